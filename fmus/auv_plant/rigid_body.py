# rigid_body.py - inertia, Coriolis-centripetal and restoring terms (Fossen 2021, ch. 3-4)
"""Mass matrices, the Coriolis-centripetal matrix of a symmetric inertia, and g(eta)."""
import math

import numpy as np

from .kinematics import skew

__all__ = ["rigid_body_mass_matrix", "added_mass_matrix", "coriolis_matrix",
           "restoring_forces"]


def rigid_body_mass_matrix(p):
    """M_RB about the body origin (CB): [[m I, -m S(r_g)], [m S(r_g), I_o]] (Fossen eq. 3.44)."""
    m = p.m
    r_g = np.array([p.x_g, p.y_g, p.z_g])
    M = np.zeros((6, 6))
    M[:3, :3] = m * np.eye(3)
    M[:3, 3:] = -m * skew(r_g)
    M[3:, :3] = m * skew(r_g)
    M[3:, 3:] = np.diag([p.I_xx, p.I_yy, p.I_zz])
    return M


def added_mass_matrix(p):
    """M_A = -[hydrodynamic derivatives]; symmetric for REMUS (Y_rdot = N_vdot, Z_qdot = M_wdot)."""
    M = -np.diag([p.X_udot, p.Y_vdot, p.Z_wdot, p.K_pdot, p.M_qdot, p.N_rdot])
    M[1, 5] = -p.Y_rdot
    M[5, 1] = -p.N_vdot
    M[2, 4] = -p.Z_qdot
    M[4, 2] = -p.M_wdot
    return M


def coriolis_matrix(M, nu):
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


def restoring_forces(p, phi, theta):
    """g(eta): weight at r_g and buoyancy at r_b, moved to the left-hand side (Fossen eq. 4.6)."""
    W, B = p.W, p.B
    sth, cth = math.sin(theta), math.cos(theta)
    sphi, cphi = math.sin(phi), math.cos(phi)
    return np.array([
        (W - B) * sth,
        -(W - B) * cth * sphi,
        -(W - B) * cth * cphi,
        -(p.y_g * W - p.y_b * B) * cth * cphi + (p.z_g * W - p.z_b * B) * cth * sphi,
        (p.z_g * W - p.z_b * B) * sth + (p.x_g * W - p.x_b * B) * cth * cphi,
        -(p.x_g * W - p.x_b * B) * cth * sphi - (p.y_g * W - p.y_b * B) * sth])
