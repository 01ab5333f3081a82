# model.py - Fossen's REMUS 100 (PythonVehicleSimulator remus100.py) as a pure state derivative
"""REMUS 100 after Fossen (2021, sec. 8.4.2) and Allen et al. (2000), in AuvPlant's conventions.

Ported from the equations of PythonVehicleSimulator's ``vehicles/remus100.py``
and ``lib/gnc.py`` (MIT licence, see this package's docstring).  The hull is a
prolate spheroid of length L = 1.6 m and diameter 0.19 m:

    M nu_r_dot + C(nu_r) nu_r + D(U_r) nu_r + g(eta)
        = tau_act + tau_liftdrag(alpha, U_r) + tau_crossflow(nu_r)

with M = M_RB + M_A (M_RB about the CO, the CG 2 cm below it; M_A from Lamb's
k-factors), C = C_RB(nu_r) + C_A(nu_r) with the Munk and pitching terms of C_A
removed (as the original does, for want of quadratic rotational damping),
D the linear damping of the time constants and damping ratios (surge and sway
faded with exp(-3 U_r)), the hull's lift and drag at the angle of attack
alpha = atan2(w_r, u_r) (Beard and McLain's wing model), the sway/yaw
cross-flow drag by strip theory on Hoerner's 2-D coefficient, and the
actuators: one rudder, one stern plane, a propeller with K_T and K_Q linear
in the advance ratio (Wageningen B3-71.8).

What differs from the original, and why:

* Interface.  Inputs and outputs are AuvPlant's: the propeller in rps (the
  original works in rpm), the rudder positive to port (the original's
  positive rudder turns the nose to starboard: delta_r here = -delta_r there),
  the stern plane positive nose down (the same sign in both).  The single
  stern plane takes the mean of the port and starboard commands, and both
  halves report its one position: it has no roll authority.
* Integration.  The original steps nu, then eta, by forward Euler inside its
  own loop; this is the state derivative, integrated by the FMU with RK4.
  The actuators are first-order lags toward the raw command whose positions
  are held at their limits, the continuous form of the original's clip before
  each Euler step.
* Currents.  The original takes a horizontal current and its rate in the yaw
  frame only; here the current is any NED vector, v_c = R^T current, and
  nu_c_dot = R^T current_dot - omega x v_c (the same for a horizontal current
  at zero roll and pitch).  The propeller's advance speed uses the speed over
  ground, as the original does.
"""
from collections.abc import Sequence
from dataclasses import dataclass
import math

import numpy as np

__all__ = ["FossenRemusParameters", "FossenRemusModel", "STATE_NAMES", "INPUT_NAMES",
           "state_derivative", "clip_actuators"]

STATE_NAMES = ("u", "v", "w", "p", "q", "r", "X", "Y", "Z", "phi", "theta", "psi",
               "n", "delta_r", "delta_sp", "delta_ss")
INPUT_NAMES = ("n_cmd", "delta_r_cmd", "delta_sp_cmd", "delta_ss_cmd",
               "current_x", "current_y", "current_z",
               "current_dot_x", "current_dot_y", "current_dot_z")
_DEG = math.pi / 180.0


@dataclass(frozen=True)
class FossenRemusParameters:
    """The constants of remus100.py, SI units, angles in rad, propeller in rps."""

    rho: float = 1026.0          # water density [kg/m^3]
    g: float = 9.81              # [m/s^2]
    L: float = 1.6               # length [m]
    diam: float = 0.19           # diameter [m]
    z_g: float = 0.02            # CG below the CO [m]
    Cd: float = 0.42             # axial drag coefficient on the frontal area, Allen et al. (2000)
    r44: float = 0.3             # roll added inertia / I_x
    S_fin: float = 0.00665       # area of one fin [m^2]; a rudder or a stern plane is two
    CL_delta_r: float = 0.5      # rudder lift coefficient [1/rad]
    CL_delta_s: float = 0.7      # stern-plane lift coefficient [1/rad]
    T_surge: float = 20.0        # linear damping time constants [s] and damping ratios
    T_sway: float = 20.0
    T_heave: float = 20.0
    zeta_roll: float = 0.3
    zeta_pitch: float = 0.8
    T_yaw: float = 1.0
    linear_fade: float = 3.0     # surge and sway linear damping * exp(-k U_r) [s/m]
    fin_max: float = 15.0 * _DEG          # rudder and stern-plane limit [rad]
    n_max: float = 1525.0 / 60.0          # propeller limit [rps] (1525 rpm)
    T_fin: float = 0.1           # rudder and stern-plane time constant [s]
    T_prop: float = 1.0          # propeller time constant [s]
    D_prop: float = 0.14         # propeller diameter [m] (5.5 in)
    t_prop: float = 0.1          # thrust deduction
    wake: float = 0.944          # 1 - w: advance speed V_a = 0.944 U
    J_max: float = 0.6632        # advance ratio at 2.5 m/s and 1525 rpm
    KT_0: float = 0.4566         # Wageningen B3-71.8 at P/D = 1: K_T, K_Q at J = 0 ...
    KQ_0: float = 0.0700
    KT_max: float = 0.1798       # ... and at J_max
    KQ_max: float = 0.0312
    K_prop_scale: float = 0.1    # the original scales the propeller's roll moment by 1/10
    # Hoerner's 2-D cross-flow drag coefficient at B/(2T) = 0.5 (a circular section):
    # linear between the two points of the original's digitised curve that bracket it
    hoerner_bracket: tuple = ((0.4933, 1.2108), (0.5585, 1.0836))
    strips: int = 20             # cross-flow strips (the original sums 21 stations of L/20)
    oswald: float = 0.7          # Oswald efficiency of the hull's wing model


def _smtrx(a):
    """S(a), with S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _dot6(a, b):
    """a . b of two 6-sequences, unrolled."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


def _m2c(M, nu):
    """C(nu) of a 6x6 mass matrix (Fossen 2021, eq. 3.46), as nested lists:
    C = [[0, -S(M11 nu1 + M12 nu2)], [-S(M11 nu1 + M12 nu2), -S(M21 nu1 + M22 nu2)]]."""
    a = [_dot6(M[i], nu) for i in range(3)]
    b = [_dot6(M[i], nu) for i in range(3, 6)]
    Sa = ((0.0, a[2], -a[1]), (-a[2], 0.0, a[0]), (a[1], -a[0], 0.0))      # -S(a)
    Sb = ((0.0, b[2], -b[1]), (-b[2], 0.0, b[0]), (b[1], -b[0], 0.0))      # -S(b)
    return [[0.0, 0.0, 0.0, *Sa[0]], [0.0, 0.0, 0.0, *Sa[1]], [0.0, 0.0, 0.0, *Sa[2]],
            [*Sa[0], *Sb[0]], [*Sa[1], *Sb[1]], [*Sa[2], *Sb[2]]]


def _rows(A):
    """A symmetrised matrix as nested tuples of floats (the scalar inner loop's constants)."""
    A = 0.5 * (A + A.T)
    return tuple(tuple(float(v) for v in row) for row in A)


@dataclass(frozen=True)
class FossenRemusModel:
    """The parameters and the constants derived once from them."""

    p: FossenRemusParameters
    MRB: tuple                   # rigid-body mass about the CO, symmetrised rows
    MA: tuple                    # added mass, symmetrised rows
    Minv: tuple                  # (M_RB + M_A)^-1, rows
    D0: tuple                    # diagonal of the linear damping before the fade
    W: float                     # weight = buoyancy [N]
    S: float                     # hull reference area, 70 % of L x diam [m^2]
    CD_0: float                  # parasitic drag on S
    hoerner: float               # 2-D cross-flow drag coefficient
    stations: tuple              # x of the cross-flow strips [m]

    @classmethod
    def from_parameters(cls, p: FossenRemusParameters = FossenRemusParameters()) -> "FossenRemusModel":
        """M_RB of the spheroid about the CO, M_A from Lamb's k-factors, D from the time constants."""
        a, b = p.L / 2.0, p.diam / 2.0
        S = 0.7 * p.L * p.diam
        CD_0 = p.Cd * math.pi * b ** 2 / S
        m = 4.0 / 3.0 * math.pi * p.rho * a * b ** 2
        Ix = 0.4 * m * b ** 2
        Iy = 0.2 * m * (a ** 2 + b ** 2)
        H = np.eye(6)
        H[0:3, 3:6] = _smtrx((0.0, 0.0, p.z_g)).T
        MRB = H.T @ np.diag([m, m, m, Ix, Iy, Iy]) @ H
        e = math.sqrt(1.0 - (b / a) ** 2)
        log = math.log((1.0 + e) / (1.0 - e))
        alpha_0 = 2.0 * (1.0 - e ** 2) / e ** 3 * (0.5 * log - e)
        beta_0 = 1.0 / e ** 2 - (1.0 - e ** 2) / (2.0 * e ** 3) * log
        k1, k2 = alpha_0 / (2.0 - alpha_0), beta_0 / (2.0 - beta_0)
        k_prime = (e ** 4 * (beta_0 - alpha_0)
                   / ((2.0 - e ** 2) * (2.0 * e ** 2 - (2.0 - e ** 2) * (beta_0 - alpha_0))))
        MA = np.diag([m * k1, m * k2, m * k2, p.r44 * Ix, k_prime * Iy, k_prime * Iy])
        M = MRB + MA
        W = m * p.g
        w_roll = math.sqrt(W * p.z_g / M[3, 3])
        w_pitch = math.sqrt(W * p.z_g / M[4, 4])
        D0 = (M[0, 0] / p.T_surge, M[1, 1] / p.T_sway, M[2, 2] / p.T_heave,
              M[3, 3] * 2.0 * p.zeta_roll * w_roll, M[4, 4] * 2.0 * p.zeta_pitch * w_pitch,
              M[5, 5] / p.T_yaw)
        (x0, c0), (x1, c1) = p.hoerner_bracket
        hoerner = c0 + (0.5 - x0) / (x1 - x0) * (c1 - c0)
        stations = tuple(-p.L / 2.0 + (p.L / p.strips) * i for i in range(p.strips + 1))
        return cls(p, _rows(MRB), _rows(MA), tuple(map(tuple, np.linalg.inv(M).tolist())), D0, W, S,
                   CD_0, hoerner, stations)


def _hull_lift_drag(model, alpha, U_r):
    """The hull as a wing at the angle of attack alpha (Beard and McLain 2012):
    C_L = C_L_alpha alpha, C_D = C_D0 + C_L^2 / (pi e AR), AR = diam^2 / S, turned from the
    flow axes into the body axes."""
    p = model.p
    AR = p.diam ** 2 / model.S
    CL = math.pi * AR / (1.0 + math.sqrt(1.0 + (AR / 2.0) ** 2)) * alpha
    CD = model.CD_0 + CL ** 2 / (math.pi * p.oswald * AR)
    q_S = 0.5 * p.rho * U_r ** 2 * model.S
    F_drag, F_lift = q_S * CD, q_S * CL
    return (-math.cos(alpha) * F_drag + math.sin(alpha) * F_lift,
            -math.sin(alpha) * F_drag - math.cos(alpha) * F_lift)


def _crossflow(model, v_r, r):
    """Sway force and yaw moment of the cross flow, summed over the strips:
    Y = -1/2 rho diam C_D,2D sum |v_r + x r| (v_r + x r) dx, N the same weighted by x."""
    p = model.p
    k = -0.5 * p.rho * p.diam * model.hoerner * (p.L / p.strips)
    Y = N = 0.0
    for x in model.stations:
        flow = v_r + x * r
        dY = k * abs(flow) * flow
        Y += dY
        N += x * dY
    return Y, N


def _propeller(p, n, U):
    """Thrust and roll moment: T = rho D^4 (K_T0 |n| n + (K_Tmax - K_T0)/J_max (V_a / D) |n|),
    the torque alike with D^5 and K_Q (the original's linear K_T(J), K_Q(J)); at n <= 0 only
    the bollard terms."""
    Va = p.wake * U
    if n > 0.0:
        J_n = (Va / p.D_prop) * abs(n)          # J n |n|, the advance term
        X = p.rho * p.D_prop ** 4 * (p.KT_0 * abs(n) * n + (p.KT_max - p.KT_0) / p.J_max * J_n)
        K = p.rho * p.D_prop ** 5 * (p.KQ_0 * abs(n) * n + (p.KQ_max - p.KQ_0) / p.J_max * J_n)
    else:
        X = p.rho * p.D_prop ** 4 * p.KT_0 * abs(n) * n
        K = p.rho * p.D_prop ** 5 * p.KQ_0 * abs(n) * n
    return X, K


def clip_actuators(p: FossenRemusParameters, actual: Sequence[float]) -> list[float]:
    """The actuator positions held within their limits [n rps, delta_r, delta_sp, delta_ss rad]."""
    lim = (p.n_max, p.fin_max, p.fin_max, p.fin_max)
    return [min(max(a, -m), m) for a, m in zip(actual, lim)]


# the added-mass Coriolis entries the original removes: the Munk moments and the pitching
# terms, destabilising without quadratic rotational damping
_NO_MUNK = ((4, 0), (0, 4), (4, 2), (2, 4), (5, 0), (0, 5), (5, 1), (1, 5))


def _servo_rate(command, position, limit, T):
    """(command - position) / T, zero where the position is held at its limit."""
    rate = (command - position) / T
    if (position >= limit and rate > 0.0) or (position <= -limit and rate < 0.0):
        return 0.0
    return rate


def state_derivative(t: float, x: Sequence[float], u: Sequence[float], model: FossenRemusModel) -> np.ndarray:
    """x_dot = f(t, x, u) for the 16 states of :data:`STATE_NAMES`, inputs :data:`INPUT_NAMES`.

    Written in scalars: it runs four times per RK4 sub-step.
    """
    p = model.p
    x = x.tolist() if hasattr(x, "tolist") else list(x)
    u = u.tolist() if hasattr(u, "tolist") else list(u)
    nu = x[0:6]
    phi, theta, psi = x[9], x[10], x[11]
    n, d_r, d_s = clip_actuators(p, x[12:16])[0:3]
    cphi, sphi, cth, sth = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    R = ((cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth),
         (spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi),
         (-sth, cth * sphi, cth * cphi))
    cur = u[4:7]
    rate = u[7:10] if len(u) >= 10 else (0.0, 0.0, 0.0)
    v_c = [R[0][i] * cur[0] + R[1][i] * cur[1] + R[2][i] * cur[2] for i in range(3)]      # R^T current
    a_c = [R[0][i] * rate[0] + R[1][i] * rate[1] + R[2][i] * rate[2] for i in range(3)]
    pr, q, r = nu[3], nu[4], nu[5]
    # d/dt (R^T v_c) = R^T v_c_dot - omega x R^T v_c
    nu_c_dot = (a_c[0] - (q * v_c[2] - r * v_c[1]), a_c[1] - (r * v_c[0] - pr * v_c[2]),
                a_c[2] - (pr * v_c[1] - q * v_c[0]))
    nu_r = [nu[0] - v_c[0], nu[1] - v_c[1], nu[2] - v_c[2], pr, q, r]
    alpha = math.atan2(nu_r[2], nu_r[0])
    U = math.sqrt(nu[0] ** 2 + nu[1] ** 2 + nu[2] ** 2)
    U_r = math.sqrt(nu_r[0] ** 2 + nu_r[1] ** 2 + nu_r[2] ** 2)

    X_prop, K_prop = _propeller(p, n, U)
    C_RB = _m2c(model.MRB, nu_r)
    C_A = _m2c(model.MA, nu_r)
    for i, j in _NO_MUNK:
        C_A[i][j] = 0.0
    fade = math.exp(-p.linear_fade * U_r)
    D = (model.D0[0] * fade, model.D0[1] * fade, *model.D0[2:6])
    Y_cf, N_cf = _crossflow(model, nu_r[1], nu_r[5])
    X_hull, Z_hull = _hull_lift_drag(model, alpha, U_r)
    g = (0.0, 0.0, 0.0, p.z_g * model.W * cth * sphi, p.z_g * model.W * sth, 0.0)

    # the original's rudder is positive nose to starboard: ours is its negative
    dr_f = -d_r
    U_rh2 = nu_r[0] ** 2 + nu_r[1] ** 2
    U_rv2 = nu_r[0] ** 2 + nu_r[2] ** 2
    A_fin = 2.0 * p.S_fin
    Y_r = -0.5 * p.rho * U_rh2 * A_fin * p.CL_delta_r * dr_f
    Z_s = -0.5 * p.rho * U_rv2 * A_fin * p.CL_delta_s * d_s
    X_r = -0.5 * p.rho * U_rh2 * A_fin * p.CL_delta_r * dr_f ** 2
    X_s = -0.5 * p.rho * U_rv2 * A_fin * p.CL_delta_s * d_s ** 2
    x_fin = -p.L / 2.0
    tau = ((1.0 - p.t_prop) * X_prop + X_r + X_s + X_hull, Y_r + Y_cf, Z_s + Z_hull,
           p.K_prop_scale * K_prop, -x_fin * Z_s, x_fin * Y_r + N_cf)
    tau_sum = [tau[i] - _dot6(C_RB[i], nu_r) - _dot6(C_A[i], nu_r) - D[i] * nu_r[i] - g[i]
               for i in range(6)]

    x_dot = np.empty(16)
    x_dot[0:6] = [_dot6(model.Minv[i], tau_sum) + (nu_c_dot[i] if i < 3 else 0.0) for i in range(6)]
    x_dot[6:9] = [R[i][0] * nu[0] + R[i][1] * nu[1] + R[i][2] * nu[2] for i in range(3)]
    x_dot[9] = pr + (sphi * q + cphi * r) * sth / cth
    x_dot[10] = cphi * q - sphi * r
    x_dot[11] = (sphi * q + cphi * r) / cth
    # one stern plane, commanded by the mean of the two halves' commands
    c_s = 0.5 * (u[2] + u[3])
    x_dot[12] = _servo_rate(u[0], x[12], p.n_max, p.T_prop)
    x_dot[13] = _servo_rate(u[1], x[13], p.fin_max, p.T_fin)
    x_dot[14] = x_dot[15] = _servo_rate(c_s, x[14], p.fin_max, p.T_fin)
    return x_dot
