"""Terminal pursuit, through the FMUs, judged by the launcher, and as geometry.

A docking start 10 m in front with its heading 13-19 deg off the axis turns in
on the stage-1 path, and the position loops' sliding dynamics (poles -0.35 to
-0.45 1/s) have not settled when the nose meets the plane.  With pursuit the
reference turns toward the line of sight to the aim point as the time to go
runs out (w = 1 - t_go / pursuit_time), so the error left is flown out as a
heading.  The same draws are flown with pursuit on (the default, 8 s) and off.
"""
import math

import numpy as np
import pytest

from auvdock_guidance.geometry import LauncherState, Situation, axis_reference, terminal_pursuit
from auvdock_guidance.parameters import GuidanceParams

from helpers import docking_campaign_pair

SPEC = """
[campaign]
name = "pursuit"
system = "docking"
runs = 6
seed = 41

[inputs]
start = "docking"
heave_amplitude = 0.0
start_heading_deg = {choice = [-19.0, -16.0, -13.0, 13.0, 16.0, 19.0]}
start_depth_offset = {uniform = [-0.5, 0.5]}
stop_time = 12.0
"""


@pytest.fixture(scope="module")
def pursuit_runs(built, tmp_path_factory):
    return docking_campaign_pair(built, tmp_path_factory, SPEC,
                                 {True: "", False: '"controller.pursuit_time" = 0.0'})


def _first_misses(rows):
    return np.array([r["first_nose_miss"] for r in rows], float)


@pytest.mark.scenario
def test_pursuit_brings_far_off_axis_starts_into_paper_grade(pursuit_runs):
    on, off = pursuit_runs[True], pursuit_runs[False]
    assert not any(r["error"] for r in on + off)
    assert all(r["first_attempt_captured"] for r in on)
    m_on, m_off = _first_misses(on), _first_misses(off)
    # the same draws: the switch changes nothing else
    assert [r["start_heading_deg"] for r in on] == [r["start_heading_deg"] for r in off]
    assert np.all(np.isfinite(m_off))
    # measured 1.75 cm against 5.85 cm (median of these 6: 13-16 deg off); the paper grade is 5 cm
    assert np.median(m_on) <= 0.05, m_on
    assert np.median(m_off) >= 2.0 * np.median(m_on), (m_on, m_off)


@pytest.mark.unit
def test_pursuit_blends_the_reference_toward_the_line_of_sight():
    """Hand-made geometry: the docking point 10 m north on a still, level station, the CB 0.3 m
    east of the axis, 2 s to go.  At w = 1 - t_go / T the reference line's cross-track error
    is (1 - w) of the axis's, and its heading is turned from the axis toward the line of sight
    to the docking point; at or below t_go (w = 0), and off (T = 0), the axis is handed on."""
    launcher = LauncherState(np.array([10.0, 0.0, 10.0]), np.zeros(3), 0.0)
    s = Situation(launcher, z_mean=10.0, t_go=2.0, u_dock=2.0)
    pos = np.array([0.0, 0.3, 10.0])
    los = math.atan2(-0.3, 10.0)
    for T, w in ((0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (4.0, 0.5), (8.0, 0.75), (math.inf, 1.0)):
        p = GuidanceParams(pursuit_time=T)
        axis = axis_reference(p, s, 2.0)             # stage 2's own reference
        assert axis.point == (10.0, 0.0, 10.0) and axis.psi == 0.0
        ref = terminal_pursuit(p, s, axis, pos)
        ey = -math.sin(ref.psi) * (pos[0] - ref.point[0]) + math.cos(ref.psi) * (pos[1] - ref.point[1])
        assert ey == pytest.approx((1.0 - w) * 0.3 * math.cos(ref.psi), abs=1e-12), (T, ey)
        assert ref.point[2] == pos[2] and ref.gamma == pytest.approx(0.0, abs=1e-12)
        if w == 0.0:
            assert ref == axis, T
        else:
            assert los - 1e-12 <= ref.psi < 0.0, (T, ref.psi, los)
    assert ref.psi == pytest.approx(los, abs=1e-6)         # w = 1: on the line of sight
