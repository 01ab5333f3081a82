# analysis.py - python-control checks of the sliding dynamics (paper eqs. 3.5-3.13)
"""Linearisation, regular form, stability and robustness bounds of the SMC design.

The controller designs on its own identified model (``auvdock_smc.design_model``);
the plant is a different model.  Every check works on the same numbers the
controller FMU uses: its design model linearised by ``control.nlsys(...).linearize``
and its own surfaces (``auvdock_smc``); the plant's model code, linearised the
same way at its own trim, is the truth the design is checked against.  The
report declares the mismatch between the two and has, per mode:

* the regular form (eq. 3.5) and the eigenvalues of A11_bar (eq. 3.9),
  continuous and for the closed loop in the boundary layer;
* the same loop at 10 Hz in discrete time, with the one-step delay of the
  Jacobi coupling and the actuator lags, |z| < 1;
* the Lyapunov solution P1 A11_bar + A11_bar^T P1 = -Q1 (``control.lyap``),
  the admissible unmatched uncertainty of eq. 3.13 and the declared one;
* the mismatch of the design model: the largest entry of A_plant - A_design
  and B_plant - B_design of the mode, relative to the plant's;
* the minimum switching gain of eq. 3.12 for the declared uncertainty set: the
  plant against the design model, at nominal and at every corner of the
  +-uncertainty box on the plant's coefficient groups;

and, for the whole loop, the spectral radius of the linearised closed loop of
the implemented controller (its integrals and actuator estimate included) with
the ZOH-discretised 16-state plant, at the plant's trim.
"""
from collections.abc import Sequence
import copy
from dataclasses import replace
import itertools
from typing import Optional

import control as ct
import numpy as np

from auvdock_plant.dynamics import PlantModel, state_derivative
from auvdock_plant.integration import DEFAULT_SUB_STEP, integrate_fixed
from auvdock_plant.parameters import REMUS100, RemusParameters
from auvdock_plant.trim import TrimPoint, trim_at_speed
from auvdock_smc.design import MODES, RIGID_STATES, SurfaceDesign, mode_model, regular_form, with_integral
from auvdock_smc.design_model import DesignModel, DesignTrim, load_design_model
from auvdock_smc.parameters import DEFAULT_GAINS, SmcGains
from auvdock_smc.sliding_mode import LineReference, SlidingModeController, actuators_from_controls

__all__ = ["linearize_plant", "linearize_design", "mode_mismatch", "mode_closed_loop", "discrete_closed_loop",
           "lyapunov_bound", "switching_gain_bound", "implemented_loop_radius", "sliding_mode_report"]

_INPUTS = ("n", "delta_s", "delta_r", "delta_rol")
_GROUPS = ("added_mass", "damping", "lift", "thrust")
# Actuator time constants [s] per control input, from the design model's servos.
_LAG = {"n": "T_prop", "delta_s": "T_fin", "delta_r": "T_fin", "delta_rol": "T_fin"}


def linearize_plant(model: Optional[PlantModel] = None, u0: float = 2.0) -> tuple[ct.StateSpace, TrimPoint]:
    """12-state rigid-body linearisation at straight, level trim, via ``control.nlsys``.

    Inputs are [n, delta_s, delta_r, delta_rol] (rps, rad), actuators at their
    commanded positions.

    Returns
    -------
    sys : control.StateSpace
    trim : TrimPoint
    """
    model = model or PlantModel.from_parameters()
    trim = trim_at_speed(u0, model)

    def updfcn(t, x, u, params):
        act = actuators_from_controls(u)
        return state_derivative(t, np.r_[x, act], np.r_[act, 0.0, 0.0, 0.0], model)[:12]

    return _linearize_rigid(updfcn, trim, "remus100"), trim


def linearize_design(design: Optional[DesignModel] = None,
                     u0: float = 2.0) -> tuple[ct.StateSpace, DesignTrim]:
    """The same linearisation of the controller's design model, at its own trim.

    Returns
    -------
    sys : control.StateSpace
    trim : DesignTrim
    """
    design = design or load_design_model()
    trim = design.trim_at_speed(u0)

    def updfcn(t, x, u, params):
        return design.rigid_body_rates(x, actuators_from_controls(u))
    return _linearize_rigid(updfcn, trim, "design_model"), trim


def _linearize_rigid(updfcn, trim, name):
    sys = ct.nlsys(updfcn, None, states=list(RIGID_STATES), inputs=list(_INPUTS),
                   outputs=list(RIGID_STATES), name=name)
    x0 = trim.state()[:12]
    c0 = [trim.n, 2.0 * trim.delta_s, trim.delta_r, 0.0]
    return sys.linearize(x0, c0)


def _mode_ss(sys_full, mode, integral):
    A, B = mode_model(np.asarray(sys_full.A), np.asarray(sys_full.B), mode)
    if integral:
        A, B = with_integral(A, B, mode)
    return ct.ss(A, B, np.eye(A.shape[0]), np.zeros((A.shape[0], 1)))


def _layer_gain(mg):
    # inside the boundary layer: s_dot = -(lam + r/phi) s
    return mg.lam + mg.r / mg.phi


def mode_closed_loop(sys_m: ct.StateSpace, S: np.ndarray, k: float) -> tuple[ct.StateSpace, np.ndarray]:
    """Closed loop of one mode with the boundary-layer (linear) SMC.

    u = -(S B)^-1 (S A + k S) x, so that s_dot = -k s; the eigenvalues are those
    of A11_bar plus -k.
    """
    A, B = np.asarray(sys_m.A), np.asarray(sys_m.B)
    K = np.linalg.solve(S @ B, S @ A + k * S)
    return ct.ss(A - B @ K, B, np.eye(A.shape[0]), 0), K


def discrete_closed_loop(sys_m: ct.StateSpace, K: np.ndarray, h: float, T_act: float,
                         delay_steps: int = 1) -> float:
    """Spectral radius of the mode loop at step h: ZOH plant, actuator lag T_act, input delay.

    The Jacobi coupling applies at t_{k+1} the command computed from the state
    at t_k: one step of delay.
    """
    A, B = np.asarray(sys_m.A), np.asarray(sys_m.B)
    n = A.shape[0]
    Ap = np.block([[A, B], [np.zeros((1, n)), -np.ones((1, 1)) / T_act]])
    Bp = np.vstack([np.zeros((n, 1)), np.ones((1, 1)) / T_act])
    d = ct.c2d(ct.ss(Ap, Bp, np.eye(n + 1), 0), h, "zoh")
    Ad, Bd = np.asarray(d.A), np.asarray(d.B)
    Kp = np.hstack([K, np.zeros((1, 1))])
    if delay_steps == 0:
        Acl = Ad - Bd @ Kp
    else:
        Acl = np.block([[Ad, Bd], [-Kp, np.zeros((1, 1))]])
    return float(np.abs(np.linalg.eigvals(Acl)).max())


def lyapunov_bound(A11_bar: np.ndarray, Q1: Optional[np.ndarray] = None) -> tuple[float, np.ndarray]:
    """Eq. 3.13: ||f_u|| < eta ||x1|| with eta = 1/2 lambda_min(Q1) / lambda_max(P1).

    P1 solves P1 A11_bar + A11_bar^T P1 = -Q1 (``control.lyap``).
    """
    n = A11_bar.shape[0]
    Q1 = np.eye(n) if Q1 is None else Q1
    P1 = np.asarray(ct.lyap(A11_bar.T, Q1))
    return 0.5 * np.linalg.eigvalsh(Q1).min() / np.linalg.eigvalsh(P1).max(), P1


def _perturbed_modes(mode, integral, trim, scale, plant=None):
    """Mode (A, B) of the nominal plant and of every corner of its +-scale uncertainty box,
    each linearised at the nominal plant's trim.  ``plant``: its parameter set (default REMUS100)."""
    out = []
    corners = [(1.0,) * len(_GROUPS)] + list(itertools.product((1 - scale, 1 + scale),
                                                               repeat=len(_GROUPS)))
    for corner in corners:
        model = PlantModel.from_parameters(plant or REMUS100, **dict(zip(_GROUPS, corner)))

        def updfcn(t, x, u, params, model=model):
            act = actuators_from_controls(u)
            return state_derivative(0.0, np.r_[x, act], np.r_[act, 0.0, 0.0, 0.0], model)[:12]
        sys_m = _mode_ss(_linearize_rigid(updfcn, trim, "corner"), mode, integral)
        out.append((corner, np.asarray(sys_m.A), np.asarray(sys_m.B)))
    return out


def mode_mismatch(A_design: np.ndarray, B_design: np.ndarray, A_plant: np.ndarray,
                  B_plant: np.ndarray) -> tuple[float, float]:
    """The design model's error in one mode: max |A_p - A_d| / max |A_p|, and the same for B."""
    return (float(np.abs(A_plant - A_design).max() / np.abs(A_plant).max()),
            float(np.abs(B_plant - B_design).max() / np.abs(B_plant).max()))


def switching_gain_bound(surface: SurfaceDesign, A: np.ndarray, B: np.ndarray, perturbed: Sequence,
                         K: np.ndarray, envelope: Sequence[float]) -> float:
    """Eq. 3.12: r >= ||S2|| ||f~_m - f_m|| + ||S1|| ||f~_u - f_u||, over the uncertainty set.

    The model error at a state x is (A~ - A) x + (B~ - B) u(x) with the
    equivalent control u = -K x, split by T_r into unmatched (f_u) and matched
    (f_m) parts; the maximum is over the corners of the uncertainty box and
    the vertices of the state ``envelope`` (half-widths per mode state).
    """
    Tr = surface.Tr
    m = B.shape[1]
    worst = 0.0
    for _, At, Bt in perturbed:
        for signs in itertools.product((-1.0, 1.0), repeat=len(envelope)):
            x = np.asarray(signs) * envelope
            df = Tr @ ((At - A) @ x + (Bt - B) @ (-K @ x))
            f_u, f_m = df[:-m], df[-m:]
            worst = max(worst, np.linalg.norm(surface.S2) * np.linalg.norm(f_m)
                        + np.linalg.norm(surface.S1) * np.linalg.norm(f_u))
    return worst


def implemented_loop_radius(controller: Optional[SlidingModeController] = None,
                            model: Optional[PlantModel] = None, h: float = 0.1,
                            settle: float = 120.0) -> float:
    """Spectral radius of the linearised loop of the *implemented* controller and the plant.

    The equilibrium is the closed loop's own: the controller and the plant
    are flown together from the plant's trim on a straight line until both
    settle (the model-error estimate takes up the design model's error, which
    a controller fed a frozen state would integrate without end).  About it,
    the controller is linearised by finite differences of its own ``update``
    (its integrals, its actuator estimate and its model-error estimate are
    states), and the 16-state plant (actuator lags and rate limits inactive)
    is discretised by ZOH.  The plant's X (north position) is not controlled,
    which leaves one eigenvalue at exactly 1; it is left out.
    """
    ctrl = controller or SlidingModeController()
    model = model or PlantModel.from_parameters()
    x0 = trim_at_speed(ctrl.gains.u_design, model).state(Z=10.0)
    ref = LineReference(x0[0], x0[7], x0[8])
    ints = [m.name for m in MODES if ctrl.gains.mode(m.name).integral]

    # its states: the integrals, the actuator estimate, the command being applied and,
    # where it has one, the model-error estimator's memory
    estimating = ctrl.model_error is not None

    def get_z(c):
        return np.r_[[c.integrals[m] for m in ints], c.actuators,
                     c.model_error.state if estimating else [], c.applied]

    def set_z(c, z):
        for i, m in enumerate(ints):
            c.integrals[m] = z[i]
        k = len(ints)
        c.actuators = z[k:k + 4].copy()
        if estimating:
            c.model_error.state = z[k + 4:k + 22]
        c.applied = z[-4:].copy()

    base = copy.deepcopy(ctrl)
    base.reset(x0[12:16])
    for _ in range(int(settle / h)):     # the closed loop, one step of delay (Jacobi)
        applied = base.applied.copy()
        base.update(x0[:12], ref, h)
        x0 = integrate_fixed(lambda t, x, a=applied: state_derivative(t, x, np.r_[a, 0, 0, 0], model),
                             0.0, x0, h, DEFAULT_SUB_STEP)
    z0 = get_z(base)

    def F(z, y):
        c = copy.deepcopy(base)
        set_z(c, z)
        c.update(y, ref, h)
        return get_z(c)

    nz, eps = z0.size, 1e-6
    Fz = np.column_stack([(F(z0 + eps * e, x0[:12]) - F(z0 - eps * e, x0[:12])) / (2 * eps)
                          for e in np.eye(nz)])
    Fy = np.column_stack([(F(z0, x0[:12] + eps * e) - F(z0, x0[:12] - eps * e)) / (2 * eps)
                          for e in np.eye(12)])
    plant = ct.nlsys(lambda t, x, u, params: state_derivative(t, x, np.r_[u, 0, 0, 0], model),
                     None, states=16, inputs=4)
    lin = ct.c2d(plant.linearize(x0, x0[12:16]), h, "zoh")
    Ad, Bd = np.asarray(lin.A), np.asarray(lin.B)
    Pz = np.zeros((4, nz))
    Pz[:, -4:] = np.eye(4)           # the plant runs on the command being applied
    Acl = np.block([[Ad, Bd @ Pz], [np.hstack([Fy, np.zeros((nz, 4))]), Fz]])
    ev = np.linalg.eigvals(Acl)
    ev = ev[np.abs(np.abs(ev) - 1.0) > 1e-6]
    return float(np.abs(ev).max())


# half-widths of the state envelope per mode, for eq. 3.12 (a lane change of 2 m)
_ENVELOPE = {"u": 0.1, "q": 0.2, "theta": 0.2, "Z": 1.0, "r": 0.2, "psi": 0.3, "Y": 1.0,
             "p": 0.2, "phi": 0.1}


def sliding_mode_report(gains: SmcGains = DEFAULT_GAINS, h: float = 0.1, uncertainty: float = 0.2,
                        plant: Optional[RemusParameters] = None) -> dict:
    """Per-mode design and stability report as a JSON-ready dict; ``passed`` sums it up.

    ``plant`` is the plant's parameter set the design is checked against (default REMUS100,
    Prestero's adjusted set; e.g. ``COEFFICIENT_SETS[2]``, a REMUS it was not identified on).
    """
    model = PlantModel.from_parameters(plant or REMUS100)
    design = load_design_model()
    sys_full, trim = linearize_design(design, gains.u_design)
    plant_sys, plant_trim = linearize_plant(model, gains.u_design)
    ctrl = SlidingModeController(gains, design)
    report = {"design_speed_mps": gains.u_design, "step_s": h, "uncertainty": uncertainty,
              "design_model": design.source,
              "trim": {"n_rps": trim.n, "theta_rad": trim.theta, "delta_s_rad": 2 * trim.delta_s},
              "plant_trim": {"n_rps": plant_trim.n, "theta_rad": plant_trim.theta,
                             "delta_s_rad": 2 * plant_trim.delta_s},
              "modes": {}}
    ok = True
    surfaces = [(mode, gains.mode(mode.name), ctrl.surfaces[mode.name], mode.name) for mode in MODES]
    # the surfaces the controller switches to, checked like the others where they differ:
    # the steer mode after a missed approach (SmcGains.retry_steer_poles) and the dive mode
    # of an approach down the docking axis (SmcGains.approach_dive)
    retry = gains.retry_steer_poles and replace(gains.steer, poles=tuple(gains.retry_steer_poles))
    by_name = {m.name: m for m in MODES}
    for mode_name, mg, surf, name in (
            ("steer", retry, ctrl.retry_steer_surface, "steer_after_go_around"),
            ("dive", gains.approach_dive, ctrl.approach_dive_surface, "dive_on_axis_approach")):
        if mg and mg != gains.mode(mode_name):
            surfaces.append((by_name[mode_name], mg, surf, name))
    for mode, mg, surf, name in surfaces:
        sys_m = _mode_ss(sys_full, mode, mg.integral)
        A, B = np.asarray(sys_m.A), np.asarray(sys_m.B)
        Tr, _, _, _, _, B2 = regular_form(A, B)
        S = surf.S
        k = _layer_gain(mg)
        cl, K = mode_closed_loop(sys_m, S, k)
        ev_sliding = np.linalg.eigvals(surf.A11_bar) if surf.A11_bar.size else np.array([])
        ev_cl = np.asarray(cl.poles())
        T_act = getattr(design.servo, _LAG[mode.input])
        rho = discrete_closed_loop(sys_m, K, h, T_act)
        rho_no_delay = discrete_closed_loop(sys_m, K, h, T_act, delay_steps=0)
        entry = {
            "states": list(mode.states) + (["int_" + mode.tracked] if mg.integral else []),
            "input": mode.input,
            "S": S[0].tolist(),
            "Tr_B": (Tr @ B).ravel().tolist(), "B2": B2.ravel().tolist(),
            "designed_poles": list(mg.poles),
            "sliding_eigenvalues": [complex(e).real for e in ev_sliding],
            "closed_loop_eigenvalues": [[complex(e).real, complex(e).imag] for e in ev_cl],
            "layer_gain_per_s": k,
            "discrete_spectral_radius": rho,
            "discrete_spectral_radius_no_delay": rho_no_delay,
        }
        checks = {"sliding_stable": bool(np.all(np.real(ev_sliding) < 0)),
                  "closed_loop_stable": bool(np.all(np.real(ev_cl) < 0)),
                  "discrete_stable": bool(rho < 1.0)}
        if surf.A11_bar.size:
            eta, P1 = lyapunov_bound(surf.A11_bar)
            perturbed = _perturbed_modes(mode, mg.integral, plant_trim, uncertainty, plant)
            mis_A, mis_B = mode_mismatch(A, B, perturbed[0][1], perturbed[0][2])
            S1, S2 = surf.S1, surf.S2
            Kx = np.linalg.solve(S2, S1)
            # unmatched error on the surface: f_u = (dA11 - dA12 S2^-1 S1) x1, in regular form
            declared = 0.0
            n1 = surf.A11_bar.shape[0]
            for _, At, _ in perturbed:
                dA = Tr @ (At - A) @ Tr.T
                declared = max(declared, np.linalg.norm(dA[:n1, :n1] - dA[:n1, n1:] @ Kx, 2))
            env = np.array([_ENVELOPE.get(s, 1.0) for s in mode.states]
                           + ([1.0] if mg.integral else []))
            r_min = switching_gain_bound(surf, A, B, perturbed, K, env)
            entry.update(design_mismatch_A=mis_A, design_mismatch_B=mis_B,
                         lyapunov_eta=float(eta), lyapunov_P1=P1.tolist(),
                         unmatched_uncertainty_declared=float(declared),
                         switching_gain_r=mg.r, switching_gain_min=float(r_min))
            checks.update(unmatched_within_bound=bool(declared < eta),
                          switching_gain_sufficient=bool(mg.r >= r_min))
        entry["checks"] = checks
        ok = ok and all(checks.values())
        report["modes"][name] = entry
    report["implemented_loop_spectral_radius"] = implemented_loop_radius(ctrl, model, h)
    report["implemented_loop_stable"] = bool(report["implemented_loop_spectral_radius"] < 1.0)
    report["passed"] = bool(ok and report["implemented_loop_stable"])
    return report


def format_report(report: dict) -> str:
    """The report as text, one block per mode."""
    lines = [f"SMC design at u = {report['design_speed_mps']} m/s, step {report['step_s']} s, "
             f"on the design model ({report['design_model']}); checked against the plant, "
             f"nominal and +-{100 * report['uncertainty']:.0f} % on its coefficient groups"]
    for name, m in report["modes"].items():
        lines.append(f"\n[{name}] states {m['states']}, input {m['input']}")
        lines.append(f"  S = {np.round(m['S'], 4).tolist()}   T_r B = {np.round(m['Tr_B'], 4).tolist()}")
        lines.append(f"  sliding eigenvalues {np.round(m['sliding_eigenvalues'], 4).tolist()} "
                     f"(designed {m['designed_poles']})")
        lines.append(f"  layer gain {m['layer_gain_per_s']:.2f} 1/s; discrete |z|max "
                     f"{m['discrete_spectral_radius']:.4f} with delay, "
                     f"{m['discrete_spectral_radius_no_delay']:.4f} without")
        if "lyapunov_eta" in m:
            lines.append(f"  design model against the plant: A off by {100 * m['design_mismatch_A']:.0f} %, "
                         f"B by {100 * m['design_mismatch_B']:.0f} % (largest entry)")
            lines.append(f"  eq. 3.13: eta = {m['lyapunov_eta']:.4f}, declared unmatched "
                         f"{m['unmatched_uncertainty_declared']:.4f}")
            lines.append(f"  eq. 3.12: r = {m['switching_gain_r']:.3f} >= r_min = "
                         f"{m['switching_gain_min']:.3f}?")
        lines.append("  checks: " + ", ".join(f"{k} {'OK' if v else 'FAIL'}"
                                              for k, v in m["checks"].items()))
    lines.append(f"\nimplemented loop (controller + 16-state plant, 10 Hz, delay): |z|max = "
                 f"{report['implemented_loop_spectral_radius']:.4f}")
    lines.append("PASSED" if report["passed"] else "FAILED")
    return "\n".join(lines)
