# dynamics.py - the 6-DOF equations of motion, M nu_dot + C nu + D nu + g = tau (Fossen 2021, eq. 8.1)
"""REMUS 100 state derivative, a pure function of (t, x, u) for a fixed model.

State x (16): nu = [u v w p q r] (body, m/s and rad/s), eta = [X Y Z phi theta
psi] (NED, m and rad, ZYX Euler angles), then the actual actuator positions
[n, delta_r, delta_sp, delta_ss] (rps, rad).

Input u (10): commands [n_cmd, delta_r_cmd, delta_sp_cmd, delta_ss_cmd], the
water velocity at the vehicle [current_x, current_y, current_z] in NED [m/s],
and its rate [current_dot_x, current_dot_y, current_dot_z] in NED [m/s^2]
(the last three may be left off: a current constant in time).

With nu_r = nu - [R^T v_c; 0] the velocity relative to the water,

    M_RB nu_dot + C_RB(nu) nu + M_A nu_r_dot + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta)
        = tau_prop + tau_fins + tau_lift + tau_FK

and nu_r_dot = nu_dot + [omega x R^T v_c - R^T v_c_dot; 0].  In an unsteady
flow (the orbital velocity of a wave) the pressure gradient that accelerates
the water pushes on the displaced volume too: the Froude-Krylov force
tau_FK = [(B/g) R^T v_c_dot; r_b x (B/g) R^T v_c_dot] (Morison's inertia term,
Faltinsen 1990, ch. 7).  With the added-mass term, a neutrally buoyant body
in a long wave moves with the water.  For a current constant in time both
vanish and this is Fossen's (2021, sec. 10.3) irrotational-current form.
"""
from collections.abc import Sequence
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike

from auvdock_fmu_base.kinematics import rotation_zyx_rows
from auvdock_fmu_base.signals import ACTUATOR_STATES, COMMANDS, CURRENT, CURRENT_RATE, RIGID_BODY_STATES

from .actuators import actuator_rates
from .hydrodynamics import body_lift, fin_forces, linear_damping_at_rest, propeller_forces, quadratic_drag
from .parameters import REMUS100, with_uncertainty
from .rigid_body import added_mass_matrix, coriolis_forces, restoring_forces, rigid_body_mass_matrix

__all__ = ["STATE_NAMES", "INPUT_NAMES", "PlantModel", "KinematicSingularity",
           "generalized_forces", "state_derivative", "inputs_after"]

STATE_NAMES = RIGID_BODY_STATES + ACTUATOR_STATES
INPUT_NAMES = COMMANDS + CURRENT + CURRENT_RATE

# Euler kinematics are singular at theta = +-90 deg; stop well before.
_MIN_COS_THETA = math.cos(math.radians(85.0))


class KinematicSingularity(ArithmeticError):
    """Pitch reached the Euler-angle singularity (|theta| > 85 deg)."""


@dataclass(frozen=True)
class PlantModel:
    """Parameters together with the matrices derived once from them.

    The ``*_rows`` and ``D_L0`` fields are the same constants as nested tuples
    of floats, for the scalar arithmetic of :func:`generalized_forces`.
    """

    p: object
    M_RB: np.ndarray
    M_A: np.ndarray
    M: np.ndarray
    M_inv: np.ndarray
    M_RB_rows: tuple
    M_A_rows: tuple
    D_L0: tuple          # diagonal of the low-speed linear damping at rest

    @classmethod
    def from_parameters(cls, p=REMUS100, *, added_mass=1.0, damping=1.0, lift=1.0,
                        thrust=1.0):
        """Build the model, with optional uncertainty multipliers on coefficient groups."""
        p = with_uncertainty(p, added_mass=added_mass, damping=damping, lift=lift,
                             thrust=thrust)
        M_RB = rigid_body_mass_matrix(p)
        M_A = added_mass_matrix(p)
        M = M_RB + M_A
        return cls(p, M_RB, M_A, M, np.linalg.inv(M), _rows(M_RB), _rows(M_A),
                   linear_damping_at_rest(p, M))


def _rows(A):
    return tuple(tuple(float(v) for v in row) for row in A)


def _sum6(*terms):
    return [sum(column) for column in zip(*terms)]


def generalized_forces(model: "PlantModel", nu: Sequence[float], eta: Sequence[float],
                       actual: Sequence[float], current_ned: Sequence[float],
                       current_rate_ned: Sequence[float] = (0.0, 0.0, 0.0)) -> tuple[list, list]:
    """Everything but the inertia: returns (rhs, nu_r) with M nu_dot = rhs.

    Parameters
    ----------
    model : PlantModel
    nu : sequence of 6 floats     body velocities [m/s, rad/s]
    eta : sequence of 6 floats    NED position [m] and Euler angles [rad]
    actual : sequence of 4 floats [n rps, delta_r, delta_sp, delta_ss rad]
    current_ned : sequence of 3 floats  water velocity in NED [m/s]
    current_rate_ned : sequence of 3 floats  its rate of change in NED [m/s^2]

    Returns
    -------
    rhs : list of 6 floats
    nu_r : tuple of 6 floats
    """
    p = model.p
    phi, theta, psi = eta[3], eta[4], eta[5]
    R = rotation_zyx_rows(phi, theta, psi)
    cx, cy, cz = current_ned[0], current_ned[1], current_ned[2]
    # v_c = R^T current: the current in body axes
    v_c = (R[0][0] * cx + R[1][0] * cy + R[2][0] * cz,
           R[0][1] * cx + R[1][1] * cy + R[2][1] * cz,
           R[0][2] * cx + R[1][2] * cy + R[2][2] * cz)
    nu_r = (nu[0] - v_c[0], nu[1] - v_c[1], nu[2] - v_c[2], nu[3], nu[4], nu[5])
    U_r = math.sqrt(nu_r[0] ** 2 + nu_r[1] ** 2 + nu_r[2] ** 2)
    fade = math.exp(-p.linear_damping_fade * U_r)
    linear = tuple(-d * fade * v for d, v in zip(model.D_L0, nu_r))
    # The water seen from the rotating body frame changes by omega x v_c - R^T v_c_dot;
    # the added mass reacts to that change, and the Froude-Krylov force
    # (B/g) R^T v_c_dot acts at the CB (module docstring)
    ax, ay, az = current_rate_ned[0], current_rate_ned[1], current_rate_ned[2]
    a_c = (R[0][0] * ax + R[1][0] * ay + R[2][0] * az,
           R[0][1] * ax + R[1][1] * ay + R[2][1] * az,
           R[0][2] * ax + R[1][2] * ay + R[2][2] * az)
    w1, w2, w3 = nu[3], nu[4], nu[5]
    dv = (w2 * v_c[2] - w3 * v_c[1] - a_c[0], w3 * v_c[0] - w1 * v_c[2] - a_c[1],
          w1 * v_c[1] - w2 * v_c[0] - a_c[2])
    m_d = p.B / p.g
    f_fk = (m_d * a_c[0], m_d * a_c[1], m_d * a_c[2])
    current_reaction = tuple(-(row[0] * dv[0] + row[1] * dv[1] + row[2] * dv[2]) + fk
                             for row, fk in zip(model.M_A_rows, (
                                 *f_fk, p.y_b * f_fk[2] - p.z_b * f_fk[1],
                                 p.z_b * f_fk[0] - p.x_b * f_fk[2], p.x_b * f_fk[1] - p.y_b * f_fk[0])))
    rhs = _sum6(propeller_forces(p, actual[0], nu_r[0]),
                fin_forces(p, nu_r, actual[1], actual[2], actual[3])[0],
                body_lift(p, nu_r),
                quadratic_drag(p, nu_r),
                linear,
                [-c for c in coriolis_forces(model.M_RB_rows, nu)],
                [-c for c in coriolis_forces(model.M_A_rows, nu_r)],
                [-g for g in restoring_forces(p, phi, theta)],
                current_reaction)
    return rhs, nu_r


def state_derivative(t: float, x: ArrayLike, u: ArrayLike, model: "PlantModel") -> np.ndarray:
    """x_dot = f(t, x, u) for the 16-state plant (python-control's updfcn signature).

    Raises
    ------
    KinematicSingularity
        If |theta| passes 85 deg, where the ZYX Euler rates blow up.
    """
    # Python floats: numpy scalars would make the arithmetic below 2-3x slower
    x, u = x.tolist() if hasattr(x, "tolist") else x, u.tolist() if hasattr(u, "tolist") else u
    nu, eta, actual = x[0:6], x[6:12], x[12:16]
    phi, theta, psi = eta[3], eta[4], eta[5]
    cth = math.cos(theta)
    if cth < _MIN_COS_THETA:
        raise KinematicSingularity(
            f"pitch theta = {math.degrees(theta):.1f} deg is past +-85 deg")
    rhs, _ = generalized_forces(model, nu, eta, actual, u[4:7], u[7:10] if len(u) >= 10 else (0.0, 0.0, 0.0))
    # eta_dot = J(eta) nu (Fossen eq. 2.40)
    R = rotation_zyx_rows(phi, theta, psi)
    sphi, cphi, tth = math.sin(phi), math.cos(phi), math.tan(theta)
    p_, q, r = nu[3], nu[4], nu[5]
    x_dot = np.empty(16)
    x_dot[0:6] = model.M_inv @ rhs
    x_dot[6:12] = (R[0][0] * nu[0] + R[0][1] * nu[1] + R[0][2] * nu[2],
                   R[1][0] * nu[0] + R[1][1] * nu[1] + R[1][2] * nu[2],
                   R[2][0] * nu[0] + R[2][1] * nu[1] + R[2][2] * nu[2],
                   # T(Theta) omega, attitude_rate_transform written out
                   p_ + (sphi * q + cphi * r) * tth,
                   cphi * q - sphi * r,
                   (sphi * q + cphi * r) / cth)
    x_dot[12:16] = actuator_rates(model.p, u[0:4], actual)
    return x_dot


def inputs_after(u: ArrayLike, dt: float) -> np.ndarray:
    """The input vector dt seconds on, the water velocity advanced by its rate (first-order hold).

    A host holds every input over a communication step; the water velocity of
    a wave changes along it, and its rate is an input, so the plant ramps it.
    """
    u = np.array(u, dtype=float)
    if u.size >= 10:
        u[4:7] += dt * u[7:10]
    return u
