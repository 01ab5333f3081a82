# homing_path.py - minimum-length cubic homing paths under a curvature bound (paper sec. 4.1)
"""Cubic paths r(tau) = a tau^3 + b tau^2 + c tau + d, tau in [0, 1] (eq. 4.1), and splines of them.

The position and tangent boundary conditions fix a, b, c, d once the tangent
magnitudes are chosen.  Those magnitudes, and for a spline of several cubics
the waypoints between them with their tangents, are what SQP (scipy SLSQP)
optimises: minimum length subject to a radius of curvature >= rho (6 m), a
bounded climb angle and a speed |r'| bounded away from zero (no near-cusps).

How it is made fast and exact
-----------------------------
* **One cubic per Dubins piece.**  The horizontal Dubins path (:mod:`.dubins`,
  the length bound) is cut into its turns and straight (turns longer than
  120 deg into equal parts, :func:`dubins_pieces`), and each piece becomes one
  cubic, matched to it (tangent magnitudes 4 tan(theta/4) rho for an arc of
  theta).  Taken on a radius 3 % larger, this spline already keeps the 6 m
  bound, so the SQP starts feasible and near the optimum, and a start it
  cannot improve is still a feasible answer.  Where the Dubins path is one
  straight, this is the single cubic of eq. 4.1; one or two free cubics (the
  earlier formulation) stay available through ``segments``.
* **Closed-form Jacobians.**  In Hermite form

      r'(tau)  = (6 tau - 6 tau^2) D + (3 tau^2 - 4 tau + 1) m0 + (3 tau^2 - 2 tau) m1
      r''(tau) = (6 - 12 tau) D + (6 tau - 4) m0 + (6 tau - 2) m1,     D = p1 - p0,

  so r' and r'' at every sample are linear in (D, m0, m1) with known weights,
  and (D, m0, m1) are simple functions of the decision variables.  The
  length (24-point Gauss-Legendre quadrature of |r'|) and the constraints

      curvature  1 - rho |r' x r''| / |r'|^3          >= 0
      speed      |r'|^2 / chord^2 - v_min^2           >= 0
      climb      sin^2(gamma_max) |r'|^2 - r'_z^2     >= 0

  are differentiated by the chain rule (no finite differences).
* **Few samples, exact check.**  The SQP constrains ``samples`` points per
  segment; the result is re-checked on ``fine`` points.  Where the fine grid
  finds a bound broken between the samples, the worst points are added to the
  constrained set and the SQP is resumed from its solution (an exchange
  method), so what is returned keeps the bounds on the fine grid.
* **Warm starts.**  ``warm`` (a previous path) starts the SQP from its
  solution: the re-plans of the Fig. 5 prediction move the target by
  centimetres.
* **Bounded work, sliced.**  At most ``maxiter`` SLSQP iterations per solve;
  :class:`HomingPathPlanner` does them a budget per call, SLSQP paused in
  between (:mod:`.resumable_slsqp`), so a 10 Hz controller plans anytime.
* **Never an infeasible path.**  If no cubic spline keeps the bounds, the
  Dubins path itself is returned (``fallback``), which does.
"""
from collections.abc import Sequence
from dataclasses import dataclass, field
import math
from typing import Annotated, Any, Optional, Union

import numpy as np
from numpy.typing import ArrayLike

from auvdock_fmu_base.state_codec import NOT_STATE, Count, Items, MaybeNan, Shape, Vec3

from .dubins import DubinsPath, dubins_pose, dubins_shortest
from .resumable_slsqp import ResumableSLSQP

__all__ = ["hermite_coefficients", "segment_curvature", "segment_length", "CubicPath",
           "path_with_tangent_lengths", "plan_homing_path", "unit_vector", "dubins_bound",
           "feasible_fallback", "dubins_pieces", "PlannerSettings", "HomingPathPlanner", "Path",
           "SplineProblem", "matched_start", "variable_bounds"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W       # on [0, 1]


def unit_vector(psi: float, gamma: float = 0.0) -> np.ndarray:
    """Direction of heading psi and climb angle gamma in NED (gamma > 0 climbs, i.e. -Z)."""
    return np.array([math.cos(gamma) * math.cos(psi), math.cos(gamma) * math.sin(psi),
                     -math.sin(gamma)])


def _unit_vector_derivatives(psi, gamma):
    """d/dpsi and d/dgamma of :func:`unit_vector`."""
    cg, sg, cp, sp = math.cos(gamma), math.sin(gamma), math.cos(psi), math.sin(psi)
    return np.array([-cg * sp, cg * cp, 0.0]), np.array([-sg * cp, -sg * sp, -cg])


def hermite_coefficients(p0: np.ndarray, p1: np.ndarray, m0: np.ndarray, m1: np.ndarray) -> tuple:
    """(a, b, c, d) of eq. 4.1 from r(0) = p0, r(1) = p1, r'(0) = m0, r'(1) = m1."""
    p0, p1, m0, m1 = map(np.asarray, (p0, p1, m0, m1))
    return (2 * (p0 - p1) + m0 + m1, 3 * (p1 - p0) - 2 * m0 - m1, m0, p0)


def _derivs(coef, tau):
    a, b, c, _ = coef
    tau = np.asarray(tau)[:, None]
    return 3 * a * tau**2 + 2 * b * tau + c, 6 * a * tau + 2 * b


def segment_curvature(coef: Sequence[np.ndarray], tau: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Curvature |r' x r''| / |r'|^3 and speed |r'| at the parameters tau."""
    d1, d2 = _derivs(coef, tau)
    speed = np.linalg.norm(d1, axis=1)
    return np.linalg.norm(np.cross(d1, d2), axis=1) / np.maximum(speed, 1e-12) ** 3, speed


def segment_length(coef: Sequence[np.ndarray]) -> float:
    """Arc length by 24-point Gauss-Legendre quadrature of |r'|."""
    d1, _ = _derivs(coef, _GL_X)
    return float(np.linalg.norm(d1, axis=1) @ _GL_W)


def dubins_bound(p0: np.ndarray, t0: np.ndarray, p1: np.ndarray, t1: np.ndarray, rho: float) -> float:
    """Lower bound on the length [m]: the horizontal Dubins length, with the depth change.

    A path of horizontal length >= L_D and vertical travel >= |dZ| is at least
    hypot(L_D, dZ) long (Minkowski's inequality).
    """
    h0, h1 = math.atan2(t0[1], t0[0]), math.atan2(t1[1], t1[0])
    planar = dubins_shortest((p0[0], p0[1], h0), (p1[0], p1[1], h1), rho)[0]
    return math.hypot(planar, p1[2] - p0[2])


# the most segments a spline is planned with (a cubic per Dubins piece: a few)
MAX_SEGMENTS = 64


@dataclass
class CubicPath:
    """Consecutive cubic segments (coefficients (a, b, c, d) per segment) with their checks."""

    segments: Annotated[list[tuple[Vec3, Vec3, Vec3, Vec3]], Items(MAX_SEGMENTS)]
    length: MaybeNan = 0.0
    min_radius: MaybeNan = 0.0   # on the fine grid [m] (inf: straight)
    min_speed: MaybeNan = 0.0    # min |r'| relative to the segment chord
    max_climb: MaybeNan = 0.0    # largest |climb angle| on the fine grid [rad]
    success: bool = False
    message: str = ""
    # the SQP's decision vector (for warm starts); None for a path not made by the SQP
    x: Optional[Annotated[np.ndarray, Shape(("k",))]] = None
    evaluations: Annotated[int, Count(0)] = 0   # objective + constraint evaluations of the SQP
    bound: MaybeNan = math.nan   # the Dubins bound [m] (see dubins_bound)
    fallback: bool = False       # True only for the Dubins fallback (see HomingPathPlanner)

    @property
    def end(self):
        """r(1) of the last segment."""
        a, b, c, d = self.segments[-1]
        return a + b + c + d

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

    def discretize(self, step):
        """Points, r' and r'' along the path, about ``step`` [m] apart (for path following)."""
        out = [], [], []
        for coef in self.segments:
            n = max(2, int(math.ceil(segment_length(coef) / step)) + 1)
            tau = np.linspace(0.0, 1.0, n)
            a, b, c, d = coef
            d1, d2 = _derivs(coef, tau)
            for lst, v in zip(out, (np.outer(tau**3, a) + np.outer(tau**2, b) + np.outer(tau, c) + d,
                                    d1, d2)):
                lst.append(v)
        return tuple(np.vstack(v) for v in out)

    def radius_profile(self, n=200):
        """Radius of curvature along the samples of :meth:`sample`."""
        tau = np.linspace(0, 1, n)
        return np.concatenate([1.0 / np.maximum(segment_curvature(c, tau)[0], 1e-12)
                               for c in self.segments])


Path = Union[CubicPath, DubinsPath]


def _check(path, fine):
    """Length, and the radius, speed and climb on ``fine`` samples per segment.

    Returns the parameters where each segment comes closest to each bound
    (largest curvature and climb, lowest speed), for the exchange step.
    """
    tau = np.linspace(0.0, 1.0, fine)
    kmax, vmin, climb, worst = 0.0, math.inf, 0.0, []
    for coef in path.segments:
        kappa, speed = segment_curvature(coef, tau)
        d1 = _derivs(coef, tau)[0]
        sin_climb = np.abs(d1[:, 2]) / np.maximum(speed, 1e-12)
        climb = max(climb, float(sin_climb.max()))
        chord = np.linalg.norm(coef[0] + coef[1] + coef[2])   # r(1) - r(0)
        kmax = max(kmax, kappa.max())
        vmin = min(vmin, speed.min() / max(chord, 1e-9))
        worst += [tau[np.argmax(kappa)], tau[np.argmin(speed)], tau[np.argmax(sin_climb)]]
    path.length = sum(segment_length(c) for c in path.segments)
    path.min_radius = 1.0 / kmax if kmax > 0 else math.inf
    path.min_speed = vmin
    path.max_climb = math.asin(min(climb, 1.0))
    return worst


def path_with_tangent_lengths(p0: ArrayLike, t0: ArrayLike, p1: ArrayLike, t1: ArrayLike, L0: float,
                              L1: float, rho: float = 6.0, fine: int = 2001) -> "CubicPath":
    """A single cubic with given tangent magnitudes (the paper's candidate paths)."""
    path = CubicPath([hermite_coefficients(p0, p1, L0 * np.asarray(t0), L1 * np.asarray(t1))])
    _check(path, fine)
    return path


def _weights(tau):
    """Hermite weights of r' and r'' on (D, m0, m1) at the parameters tau, each (n, 3)."""
    tau = np.asarray(tau, float)
    w1 = np.c_[6 * tau - 6 * tau**2, 3 * tau**2 - 4 * tau + 1, 3 * tau**2 - 2 * tau]
    w2 = np.c_[6 - 12 * tau, 6 * tau - 4, 6 * tau - 2]
    return w1, w2


_W1_GL = _weights(_GL_X)[0]

# Tuning, measured on the 8 standard poses and 200 random ones (bench/bench_planning.py)
SAMPLES = 17            # constrained parameters per segment (plus the exchange step's)
MARGIN = 0.002          # the SQP keeps each bound with this relative margin
FTOL = 1e-5             # SLSQP's tolerance on the relative change of the length
MAXITER = 30            # SLSQP iterations per solve: the work bound
GOOD_ENOUGH = 0.002     # a feasible candidate this close to the Dubins bound ends the search
START_INFLATION = 1.03  # the matched spline's Dubins radius, relative to rho
# The length is weighted down in the SQP: SLSQP's first step, taken with an
# identity Hessian, is then short, inside the region where the constraints'
# linearisation holds; a full-size first step leaves its QP with many violated
# constraints, which can cost tens of milliseconds in one iteration.
OBJECTIVE_WEIGHT = 0.03


@dataclass(init=False, eq=False)
class SplineProblem:
    """Objective, constraints and their Jacobians for a chain of cubic segments.

    Decision variables, lengths scaled by ``scale`` (the larger of the chord
    and the Dubins length), angles in rad::

        [l0, l1,  la_1, lb_1, q_1 (3), psi_1, gamma_1,  la_2, ...]

    m0 = s l0 t0 starts the first segment and m1 = s l1 t1 ends the last; the
    k-th waypoint sits at p0 + s q_k with the tangent t_k = unit_vector(psi_k,
    gamma_k), which ends the segment before it with magnitude s la_k and starts
    the one after it with s lb_k (the path is G1: one tangent direction,
    two magnitudes).

    Every segment is constrained at the same parameters tau, so the segments
    are evaluated together as one batch of arrays (segment, sample, xyz).

    Its state is the segments, the constrained parameters and the point whose
    values (and derivatives) are cached; the rest follows from the planner's
    poses and settings (:meth:`reattach`).
    """

    n_seg: Annotated[int, Count(1, MAX_SEGMENTS)]
    evaluations: Annotated[int, Count(0)]
    tau: Annotated[np.ndarray, Shape(("k",))]
    cached_x: Optional[Annotated[np.ndarray, Shape(("nx",))]]   # None: nothing cached
    cached_derivatives: bool            # the derivatives at cached_x are cached too

    def __init__(self, p0, t0, p1, t1, n_seg, rho, min_speed, max_climb, scale, samples):
        self.n_seg = n_seg
        self._configure(p0, t0, p1, t1, rho, min_speed, max_climb, scale)
        self.evaluations = 0
        self._set_tau(np.linspace(0.0, 1.0, samples))

    def _configure(self, p0, t0, p1, t1, rho, min_speed, max_climb, scale):
        self.p0, self.t0, self.p1, self.t1 = p0, t0, p1, t1
        self.s = scale
        # a hair of margin on each bound, so that the fine check holds between the samples
        self.rho = (1.0 + MARGIN) * rho
        self.vmin2, self.sin2 = ((1.0 + MARGIN) * min_speed) ** 2, (math.sin(max_climb) / (1.0 + MARGIN)) ** 2

    def reattach(self, p0, t0, p1, t1, rho, min_speed, max_climb, scale):
        """Take the poses and bounds again, after a restore (the cache is recomputed, uncounted)."""
        self._configure(p0, t0, p1, t1, rho, min_speed, max_climb, scale)
        x, derivatives, evaluations = self.cached_x, self.cached_derivatives, self.evaluations
        self._set_tau(self.tau)
        if x is not None:
            self._values(x)
            if derivatives:
                self._derivatives(x)
        self.evaluations = evaluations

    def state_problem(self):
        if len(self.tau) < 2:
            return f"{len(self.tau)} constrained parameters"
        nx = 2 + 7 * (self.n_seg - 1)
        if self.cached_x is not None and len(self.cached_x) != nx:
            return f"cached_x has {len(self.cached_x)} entries, not {nx} for {self.n_seg} segment(s)"
        return None

    def _set_tau(self, tau):
        self.tau = tau
        self.w1, self.w2 = _weights(tau)
        self.cached_x, self.cached_derivatives = None, False

    def add_samples(self, taus):
        """Constrain at these parameters too (the exchange step)."""
        self._set_tau(np.union1d(self.tau, taus))

    def _geometry(self, x):
        """H (segments, 3, 3): the rows D, m0, m1 of each segment."""
        s = self.s
        points, tangents = [self.p0], [(s * x[0], self.t0)]
        for k in range(self.n_seg - 1):
            la, lb, q = x[2 + 7 * k], x[3 + 7 * k], x[4 + 7 * k:7 + 7 * k]
            psi, gam = x[7 + 7 * k], x[8 + 7 * k]
            tm = unit_vector(psi, gam)
            points.append(self.p0 + s * q)
            tangents += [(s * la, tm), (s * lb, tm)]
        points.append(self.p1)
        tangents.append((s * x[1], self.t1))
        return np.array([[points[i + 1] - points[i], tangents[2 * i][0] * tangents[2 * i][1],
                          tangents[2 * i + 1][0] * tangents[2 * i + 1][1]] for i in range(self.n_seg)])

    def _jacobian_of_geometry(self, x):
        """P (segments, 9, nx): the Jacobian of each segment's [D; m0; m1] (flattened) on x."""
        s, n = self.s, self.n_seg
        P = np.zeros((n, 9, len(x)))
        P[0, 3:6, 0] = s * self.t0
        P[n - 1, 6:9, 1] = s * self.t1
        for k in range(n - 1):              # waypoint k ends segment k and starts segment k + 1
            i = 2 + 7 * k
            la, lb, psi, gam = x[i], x[i + 1], x[i + 5], x[i + 6]
            tm = unit_vector(psi, gam)
            d_psi, d_gam = _unit_vector_derivatives(psi, gam)
            P[k, 0:3, i + 2:i + 5] = s * np.eye(3)
            P[k + 1, 0:3, i + 2:i + 5] = -s * np.eye(3)
            P[k, 6:9, i], P[k, 6:9, i + 5], P[k, 6:9, i + 6] = s * tm, s * la * d_psi, s * la * d_gam
            P[k + 1, 3:6, i + 1], P[k + 1, 3:6, i + 5], P[k + 1, 3:6, i + 6] = (
                s * tm, s * lb * d_psi, s * lb * d_gam)
        return P

    def _values(self, x):
        """Length and constraint values at x, with what their derivatives need (cached).

        SLSQP asks for values at every trial point of its line search and for
        derivatives only at accepted points, so the two are computed apart.
        """
        if self.cached_x is not None and np.array_equal(x, self.cached_x):
            return self._v
        self.evaluations += 1
        H = self._geometry(x)
        gl1 = _W1_GL @ H                                    # r' at the quadrature nodes
        speed = np.maximum(np.linalg.norm(gl1, axis=2), 1e-12)
        d1, d2 = self.w1 @ H, self.w2 @ H                   # r', r'' at the samples (seg, n, 3)
        S = np.maximum(np.einsum("snj,snj->sn", d1, d1), 1e-18)
        A = np.einsum("snj,snj->sn", d2, d2)
        dd = np.einsum("snj,snj->sn", d1, d2)
        c = np.sqrt(np.maximum(S * A - dd * dd, 0.0))      # |r' x r''|
        S15 = S ** 1.5
        kappa = c / S15
        chord2 = np.maximum(np.einsum("sj,sj->s", H[:, 0], H[:, 0]), 1e-18)[:, None]
        s2 = self.s ** 2
        # curvature 1 - rho kappa is linear in kappa: the square of it linearises
        # badly far from the bound (at the near-cusps of a poor start)
        cons = np.stack([1.0 - self.rho * kappa, S / chord2 - self.vmin2,
                         (self.sin2 * S - d1[..., 2] ** 2) / s2])
        v = dict(H=H, gl1=gl1, speed=speed, d1=d1, d2=d2, S=S, A=A, dd=dd, c=c, S15=S15,
                 kappa=kappa, chord2=chord2, s2=s2,
                 f=float(np.sum(speed @ _GL_W)) / self.s,
                 # order: per segment, the three constraints at all samples
                 c_all=cons.transpose(1, 0, 2).reshape(-1))
        self.cached_x, self._v, self.cached_derivatives = np.array(x, copy=True), v, False
        return v

    def _derivatives(self, x):
        """Gradient of the length and Jacobian of the constraints at x (cached)."""
        v = self._values(x)
        if self.cached_derivatives:
            return self._d
        P = self._jacobian_of_geometry(x)
        H, d1, d2, S, A, dd = v["H"], v["d1"], v["d2"], v["S"], v["A"], v["dd"]
        c, S15, kappa, chord2, s2 = v["c"], v["S15"], v["kappa"], v["chord2"], v["s2"]
        nx = P.shape[2]
        # length: d/dH of sum w |r'| is sum w (r'/|r'|) times the Hermite weights
        u = (_GL_W / v["speed"])[:, :, None] * v["gl1"]
        g_f = np.einsum("snh,shx->x", (_W1_GL.T @ u).reshape(self.n_seg, 1, 9), P) / self.s
        # constraint gradients on r' (g1) and r'' (g2), per constraint (3, seg, n, 3);
        # on a straight stretch (c = 0) the curvature's gradient is taken as zero
        inv_c = np.where(c > 1e-12 * S, 1.0 / np.maximum(c, 1e-300), 0.0)
        dc1 = (inv_c * A)[..., None] * d1 - (inv_c * dd)[..., None] * d2      # d|c| / dr'
        dc2 = (inv_c * S)[..., None] * d2 - (inv_c * dd)[..., None] * d1      # d|c| / dr''
        g1 = np.empty((3,) + d1.shape)
        g1[0] = -self.rho * (dc1 / S15[..., None] - (3 * kappa / S)[..., None] * d1)
        g1[1] = 2 * d1 / chord2[..., None]
        g1[2] = 2 * self.sin2 * d1 / s2
        g1[2, ..., 2] -= 2 * d1[..., 2] / s2
        g2 = -self.rho * dc2 / S15[..., None]
        # chain rule: with V = w @ dH/dx (how r', r'' at each sample move with x),
        # dc/dx = g1 . V1 + g2 . V2  (g2 only for the curvature)
        dH = P.reshape(self.n_seg, 3, 3 * nx)
        V1 = (self.w1 @ dH).reshape(self.n_seg, -1, 3, nx)
        V2 = (self.w2 @ dH).reshape(self.n_seg, -1, 3, nx)
        J = (g1[..., None, :] @ V1)[..., 0, :]              # (3, seg, n, nx)
        J[0] += (g2[..., None, :] @ V2)[..., 0, :]
        # the speed constraint is relative to the chord |D|, which moves with the waypoint
        J[1] -= (2 * S / chord2 ** 2)[..., None] * np.einsum("sj,sjx->sx", H[:, 0], P[:, 0:3])[:, None, :]
        self._d = (g_f, J.transpose(1, 0, 2, 3).reshape(-1, nx))
        self.cached_derivatives = True
        return self._d

    def worst_and_length(self, x):
        """(the most violated constraint, the length / scale) at x."""
        v = self._values(x)
        return float(v["c_all"].min()), v["f"]

    def objective(self, x):
        return OBJECTIVE_WEIGHT * self._values(x)["f"]

    def gradient(self, x):
        return OBJECTIVE_WEIGHT * self._derivatives(x)[0]

    def constraints(self, x):
        return self._values(x)["c_all"]

    def jacobian(self, x):
        return self._derivatives(x)[1]

    def _length_entries(self, nx):
        """Which entries of x are lengths (scaled by ``scale``): l0, l1 and each waypoint's la, lb, q."""
        mask = np.zeros(nx, bool)
        mask[:2] = True
        for k in range(self.n_seg - 1):
            mask[2 + 7 * k:7 + 7 * k] = True
        return mask

    def physical(self, x):
        """x with lengths in metres (what :attr:`CubicPath.x` keeps, independent of the scale)."""
        x = np.array(x, float)
        x[self._length_entries(len(x))] *= self.s
        return x

    def scaled(self, x_phys):
        """Inverse of :meth:`physical`."""
        x = np.array(x_phys, float)
        x[self._length_entries(len(x))] /= self.s
        return x

    def path(self, x):
        H = self._geometry(x)
        start, segs = self.p0, []
        for D, m0, m1 in H:
            segs.append(hermite_coefficients(start, start + D, m0, m1))
            start = start + D
        return CubicPath(segs, x=self.physical(x))


# Longest arc one cubic stands for: its curvature then stays within 2.5 % of
# the circle's (0.8 % at 90 deg, 12 % at 180 deg).
MAX_ARC = math.radians(120.0)


def dubins_pieces(word: str, segs: Sequence[float], rho: float, length: float,
                  min_piece: float = 0.02) -> list:
    """The Dubins path cut into pieces a cubic can match: (kind, s_start, s_end) [m].

    Each arc is split into equal parts of at most :data:`MAX_ARC`; pieces
    shorter than ``min_piece`` of the length are merged into their neighbour.
    """
    pieces, s0 = [], 0.0
    for kind, seg in zip(word, segs):
        L = seg * rho
        n = 1 if kind == "S" else max(1, math.ceil(seg / MAX_ARC - 1e-9))
        for k in range(n):
            pieces.append([kind, s0 + k * L / n, s0 + (k + 1) * L / n])
        s0 += L
    pieces[-1][2] = length          # the chord may be longer than the Dubins length
    merged = []
    for piece in pieces:
        if merged and piece[2] - piece[1] < min_piece * length:
            merged[-1][2] = piece[2]
        elif merged and merged[-1][2] - merged[-1][1] < min_piece * length:
            merged[-1] = [piece[0], merged[-1][1], piece[2]]
        else:
            merged.append(piece)
    return [tuple(p) for p in merged]


def _arc_magnitude(piece, rho):
    """Tangent magnitude of the cubic standing for one Dubins piece (kind, s_start, s_end).

    A straight is its length; an arc of angle theta is 4 tan(theta/4) rho, the
    cubic that best matches a circular arc (the Bezier circle rule).
    """
    kind, s_a, s_b = piece
    L = s_b - s_a
    if kind == "S":
        return L
    theta = L / rho
    return 4.0 * math.tan(min(theta, 3.0) / 4.0) * rho * max(1.0, theta / 3.0)


def _dubins_starts(p0, t0, p1, t1, rho, n_seg, scale):
    """Candidate starting points for one or two segments from the horizontal Dubins path.

    One segment: tangent magnitudes of the order of the Dubins length L.  Two
    segments: the waypoint on the Dubins path where its first turn ends, where
    its last turn begins, or at its middle, with the heading there and the
    mean climb, and each segment's tangent magnitudes of the order of the
    Dubins length it stands for.  Each is scaled by a few factors; the best of
    them is where the SQP starts (see :func:`_best_start`).
    """
    h0, h1 = math.atan2(t0[1], t0[0]), math.atan2(t1[1], t1[0])
    start = (p0[0], p0[1], h0)
    length, word, segs = dubins_shortest(start, (p1[0], p1[1], h1), rho)
    length = max(length, float(np.linalg.norm(p1 - p0)))
    if n_seg == 1:
        factors = (0.4, 0.7, 1.0, 1.3)
        return [np.array([f0, f1]) * length / scale for f0 in factors for f1 in factors]
    gm = math.atan2(-(p1[2] - p0[2]), length)
    starts = []
    for s_m in (segs[0] * rho, length - segs[2] * rho, 0.5 * length):
        s_m = min(max(s_m, 0.1 * length), 0.9 * length)
        xm, ym, hm = dubins_pose(start, word, segs, rho, s_m)
        q = (np.array([xm, ym, p0[2] + (p1[2] - p0[2]) * s_m / length]) - p0) / scale
        a, b = s_m / scale, (length - s_m) / scale
        # the magnitude at the waypoint's side of the longer segment can be large:
        # the shortest cubics run straight into a tight turn at the waypoint
        for f_out, f_in in ((0.7, 0.7), (1.0, 1.0), (1.3, 1.3), (1.0, 2.0)):
            starts.append(np.r_[f_out * a, f_out * b, f_in * a, f_in * b, q, hm, gm])
    return starts


def matched_start(p0: np.ndarray, t0: np.ndarray, p1: np.ndarray, t1: np.ndarray, rho: float,
                  scale: float) -> tuple[int, np.ndarray]:
    """A cubic per piece of the Dubins path (:func:`dubins_pieces`): (segments, start x).

    The waypoints sit where the pieces meet, with the Dubins heading and the
    mean climb; each cubic's tangent magnitudes match the piece it stands for.
    The Dubins path is taken at a radius :data:`START_INFLATION` larger than
    rho, so that the matched cubics, whose curvature exceeds the circle's by up
    to 2.5 %, already keep the bound: the SQP starts feasible, and its start
    is a feasible answer should it not converge.
    """
    rho_s = START_INFLATION * rho
    h0, h1 = math.atan2(t0[1], t0[0]), math.atan2(t1[1], t1[0])
    start = (p0[0], p0[1], h0)
    length, word, segs = dubins_shortest(start, (p1[0], p1[1], h1), rho_s)
    length = max(length, float(np.linalg.norm(p1 - p0)))
    pieces = dubins_pieces(word, segs, rho_s, length)
    gm = math.atan2(-(p1[2] - p0[2]), length)
    x = np.r_[_arc_magnitude(pieces[0], rho_s), _arc_magnitude(pieces[-1], rho_s)] / scale
    for piece_a, piece_b in zip(pieces[:-1], pieces[1:]):
        s_m = piece_a[2]
        xm, ym, hm = dubins_pose(start, word, segs, rho_s, s_m)
        q = (np.array([xm, ym, p0[2] + (p1[2] - p0[2]) * s_m / length]) - p0) / scale
        x = np.r_[x, _arc_magnitude(piece_a, rho_s) / scale, _arc_magnitude(piece_b, rho_s) / scale,
                  q, hm, gm]
    return len(pieces), x


def _best_start(problem, starts):
    """The shortest start that meets every constraint, else the least infeasible one."""
    def key(x):
        worst, length = problem.worst_and_length(x)
        return (worst >= 0.0, -length if worst >= 0.0 else worst)
    return max(starts, key=key)


def variable_bounds(n_seg: int, max_climb: float) -> list:
    """SLSQP's (low, high) bounds of each decision variable of :class:`SplineProblem` [scale, rad].

    The magnitudes (in units of the scale) are only kept positive: the speed constraint,
    relative to each segment's chord, is what keeps them from a cusp.
    """
    mag = (1e-3, 4.0)
    waypoint = [mag, mag] + [(-4.0, 4.0)] * 3 + [(None, None), (-max_climb, max_climb)]
    return [mag, mag] + waypoint * (n_seg - 1)


def _checked_path(problem, x, fine, rho, min_speed, max_climb):
    path = problem.path(x)
    worst = _check(path, fine)
    path.success = bool(path.min_radius >= rho * (1 - 1e-3)
                        and path.min_speed >= min_speed * (1 - 1e-3)
                        and path.max_climb <= max_climb * (1 + 1e-3))
    return path, worst


@dataclass(frozen=True)
class PlannerSettings:
    """Constants of the homing-path planner (SI units, rad).

    Attributes
    ----------
    rho : float            minimum radius of curvature [m] (paper: 6)
    segments : tuple       the cubic splines to try, in order: a number of segments, or
                           ``"dubins"``, a cubic per piece of the Dubins path
                           (:func:`dubins_pieces`)
    samples : int          constrained parameters per segment in the SQP
    fine : int             samples per segment of the final check
    min_speed : float      |r'| >= min_speed x chord everywhere (no near-cusps)
    max_climb : float      |climb angle| <= max_climb everywhere [rad]: without it the
                           shortest turn-around can be a vertical loop, through the surface
    good_enough : float    stop once a feasible path is within this fraction of the
                           Dubins bound
    maxiter : int          SLSQP iterations per solve (the work bound)
    ftol : float           SLSQP's tolerance on the relative change of the length
    exchanges : int        re-solves with the fine grid's worst points added
    """

    rho: float = 6.0
    segments: tuple = ("dubins",)
    samples: int = SAMPLES
    fine: int = 2001
    min_speed: float = 0.2
    max_climb: float = math.radians(15.0)
    good_enough: float = GOOD_ENOUGH
    maxiter: int = MAXITER
    ftol: float = FTOL
    exchanges: int = 2


@dataclass(init=False, eq=False)
class HomingPathPlanner:
    """Plans one path in bounded slices of work, so that a 10 Hz controller can plan anytime.

    Call :meth:`step` with a budget of work (SLSQP iterations times
    segments) until :attr:`done`; then :attr:`result` is the path.  SLSQP is
    paused between steps, not restarted
    (:class:`~auvdock_guidance.resumable_slsqp.ResumableSLSQP`), so the path is the
    same however the work is sliced, and it never depends on the clock.

    When no candidate is feasible, the result is the Dubins path between the
    poses (:class:`~auvdock_guidance.dubins.DubinsPath`), with ``fallback`` set:
    an infeasible cubic is never returned.

    Its state is the poses, the candidates tried and the one being solved; the
    settings, and what follows from them, are its owner's to attach again
    after a restore (:meth:`reattach`).
    """

    p0: Vec3
    t0: Vec3                       # unit tangent
    p1: Vec3
    t1: Vec3
    warm: Optional[CubicPath]      # the plan it starts from; None: none
    next_candidate: Annotated[int, Count(0, MAX_SEGMENTS)]   # candidates set up so far
    tried: Annotated[set[int], Items(MAX_SEGMENTS)]          # the numbers of segments tried
    best: Optional[Path]           # the best candidate so far; None: none yet
    result: Optional[Path]         # the path, once planned
    slices: Annotated[int, Count(0)]
    evaluations: Annotated[int, Count(0)]
    _problem: Optional[SplineProblem]   # the candidate being solved; None: between candidates
    _solver: Optional[ResumableSLSQP]
    _start_path: Optional[CubicPath]   # the candidate's start, a feasible answer should SQP not improve it
    _exchanges: Annotated[int, Count(0, 100)]
    settings: PlannerSettings = field(metadata=NOT_STATE)

    def __init__(self, p0, t0, p1, t1, settings=PlannerSettings(), warm=None):
        p0, t0, p1, t1 = (np.asarray(v, float) for v in (p0, t0, p1, t1))
        self.p0, self.t0 = p0, t0 / np.linalg.norm(t0)
        self.p1, self.t1 = p1, t1 / np.linalg.norm(t1)
        self.warm = warm if warm is not None and getattr(warm, "x", None) is not None else None
        self.next_candidate = 0
        self.tried = set()
        self._problem = self._solver = self._start_path = None
        self._exchanges = 0
        self.best = None
        self.result = None
        self.slices = 0
        self.evaluations = 0
        self.reattach(settings)

    def reattach(self, settings: PlannerSettings) -> None:
        """Take the settings (again, after a restore) and what follows from them; raises
        ValueError where the candidate being solved does not fit them."""
        self.settings = settings
        self.bound = dubins_bound(self.p0, self.t0, self.p1, self.t1, settings.rho)
        self.scale = max(float(np.linalg.norm(self.p1 - self.p0)), self.bound, 1e-3)
        # the candidates, in order: a warm start's number of segments first, from it
        self._candidates = ([("warm", len(self.warm.segments))] if self.warm is not None else []) \
            + list(settings.segments)
        if self.next_candidate > len(self._candidates):
            raise ValueError(f"next_candidate {self.next_candidate}: there are {len(self._candidates)}")
        if (self._problem is None) != (self._solver is None):
            raise ValueError("_problem and _solver: one without the other")
        if self._problem is not None and self._start_path is None:
            raise ValueError("_start_path: missing for the candidate being solved")
        if self._problem is not None:
            problem = self._problem
            problem.reattach(self.p0, self.t0, self.p1, self.t1, settings.rho, settings.min_speed,
                             settings.max_climb, self.scale)
            self._bounds = variable_bounds(problem.n_seg, settings.max_climb)
            nx, m = 2 + 7 * (problem.n_seg - 1), 3 * problem.n_seg * len(problem.tau)
            solver = self._solver
            if len(solver.x0) != nx or (solver.iterate is not None and solver.iterate.C.shape[0] != m):
                raise ValueError(f"_solver: sized for another problem than {problem.n_seg} segment(s) "
                                 f"at {len(problem.tau)} parameters")
            solver.problem = problem

    @property
    def done(self):
        """True once :attr:`result` is set."""
        return self.result is not None

    def step(self, work=None):
        """Plan on for at most about ``work`` units; return the units spent.

        A unit is one SLSQP iteration of one segment (an iteration's cost grows
        with the segments); setting up a candidate or checking a solution on
        the fine grid counts as one iteration.  ``work=None`` plans to the end.
        """
        spent = 0
        while self.result is None and (work is None or spent < work):
            if self._problem is None:
                self._start_next()
                spent += self._problem.n_seg if self._problem is not None else 1
                continue
            n_seg, solver = self._problem.n_seg, self._solver
            before = solver.iterations
            iterations = None if work is None else max(1, (work - spent) // n_seg)
            finished = solver.advance(iterations)
            spent += (solver.iterations - before) * n_seg
            if finished:
                self._solved()
                spent += n_seg
        self.slices += 1
        return spent

    def run(self):
        """Plan to the end; return the path."""
        self.step()
        return self.result

    # -- the slices ----------------------------------------------------------------
    def _start_next(self):
        """Set up the next candidate: its problem and best start (cheap, no SQP)."""
        st = self.settings
        while self.next_candidate < len(self._candidates):
            spec = self._candidates[self.next_candidate]
            self.next_candidate += 1
            if isinstance(spec, tuple):
                n_seg, starts = spec[1], None
            elif spec == "dubins":
                n_seg, x = matched_start(self.p0, self.t0, self.p1, self.t1, st.rho, self.scale)
                starts = [x]
            else:
                n_seg, starts = int(spec), None
            if n_seg in self.tried:
                continue
            self.tried.add(n_seg)
            problem = SplineProblem(self.p0, self.t0, self.p1, self.t1, n_seg, st.rho, st.min_speed,
                               st.max_climb, self.scale, st.samples)
            if isinstance(spec, tuple):
                starts = [problem.scaled(self.warm.x)]
            elif starts is None:
                starts = _dubins_starts(self.p0, self.t0, self.p1, self.t1, st.rho, n_seg, self.scale)
            self._bounds = variable_bounds(n_seg, st.max_climb)
            lo = [v if v is not None else -np.inf for v, _ in self._bounds]
            hi = [v if v is not None else np.inf for _, v in self._bounds]
            x0 = _best_start(problem, [np.clip(x, lo, hi) for x in starts])
            self._start_path, _ = self._checked(problem, x0)
            self._start_path.message = f"{n_seg} segment(s): the start (the SQP did not improve on it)"
            self._problem, self._exchanges = problem, 0
            self._solver = ResumableSLSQP(problem, x0, self._bounds, st.maxiter, OBJECTIVE_WEIGHT * st.ftol)
            return
        self._finish()

    def _checked(self, problem, x):
        st = self.settings
        path = problem.path(x)
        worst = _check(path, st.fine)
        path.success = bool(path.min_radius >= st.rho * (1 - 1e-3)
                            and path.min_speed >= st.min_speed * (1 - 1e-3)
                            and path.max_climb <= st.max_climb * (1 + 1e-3))
        return path, worst

    def _solved(self):
        """The checks of a finished solve: refine it, or take it (or its start) as the candidate."""
        st, problem = self.settings, self._problem
        sol = self._solver.result
        path, worst = self._checked(problem, sol.x)
        path.message = f"{problem.n_seg} segment(s): {sol.message}"
        # only a converged solve is refined: the violations of one that stopped
        # short are not (only) between the samples
        if not path.success and sol.status == 0 and self._exchanges < st.exchanges:
            self._exchanges += 1
            problem.add_samples(worst)
            self._solver = ResumableSLSQP(problem, sol.x, self._bounds, st.maxiter,
                                          OBJECTIVE_WEIGHT * st.ftol)
            return
        feasible = [p for p in (path, self._start_path) if p.success]
        cand = min(feasible, key=lambda p: p.length) if feasible else path
        self.evaluations += problem.evaluations
        self._problem = self._solver = None
        if self.best is None or (cand.success, -cand.length) > (self.best.success, -self.best.length):
            self.best = cand
        if self.best.success and self.best.length <= (1.0 + st.good_enough) * self.bound:
            self._finish()

    def _finish(self):
        best = self.best
        if best is None or not best.success:
            best = feasible_fallback(self.p0, self.t0, self.p1, self.t1, self.settings.rho)
            best.message = (f"no feasible cubic ({self.best.message if self.best else 'none tried'}); "
                            f"{best.message}")
            best.x = None
        best.bound, best.evaluations = self.bound, self.evaluations
        self.result = best


def plan_homing_path(p0: ArrayLike, t0: ArrayLike, p1: ArrayLike, t1: ArrayLike, rho: float = 6.0,
                     warm: Optional["CubicPath"] = None, **settings: Any) -> "Path":
    """Minimum-length cubic path from (p0, heading t0) to (p1, heading t1), radius >= rho.

    Parameters
    ----------
    p0, p1 : array_like (3,)   start and end points [m, NED]
    t0, t1 : array_like (3,)   unit tangents there (see :func:`unit_vector`)
    rho : float                minimum radius of curvature [m] (paper: 6)
    warm : CubicPath, optional a previous plan to start from (its number of segments is
                               tried first), e.g. the last iteration of Fig. 5
    **settings                 the other fields of :class:`PlannerSettings`

    Returns
    -------
    CubicPath or DubinsPath
        The shortest feasible cubic spline found, or, if there is none, the
        Dubins path (``fallback`` True).  ``bound`` is the Dubins bound and
        ``evaluations`` the work done.
    """
    return HomingPathPlanner(p0, t0, p1, t1, PlannerSettings(rho=rho, **settings), warm).run()


def feasible_fallback(p0: ArrayLike, t0: ArrayLike, p1: ArrayLike, t1: ArrayLike,
                      rho: float = 6.0) -> DubinsPath:
    """The Dubins path between the poses, at a constant slope: feasible when no cubic is."""
    return DubinsPath(p0, math.atan2(t0[1], t0[0]), p1, math.atan2(t1[1], t1[0]), rho)
