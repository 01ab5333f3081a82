"""The docking scenarios through the plant, controller and launcher FMUs (paper 5.2 and sec. 6).

Success is the launcher's judgement (``captured``, from the plant's pose), never the
controller's own ``docked``; the two must agree in these runs.
Targets: captured at the first approach (within 40 % of the 4.2 s the approach takes), with the nose
within 5 cm of the launcher's axis (the paper's accuracy), at 0.1 and 0.2 m/s of current; the phases in
their order.  The paper's "path error < 5 cm after the first 10 s" cannot apply to ``docking``:
the approach from 10 m in front ends in under 5 s; the README reports its path error.
"""
import math

import numpy as np
import pytest

from auvdock.master import SimulationSettings, simulate
from auvdock.metrics import docking_metrics
from auvdock.scenarios import docking_current
from auvdock.ssp import read_ssp
from auvdock_fmu_base.signals import Phase
from auvdock_fmu_base.vehicle import NOSE_OFFSET

pytestmark = pytest.mark.scenario

NOSE_TOLERANCE = 0.05      # m, paper 5.2


def run(built, scenario, current, stop_time, plant_set=0):
    parameters = {**docking_current(current, scenario), "plant.coefficient_set": plant_set}
    res = simulate(read_ssp(built[scenario]),
                   SimulationSettings(stop_time=stop_time, time_steps=True, parameters=parameters))
    return res, docking_metrics(res)


def phases_until_docked(res):
    phase = res["controller.phase"].astype(int)
    k = int(np.argmax(res["launcher.captured"] > 0.5))
    return [p for i, p in enumerate(phase[:k + 1]) if i == 0 or p != phase[i - 1]]


# (scenario, current [m/s], stop time [s]) of each run the tests use
RUNS = {"docking_01": ("docking", 0.1, 20.0), "docking_02": ("docking", 0.2, 20.0),
        "homing_docking": ("homing-docking", 0.2, 90.0), "docking_retry": ("docking-retry", 0.2, 50.0),
        # the plant on Hall and Anstee's REMUS file, which the controller was not identified on
        "docking_dsto": ("docking", 0.2, 20.0, 2), "homing_docking_dsto": ("homing-docking", 0.2, 90.0, 2)}


@pytest.fixture(scope="module")
def runs(built):
    """name -> (results, metrics), each run once per module on first use."""
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = run(built, *RUNS[name])
        return cache[name]
    return get


def test_wired_by_name_across_three_fmus(built):
    for name in ("docking", "homing-docking", "docking-retry"):
        system = read_ssp(built[name])
        assert {c.name for c in system.components} == {"plant", "controller", "launcher"}
        assert all(c.start_connector == c.end_connector for c in system.connections)
        fed = {(c.end_element, c.end_connector) for c in system.connections}
        assert ("plant", "current_y") in fed and ("controller", "launcher_Z") in fed
        assert ("launcher", "X") in fed


@pytest.mark.parametrize("case", ["docking_01", "docking_02"])
def test_docks_within_5_cm_with_the_stages_in_order(case, runs):
    res, m = runs(case)
    # 10 m to the cage less the nose's 0.611 m at u_dock = 2.2 m/s is 4.3 s: docked at the
    # first approach, within a 40 % margin (the runs stop at 20 s, so this bound can fail)
    assert m["captured"] and m["t_captured_s"] <= 1.4 * (10.0 - NOSE_OFFSET) / 2.2
    assert m["capture_attempts"] == 1 and m["nose_miss_m"] <= NOSE_TOLERANCE
    assert not m["judge_disagrees"]
    # the controller believes it docked on the same step the station captured it
    # stage 1, stage 2, then captured (the controller's DOCKED may fall on that step or the next)
    S1, S2, D = Phase.STAGE1, Phase.STAGE2, Phase.DOCKED
    assert phases_until_docked(res) in ([S1, S2], [S1, S2, D])


@pytest.mark.parametrize("scenario", ["docking", "homing-docking", "docking-retry"])
def test_heave_period_is_one_value_for_launcher_and_controller(built, scenario):
    """The controller takes the heave period as known (paper 5.2): the SSP gives it the
    launcher's value, not a default that happens to agree."""
    system = read_ssp(built[scenario])
    period = {c: system.component(c).parameters.get("heave_period") for c in ("launcher", "controller")}
    assert period["launcher"] is not None and period["launcher"] == period["controller"]


def test_launcher_heaves_and_drifts_in_the_run(runs):
    res, _ = runs("docking_01")
    z = res["launcher.launcher_Z"]
    assert np.ptp(z) == pytest.approx(0.5, abs=0.01)
    np.testing.assert_allclose(np.diff(res["launcher.launcher_Y"]) / 0.1, 0.1, atol=1e-9)
    np.testing.assert_allclose(res["launcher.current_y"], -0.1)     # what the plant is fed
    np.testing.assert_allclose(res["launcher.current_z"], -0.1)


def test_homing_from_over_100_m_facing_away_then_docking(runs):
    res, m = runs("homing_docking")
    start = np.array([res[f"plant.{c}"][0] for c in "XY"])
    target = np.array([res[f"launcher.launcher_{c}"][0] for c in "XY"])
    bearing = math.atan2(*(target - start)[::-1])
    facing = abs(math.remainder(res["plant.psi"][0] - bearing, 2 * math.pi))
    assert np.linalg.norm(target - start) >= 100.0 and facing > math.radians(90)
    assert m["captured"] and m["nose_miss_m"] <= NOSE_TOLERANCE and not m["judge_disagrees"]
    H, RI, S1, S2, D = Phase.HOMING, Phase.RUN_IN, Phase.STAGE1, Phase.STAGE2, Phase.DOCKED
    assert phases_until_docked(res) in ([H, RI, S1, S2], [H, RI, S1, S2, D])
    assert m["go_arounds"] == 0
    # the run-in hands stage 1 a vehicle on the axis: stage 1 flies its path to 5 cm
    assert m["max_path_error_by_phase_m"]["stage1"] < 0.05


def test_judgement_refuses_flies_a_go_around_and_then_docks(runs):
    res, m = runs("docking_retry")
    phases = phases_until_docked(res)
    S1, S2, D, R, RI = Phase.STAGE1, Phase.STAGE2, Phase.DOCKED, Phase.RETRY, Phase.RUN_IN
    assert phases[:2] == [S1, R]                # refused at once: no stage 2 into the cage
    assert phases[-4:] in ([R, RI, S1, S2], [RI, S1, S2, D]) and m["go_arounds"] == 1
    assert m["docking_attempts"] == 2
    # the refused first approach never reached the funnel: one attempt at the station
    assert m["captured"] and m["capture_attempts"] == 1 and not m["judge_disagrees"]
    assert m["nose_miss_m"] <= NOSE_TOLERANCE
    # the go-around keeps off the surface and the vehicle within its pitch envelope
    assert res["plant.Z"].min() > 3.0 and np.abs(res["plant.theta"]).max() < math.radians(30)


@pytest.mark.parametrize("case", ["docking_dsto", "homing_docking_dsto"])
def test_docks_a_remus_it_was_not_identified_on(case, runs):
    """Hall and Anstee's REMUS (``coefficient_set`` = 2: 1.8 times the axial drag, a 7 % longer
    fin arm, less buoyancy) is captured at the first approach within the paper's 5 cm, on a
    design model identified on Prestero's adjusted set."""
    res, m = runs(case)
    assert m["captured"] and m["capture_attempts"] == 1 and m["go_arounds"] == 0
    assert m["nose_miss_m"] <= NOSE_TOLERANCE and not m["judge_disagrees"]


@pytest.mark.parametrize("case", list(RUNS))
def test_no_controller_step_stalls_and_every_plan_is_a_cubic(case, runs):
    """Planning is spread over steps: no controller doStep comes near a stall (200 ms is a guard
    against a regression to seconds; bench/bench_step_times.py measures the real figures), and
    every plan of these runs found a feasible cubic spline (no Dubins fallback)."""
    res, m = runs(case)
    assert res.step_times["controller"].max() < 0.2
    assert m["plans"] >= 1 and m["plan_fallbacks"] == 0
