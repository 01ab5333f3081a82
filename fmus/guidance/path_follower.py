# path_follower.py - the closest point, tangent and turn rates on a planned path
"""Path following: the reference point slides along a discretised path as the vehicle flies it."""
from dataclasses import dataclass
from functools import cached_property
import math
from typing import Annotated

import numpy as np

from auvdock_fmu_base.state_codec import Shape

from .homing_path import Path
from .reference import TrackReference

__all__ = ["PathFollower"]


_Samples = Annotated[np.ndarray, Shape(("n", 3))]


@dataclass(init=False, eq=False)
class PathFollower:
    """Closest point, tangent and turn rates on a planned path (a cubic spline or a Dubins path).

    The path is discretised once, about ``step`` apart, with its first and
    second derivatives at every point; each control step finds the nearest
    sample and projects onto the chords beside it, so the reference point
    moves continuously along the path (the chords lie within
    kappa step^2 / 8 = 0.05 mm of a 6 m-radius curve at 5 cm).

    Its state is the path and its samples (points [m, NED], r' and r'' there),
    with any lead-in before the path's start.
    """

    path: Path
    points: _Samples
    _d1: _Samples
    _d2: _Samples

    def __init__(self, path, step=0.05, lead_in_from=None, lead_in_path=None):
        self.path = path
        self.points, self._d1, self._d2 = path.discretize(step)
        if lead_in_path is not None:
            # the part of the path flown while this one was planned, up to its start
            pts, d1, d2 = lead_in_path
            self.points = np.vstack([pts, self.points])
            self._d1, self._d2 = np.vstack([d1, self._d1]), np.vstack([d2, self._d2])
        elif lead_in_from is not None:
            # the straight line flown while the path was planned, up to its start
            a, b = np.asarray(lead_in_from, float), self.points[0]
            n = int(np.ceil(np.linalg.norm(b - a) / step))
            if n > 0:
                f = np.linspace(0.0, 1.0, n + 1)[:-1, None]
                tangent = self._d1[0] / np.linalg.norm(self._d1[0]) * np.linalg.norm(b - a)
                self.points = np.vstack([a + f * (b - a), self.points])
                self._d1 = np.vstack([np.repeat(tangent[None], n, axis=0), self._d1])
                self._d2 = np.vstack([np.zeros((n, 3)), self._d2])

    def state_problem(self):
        return f"{len(self.points)} samples: a path has at least 2" if len(self.points) < 2 else None

    @property
    def end(self):
        """The last sample [m, NED]."""
        return self.points[-1]

    @cached_property
    def _to_end(self):
        """The arc length from each sample to the path's end [m]."""
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        return np.r_[np.cumsum(seg[::-1])[::-1], 0.0]

    def closest(self, p):
        """(index, fraction, point, distance): the closest point of the chords to p lies the
        fraction of the way from sample index to index + 1."""
        pts = self.points
        i = int(np.argmin(np.einsum("ij,ij->i", pts - p, pts - p)))
        best = None
        for j in (i - 1, i):
            if 0 <= j < len(pts) - 1:
                a, ab = pts[j], pts[j + 1] - pts[j]
                f = min(max(float((p - a) @ ab) / max(float(ab @ ab), 1e-18), 0.0), 1.0)
                q = a + f * ab
                d = float(np.linalg.norm(p - q))
                if best is None or d < best[3]:
                    best = (j, f, q, d)
        return best if best is not None else (0, 0.0, pts[0], float(np.linalg.norm(p - pts[0])))

    def reference(self, p, speed, u_ref):
        """TrackReference at the closest point, with the path's heading and climb rates."""
        j, f, point, dist = self.closest(p)
        k = min(j + 1, len(self.points) - 1)
        d1 = (1 - f) * self._d1[j] + f * self._d1[k]
        d2 = (1 - f) * self._d2[j] + f * self._d2[k]
        h2 = d1[0] ** 2 + d1[1] ** 2
        psi = math.atan2(d1[1], d1[0])
        gamma = math.atan2(-d1[2], math.sqrt(h2))
        tau_dot = speed / max(np.linalg.norm(d1), 1e-9)
        psi_rate = (d1[0] * d2[1] - d1[1] * d2[0]) / max(h2, 1e-12) * tau_dot
        n1 = float(d1 @ d1)
        gamma_rate = (-(d2[2] * h2 - d1[2] * (d1[0] * d2[0] + d1[1] * d2[1])) /
                      (max(n1, 1e-12) * math.sqrt(max(h2, 1e-12)))) * tau_dot
        ref = TrackReference(u_ref, tuple(point), psi, gamma, psi_rate, gamma_rate)
        at_end = j == len(self.points) - 2 and f >= 1.0
        return ref, dist, at_end

    def remaining(self, p):
        """Length of path left from the closest point to p to the end [m]."""
        j, f, _, _ = self.closest(p)
        return float(self._to_end[j] - f * (self._to_end[j] - self._to_end[min(j + 1, len(self.points) - 1)]))

    def ahead(self, p, distance):
        """The sample ``distance`` along the path ahead of the closest point to p:
        (point, unit tangent, the samples from the closest point up to it)."""
        j, _, _, _ = self.closest(p)
        k = int(np.searchsorted(-self._to_end, -(self._to_end[j] - distance)))
        k = min(max(k, j + 1), len(self.points) - 1)
        d1 = self._d1[k] / np.linalg.norm(self._d1[k])
        return self.points[k].copy(), d1, (self.points[j:k], self._d1[j:k], self._d2[j:k])

    def passed_end(self, p):
        """The closest point to p is the path's end: the path has been flown."""
        j, f, _, _ = self.closest(p)
        return j == len(self.points) - 2 and f >= 1.0
