"""The docking scenario (paper 5.2) through the plant, controller and launcher FMUs.

Targets: docked within 60 s with the nose within 5 cm of the launcher's axis, at 0.1 and 0.2 m/s
of current.  (The paper's "path error < 5 cm after the first 10 s" does not apply: the approach
from 10 m in front ends in under 5 s; the README reports the path error of the approach.)
"""
import numpy as np
import pytest

from auvdock.master import SimulationSettings, simulate
from auvdock.metrics import docking_metrics
from auvdock.scenarios import docking_current
from auvdock.ssp import read_ssp


def run_docking(built, current):
    res = simulate(read_ssp(built["docking"]),
                   SimulationSettings(stop_time=20.0, parameters=docking_current(current)))
    return res, docking_metrics(res)


@pytest.fixture(scope="module")
def docking_01(built):
    return run_docking(built, 0.1)


@pytest.fixture(scope="module")
def docking_02(built):
    return run_docking(built, 0.2)


def test_wired_by_name_across_three_fmus(built):
    system = read_ssp(built["docking"])
    assert {c.name for c in system.components} == {"plant", "controller", "launcher"}
    assert all(c.start_connector == c.end_connector for c in system.connections)
    fed = {(c.end_element, c.end_connector) for c in system.connections}
    assert ("plant", "current_y") in fed and ("controller", "launcher_Z") in fed
    assert ("launcher", "X") in fed


@pytest.mark.parametrize("case", ["docking_01", "docking_02"])
def test_docks_within_5_cm_with_the_stages_in_order(case, request):
    res, m = request.getfixturevalue(case)
    assert m["docked"] and m["t_docked_s"] <= 60.0
    assert m["lateral_offset_at_docking_m"] <= 0.05          # the paper's accuracy
    phase = res["controller.phase"].astype(int)
    k = int(np.argmax(res["controller.docked"] > 0.5))
    seen = [p for i, p in enumerate(phase[:k + 1]) if i == 0 or p != phase[i - 1]]
    assert seen == [2, 3, 4]                                   # stage 1, stage 2, docked


def test_launcher_heaves_and_drifts_in_the_run(docking_01):
    res, _ = docking_01
    z = res["launcher.launcher_Z"]
    assert np.ptp(z) == pytest.approx(0.5, abs=0.01)
    np.testing.assert_allclose(np.diff(res["launcher.launcher_Y"]) / 0.1, 0.1, atol=1e-9)
    np.testing.assert_allclose(res["launcher.current_y"], -0.1)     # what the plant is fed
    np.testing.assert_allclose(res["launcher.current_z"], -0.1)
