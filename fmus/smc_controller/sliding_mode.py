# sliding_mode.py - the four-mode sliding-mode autopilot (paper sec. 3.2, eq. 3.11)
"""Sliding-mode control of REMUS in the four decoupled modes of Table 3.

For each mode the error vector e (in the mode's states) gives s = S e, and the
control makes

    s_dot = -lam s - r sat(s / phi)                          (eq. 3.11, Phi = -lam)

using the autopilot's *design model* for the known terms: the rates
nu_dot(x, delta) come from its identified manoeuvring model
(:mod:`auvdock_smc.design_model`, no plant code) at the measured state and
the estimated actuator positions, corrected by the estimate of that model's
error (:class:`ModelErrorEstimator`), and the control effectiveness from the
linearised B scaled with u^2 (fin lift goes with u^2).
This is eq. 3.11 written in the mode's original coordinates: since T_r is
orthogonal, S2 B2 = S B and A_s1 x1 + A_ss s + S2 f_m + S1 f_u = S x_dot.
The three fin modes share one 3x3 solve, so their cross-couplings in the
known model are cancelled too; what the model gets wrong is left to the
switching term.

Angles tracked: in the dive and steer modes Table 3's theta and psi are
replaced by the flight-path angle gamma and the course chi of the measured
ground velocity, the angles the position errors really turn with.  They equal
theta and psi when v = w = 0 and there is no current; with them the sideslip,
the angle of attack and a cross current leave no steady offset, and their
rates (affine in nu_dot, so in the fins) enter the equivalent control exactly.

Saturation: the commands are clipped at +-30 deg and +-20 rps.  While clipped
the sliding condition cannot hold; there is no integrator to wind up, and the
cross-track errors enter s clipped at +-e_max, so a large offset is approached
at a bounded intercept angle instead of by a long saturated turn.  Once the
commands leave the limits, s returns to its layer at the rate lam.
"""
from collections.abc import Sequence
import copy
from dataclasses import dataclass
import math
from typing import Annotated, Optional

import numpy as np

from auvdock_fmu_base.kinematics import rotation_zyx, ssa
from auvdock_fmu_base.state_codec import Count, Keys, Shape
from auvdock_fmu_base.vehicle import FIN_POST_X
from auvdock_guidance.reference import LineReference, TrackReference

from .design import CONTROL_INPUTS, MODES, linearize, mode_model, sliding_surface, with_integral
from .design_model import DesignModel, DesignTrim, load_design_model
from .parameters import DEFAULT_GAINS

__all__ = ["TrackReference", "LineReference", "SlidingModeController", "ModelErrorEstimator", "SmcState",
           "rigid_body_linearization", "boundary_sat", "actuators_from_controls"]

def boundary_sat(x: float) -> float:
    """sat(x) = x for |x| <= 1, sign(x) beyond (the boundary-layer switching function)."""
    return min(max(x, -1.0), 1.0)


def actuators_from_controls(c: Sequence[float]) -> np.ndarray:
    """[n, delta_s, delta_r, delta_rol] -> plant actuators [n, delta_r, delta_sp, delta_ss]."""
    n, ds, dr, drol = c
    return np.array([n, dr, 0.5 * (ds + drol), 0.5 * (ds - drol)])


def rigid_body_linearization(model: DesignModel, trim: DesignTrim) -> tuple[np.ndarray, np.ndarray]:
    """A (12x12), B (12x4) of the design model at a trim, inputs [n, delta_s, delta_r, delta_rol].

    The actuators are taken at their commanded positions (the lags are left
    out of the design and checked in the analysis).
    """
    x0 = trim.state()[:12]
    c0 = np.array([trim.n, 2.0 * trim.delta_s, trim.delta_r, 0.0])
    return linearize(lambda x, c: model.rigid_body_rates(x, actuators_from_controls(c)), x0, c0)


class ModelErrorEstimator:
    """The design model's error in the body accelerations, from the measured velocities.

    Over the last step the measured nu changed by nu_k - nu_{k-1}; the model,
    at the measured states and the estimated actuators, predicted the
    trapezoidal mean of its nu_dot at both ends.  The difference, low-passed
    with time constant ``tau``, is the estimate d, and the equivalent control
    uses nu_dot_model + d (time-delay estimation of the perturbation).  It
    takes up what no fixed switching gain covers well: an unstable hull whose
    damping or added mass the model gets wrong, the water's acceleration in
    a wave, fin lift beyond the model.  ``bound`` clips each component.
    """

    def __init__(self, tau, bound=(0.5, 0.5, 0.5, 2.0, 2.0, 2.0)):
        self.tau, self.bound = tau, np.asarray(bound, float)
        self.reset()

    def reset(self):
        self.nu_prev = np.full(6, np.nan)
        self.nu_dot_prev = np.full(6, np.nan)
        self.d = np.zeros(6)

    def update(self, nu, nu_dot_model, h):
        """Take the step's measurement; returns the estimate d [m/s^2, rad/s^2, body]."""
        nu, nu_dot_model = np.asarray(nu, float), np.asarray(nu_dot_model, float)
        if np.all(np.isfinite(self.nu_prev)):
            raw = (nu - self.nu_prev) / h - 0.5 * (nu_dot_model + self.nu_dot_prev)
            self.d = self.d + h / (self.tau + h) * (np.clip(raw, -self.bound, self.bound) - self.d)
        self.nu_prev, self.nu_dot_prev = nu.copy(), nu_dot_model.copy()
        return self.d

    @property
    def state(self):
        """The estimator's states as one vector (for the linearisation in the analysis)."""
        return np.r_[self.nu_prev, self.nu_dot_prev, self.d]

    @state.setter
    def state(self, z):
        z = np.asarray(z, float)
        self.nu_prev, self.nu_dot_prev, self.d = z[0:6].copy(), z[6:12].copy(), z[12:18].copy()


@dataclass
class SmcState:
    """What the SMC carries between steps; its design is rebuilt from the gains.

    Attributes
    ----------
    actuators, applied : ndarray (4,)   the actuators as estimated, and the commands the plant
                                        uses now [rps, rad]
    integrals : dict                    int(e_tracked) dt of each mode
    flow_turn : tuple or None           the last flow-turn references (w_c, g_c) [rad/s]; None
                                        before the first step that fed them
    model_error : ndarray (18,) or None the model-error estimator's states (nu_prev, nu_dot_prev, d;
                                        nan before its first step); None where the gains have none
    after_go_around, axis_approach, approach : the host's switches (see SlidingModeController)
    integrals_approach : int            the approach the integral states were gathered on
    """

    actuators: Annotated[np.ndarray, Shape((4,))]
    applied: Annotated[np.ndarray, Shape((4,))]
    integrals: Annotated[dict[str, float], Keys(tuple(m.name for m in MODES))]
    flow_turn: Optional[tuple[float, float]]
    model_error: Optional[Annotated[np.ndarray, Shape((18,), finite=False)]]
    after_go_around: bool
    axis_approach: bool
    approach: Annotated[int, Count(0, 2 ** 31 - 1)]
    integrals_approach: Annotated[int, Count(0, 2 ** 31 - 1)]


class SlidingModeController:
    """The autopilot's SMC: design at construction, one :meth:`update` per control step.

    Parameters
    ----------
    gains : SmcGains
    model : DesignModel, optional
        The model used for the equivalent control and the design (default:
        the identified one the controller ships, ``load_design_model()``).

    Attributes
    ----------
    surfaces : dict
        The SurfaceDesign of each mode.
    retry_steer_surface : SurfaceDesign
        The steer mode's surface on ``gains.retry_steer_poles``.
    approach_dive_surface : SurfaceDesign
        The dive mode's surface on ``gains.approach_dive``'s poles.
    after_go_around : bool
        Set by the host once an approach was missed: the steer mode then slides
        on ``retry_steer_surface``.
    axis_approach : bool
        Set by the host while the vehicle approaches down the docking axis from
        the run-in: the dive mode then slides on ``approach_dive_surface``, with
        ``gains.approach_dive``'s reaching law, unless an approach was missed
        before (``after_go_around``: then the first approach's dive gains).
    approach : int
        Set by the host: the docking approach being flown (the guidance's
        attempts, 0 before the first).  When it changes the integral states
        restart from zero: they hold the steady error of the flight before it
        (a homing at its own speed, a go-around), not the approach's.
    """

    def __init__(self, gains=DEFAULT_GAINS, model=None):
        self.gains = gains
        self.model = model or load_design_model()
        self.trim = self.model.trim_at_speed(gains.u_design)
        self.A, self.B = rigid_body_linearization(self.model, self.trim)
        self.surfaces = {}
        for mode in MODES:
            A_m, B_m = mode_model(self.A, self.B, mode)
            if gains.mode(mode.name).integral:
                A_m, B_m = with_integral(A_m, B_m, mode)
            self.surfaces[mode.name] = sliding_surface(
                A_m, B_m, gains.mode(mode.name).poles, rate_index=mode.states.index(mode.rate))
            if mode.name == "steer":
                poles = gains.retry_steer_poles or gains.steer.poles
                self.retry_steer_surface = sliding_surface(A_m, B_m, poles,
                                                           rate_index=mode.states.index(mode.rate))
            if mode.name == "dive":
                poles = (gains.approach_dive or gains.dive).poles
                self.approach_dive_surface = sliding_surface(A_m, B_m, poles,
                                                             rate_index=mode.states.index(mode.rate))
        # after a go-around the steer mode slides on the retry poles (SmcGains.retry_steer_poles)
        self.after_go_around = False
        # on an approach down the docking axis the dive mode slides on the approach
        # surface, with its gains (SmcGains.approach_dive)
        self.axis_approach = False
        self.approach = 0
        self._integrals_approach = 0     # the approach the integral states were gathered on
        self._k_alpha, self._k_beta = self._quasi_steady_flow_angles()
        fin_cols = [CONTROL_INPUTS.index(k) for k in ("delta_s", "delta_r", "delta_rol")]
        # fin effectiveness per u^2, at the design speed
        self._B_fin = self.B[:6, fin_cols] / gains.u_design**2
        trim_act = actuators_from_controls([self.trim.n, 2 * self.trim.delta_s,
                                             self.trim.delta_r, 0.0])
        self.reset(trim_act)

    def _quasi_steady_flow_angles(self):
        """w per q and v per r in a steady pitching or turning manoeuvre (linear model).

        Turning the flight path needs lift from the hull, so the angle of attack
        follows the path's curvature: alpha ~ (w/q) gamma_dot / U.  On a path whose
        curvature changes (the heave) the pitch rate must lead the flight-path
        rate by alpha_dot; likewise the yaw rate lags the course rate by beta_dot.
        """
        A, B = self.A, self.B
        pairs = {}
        for rows, state, inp, rate in (((2, 4), 2, 1, 4), ((1, 5), 1, 2, 5)):
            M = np.array([[A[i, state], B[i, inp]] for i in rows])
            rhs = -np.array([A[i, rate] for i in rows])
            pairs[state] = np.linalg.solve(M, rhs)[0]
        return pairs[2], pairs[1]

    def reset(self, actuators):
        """Start with the actuators at ``actuators`` = [n, delta_r, delta_sp, delta_ss]."""
        self.actuators = np.array(actuators, dtype=float)   # estimate at the current time
        self.applied = self.actuators.copy()                # command the plant uses now
        self.integrals = {m.name: 0.0 for m in MODES}       # int(e_tracked) dt per mode
        self._flow_turn = None                              # last (w_c, g_c), see errors()
        tau = self.gains.model_error_tau
        self.model_error = None if tau is None else ModelErrorEstimator(tau)

    def saved_state(self) -> SmcState:
        """The state it carries between steps (see :class:`SmcState`)."""
        return SmcState(self.actuators, self.applied, dict(self.integrals), self._flow_turn,
                        None if self.model_error is None else self.model_error.state,
                        self.after_go_around, self.axis_approach, self.approach, self._integrals_approach)

    def restored(self, s: SmcState) -> "SlidingModeController":
        """A copy of this controller in the state ``s``: its design is shared, not redone."""
        if (s.model_error is None) != (self.model_error is None):
            raise ValueError("model_error: the gains " + ("have no" if self.model_error is None else "have a")
                             + " model-error estimator")
        ctrl = copy.copy(self)
        ctrl.actuators, ctrl.applied, ctrl.integrals = s.actuators, s.applied, dict(s.integrals)
        ctrl._flow_turn = s.flow_turn
        if s.model_error is not None:
            ctrl.model_error = ModelErrorEstimator(self.model_error.tau, self.model_error.bound)
            ctrl.model_error.state = s.model_error
        ctrl.after_go_around, ctrl.axis_approach = s.after_go_around, s.axis_approach
        ctrl.approach = s.approach
        ctrl._integrals_approach = s.integrals_approach
        return ctrl

    def _propagate(self, h):
        # the design model's servos, run on the command they are being given
        self.actuators = self.model.servo.advance(self.applied, self.actuators, h)

    def errors(self, y, ref, current_rate=None, h=None):
        """Per mode: the error vector e (ordered as the mode's states, plus the
        integral state where the mode has one) and the known part of e_dot.

        The dive and steer modes use the flight-path angle and the course of
        the measured ground velocity in place of theta and psi; positions come
        from the path frame, clipped to +-e_max.

        Parameters
        ----------
        y : array_like (12,)  measured [u v w p q r X Y Z phi theta psi]
        ref : TrackReference
        current_rate : array_like (3,), optional
            The water's acceleration [m/s^2, NED]; None leaves the turning it
            gives the ground velocity to the feedback.  Called once per step
            with it (the rate feed-forward differences it over ``h``).
        h : float, optional
            The control step [s].

        Returns
        -------
        dict
            mode -> (e, e_dot_known, tracked, nu_coef): e_dot = e_dot_known +
            nu_coef @ nu_dot, where nu_dot (the body accelerations) comes from
            the model; tracked is the error the integral state integrates.
        """
        u, v, w, p, q, r = y[0:6]
        phi, theta, psi = y[9], y[10], y[11]
        sphi, cphi, sth, cth = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
        spsi, cpsi = math.sin(psi), math.cos(psi)
        emax = self.gains.e_max
        # NED velocity J(eta) nu, exact
        X_dot = (cpsi * cth * u + (-spsi * cphi + cpsi * sth * sphi) * v
                 + (spsi * sphi + cpsi * cphi * sth) * w)
        Y_dot = (spsi * cth * u + (cpsi * cphi + sphi * sth * spsi) * v
                 + (-cpsi * sphi + sth * spsi * cphi) * w)
        Z_dot = -sth * u + cth * sphi * v + cth * cphi * w
        U_h = max(math.hypot(X_dot, Y_dot), 0.3)
        U = max(math.sqrt(X_dot**2 + Y_dot**2 + Z_dot**2), 0.3)
        # path frame: horizontal normal n = (-sin psi_p, cos psi_p); errors and their rates
        sp, cp = math.sin(ref.psi), math.cos(ref.psi)
        vr, ar, jr = ref.velocity, ref.acceleration, ref.jerk
        ey = -sp * (y[6] - ref.point[0]) + cp * (y[7] - ref.point[1])
        ey_dot = -sp * (X_dot - vr[0]) + cp * (Y_dot - vr[1])
        ez = y[8] - ref.point[2]
        ez_dot = Z_dot - vr[2]
        # Course chi and flight-path angle gamma of the ground velocity: the
        # angles the position errors really turn with (in a current they differ
        # from psi and theta by the crab and the angle of attack).  Their rates
        # are affine in nu_dot: d/dt(R nu) = R S(omega) nu + R nu_dot.
        R = rotation_zyx(phi, theta, psi)
        acc_known = R @ np.cross(y[3:6], y[0:3])
        c_chi = np.array([-Y_dot, X_dot, 0.0]) / U_h**2
        chi, chi_dot_known, chi_nu = math.atan2(Y_dot, X_dot), c_chi @ acc_known, c_chi @ R
        c_gam = np.array([Z_dot * X_dot, Z_dot * Y_dot, -U_h**2]) / (U_h * U**2)
        gam, gam_dot_known, gam_nu = math.atan2(-Z_dot, U_h), c_gam @ acc_known, c_gam @ R
        # the course and climb that make the error rates zero, and their rates
        vn, an, jn = (-sp * vr[0] + cp * vr[1], -sp * ar[0] + cp * ar[1], -sp * jr[0] + cp * jr[1])
        cs = min(max(vn / U_h, -0.9), 0.9)
        chi_d = ref.psi + math.asin(cs)
        k_psi = 1.0 / (U_h * math.sqrt(1.0 - cs * cs))
        r_d = ref.psi_rate + an * k_psi
        r_d_dot = jn * k_psi
        r_d -= self._k_beta * r_d_dot / U_h         # the sideslip's rate
        sg = min(max(math.sin(ref.gamma) - vr[2] / U, -0.9), 0.9)
        gam_d = math.asin(sg)
        k_th = 1.0 / (U * math.sqrt(1.0 - sg * sg))
        q_d = ref.gamma_rate - ar[2] * k_th
        q_d_dot = -jr[2] * k_th
        q_d += self._k_alpha * q_d_dot / U          # the angle of attack's rate, see above
        # The water's acceleration turns the ground velocity by itself (a wave
        # carries the hull with it): at a fixed velocity through the water the
        # course and the climb turn at w_c = c_chi . c_dot and g_c = c_gam . c_dot.
        # The hull's own rates must make up the rest, so r and q are asked for
        # r_d - w_c and q_d - g_c, with the rates of w_c and g_c (a finite
        # difference over the step) in their derivatives.  The course and climb
        # errors keep r_d and q_d.  Without this the wave's turning entered the
        # sliding dynamics unmatched, below their 0.35-0.45 rad/s poles: a
        # 6-9 s swell left 10-20 cm of path error.
        r_ref, q_ref = r_d, q_d
        if current_rate is not None:
            c_dot = np.asarray(current_rate, float)
            w_c, g_c = float(c_chi @ c_dot), float(c_gam @ c_dot)
            if self._flow_turn is not None and h:
                r_d_dot -= (w_c - self._flow_turn[0]) / h
                q_d_dot -= (g_c - self._flow_turn[1]) / h
            self._flow_turn = (w_c, g_c)
            r_ref, q_ref = r_d - w_c, q_d - g_c
        e_z, e_y = min(max(ez, -emax), emax), min(max(ey, -emax), emax)
        zero = np.zeros(3)
        # per state: (error, known part of its rate, coefficients of its rate on
        # nu_dot = [u v w p q r]_dot); the model supplies nu_dot
        unit = lambda i: np.eye(6)[i]  # noqa: E731
        table = {
            "u": (u - ref.u_ref, 0.0, unit(0)),
            "p": (p, 0.0, unit(3)), "q": (q - q_ref, -q_d_dot, unit(4)),
            "r": (r - r_ref, -r_d_dot, unit(5)),
            "phi": (phi, p + (q * sphi + r * cphi) * math.tan(theta), np.zeros(6)),
            "theta": (gam - gam_d, gam_dot_known - q_d, np.r_[gam_nu, zero]),
            "psi": (ssa(chi - chi_d), chi_dot_known - r_d, np.r_[chi_nu, zero]),
            "Z": (e_z, ez_dot if abs(ez) < emax else 0.0, np.zeros(6)),
            "Y": (e_y, ey_dot if abs(ey) < emax else 0.0, np.zeros(6)),
        }
        result = {}
        for mode in MODES:
            e = [table[k][0] for k in mode.states]
            de = [table[k][1] for k in mode.states]
            coef = [table[k][2] for k in mode.states]
            tracked = table[mode.tracked][0]
            if self.gains.mode(mode.name).integral:
                e, de, coef = e + [self.integrals[mode.name]], de + [tracked], coef + [np.zeros(6)]
            result[mode.name] = (np.array(e), np.array(de), tracked, np.array(coef))
        return result

    def fin_limits(self, y, current):
        """Command bounds of the rudder and of each stern plane [rad]: +-fin_max, narrowed to
        the deflections within fin_stall + stall_margin of the fin's local flow angle.

        The flow angles at the fin post x_fin: rudder alpha_e = delta_r -
        atan2(v + r x_fin, u), stern plane alpha_e = delta_s + atan2(w - q x_fin,
        u), through the water, with the roll-rate terms of the individual fins
        left out.
        """
        g = self.gains
        fmax = g.fin_max
        if g.stall_margin is None:
            return (-fmax, fmax), (-fmax, fmax)
        y = np.asarray(y, float)
        u, v, w = np.asarray(y[0:3]) - rotation_zyx(y[9], y[10], y[11]).T @ np.asarray(current, float)
        q, r = y[4], y[5]
        u = max(u, 0.1)
        reach = g.fin_stall + g.stall_margin

        def bounds(centre):
            lo, hi = max(-fmax, centre - reach), min(fmax, centre + reach)
            return (lo, hi) if lo < hi else (-fmax, fmax)
        return (bounds(math.atan2(v + r * FIN_POST_X, u)), bounds(-math.atan2(w - q * FIN_POST_X, u)))

    def update(self, y, ref, h, current=(0.0, 0.0, 0.0), current_rate=(0.0, 0.0, 0.0)):
        """One control step from the measured state y at t_k; returns (commands, s).

        commands = [n_cmd, delta_r_cmd, delta_sp_cmd, delta_ss_cmd] (rps, rad),
        already within the limits; s = {mode: value}.  The commands act from
        t_{k+1} (one step of delay, the Jacobi coupling); the actuator estimate
        is advanced on that assumption.  ``current`` is the measured ocean
        current [m/s, NED] (e.g. from a DVL); the model's hydrodynamics use the
        velocity relative to it.  ``current_rate`` is its rate [m/s^2, NED]:
        in a wave the water accelerates and carries the vehicle with it.
        """
        y = np.asarray(y, dtype=float)
        c = np.r_[np.asarray(current, dtype=float), np.asarray(current_rate, dtype=float)]
        if self.approach != self._integrals_approach:
            # carried from a homing into the approach in a swell, they would hold the homing's
            # error, wound up, and cost centimetres at the cage (docs/design/tuning-rationale.md,
            # docking speed and integral action)
            self.integrals = dict.fromkeys(self.integrals, 0.0)
            self._integrals_approach = self.approach
        g, model = self.gains, self.model
        act = self.actuators
        nu_dot = model.accelerations(y[0:6], y[6:12], act, c[:3], c[3:])
        d = np.zeros(6) if self.model_error is None else self.model_error.update(y[0:6], nu_dot, h)
        nu_dot = nu_dot + d
        err = self.errors(y, ref, c[3:] if g.flow_turn_feedforward else None, h)
        S = {m: self.surfaces[m].S[0] for m in err}
        if self.after_go_around:
            S["steer"] = self.retry_steer_surface.S[0]
        mg = {m: g.mode(m) for m in err}
        if self.axis_approach and not self.after_go_around and g.approach_dive:
            S["dive"], mg["dive"] = self.approach_dive_surface.S[0], g.approach_dive
        s = {m: float(S[m] @ err[m][0]) for m in err}
        s_dot_des = {m: -mg[m].lam * s[m] - mg[m].r * boundary_sat(s[m] / mg[m].phi) for m in s}
        # s_dot = S . e_dot: the body-velocity entries come from the model,
        # nu_dot0 + B (delta - delta_est); the others are known kinematics
        nu_row = {m: S[m] @ err[m][3] for m in err}    # s_dot = nu_row . nu_dot + known
        s_dot_free = {m: float(S[m] @ err[m][1] + nu_row[m] @ nu_dot) for m in err}

        # the propeller and the fins see the water: surge relative to the current
        u = y[0] - (rotation_zyx(y[9], y[10], y[11]).T @ c[:3])[0]
        # fin modes: one 3x3 solve in [delta_s, delta_r, delta_rol]
        names = ("dive", "steer", "roll")
        B_fin = self._B_fin * max(u, 0.5 * g.u_design) ** 2
        G = np.array([nu_row[m] @ B_fin for m in names])
        rhs = np.array([s_dot_des[m] - s_dot_free[m] for m in names])
        d_s, d_r, d_rol = np.linalg.solve(G, rhs)
        ds = act[2] + act[3] + d_s
        drol = act[2] - act[3] + d_rol
        dr = act[1] + d_r

        # surge, after the fins so that their drag at the new angles is known:
        # u_dot = u_dot0 + a_T(n) - a_T(n_est), solved for n; then the
        # known first-order propeller lag T_prop is sped up to T_prop_closed by a
        # lead on the command (bounded by the +-20 rps limit and the rate limit)
        act_new = act.copy()
        act_new[1:] = (dr, 0.5 * (ds + drol), 0.5 * (ds - drol))
        u_dot0 = model.accelerations(y[0:6], y[6:12], act_new, c[:3], c[3:])[0] + d[0]
        a_new = model.thrust_acceleration(act[0], u) \
            + s_dot_des["surge"] - s_dot_free["surge"] + nu_dot[0] - u_dot0
        n_req = model.propeller_speed_for_acceleration(a_new, u)
        lead = (1.0 - math.exp(-h / g.T_prop_closed)) / (1.0 - math.exp(-h / model.servo.T_prop))
        n_cmd = act[0] + lead * (n_req - act[0])

        # limits: the stern-plane sum (depth) has priority over the difference (roll)
        (lo_r, hi_r), (lo_s, hi_s) = self.fin_limits(y, c[:3])
        clipped = {"surge": abs(n_cmd) > g.n_max, "dive": not 2 * lo_s <= ds <= 2 * hi_s,
                   "steer": not lo_r <= dr <= hi_r}
        ds = min(max(ds, 2 * lo_s), 2 * hi_s)
        room = 2 * min(0.5 * ds - lo_s, hi_s - 0.5 * ds)
        clipped["roll"] = abs(drol) > room
        drol = min(max(drol, -room), room)
        cmd = np.array([min(max(n_cmd, -g.n_max), g.n_max), min(max(dr, lo_r), hi_r),
                        0.5 * (ds + drol), 0.5 * (ds - drol)])

        # conditional integration (anti-windup): integrate only near the
        # target and never while the mode's command is clipped
        for m in err:
            band = g.e_int * (0.1 if m == "surge" else 1.0)
            if g.mode(m).integral and not clipped[m] and abs(err[m][2]) < band:
                self.integrals[m] += h * err[m][2]
        self._propagate(h)
        self.applied = cmd
        return cmd, s
