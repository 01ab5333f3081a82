# predicted_plan.py - the paper's Fig. 5 prediction loop, planned anytime
"""Plan to where the target will be when the path has been flown, a bounded slice per step."""
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated, Optional

import numpy as np

from auvdock_fmu_base.state_codec import NOT_STATE, Count, NonNegative, Num, Vec3

from .homing_path import HomingPathPlanner, Path, PlannerSettings, dubins_bound, path_with_tangent_lengths

__all__ = ["smooth_cubic", "PredictedPlan"]


def smooth_cubic(plan: Path, p0: np.ndarray, t0: np.ndarray, p1: np.ndarray, t1: np.ndarray,
                 settings: PlannerSettings) -> Path:
    """The cubic from (p0, t0) to (p1, t1) with both tangent magnitudes equal to the chord,
    if it keeps the radius, speed and climb bounds; else ``plan``.

    A shortest path turns at its tightest radius where it ends, so a
    straight line flown after it (docking stage 2) starts with a step in
    curvature of 1/rho, which the vehicle cannot follow.  The chord-length
    cubic spreads its turning over its length and, for ends nearly aligned
    with the chord, ends nearly straight: r''(1) = 6 (p0 - p1) + 2 D t0 + 4 D t1
    vanishes when t0 = t1 = (p1 - p0) / D.
    """
    D = float(np.linalg.norm(np.asarray(p1) - np.asarray(p0)))
    if D <= 0.0:
        return plan
    smooth = path_with_tangent_lengths(p0, t0, p1, t1, D, D, settings.rho, settings.fine)
    if (smooth.min_radius >= settings.rho and smooth.min_speed >= settings.min_speed
            and smooth.max_climb <= settings.max_climb):
        smooth.message = "chord-length cubic (smooth end)"
        return smooth
    return plan


@dataclass(init=False, eq=False)
class PredictedPlan:
    """The paper's Fig. 5 loop as a resumable task, a budget of work per :meth:`step`.

    Plan to where the target will be when the path has been flown: plan,
    take the tracking time T = T_lead + L / speed, move the target to
    ``end_point(T)``, re-plan (warm-started from the last plan), until the
    target moves less than ``tol``; the last plan is the path (it was made for
    a target within ``tol`` of the converged one).  The loop is first run on
    the Dubins length, which costs microseconds and is within a few per cent
    of the path's, so the SQP plans start from a nearly converged target.

    The target's motion is not kept: the owner hands ``end_point`` and
    ``end_tangent`` to each :meth:`step`, from what it knows then.  Nor are the
    planner's settings, which the owner attaches again after a restore
    (:meth:`reattach`).

    Parameters
    ----------
    start, direction : ndarray (3,)   where the path starts, and its unit tangent [NED]
    end_point, end_tangent : callable  T -> the target point and its unit tangent [NED]
    speed : float                      speed along the path [m/s]
    settings : PlannerSettings
    tol : float                        convergence of the target [m]
    max_iterations : int
    lead_time : float                  time until the vehicle reaches ``start`` [s]
    smooth : bool                      fly the cubic with both tangent magnitudes equal
                                       to the chord instead of the shortest one,
                                       where it keeps the radius bound (see
                                       :func:`smooth_cubic`)
    """

    start: Vec3
    direction: Vec3
    speed: Annotated[float, Num(1e-3, 100.0)]
    tol: NonNegative
    max_iterations: Annotated[int, Count(1, 10_000)]
    lead_time: NonNegative
    smooth: bool
    iterations: Annotated[int, Count(0)]
    slices: Annotated[int, Count(0)]
    fallbacks: Annotated[int, Count(0)]
    target: Vec3                   # where the present iteration plans to [m, NED]
    path: Optional[Path]           # the path, once planned
    _planner: HomingPathPlanner    # the present iteration's planner
    settings: PlannerSettings = field(metadata=NOT_STATE)

    def __init__(self, start, direction, end_point, end_tangent, speed, settings, tol, max_iterations,
                 lead_time=0.0, smooth=False):
        self.smooth = smooth
        self.start, self.direction = np.asarray(start, float), np.asarray(direction, float)
        self.speed, self.settings, self.tol, self.max_iterations = speed, settings, tol, max_iterations
        self.lead_time = lead_time
        self.iterations = 0
        self.slices = 0            # steps it took
        self.fallbacks = 0
        self.path = None
        T = lead_time
        self.target = end_point(T)
        for _ in range(max_iterations):
            T = lead_time + dubins_bound(self.start, self.direction, self.target, end_tangent(T),
                                         settings.rho) / speed
            moved = np.linalg.norm(end_point(T) - self.target)
            self.target = end_point(T)
            if moved < tol:
                break
        self._planner = HomingPathPlanner(self.start, self.direction, self.target, end_tangent(T),
                                          settings)

    def reattach(self, settings: PlannerSettings) -> None:
        """Take the planner's settings again (after a restore); raises ValueError where the
        plan does not fit them."""
        self.settings = settings
        self._planner.reattach(settings)

    def step(self, work: Optional[int], end_point: Callable[[float], np.ndarray],
             end_tangent: Callable[[float], np.ndarray]) -> bool:
        """Plan on for about ``work`` units (see :meth:`HomingPathPlanner.step`; None: to the
        end); True when the path is ready (:attr:`path`)."""
        if self.path is None:
            self.slices += 1
            spent = 0
            while self.path is None and (work is None or spent < work):
                spent += self._planner.step(None if work is None else work - spent)
                if self._planner.done:
                    self._planned(self._planner.result, end_point, end_tangent)
        return self.path is not None

    def _planned(self, plan, end_point, end_tangent):
        """One iteration of Fig. 5 done: converged, or re-plan for the moved target."""
        if self.smooth:
            plan = smooth_cubic(plan, self._planner.p0, self._planner.t0, self._planner.p1,
                                self._planner.t1, self.settings)
        self.iterations += 1
        self.fallbacks += bool(getattr(plan, "fallback", False))
        T = self.lead_time + plan.length / self.speed
        new_target = end_point(T)
        if np.linalg.norm(new_target - self.target) < self.tol or self.iterations >= self.max_iterations:
            self.path = plan
            return
        self.target = new_target
        self._planner = HomingPathPlanner(self.start, self.direction, new_target, end_tangent(T),
                                          self.settings, warm=plan)
