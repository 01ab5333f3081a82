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
import math

import numpy as np

__all__ = ["WORDS", "dubins_words", "dubins_shortest", "sample_dubins"]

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


def dubins_words(start, goal, rho):
    """All feasible words: {word: (length [m], (t, p, q) normalised)} from start to goal (x, y, heading)."""
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    d = math.hypot(dx, dy) / rho
    phi = math.atan2(dy, dx)
    a, b = _mod(start[2] - phi), _mod(goal[2] - phi)
    return {w: (rho * sum(seg), seg) for w, seg in _word_lengths(d, a, b).items()}


def dubins_shortest(start, goal, rho):
    """(length [m], word, segments) of the shortest Dubins path."""
    words = dubins_words(start, goal, rho)
    word = min(words, key=lambda w: words[w][0])
    return words[word][0], word, words[word][1]


def sample_dubins(start, word, segments, rho, step=0.05):
    """Points (x, y, heading) along a word, integrated exactly arc by arc (for checks and plots)."""
    x, y, h = start
    pts = [(x, y, h)]
    for kind, length in zip(word, segments):
        n = max(1, int(math.ceil(length * rho / step)))
        ds = length * rho / n
        for _ in range(n):
            if kind == "S":
                x, y = x + ds * math.cos(h), y + ds * math.sin(h)
            else:
                sgn = 1.0 if kind == "L" else -1.0
                dh = sgn * ds / rho
                # exact arc: chord of the circle of radius rho
                x += rho * sgn * (math.sin(h + dh) - math.sin(h))
                y += rho * sgn * (-math.cos(h + dh) + math.cos(h))
                h += dh
            pts.append((x, y, h))
    return np.array(pts)
