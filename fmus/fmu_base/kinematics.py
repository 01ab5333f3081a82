# kinematics.py - Euler-angle kinematics in NED (Fossen 2021, ch. 2), shared by every FMU
"""Rotation and attitude-rate transforms for ZYX Euler angles (phi, theta, psi)."""
from collections.abc import Sequence
import math

import numpy as np

__all__ = ["skew", "rotation_zyx", "rotation_zyx_rows", "attitude_rate_transform", "ssa"]


def skew(a: Sequence[float]) -> np.ndarray:
    """Skew-symmetric matrix S(a), with S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]],
                     [a[2], 0.0, -a[0]],
                     [-a[1], a[0], 0.0]])


def rotation_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """R_b^n(Theta): body-to-NED rotation, R = Rz(psi) Ry(theta) Rx(phi) (Fossen eq. 2.18)."""
    return np.array(rotation_zyx_rows(phi, theta, psi))


def rotation_zyx_rows(phi: float, theta: float, psi: float) -> tuple:
    """The rows of :func:`rotation_zyx` as tuples of floats (for scalar code in the plant's inner loop)."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    return ((cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth),
            (spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi),
            (-sth, cth * sphi, cth * cphi))


def attitude_rate_transform(phi: float, theta: float) -> np.ndarray:
    """T(Theta) with Theta_dot = T omega_b (Fossen eq. 2.28); singular at theta = +-pi/2."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, tth = math.cos(theta), math.tan(theta)
    return np.array([[1.0, sphi * tth, cphi * tth],
                     [0.0, cphi, -sphi],
                     [0.0, sphi / cth, cphi / cth]])


def ssa(angle: float) -> float:
    """Smallest signed angle, mapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
