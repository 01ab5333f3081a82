# rigid_body.py - inertia, Coriolis-centripetal and restoring terms (Fossen 2021, ch. 3-4)
"""Mass matrices, the Coriolis-centripetal matrix of a symmetric inertia, and g(eta)."""
from collections.abc import Sequence
import math
from typing import Union

import numpy as np
from numpy.typing import ArrayLike

from auvdock_fmu_base.kinematics import skew

from .parameters import RemusParameters

__all__ = ["rigid_body_mass_matrix", "added_mass_matrix", "coriolis_matrix",
           "coriolis_forces", "restoring_forces"]


def rigid_body_mass_matrix(p: RemusParameters) -> np.ndarray:
    """M_RB about the body origin (CB): [[m I, -m S(r_g)], [m S(r_g), I_o]] (Fossen eq. 3.44)."""
    m = p.m
    r_g = np.array([p.x_g, p.y_g, p.z_g])
    M = np.zeros((6, 6))
    M[:3, :3] = m * np.eye(3)
    M[:3, 3:] = -m * skew(r_g)
    M[3:, :3] = m * skew(r_g)
    M[3:, 3:] = np.diag([p.I_xx, p.I_yy, p.I_zz])
    return M


def added_mass_matrix(p: RemusParameters) -> np.ndarray:
    """M_A = -[hydrodynamic derivatives]; symmetric for REMUS (Y_rdot = N_vdot, Z_qdot = M_wdot)."""
    M = -np.diag([p.X_udot, p.Y_vdot, p.Z_wdot, p.K_pdot, p.M_qdot, p.N_rdot])
    M[1, 5] = -p.Y_rdot
    M[5, 1] = -p.N_vdot
    M[2, 4] = -p.Z_qdot
    M[4, 2] = -p.M_wdot
    return M


def coriolis_matrix(M: np.ndarray, nu: ArrayLike) -> np.ndarray:
    """C(nu) from a symmetric 6x6 inertia M (Fossen eq. 3.46 / 6.43).

    C = [[0, -S(M11 nu1 + M12 nu2)], [-S(M11 nu1 + M12 nu2), -S(M21 nu1 + M22 nu2)]],
    skew-symmetric, so nu^T C(nu) nu = 0: these terms do no work.
    """
    nu1, nu2 = nu[:3], nu[3:]
    a = M[:3, :3] @ nu1 + M[:3, 3:] @ nu2
    b = M[3:, :3] @ nu1 + M[3:, 3:] @ nu2
    C = np.zeros((6, 6))
    Sa = skew(a)
    C[:3, 3:] = -Sa
    C[3:, :3] = -Sa
    C[3:, 3:] = -skew(b)
    return C


def coriolis_forces(M: Union[np.ndarray, Sequence[Sequence[float]]], nu: Sequence[float]) -> tuple:
    """C(nu) nu of :func:`coriolis_matrix` without forming C: the momentum form (Kirchhoff).

    With the momenta [a; b] = M nu (linear, angular) and nu = [v; omega],

        C(nu) nu = [omega x a;  v x a + omega x b]          (Fossen eq. 6.43)

    M is a nested tuple (rows) or an array; the result is a tuple of 6 floats.
    """
    v1, v2, v3, w1, w2, w3 = nu
    a1, a2, a3, b1, b2, b3 = (r[0] * v1 + r[1] * v2 + r[2] * v3 + r[3] * w1 + r[4] * w2 + r[5] * w3
                              for r in M)
    return (w2 * a3 - w3 * a2, w3 * a1 - w1 * a3, w1 * a2 - w2 * a1,
            v2 * a3 - v3 * a2 + w2 * b3 - w3 * b2,
            v3 * a1 - v1 * a3 + w3 * b1 - w1 * b3,
            v1 * a2 - v2 * a1 + w1 * b2 - w2 * b1)


def restoring_forces(p: RemusParameters, phi: float, theta: float) -> tuple:
    """g(eta): weight at r_g and buoyancy at r_b, moved to the left-hand side (Fossen eq. 4.6)."""
    W, B = p.W, p.B
    sth, cth = math.sin(theta), math.cos(theta)
    sphi, cphi = math.sin(phi), math.cos(phi)
    return (
        (W - B) * sth,
        -(W - B) * cth * sphi,
        -(W - B) * cth * cphi,
        -(p.y_g * W - p.y_b * B) * cth * cphi + (p.z_g * W - p.z_b * B) * cth * sphi,
        (p.z_g * W - p.z_b * B) * sth + (p.x_g * W - p.x_b * B) * cth * cphi,
        -(p.x_g * W - p.x_b * B) * cth * sphi - (p.y_g * W - p.y_b * B) * sth)
