# hydrodynamics.py - drag, body lift, fin lift with stall, propeller (Prestero 2001, ch. 4)
"""Hydrodynamic forces on REMUS, all from the velocity relative to the water, nu_r.

Each force function returns a generalised force tau = (X, Y, Z, K, M, N) in
body axes (forces in N, moments in N m about the CB), on the right-hand side
of M nu_dot + C nu + D nu + g = tau, as a tuple of floats.
"""
from collections.abc import Sequence
import math

import numpy as np

from .parameters import RemusParameters

__all__ = ["linear_damping_matrix", "linear_damping_at_rest", "quadratic_drag", "body_lift", "FINS",
           "fin_forces", "propeller_forces", "propeller_speed_for_thrust"]


def linear_damping_matrix(p: RemusParameters, M: np.ndarray, U_r: float) -> np.ndarray:
    """Low-speed linear damping D_L(U_r), faded out with exp(-k U_r) (after Fossen 2021).

    D_L = diag(M11/T_surge, M22/T_sway, M33/T_heave, 2 zeta_roll w_roll M44,
    2 zeta_pitch w_pitch M55, M66/T_yaw) exp(-k U_r), with w = sqrt(BG_z W / M_ii).
    """
    return np.diag(np.asarray(linear_damping_at_rest(p, M)) * math.exp(-p.linear_damping_fade * U_r))


def linear_damping_at_rest(p: RemusParameters, M: np.ndarray) -> tuple:
    """The diagonal of D_L(0) (see :func:`linear_damping_matrix`), a constant of the model."""
    bg = p.z_g * p.W - p.z_b * p.B
    w_roll = math.sqrt(bg / M[3, 3])
    w_pitch = math.sqrt(bg / M[4, 4])
    return (M[0, 0] / p.T_surge, M[1, 1] / p.T_sway, M[2, 2] / p.T_heave,
            2.0 * p.zeta_roll * w_roll * M[3, 3], 2.0 * p.zeta_pitch * w_pitch * M[4, 4],
            M[5, 5] / p.T_yaw)


# The term functions below take and return plain floats and tuples: they run
# four times per RK4 sub-step, where numpy's per-call overhead on 6-vectors
# would cost more than the arithmetic.

def quadratic_drag(p: RemusParameters, nu_r: Sequence[float]) -> tuple:
    """Axial and cross-flow drag, Prestero eqs. 4.2-4.11 (sign already in the coefficients)."""
    u, v, w, pr, q, r = nu_r
    return (p.X_uu * u * abs(u),
            p.Y_vv * v * abs(v) + p.Y_rr * r * abs(r),
            p.Z_ww * w * abs(w) + p.Z_qq * q * abs(q),
            p.K_pp * pr * abs(pr),
            p.M_ww * w * abs(w) + p.M_qq * q * abs(q),
            p.N_vv * v * abs(v) + p.N_rr * r * abs(r))


def body_lift(p: RemusParameters, nu_r: Sequence[float]) -> tuple:
    """Hull lift and its moment about the CB, Prestero eqs. 4.34-4.37 (body-lift parts)."""
    u, v, w = nu_r[0], nu_r[1], nu_r[2]
    return (0.0, p.Y_uv_body * u * v, p.Z_uw_body * u * w, 0.0,
            p.M_uw_body * u * w, p.N_uv_body * u * v)


# The four cruciform fins: name, which plane they lift in, and (y, z) of the
# centre of pressure in units of the fin arm.  Rudder fins lift along +y; the
# stern planes along z.  Both halves of the rudder take the rudder angle.
FINS = (("rudder_upper", "vertical", 0.0, -1.0),
        ("rudder_lower", "vertical", 0.0, 1.0),
        ("stern_port", "horizontal", -1.0, 0.0),
        ("stern_starboard", "horizontal", 1.0, 0.0))


def fin_forces(p: RemusParameters, nu_r: Sequence[float], delta_r: float, delta_sp: float,
               delta_ss: float) -> tuple[tuple, tuple]:
    """Lift and induced drag of the four fins, each at its own position (r x F).

    For each fin the local flow is v_fin = v_r + omega x r_fin.  The effective
    angle of attack is the deflection minus the local flow angle,

    rudder:      alpha_e = delta_r - atan2(v_fin, u_fin)
    stern plane: alpha_e = delta_s + atan2(w_fin, u_fin)

    (Prestero's sign convention: +delta_r gives +Y, +delta_s gives -Z, i.e. the
    nose pitches down).  The lift is K u_fin^2 sat(alpha_e), with K half of
    Prestero's per-pair coefficient and sat() the stall clip at +-fin_stall;
    for small angles this is exactly Prestero's Y_uu_delta_r u^2 delta_r +
    Y_uvf u v + Y_urf u r (and the N, Z, M twins).  The induced drag is
    L C_L / (pi AR_e), which is the delta^2 term of Table 2 of the paper.

    Returns
    -------
    tau : tuple of 6 floats
    alpha_e : tuple of 4 floats
        Effective angles of attack of the fins in FINS order [rad], unclipped.
    """
    u, v, w, pr, q, r = nu_r
    k_fin = 0.5 * p.fin_lift_per_pair
    drag_per_lift = p.fin_lift_slope / (math.pi * p.fin_aspect_ratio)
    stall, x_f, arm = p.fin_stall, p.x_fin, p.fin_arm
    deflection = (delta_r, delta_r, delta_sp, delta_ss)
    X = Y = Z = K = M = N = 0.0
    alpha = []
    for (_, plane, ky, kz), delta in zip(FINS, deflection):
        y_f, z_f = ky * arm, kz * arm
        # v_fin = v_r + omega x r_fin, written out
        u_f = u + q * z_f - r * y_f
        if plane == "vertical":
            a = delta - math.atan2(v + r * x_f - pr * z_f, u_f)
        else:
            a = delta + math.atan2(w + pr * y_f - q * x_f, u_f)
        alpha.append(a)
        a_sat = min(max(a, -stall), stall)
        lift = k_fin * u_f * u_f * a_sat
        fx = -abs(lift) * drag_per_lift * abs(a_sat)
        fy, fz = (lift, 0.0) if plane == "vertical" else (0.0, -lift)
        # r_fin x F
        X += fx
        Y += fy
        Z += fz
        K += y_f * fz - z_f * fy
        M += z_f * fx - x_f * fz
        N += x_f * fy - y_f * fx
    return (X, Y, Z, K, M, N), tuple(alpha)


def propeller_forces(p: RemusParameters, n: float, u_r: float) -> tuple:
    """Thrust and shaft torque reaction, K_T and K_Q linear in the advance ratio J.

    T = rho D^4 K_T(J) n|n|, Q = rho D^5 K_Q(J) n|n|, J = (1-w) u_r / (n D)
    (Fossen 2021, eq. 9.6 and remus100.py), written without dividing by n so
    that it holds at n = 0.  In reverse (n < 0) only the bollard coefficients
    are used.  The torque reaction rolls the vehicle to port (Prestero's
    K_prop < 0, the -5.3 deg roll offset).
    """
    D = p.prop_diameter
    Va = p.wake_factor * u_r
    if n > 0.0:
        T = p.rho * D**4 * (p.K_T0 * n * n + p.K_T_J * (Va / D) * n)
        Q = p.rho * D**5 * (p.K_Q0 * n * n + p.K_Q_J * (Va / D) * n)
    else:
        T = p.rho * D**4 * p.K_T0 * n * abs(n)
        Q = p.rho * D**5 * p.K_Q0 * n * abs(n)
    return ((1.0 - p.thrust_deduction) * T, 0.0, 0.0, -Q, 0.0, 0.0)


def propeller_speed_for_thrust(p: RemusParameters, X: float, u_r: float) -> float:
    """Inverse of :func:`propeller_forces` for the surge force: the n [rps] giving net thrust X [N]."""
    D = p.prop_diameter
    c = p.rho * D**4 * (1.0 - p.thrust_deduction)
    b = p.K_T_J * p.wake_factor * u_r / D
    # forward branch K_T0 n^2 + b n = X/c: the larger root, continuous through X = 0
    # (a little negative thrust is had by turning slower than the zero-thrust J)
    disc = b * b + 4.0 * p.K_T0 * X / c
    if disc >= 0.0 and (X > 0.0 or b < 0.0):
        return (-b + math.sqrt(disc)) / (2.0 * p.K_T0)
    return -math.sqrt(max(-X, 0.0) / (c * p.K_T0))
