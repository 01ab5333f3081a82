# docking_judgement.py - can the AUV reach the docking point from here? (paper sec. 6, Fig. 13)
"""The paper's failure judgement, in each of the XY and XZ planes.

Two circles of the minimum turning radius rho pass through the vehicle's
position P1 and the target T; their tangent lines at P1 open a cone about the
chord P1 -> T of half-angle

    delta = asin(|P1 T| / (2 rho))     (90 deg once |P1 T| >= 2 rho).

A vehicle whose direction vector lies inside the cone reaches T on an arc of
radius >= rho; outside it, T is inside one of its minimum-turn circles (the
Dubins geometry) and cannot be reached without a loop, so docking is declared
not possible and a retry is flown.
"""
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["PlaneJudgement", "judge_plane", "docking_possible"]


@dataclass(frozen=True)
class PlaneJudgement:
    """The judgement in one plane, with its geometry (for Fig. 13)."""

    possible: bool
    angle: float          # between the direction and the chord P1 -> T [rad]
    half_angle: float     # delta, the cone's half-angle [rad]
    centres: tuple        # the two circle centres through P1 and T (empty if |P1 T| > 2 rho)
    tangents: tuple       # the two tangent directions at P1 (unit vectors)


def judge_plane(p1: ArrayLike, direction: ArrayLike, target: ArrayLike, rho: float = 6.0) -> "PlaneJudgement":
    """Judgement in one plane; all arguments 2-D (the plane's coordinates)."""
    p1, d, t = (np.asarray(v, float) for v in (p1, direction, target))
    chord = t - p1
    dist = float(np.linalg.norm(chord))
    nd = float(np.linalg.norm(d))
    if dist < 1e-9 or nd < 1e-9:
        return PlaneJudgement(dist < 1e-9, 0.0, math.pi / 2, (), ())
    c_hat, d_hat = chord / dist, d / nd
    angle = math.atan2(c_hat[0] * d_hat[1] - c_hat[1] * d_hat[0], float(c_hat @ d_hat))
    half = math.asin(min(1.0, dist / (2.0 * rho)))
    rot = lambda v, a: np.array([v[0] * math.cos(a) - v[1] * math.sin(a),  # noqa: E731
                                 v[0] * math.sin(a) + v[1] * math.cos(a)])
    tangents = (rot(c_hat, half), rot(c_hat, -half))
    centres = ()
    if dist <= 2 * rho:
        mid, normal = p1 + 0.5 * chord, np.array([-c_hat[1], c_hat[0]])
        off = math.sqrt(max(rho * rho - 0.25 * dist * dist, 0.0))
        centres = (mid + off * normal, mid - off * normal)
    return PlaneJudgement(abs(angle) <= half + 1e-12, angle, half, centres, tangents)


def docking_possible(position: ArrayLike, direction: ArrayLike, target: ArrayLike,
                     rho: float = 6.0) -> tuple[bool, dict]:
    """The judgement in the XY and XZ planes (NED); possible only if both pass.

    Returns
    -------
    possible : bool
    planes : dict  'XY' and 'XZ' -> PlaneJudgement
    """
    p, d, t = (np.asarray(v, float) for v in (position, direction, target))
    planes = {"XY": judge_plane(p[[0, 1]], d[[0, 1]], t[[0, 1]], rho),
              "XZ": judge_plane(p[[0, 2]], d[[0, 2]], t[[0, 2]], rho)}
    return all(j.possible for j in planes.values()), planes
