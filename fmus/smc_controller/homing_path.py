# homing_path.py - minimum-length cubic homing paths under a curvature bound (paper sec. 4.1)
"""Cubic paths r(tau) = a tau^3 + b tau^2 + c tau + d, tau in [0, 1] (eq. 4.1).

The position and tangent boundary conditions fix a, b, c, d once the tangent
magnitudes are chosen; those magnitudes (and, for two segments, a free middle
waypoint) are what SQP (scipy SLSQP) optimises: minimum length subject to a
radius of curvature >= rho (6 m).  Curvature checked only at the samples
could be beaten by a near-cusp between them, so the speed |r'| is bounded away
from zero at every sample and the result is re-checked on a grid ten times
finer.
"""
from dataclasses import dataclass
import math

import numpy as np
from scipy.optimize import minimize

__all__ = ["hermite_coefficients", "segment_curvature", "segment_length", "CubicPath",
           "path_with_tangent_lengths", "plan_homing_path", "unit_vector"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W       # on [0, 1]


def unit_vector(psi, gamma=0.0):
    """Direction of heading psi and climb angle gamma in NED (gamma > 0 climbs, i.e. -Z)."""
    return np.array([math.cos(gamma) * math.cos(psi), math.cos(gamma) * math.sin(psi),
                     -math.sin(gamma)])


def hermite_coefficients(p0, p1, m0, m1):
    """(a, b, c, d) of eq. 4.1 from r(0) = p0, r(1) = p1, r'(0) = m0, r'(1) = m1."""
    p0, p1, m0, m1 = map(np.asarray, (p0, p1, m0, m1))
    return (2 * (p0 - p1) + m0 + m1, 3 * (p1 - p0) - 2 * m0 - m1, m0, p0)


def _derivs(coef, tau):
    a, b, c, _ = coef
    tau = np.asarray(tau)[:, None]
    return 3 * a * tau**2 + 2 * b * tau + c, 6 * a * tau + 2 * b


def segment_curvature(coef, tau):
    """Curvature |r' x r''| / |r'|^3 and speed |r'| at the parameters tau."""
    d1, d2 = _derivs(coef, tau)
    speed = np.linalg.norm(d1, axis=1)
    return np.linalg.norm(np.cross(d1, d2), axis=1) / np.maximum(speed, 1e-12) ** 3, speed


def segment_length(coef):
    """Arc length by 24-point Gauss-Legendre quadrature of |r'|."""
    d1, _ = _derivs(coef, _GL_X)
    return float(np.linalg.norm(d1, axis=1) @ _GL_W)


@dataclass
class CubicPath:
    """Consecutive cubic segments (coefficients per segment) with their checks."""

    segments: list
    length: float = 0.0
    min_radius: float = 0.0      # on the fine grid [m]
    min_speed: float = 0.0       # min |r'| relative to the segment chord
    max_climb: float = 0.0       # largest |climb angle| on the fine grid [rad]
    success: bool = False
    message: str = ""

    def point(self, s):
        """Position at global parameter s in [0, n_segments]."""
        k = min(int(s), len(self.segments) - 1)
        tau = s - k
        a, b, c, d = self.segments[k]
        return a * tau**3 + b * tau**2 + c * tau + d

    def sample(self, n=200):
        """n points per segment, shape (n * segments, 3)."""
        tau = np.linspace(0, 1, n)
        return np.vstack([np.outer(tau**3, a) + np.outer(tau**2, b) + np.outer(tau, c) + d
                          for a, b, c, d in self.segments])

    def radius_profile(self, n=200):
        """Radius of curvature along the samples of :meth:`sample`."""
        tau = np.linspace(0, 1, n)
        return np.concatenate([1.0 / np.maximum(segment_curvature(c, tau)[0], 1e-12)
                               for c in self.segments])


def _check(path, rho, fine):
    tau = np.linspace(0.0, 1.0, fine)
    kmax, vmin, climb = 0.0, math.inf, 0.0
    for coef in path.segments:
        kappa, speed = segment_curvature(coef, tau)
        d1 = _derivs(coef, tau)[0]
        climb = max(climb, float(np.max(np.abs(d1[:, 2]) / np.maximum(speed, 1e-12))))
        chord = np.linalg.norm(coef[0] + coef[1] + coef[2])   # r(1) - r(0)
        kmax = max(kmax, kappa.max())
        vmin = min(vmin, speed.min() / max(chord, 1e-9))
    path.length = sum(segment_length(c) for c in path.segments)
    path.min_radius = 1.0 / kmax if kmax > 0 else math.inf
    path.min_speed = vmin
    path.max_climb = math.asin(min(climb, 1.0))
    return path


def path_with_tangent_lengths(p0, t0, p1, t1, L0, L1, rho=6.0, fine=2001):
    """A single cubic with given tangent magnitudes (the paper's candidate paths)."""
    path = CubicPath([hermite_coefficients(p0, p1, L0 * np.asarray(t0), L1 * np.asarray(t1))])
    return _check(path, rho, fine)


def _segments(x, p0, t0, p1, t1, n_seg):
    if n_seg == 1:
        return [hermite_coefficients(p0, p1, x[0] * t0, x[1] * t1)]
    pm, tm = x[4:7], unit_vector(x[7], x[8])
    return [hermite_coefficients(p0, pm, x[0] * t0, x[2] * tm),
            hermite_coefficients(pm, p1, x[3] * tm, x[1] * t1)]


def plan_homing_path(p0, t0, p1, t1, rho=6.0, segments=(1, 2), samples=201, fine=2001,
                     min_speed=0.2, max_climb=math.radians(15.0)):
    """Minimum-length cubic path from (p0, heading t0) to (p1, heading t1), radius >= rho.

    Parameters
    ----------
    p0, p1 : array_like (3,)   start and end points [m, NED]
    t0, t1 : array_like (3,)   unit tangents there (see :func:`unit_vector`)
    rho : float                minimum radius of curvature [m] (paper: 6)
    segments : tuple           try one cubic, then two with a free middle waypoint
    samples : int              curvature constraints per segment in the SQP
    fine : int                 samples per segment of the final check
    min_speed : float          |r'| >= min_speed x chord at every sample (no near-cusps)
    max_climb : float          |climb angle| <= max_climb at every sample [rad]: without it
                               the shortest turn-around can be a vertical loop, through
                               the surface

    Returns
    -------
    CubicPath
        The shortest feasible candidate (``success``), or the least infeasible
        one with ``success = False``.
    """
    p0, t0, p1, t1 = (np.asarray(v, float) for v in (p0, t0, p1, t1))
    t0, t1 = t0 / np.linalg.norm(t0), t1 / np.linalg.norm(t1)
    chord = float(np.linalg.norm(p1 - p0))
    tau = np.linspace(0.0, 1.0, samples)
    best = None
    for n_seg in segments:
        def unpack(x):
            return _segments(x, p0, t0, p1, t1, n_seg)

        def objective(x):
            return sum(segment_length(c) for c in unpack(x))

        def constraints(x):
            out = []
            for c in unpack(x):
                kappa, speed = segment_curvature(c, tau)
                seg_chord = max(np.linalg.norm(c[0] + c[1] + c[2]), 1e-9)
                # 1.002 rho: a hair of margin so the fine-grid check holds too
                d1 = _derivs(c, tau)[0]
                climb = np.abs(d1[:, 2]) / np.maximum(speed, 1e-12)
                out += [1.0 - 1.002 * rho * kappa, speed / seg_chord - min_speed,
                        math.sin(max_climb) - climb]
            return np.concatenate(out)

        if n_seg == 1:
            guesses = [np.array([f * chord, f * chord]) for f in (1.0, 1.5, 0.7)]
            bounds = [(0.05 * chord, 4 * chord)] * 2
        else:
            mid = 0.5 * (p0 + p1)
            d = (p1 - p0) / max(chord, 1e-9)
            side = np.cross(d, [0.0, 0.0, 1.0])
            side = side / max(np.linalg.norm(side), 1e-9)
            psi_d = math.atan2(d[1], d[0])
            guesses = [np.r_[0.5 * chord, 0.5 * chord, 0.5 * chord, 0.5 * chord,
                             mid + off * chord * side, psi_d + dpsi, 0.0]
                       for off, dpsi in ((0.0, 0.0), (0.4, 0.8), (-0.4, -0.8), (0.8, 1.6), (-0.8, -1.6))]
            bounds = ([(0.05 * chord, 4 * chord)] * 4 + [(None, None)] * 3
                      + [(None, None), (-max_climb, max_climb)])
        for x0 in guesses:
            sol = minimize(objective, x0, method="SLSQP", bounds=bounds,
                           constraints=[{"type": "ineq", "fun": constraints}],
                           options={"maxiter": 300, "ftol": 1e-9})
            cand = _check(CubicPath(unpack(sol.x)), rho, fine)
            cand.success = bool(cand.min_radius >= rho * (1 - 1e-3)
                                and cand.min_speed >= min_speed * (1 - 1e-3)
                                and cand.max_climb <= max_climb * (1 + 1e-3))
            cand.message = f"{n_seg} segment(s): {sol.message}"
            if best is None or (cand.success, -cand.length) > (best.success, -best.length):
                best = cand
    return best
