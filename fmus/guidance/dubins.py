# dubins.py - shortest planar paths of bounded curvature (Dubins 1957), the six words
"""Dubins paths between planar poses (x, y, heading), minimum turning radius rho.

Heading is measured from +x toward +y, and L turns toward increasing heading.
The same formulas hold in the NED horizontal plane with x = X (north),
y = Y (east), heading = psi (the frame is mirrored, so L and R swap names, but
every length is the same).  The length of the shortest word is the lower bound
on any path of curvature <= 1/rho, which is what the homing paths are compared
against.

Formulas in normalised form (d = D/rho, alpha, beta the headings relative to
the chord), after Shkel and Lumelsky (2001).
"""
from collections.abc import Sequence
from dataclasses import dataclass
import math
from typing import Annotated

import numpy as np

from auvdock_fmu_base.state_codec import Count, MaybeNan, Num, Vec3

__all__ = ["WORDS", "dubins_words", "dubins_shortest", "dubins_pose", "sample_dubins", "DubinsPath"]

WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
_TAU = 2.0 * math.pi


def _mod(a):
    return a % _TAU


def _word_lengths(d, a, b):
    """Normalised segment lengths (t, p, q) of each feasible word, or None."""
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    out = {}
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
    if p2 >= 0:
        th = math.atan2(cb - ca, d + sa - sb)
        out["LSL"] = (_mod(-a + th), math.sqrt(p2), _mod(b - th))
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
    if p2 >= 0:
        th = math.atan2(ca - cb, d - sa + sb)
        out["RSR"] = (_mod(a - th), math.sqrt(p2), _mod(-b + th))
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        th = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        out["LSR"] = (_mod(-a + th), p, _mod(-_mod(b) + th))
    p2 = -2 + d * d + 2 * cab - 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        th = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        out["RSL"] = (_mod(a - th), p, _mod(b - th))
    tmp = (6 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8
    if abs(tmp) <= 1:
        p = _mod(_TAU - math.acos(tmp))
        t = _mod(a - math.atan2(ca - cb, d - sa + sb) + p / 2)
        out["RLR"] = (t, p, _mod(a - b - t + p))
    tmp = (6 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8
    if abs(tmp) <= 1:
        p = _mod(_TAU - math.acos(tmp))
        t = _mod(-a - math.atan2(ca - cb, d + sa - sb) + p / 2)
        out["LRL"] = (t, p, _mod(_mod(b) - a - t + p))
    return out


def dubins_words(start: Sequence[float], goal: Sequence[float], rho: float) -> dict:
    """All feasible words: {word: (length [m], (t, p, q) normalised)} from start to goal (x, y, heading)."""
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    d = math.hypot(dx, dy) / rho
    phi = math.atan2(dy, dx)
    a, b = _mod(start[2] - phi), _mod(goal[2] - phi)
    return {w: (rho * sum(seg), seg) for w, seg in _word_lengths(d, a, b).items()}


def dubins_shortest(start: Sequence[float], goal: Sequence[float], rho: float) -> tuple[float, str, tuple]:
    """(length [m], word, segments) of the shortest Dubins path."""
    words = dubins_words(start, goal, rho)
    word = min(words, key=lambda w: words[w][0])
    return words[word][0], word, words[word][1]


def _advance(x, y, h, kind, ds, rho):
    """The pose after ds [m] of one arc (L, R) or straight (S), exactly."""
    if kind == "S":
        return x + ds * math.cos(h), y + ds * math.sin(h), h
    sgn = 1.0 if kind == "L" else -1.0
    dh = sgn * ds / rho
    # exact arc: chord of the circle of radius rho
    return (x + rho * sgn * (math.sin(h + dh) - math.sin(h)),
            y + rho * sgn * (-math.cos(h + dh) + math.cos(h)), h + dh)


def dubins_pose(start: Sequence[float], word: str, segments: Sequence[float], rho: float,
                s: float) -> tuple[float, float, float]:
    """Pose (x, y, heading) at arc length s [m] along a word (clipped to the word's ends)."""
    x, y, h = start
    for kind, length in zip(word, segments):
        ds = min(max(s, 0.0), length * rho)
        x, y, h = _advance(x, y, h, kind, ds, rho)
        s -= ds
    return x, y, h


def sample_dubins(start: Sequence[float], word: str, segments: Sequence[float], rho: float,
                  step: float = 0.05) -> np.ndarray:
    """Points (x, y, heading) along a word, integrated exactly arc by arc (for checks and plots)."""
    x, y, h = start
    pts = [(x, y, h)]
    for kind, length in zip(word, segments):
        n = max(1, int(math.ceil(length * rho / step)))
        ds = length * rho / n
        for _ in range(n):
            x, y, h = _advance(x, y, h, kind, ds, rho)
            pts.append((x, y, h))
    return np.array(pts)


@dataclass(eq=False)
class DubinsPath:
    """The shortest Dubins path in the horizontal plane, descending or climbing at a constant slope.

    The planner's feasible fallback: its horizontal curvature is 1/rho on the
    arcs and 0 on the straights, so its curvature in 3-D is at most 1/rho, and
    its climb angle is atan(dz / L).  It offers the same sampling interface as
    :class:`~auvdock_guidance.homing_path.CubicPath`.

    Parameters
    ----------
    p0, p1 : array_like (3,)   start and end [m, NED]
    psi0, psi1 : float          headings there [rad]
    rho : float                 turning radius [m]
    message : str               what it is (default: the Dubins word)
    bound, evaluations          as a CubicPath's (set by the planner)

    The rest follows from these (the path's state is its ends and radius).
    """

    p0: Vec3
    psi0: float
    p1: Vec3
    psi1: float
    rho: Annotated[float, Num(1e-3)]
    message: str = ""
    bound: MaybeNan = math.nan
    evaluations: Annotated[int, Count(0)] = 0

    def __post_init__(self):
        psi0, psi1, rho = self.psi0, self.psi1, self.rho
        self.p0, self.p1 = np.asarray(self.p0, float), np.asarray(self.p1, float)
        self.start = (float(self.p0[0]), float(self.p0[1]), float(psi0))
        self.rho = float(rho)
        self.planar_length, self.word, self.words_segments = dubins_shortest(
            self.start, (float(self.p1[0]), float(self.p1[1]), float(psi1)), rho)
        self.slope = (self.p1[2] - self.p0[2]) / max(self.planar_length, 1e-9)   # dZ per metre
        self.length = self.planar_length * math.sqrt(1.0 + self.slope ** 2)
        self.min_radius = self.rho * (1.0 + self.slope ** 2)
        self.max_climb = math.atan(abs(self.slope))
        self.success = self.max_climb <= math.radians(15.0) * (1 + 1e-3)
        self.fallback = True
        self.x = None
        if not self.message:
            self.message = f"Dubins {self.word} fallback"

    def discretize(self, step):
        """Points, first and second derivatives along the path, about ``step`` [m] apart.

        The parameter is the horizontal arc length, so r' = (cos psi, sin psi, slope).
        """
        n = max(2, int(math.ceil(self.planar_length / step)) + 1)
        s = np.linspace(0.0, self.planar_length, n)
        poses = np.array([dubins_pose(self.start, self.word, self.words_segments, self.rho, si)
                          for si in s])
        points = np.c_[poses[:, :2], self.p0[2] + self.slope * s]
        h = poses[:, 2]
        d1 = np.c_[np.cos(h), np.sin(h), np.full(n, self.slope)]
        # heading rate per metre: +-1/rho on the arcs, 0 on the straights
        bounds = np.cumsum(self.words_segments) * self.rho
        kinds = np.array([self.word[min(np.searchsorted(bounds, si, side="right"), 2)] for si in s])
        turn = np.where(kinds == "L", 1.0, np.where(kinds == "R", -1.0, 0.0)) / self.rho
        d2 = np.c_[-np.sin(h) * turn, np.cos(h) * turn, np.zeros(n)]
        return points, d1, d2
