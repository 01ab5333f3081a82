# resumable_slsqp.py - scipy's SLSQP run a few iterations at a time (anytime planning)
"""SLSQP that can stop after any major iteration and go on at a later control step.

A 10 Hz controller may spend only a few milliseconds per step, but a path
plan takes tens of SLSQP iterations.  Restarting SLSQP from its last iterate
at every step would throw away its quasi-Newton (BFGS) model and cost more
iterations.  So this module drives SLSQP's reverse-communication core itself,
the loop of ``scipy.optimize._slsqp_py._minimize_slsqp`` (scipy >= 1.16): the
core returns whenever it needs the objective, the constraints or their
derivatives, and its whole state is a few scalars and arrays
(:class:`SlsqpIterate`).  Between two calls the solve can be left, kept
(saved with the FMU state), and resumed.  The iterates are those of
``scipy.optimize.minimize(method="SLSQP")`` bit for bit (tested), whatever the slicing.

Running ``minimize`` in a worker thread paused from its callback was tried
first: with OpenBLAS's own threads on a 2-core machine, SLSQP's QP steps then
took up to 20 ms instead of 0.2 ms.

The core is scipy's private interface.  Where it is missing (scipy < 1.16) or
has another signature, :data:`SLICEABLE` is False and a solve runs to its end
in one :meth:`ResumableSLSQP.advance` (correct, but not sliced).
"""
from dataclasses import dataclass, field, fields
from typing import Annotated, Optional

import numpy as np
from scipy.optimize import minimize

from auvdock_fmu_base.state_codec import NOT_STATE, Count, MaybeNan, Num, Shape

try:
    from scipy.optimize._slsqplib import slsqp as _slsqp_core
    SLICEABLE = True
except ImportError:           # scipy < 1.16: the Fortran core has another interface
    _slsqp_core = None
    SLICEABLE = False

__all__ = ["ResumableSLSQP", "SLICEABLE", "SolveResult", "SlsqpVariables", "SlsqpIterate"]

_EXIT = {-1: "Gradient evaluation required (g & a)", 0: "Optimization terminated successfully",
         1: "Function evaluation required (f & c)",
         2: "More equality constraints than independent variables",
         3: "More than 3*n iterations in LSQ subproblem", 4: "Inequality constraints incompatible",
         5: "Singular matrix E in LSQ subproblem", 6: "Singular matrix C in LSQ subproblem",
         7: "Rank-deficient equality constraint subproblem HFTI",
         8: "Positive directional derivative for linesearch", 9: "Iteration limit reached"}

_ITERATIONS = Count(0, 100_000)
_Vector = Annotated[np.ndarray, Shape(("n",), finite=False)]


@dataclass
class SolveResult:
    """What a finished solve returns (the fields of scipy's OptimizeResult that are used)."""

    x: _Vector
    fun: MaybeNan
    nit: Annotated[int, _ITERATIONS]
    status: Annotated[int, Count(-1, 9)]
    message: str = field(init=False, metadata=NOT_STATE)
    success: bool = field(init=False, metadata=NOT_STATE)

    def __post_init__(self):
        self.message = _EXIT.get(self.status, f"exit mode {self.status}")
        self.success = self.status == 0


def _buffer_size(m, n):
    """The work array's length for m constraints and n variables (scipy's _minimize_slsqp)."""
    return max(n * (n + 1) // 2 + 3 * m * n - (m + 5 * n + 7) * 0 + 9 * m + 8 * n * n + 35 * n + 28, 1)


@dataclass
class SlsqpVariables:
    """The SLSQP core's scalars between two of its calls (scipy's SLSQP_vars), less the sizes
    (m, n, meq, itermax), which follow from the arrays and the iteration limit."""

    acc: MaybeNan
    alpha: MaybeNan
    f0: MaybeNan
    gs: MaybeNan
    h1: MaybeNan
    h2: MaybeNan
    h3: MaybeNan
    h4: MaybeNan
    t: MaybeNan
    t0: MaybeNan
    tol: MaybeNan
    exact: Annotated[int, Count(0, 1)]
    inconsistent: Annotated[int, Count(0, 1000)]
    reset: Annotated[int, Count(0, 1000)]
    iter: Annotated[int, _ITERATIONS]
    line: Annotated[int, Count(0, 1000)]
    # paused: -1 gradients or 1 values wanted (0 before the first call)
    mode: Annotated[int, Count(-1, 1)]

    def core(self, m, n, itermax):
        """The dict the core takes and updates."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out.update(m=m, n=n, meq=0, itermax=itermax)
        return out

    @classmethod
    def of(cls, core):
        return cls(**{f.name: core[f.name] for f in fields(cls)})


@dataclass
class SlsqpIterate:
    """A started solve between two calls of the core: its scalars, the iterate x with the
    objective, gradient, constraints and their Jacobian there, the multipliers and the work
    array (the quasi-Newton model)."""

    vars: SlsqpVariables
    x: _Vector
    fx: MaybeNan
    g: _Vector
    C: Annotated[np.ndarray, Shape(("m", "n"), finite=False)]
    d: Annotated[np.ndarray, Shape(("m",), finite=False)]
    mult: Annotated[np.ndarray, Shape(("k",), finite=False)]
    buffer: Annotated[np.ndarray, Shape(("b",), finite=False)]

    def state_problem(self):
        m, n = self.C.shape
        if m < 1 or n < 1:
            return f"C is {m} x {n}"
        if len(self.mult) != max(1, m + 2 * n + 2):
            return f"mult has {len(self.mult)} entries, not m + 2 n + 2 = {m + 2 * n + 2}"
        if len(self.buffer) != _buffer_size(m, n):
            return f"buffer has {len(self.buffer)} entries, not {_buffer_size(m, n)}"
        return None


@dataclass(init=False, eq=False)
class ResumableSLSQP:
    """SLSQP on a problem with inequality constraints and bounds, a few iterations at a time.

    Parameters
    ----------
    problem : object
        With ``objective``, ``gradient``, ``constraints`` (feasible where >= 0)
        and ``jacobian`` (rows: constraints).  Not part of the solver's state:
        its owner attaches it again to a solver restored from a state.
    x0 : ndarray
    bounds : list of (low, high)   None for no bound
    maxiter : int                  major iterations in all
    ftol : float                   SLSQP's ``ftol``
    """

    problem: object = field(metadata=NOT_STATE)
    maxiter: Annotated[int, _ITERATIONS]
    ftol: Annotated[float, Num(0.0)]
    xl: _Vector                     # bounds; nan: none
    xu: _Vector
    x0: _Vector
    result: Optional[SolveResult]   # None until the solve has finished
    iterations: Annotated[int, _ITERATIONS]
    iterate: Optional[SlsqpIterate]   # None until the solve has started

    def __init__(self, problem, x0, bounds, maxiter, ftol):
        self.problem, self.maxiter, self.ftol = problem, int(maxiter), float(ftol)
        lo = np.array([np.nan if b[0] is None else b[0] for b in bounds], float)
        hi = np.array([np.nan if b[1] is None else b[1] for b in bounds], float)
        lo[~np.isfinite(lo)], hi[~np.isfinite(hi)] = np.nan, np.nan
        self.xl, self.xu = lo, hi
        self.x0 = np.clip(np.array(x0, float), np.nan_to_num(lo, nan=-np.inf),
                          np.nan_to_num(hi, nan=np.inf))
        self.result = None
        self.iterations = 0
        self.iterate = None

    def state_problem(self):
        n = len(self.x0)
        if len(self.xl) != n or len(self.xu) != n:
            return f"the bounds have {len(self.xl)} and {len(self.xu)} entries, x0 {n}"
        if self.iterate is not None and self.iterate.C.shape[1] != n:
            return f"the iterate has {self.iterate.C.shape[1]} variables, x0 {n}"
        if self.iterations > self.maxiter:
            return f"{self.iterations} iterations done of at most {self.maxiter}"
        if self.iterate is not None and self.iterate.vars.iter != self.iterations:
            return f"the core counts {self.iterate.vars.iter} iterations, the solver {self.iterations}"
        return None

    def _start(self):
        """The set-up of scipy's ``_minimize_slsqp`` (scipy 1.16/1.17), in the same order."""
        p, x = self.problem, self.x0.copy()
        n = len(x)
        m = len(np.atleast_1d(p.constraints(x)))
        st = SlsqpVariables(acc=self.ftol, alpha=0.0, f0=0.0, gs=0.0, h1=0.0, h2=0.0, h3=0.0, h4=0.0,
                            t=0.0, t0=0.0, tol=10.0 * self.ftol, exact=0, inconsistent=0, reset=0,
                            iter=0, line=0, mode=0)
        fx = float(p.objective(self._clipped(x)))
        g = np.asarray(p.gradient(self._clipped(x)), float)
        C = np.zeros((max(1, m), n), dtype=np.float64, order="F")
        d = np.zeros(max(1, m), dtype=np.float64)
        C[:m] = p.jacobian(x)
        d[:m] = p.constraints(x)
        self.iterate = SlsqpIterate(st, x, fx, g, C, d, np.zeros(max(1, m + 2 * n + 2), dtype=np.float64),
                                    np.zeros(_buffer_size(m, n), dtype=np.float64))

    def _clipped(self, x):
        # as scipy does (gh-11403): SLSQP can step a few ULP past a bound, and
        # the objective is not evaluated there
        return np.clip(x, np.nan_to_num(self.xl, nan=-np.inf), np.nan_to_num(self.xu, nan=np.inf))

    def advance(self, iterations=None):
        """Run at most ``iterations`` more major iterations (None: to the end); True when finished."""
        if self.result is not None:
            return True
        if not SLICEABLE:
            return self._whole()
        if self.iterate is None:
            self._start()
        p, it = self.problem, self.iterate
        m, n = it.C.shape
        st = it.vars.core(m, n, self.maxiter)
        # the core's integer work array holds nothing between its calls (it is set up
        # before each use), so it is not part of the state
        indices = np.zeros(max(m + 2 * n + 2, 1), dtype=np.int32)
        target = None if iterations is None else self.iterations + max(1, int(iterations))
        try:
            while True:
                _slsqp_core(st, it.fx, it.g, it.C, it.d, it.x, it.mult, self.xl, self.xu, it.buffer, indices)
                mode = st["mode"]
                if mode == 1:
                    it.fx = float(p.objective(self._clipped(it.x)))
                    it.d[:st["m"]] = p.constraints(it.x)
                elif mode == -1:
                    it.g = np.asarray(p.gradient(self._clipped(it.x)), float)
                    it.C[:st["m"]] = p.jacobian(it.x)
                self.iterations = st["iter"]
                if abs(mode) != 1:
                    self.result = SolveResult(it.x.copy(), it.fx, st["iter"], mode)
                    return True
                if target is not None and self.iterations >= target:
                    return False
        finally:
            it.vars = SlsqpVariables.of(st)

    def _whole(self):
        p = self.problem
        sol = minimize(p.objective, self.x0, jac=p.gradient, method="SLSQP",
                       bounds=[(None if np.isnan(a) else a, None if np.isnan(b) else b)
                               for a, b in zip(self.xl, self.xu)],
                       constraints=[{"type": "ineq", "fun": p.constraints, "jac": p.jacobian}],
                       options={"maxiter": self.maxiter, "ftol": self.ftol})
        self.result = SolveResult(sol.x, sol.fun, sol.nit, sol.status)
        self.iterations = sol.nit
        return True
