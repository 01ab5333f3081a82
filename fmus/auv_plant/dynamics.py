# dynamics.py - the 6-DOF equations of motion, M nu_dot + C nu + D nu + g = tau (Fossen 2021, eq. 8.1)
"""REMUS 100 state derivative, a pure function of (t, x, u) for a fixed model.

State x (16): nu = [u v w p q r] (body, m/s and rad/s), eta = [X Y Z phi theta
psi] (NED, m and rad, ZYX Euler angles), then the actual actuator positions
[n, delta_r, delta_sp, delta_ss] (rps, rad).

Input u (7): commands [n_cmd, delta_r_cmd, delta_sp_cmd, delta_ss_cmd] and the
ocean current [current_x, current_y, current_z] in NED [m/s].

With nu_r = nu - [R^T v_c; 0] the velocity relative to a uniform current,

    M_RB nu_dot + C_RB(nu) nu + M_A nu_r_dot + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta)
        = tau_prop + tau_fins + tau_lift

and nu_r_dot = nu_dot + [omega x R^T v_c; 0] for a current constant in NED.
"""
from dataclasses import dataclass
import math

import numpy as np

from .actuators import actuator_rates
from .hydrodynamics import (body_lift, fin_forces, linear_damping_matrix,
                            propeller_forces, quadratic_drag)
from .kinematics import attitude_rate_transform, rotation_zyx
from .parameters import REMUS100, with_uncertainty
from .rigid_body import (added_mass_matrix, coriolis_matrix, restoring_forces,
                         rigid_body_mass_matrix)

__all__ = ["STATE_NAMES", "INPUT_NAMES", "PlantModel", "KinematicSingularity",
           "generalized_forces", "state_derivative"]

STATE_NAMES = ("u", "v", "w", "p", "q", "r", "X", "Y", "Z", "phi", "theta", "psi",
               "n", "delta_r", "delta_sp", "delta_ss")
INPUT_NAMES = ("n_cmd", "delta_r_cmd", "delta_sp_cmd", "delta_ss_cmd",
               "current_x", "current_y", "current_z")

# Euler kinematics are singular at theta = +-90 deg; stop well before.
_MIN_COS_THETA = math.cos(math.radians(85.0))


class KinematicSingularity(ArithmeticError):
    """Pitch reached the Euler-angle singularity (|theta| > 85 deg)."""


@dataclass(frozen=True)
class PlantModel:
    """Parameters together with the matrices derived once from them."""

    p: object
    M_RB: np.ndarray
    M_A: np.ndarray
    M: np.ndarray
    M_inv: np.ndarray

    @classmethod
    def from_parameters(cls, p=REMUS100, *, added_mass=1.0, damping=1.0, lift=1.0,
                        thrust=1.0):
        """Build the model, with optional uncertainty multipliers on coefficient groups."""
        p = with_uncertainty(p, added_mass=added_mass, damping=damping, lift=lift,
                             thrust=thrust)
        M_RB = rigid_body_mass_matrix(p)
        M_A = added_mass_matrix(p)
        M = M_RB + M_A
        return cls(p, M_RB, M_A, M, np.linalg.inv(M))


def generalized_forces(model, nu, eta, actual, current_ned):
    """Everything but the inertia: returns (rhs, nu_r) with M nu_dot = rhs.

    Parameters
    ----------
    model : PlantModel
    nu : array_like, shape (6,)   body velocities [m/s, rad/s]
    eta : array_like, shape (6,)  NED position [m] and Euler angles [rad]
    actual : array_like, shape (4,)  [n rps, delta_r, delta_sp, delta_ss rad]
    current_ned : array_like, shape (3,)  ocean current in NED [m/s]
    """
    p = model.p
    phi, theta, psi = eta[3], eta[4], eta[5]
    R = rotation_zyx(phi, theta, psi)
    v_c = R.T @ np.asarray(current_ned, dtype=float)
    nu_r = np.array(nu, dtype=float)
    nu_r[:3] -= v_c
    U_r = math.sqrt(nu_r[0] ** 2 + nu_r[1] ** 2 + nu_r[2] ** 2)

    tau = propeller_forces(p, actual[0], nu_r[0])
    tau += fin_forces(p, nu_r, actual[1], actual[2], actual[3])[0]
    tau += body_lift(p, nu_r)
    tau += quadratic_drag(p, nu_r)
    tau -= linear_damping_matrix(p, model.M, U_r) @ nu_r
    tau -= coriolis_matrix(model.M_RB, nu) @ nu
    tau -= coriolis_matrix(model.M_A, nu_r) @ nu_r
    tau -= restoring_forces(p, phi, theta)
    # The current seen from the rotating body frame changes; its added-mass
    # reaction is M_A times that change.
    tau[:3] -= model.M_A[:3, :3] @ np.cross(nu[3:], v_c)
    tau[3:] -= model.M_A[3:, :3] @ np.cross(nu[3:], v_c)
    return tau, nu_r


def state_derivative(t, x, u, model):
    """x_dot = f(t, x, u) for the 16-state plant (python-control's updfcn signature).

    Raises
    ------
    KinematicSingularity
        If |theta| passes 85 deg, where the ZYX Euler rates blow up.
    """
    nu, eta, actual = x[0:6], x[6:12], x[12:16]
    phi, theta, psi = eta[3], eta[4], eta[5]
    if math.cos(theta) < _MIN_COS_THETA:
        raise KinematicSingularity(
            f"pitch theta = {math.degrees(theta):.1f} deg is past +-85 deg")
    rhs, _ = generalized_forces(model, nu, eta, actual, u[4:7])
    x_dot = np.empty(16)
    x_dot[0:6] = model.M_inv @ rhs
    x_dot[6:9] = rotation_zyx(phi, theta, psi) @ nu[0:3]
    x_dot[9:12] = attitude_rate_transform(phi, theta) @ nu[3:6]
    x_dot[12:16] = actuator_rates(model.p, u[0:4], actual)
    return x_dot
