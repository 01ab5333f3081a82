"""Homing-path geometry: our Dubins solver, the SQP cubic paths, the docking failure judgement."""
import math

import numpy as np
import pytest

from auvdock_guidance.docking_judgement import docking_possible, judge_plane
from auvdock_guidance.dubins import WORDS, dubins_shortest, dubins_words, sample_dubins
from auvdock_guidance.homing_path import (
    path_with_tangent_lengths,
    plan_homing_path,
    segment_curvature,
    unit_vector,
)

pytestmark = pytest.mark.unit

RHO = 6.0
RNG = np.random.default_rng(7)
# planar goals (x, y, heading deg) from the field notes, start at the origin heading 0
GOALS = [(60, 0, 0), (40, 20, 0), (30, 30, 90), (50, -20, 90), (20, 10, 180), (100, 40, -45),
         (15, 0, 180)]


def test_every_dubins_word_reaches_its_goal():
    """Integrating each word arc by arc ends on the goal pose (300 random cases, all six words)."""
    seen = set()
    for _ in range(300):
        start = (0.0, 0.0, RNG.uniform(-math.pi, math.pi))
        goal = (RNG.uniform(-40, 40), RNG.uniform(-40, 40), RNG.uniform(-math.pi, math.pi))
        for word, (length, seg) in dubins_words(start, goal, RHO).items():
            pts = sample_dubins(start, word, seg, RHO)
            assert math.hypot(pts[-1, 0] - goal[0], pts[-1, 1] - goal[1]) < 1e-8
            assert abs((pts[-1, 2] - goal[2] + math.pi) % (2 * math.pi) - math.pi) < 1e-8
            steps = np.hypot(np.diff(pts[:, 0]), np.diff(pts[:, 1]))
            assert steps.sum() == pytest.approx(length, rel=1e-3)
            seen.add(word)
    assert seen == set(WORDS)


def test_dubins_known_cases():
    assert dubins_shortest((0, 0, 0), (60, 0, 0), RHO)[0] == pytest.approx(60.0)
    # a U-turn to a point 2 rho to the left: half a circle
    assert dubins_shortest((0, 0, 0), (0, 2 * RHO, math.pi), RHO)[0] == pytest.approx(math.pi * RHO)


@pytest.mark.parametrize("goal", GOALS)
def test_sqp_path_respects_radius_and_dubins_bound(goal):
    x, y, h = goal
    path = plan_homing_path([0, 0, 10], [1, 0, 0], [x, y, 10], unit_vector(math.radians(h)), RHO)
    assert path.success
    # the curvature bound holds on a grid 100x finer than the SQP's, with |r'| away from zero
    tau = np.linspace(0, 1, 20001)
    for coef in path.segments:
        kappa, speed = segment_curvature(coef, tau)
        assert kappa.max() <= 1.0 / RHO * (1 + 1e-3)
        assert speed.min() > 0.19 * np.linalg.norm(coef[0] + coef[1] + coef[2])
    dubins = dubins_shortest((0, 0, 0), (x, y, math.radians(h)), RHO)[0]
    assert path.length >= dubins * (1 - 1e-6)          # no path of bounded curvature is shorter
    assert path.length <= dubins * 1.10                 # and ours is close to the bound


def test_paper_fig_3_4_candidates():
    """Shorter tangents give shorter paths that break the 6 m bound; SQP's is the shortest that keeps it."""
    p0, t0, p1, t1 = [0, 0, 10], [1, 0, 0], [40, 20, 10], [1, 0, 0]
    D = math.hypot(40, 20)
    P1 = path_with_tangent_lengths(p0, t0, p1, t1, 0.3 * D, 0.3 * D)
    P2 = path_with_tangent_lengths(p0, t0, p1, t1, 0.5 * D, 0.5 * D)
    P3 = plan_homing_path(p0, t0, p1, t1, RHO, segments=(1,))
    assert P1.length < P3.length and P2.length < P3.length
    assert P1.min_radius < RHO and P2.min_radius < RHO <= P3.min_radius * (1 + 1e-3)


def test_judgement_cone():
    # 10 m straight ahead: possible; 60 deg off the chord at 10 m: delta = asin(10/12) = 56 deg -> not
    assert judge_plane([0, 0], [1, 0], [10, 0]).possible
    assert not judge_plane([0, 0], [math.cos(math.radians(60)), math.sin(math.radians(60))], [10, 0]).possible
    assert judge_plane([0, 0], [math.cos(math.radians(50)), math.sin(math.radians(50))], [10, 0]).possible
    j = judge_plane([0, 0], [1, 0], [10, 0])
    assert j.half_angle == pytest.approx(math.asin(10 / 12))
    for c in j.centres:                                  # both circles pass through P1 and T
        assert np.linalg.norm(c) == pytest.approx(RHO) and np.linalg.norm(c - [10, 0]) == pytest.approx(RHO)
    # facing away from a far target is never possible; any forward direction is
    assert not judge_plane([0, 0], [-1, 0.1], [100, 0]).possible
    assert judge_plane([0, 0], [1, 0.9], [100, 0]).possible


def test_judgement_agrees_with_dubins_circles():
    """Inside the cone <=> the target lies outside both minimum-turn circles tangent to the direction."""
    for _ in range(2000):
        t = RNG.uniform(-15, 15, size=2)
        h = RNG.uniform(-math.pi, math.pi)
        d = np.array([math.cos(h), math.sin(h)])
        n = np.array([-d[1], d[0]])
        outside = min(np.linalg.norm(t - RHO * n), np.linalg.norm(t + RHO * n)) >= RHO
        in_front = float(d @ t) > 0
        if abs(min(np.linalg.norm(t - RHO * n), np.linalg.norm(t + RHO * n)) - RHO) < 1e-6:
            continue
        assert judge_plane([0, 0], d, t).possible == (outside and in_front)


def test_docking_possible_needs_both_planes():
    ok, planes = docking_possible([0, 0, 10], [1, 0, 0], [10, 0, 10])
    assert ok and planes["XY"].possible and planes["XZ"].possible
    ok, planes = docking_possible([0, 0, 10], unit_vector(0.0, math.radians(70)), [10, 0, 10])
    assert not ok and planes["XY"].possible and not planes["XZ"].possible
