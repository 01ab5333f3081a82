"""The homing-path planner's machinery: exact derivatives, resumable SLSQP, bounded slices, fallback.

The geometry of the paths (radius, Dubins bound, the paper's candidates) is in
test_guidance_geometry.py; these tests check what makes the planner fast and safe.
"""
import math
import pickle

import numpy as np
import pytest
from scipy.optimize import minimize

from auvdock.planning import random_poses
from auvdock_guidance.dubins import DubinsPath, dubins_shortest
from auvdock_guidance.homing_path import (
    HomingPathPlanner,
    PlannerSettings,
    SplineProblem,
    dubins_bound,
    matched_start,
    plan_homing_path,
    segment_curvature,
    unit_vector,
    variable_bounds,
)
from auvdock_guidance.resumable_slsqp import SLICEABLE, ResumableSLSQP

pytestmark = pytest.mark.unit

RHO, CLIMB = 6.0, math.radians(15.0)
P0, T0 = np.array([0.0, 0.0, 10.0]), np.array([1.0, 0.0, 0.0])
POSES = random_poses(40, seed=11)


def problem_at(goal, dz=0.0):
    """The matched-spline problem and its start for a planar goal (x, y, heading deg)."""
    x, y, h = goal
    p1, t1 = np.array([x, y, 10.0 + dz]), unit_vector(math.radians(h))
    scale = max(float(np.linalg.norm(p1 - P0)), dubins_bound(P0, T0, p1, t1, RHO))
    n, x0 = matched_start(P0, T0, p1, t1, RHO, scale)
    return SplineProblem(P0, T0, p1, t1, n, RHO, 0.2, CLIMB, scale, 17), x0


@pytest.mark.parametrize("goal", [(60, 5, 10), (30, 30, 90), (-40, 20, 150), (15, 0, 180)])
def test_closed_form_derivatives_match_finite_differences(goal):
    """Gradient of the length and Jacobian of every constraint, against central differences."""
    prob, x0 = problem_at(goal, dz=2.0)
    x = x0 + np.random.default_rng(1).normal(scale=0.02, size=x0.size)
    g, J = prob.gradient(x).copy(), prob.jacobian(x).copy()
    g_fd, J_fd = np.zeros_like(g), np.zeros_like(J)
    for j in range(x.size):
        e = np.zeros(x.size)
        e[j] = 1e-6
        g_fd[j] = (prob.objective(x + e) - prob.objective(x - e)) / 2e-6
        J_fd[:, j] = (prob.constraints(x + e) - prob.constraints(x - e)) / 2e-6
    assert prob.n_seg >= 1 and J.shape == (3 * 17 * prob.n_seg, x.size)
    np.testing.assert_allclose(g, g_fd, atol=1e-7 * np.abs(g_fd).max())
    np.testing.assert_allclose(J, J_fd, atol=1e-5 * np.abs(J_fd).max())


@pytest.mark.skipif(not SLICEABLE, reason="scipy < 1.16: SLSQP runs unsliced")
@pytest.mark.parametrize("goal", POSES[:8])
def test_resumable_slsqp_is_scipys_slsqp_bit_for_bit(goal):
    """Paused every iteration or every three, pickled half-way: the same iterates as minimize()."""
    prob, x0 = problem_at(goal)
    bounds = variable_bounds(prob.n_seg, CLIMB)
    ref = minimize(prob.objective, x0, jac=prob.gradient, method="SLSQP", bounds=bounds,
                   constraints=[{"type": "ineq", "fun": prob.constraints, "jac": prob.jacobian}],
                   options={"maxiter": 30, "ftol": 3e-7})
    for per_step in (1, 3):
        solver, steps = ResumableSLSQP(problem_at(goal)[0], x0, bounds, 30, 3e-7), 0
        while not solver.advance(per_step):
            steps += 1
            if steps == 2:
                solver = pickle.loads(pickle.dumps(solver))
        assert np.array_equal(solver.result.x, ref.x)
        assert solver.result.nit == ref.nit and solver.result.status == ref.status
        assert steps >= min(ref.nit, 2) // per_step - 1


def test_sliced_plan_equals_the_whole_plan_and_each_slice_is_bounded():
    """A plan done 12 units per step (pickled after two steps) is the plan done at once, and no
    step spends more than its budget plus one iteration of the largest spline."""
    for goal in POSES[:10]:
        x, y, h = goal
        args = (P0, T0, [x, y, 10.0], unit_vector(math.radians(h)), PlannerSettings())
        whole = HomingPathPlanner(*args).run()
        sliced, steps = HomingPathPlanner(*args), 0
        while not sliced.done:
            spent = sliced.step(12)
            assert spent <= 12 + 8            # 8: segments of the longest spline planned here
            steps += 1
            if steps == 2 and not sliced.done:
                sliced = pickle.loads(pickle.dumps(sliced))
        assert np.array_equal(np.array(sliced.result.segments), np.array(whole.segments))


def test_random_plans_are_feasible_on_a_fine_grid_and_near_the_dubins_bound():
    """40 random goals: every path keeps the 6 m radius, the |r'| floor and 15 deg of climb on a
    grid 10x finer than the planner's check, and is no longer than 3 % over the Dubins length."""
    tau = np.linspace(0.0, 1.0, 20001)
    for x, y, h in POSES:
        path = plan_homing_path(P0, T0, [x, y, 10.0], unit_vector(math.radians(h)), RHO)
        assert path.success and not getattr(path, "fallback", False)
        for coef in path.segments:
            kappa, speed = segment_curvature(coef, tau)
            assert kappa.max() <= (1 + 1e-3) / RHO
            assert speed.min() >= 0.2 * (1 - 1e-3) * np.linalg.norm(coef[0] + coef[1] + coef[2])
        bound = dubins_shortest((0, 0, 0), (x, y, math.radians(h)), RHO)[0]
        assert bound * (1 - 1e-6) <= path.length <= 1.03 * bound


def test_no_feasible_cubic_falls_back_to_the_dubins_path():
    """One cubic cannot turn back within 15 m at 6 m radius: the planner says so and returns the
    Dubins path, which ends on the goal with its heading and keeps the radius."""
    goal, heading = np.array([15.0, 0.0, 10.0]), math.pi
    path = plan_homing_path(P0, T0, goal, unit_vector(heading), RHO, segments=(1,))
    assert isinstance(path, DubinsPath) and path.fallback and path.success
    assert "no feasible cubic" in path.message
    points, d1, d2 = path.discretize(0.01)
    assert np.linalg.norm(points[-1] - goal) < 1e-6
    assert abs(math.remainder(math.atan2(d1[-1, 1], d1[-1, 0]) - heading, 2 * math.pi)) < 1e-6
    kappa = np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3
    assert kappa.max() <= (1 + 1e-9) / RHO
    assert path.length == pytest.approx(dubins_shortest((0, 0, 0), (15, 0, heading), RHO)[0])


def test_without_the_sliceable_core_a_solve_is_done_whole(monkeypatch):
    """On a host scipy without SLSQP's core (< 1.16) advance() solves in one call, and the
    result is scipy's minimize() on the same problem."""
    import auvdock_guidance.resumable_slsqp as rs
    goal = POSES[3]
    prob, x0 = problem_at(goal)
    bounds = variable_bounds(prob.n_seg, CLIMB)
    ref = minimize(prob.objective, x0, jac=prob.gradient, method="SLSQP", bounds=bounds,
                   constraints=[{"type": "ineq", "fun": prob.constraints, "jac": prob.jacobian}],
                   options={"maxiter": 30, "ftol": 3e-7})
    monkeypatch.setattr(rs, "SLICEABLE", False)
    solver = ResumableSLSQP(problem_at(goal)[0], x0, bounds, 30, 3e-7)
    assert solver.advance(1) is True
    assert np.array_equal(solver.result.x, ref.x) and solver.result.nit == ref.nit


def test_smooth_cubic_ends_straighter_than_the_shortest_one():
    """Docking stage 1: the shortest cubic turns at nearly its tightest radius where it ends; the
    chord-length one spreads the turn (here: end curvature 0.14 -> 0.086 1/m, tightest radius
    6.0 -> 8.6 m) for under a centimetre of length."""
    from auvdock_guidance.guidance import smooth_cubic
    from auvdock_guidance.homing_path import PlannerSettings, plan_homing_path, segment_curvature
    p0, p1 = np.zeros(3), np.array([4.4, 0.12, -0.15])
    t0 = np.array([math.cos(math.radians(4.0)), 0.0, math.sin(math.radians(4.0))])
    t1 = np.array([1.0, 0.0, 0.0])
    stage1 = dict(segments=(1, "dubins"), good_enough=math.inf, ftol=1e-11, maxiter=200)
    settings = PlannerSettings(**stage1)
    shortest = plan_homing_path(p0, t0, p1, t1, 6.0, **stage1)
    assert not getattr(shortest, "fallback", False)
    smooth = smooth_cubic(shortest, p0, t0, p1, t1, settings)
    assert smooth is not shortest and smooth.min_radius >= 1.4 * 6.0
    end = lambda path: float(segment_curvature(path.segments[-1], np.array([1.0]))[0][0])  # noqa: E731
    assert end(shortest) > 0.8 / 6.0            # the shortest path ends in a hard turn
    assert end(smooth) < 0.65 * end(shortest)
    # and it is barely longer (millimetres on 4.4 m)
    assert smooth.length - shortest.length < 0.01
