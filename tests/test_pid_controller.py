"""The PID/ILOS baseline autopilot: the same interface as the SMC, its gains from the
design model, and the lane change and the docking through the FMUs."""
import math
import zipfile

from fmpy import read_model_description
from fmpy.validation import validate_fmu
import numpy as np
import pytest

from auvdock.master import SimulationSettings, simulate
from auvdock.scenarios import SCENARIOS, docking_current
from auvdock.ssp import read_ssp

FIN_MAX = math.radians(30.0)


def variables(fmu):
    md = read_model_description(str(fmu))
    return {v.name: (v.causality, v.type) for v in md.modelVariables}


@pytest.mark.fmu
def test_pid_fmu_validates(built):
    assert validate_fmu(str(built["PidController"])) == []


@pytest.mark.fmu
def test_same_interface_as_the_smc(built):
    """An SSP swaps one autopilot for the other by the component's source alone: every input,
    output and guidance parameter of the one is in the other, with its type."""
    smc, pid = variables(built["SmcController"]), variables(built["PidController"])
    shared = {n: k for n, k in smc.items() if k[0] in ("input", "output")}
    own = {f"s_{m}" for m in ("surge", "dive", "steer", "roll")}     # the SMC's sliding variables
    assert {n: k for n, k in shared.items() if n not in own} == {n: pid[n] for n in shared if n not in own}
    for name in ("mode", "start_phase", "u_home", "u_dock", "heave_period", "stage2_offset",
                 "capture_radius", "heave_mean_known", "slice_work"):
        assert pid[name] == smc[name]


@pytest.mark.fmu
def test_both_autopilots_carry_one_guidance(built):
    """The guidance package is the same bytes in both FMUs (one build), as auvdock_fmu_base is."""
    def files(fmu):
        with zipfile.ZipFile(fmu) as z:
            return {n.split("resources/", 1)[1]: z.read(n) for n in z.namelist()
                    if "/auvdock_guidance/" in n and n.endswith(".py")}
    smc, pid = files(built["SmcController"]), files(built["PidController"])
    assert smc and smc == pid
    assert not any("auvdock_smc" in n for n in files(built["PidController"]))


@pytest.mark.unit
def test_gains_come_from_the_design_model_and_close_a_stable_loop():
    from auvdock.pid_design import defaults_match_the_procedure, pid_loop_margins
    ok, table = defaults_match_the_procedure(rel=0.01)
    assert ok, table
    m = pid_loop_margins()
    assert m["all_loops"]["closed_loop_stable"] and m["all_loops"]["slowest_pole"] < -0.1
    for loop in ("yaw", "pitch", "roll"):
        assert m[loop]["phase_margin_deg"] > 30.0, loop


@pytest.fixture(scope="module")
def lane_change(built):
    import auvdock_plant.trim  # noqa: F401 - before the plant FMU's copy is loaded
    s = read_ssp(built["lane-change-pid"])
    res = simulate(s, SimulationSettings())
    return res, SCENARIOS["lane-change-pid"].metrics(res, s)


@pytest.mark.scenario
def test_pid_lane_change(lane_change):
    """The paper's lane change by the baseline: settled within 10 cm of the line from 40 s
    (measured 4.9 cm across, 1.4 cm in depth; the SMC: microns), overshoot under 10 %."""
    res, m = lane_change
    assert m["max_abs_e_Y_after_40s"] <= 0.10 and m["max_abs_e_Z_after_40s"] <= 0.10
    assert m["overshoot_Y"] <= 0.10 and m["overshoot_Z"] <= 0.10
    assert m["max_abs_e_u_after_40s"] <= 0.02
    assert np.all(np.abs(res["controller.n_cmd"]) <= 20.0 + 1e-12)
    for c in ("delta_r_cmd", "delta_sp_cmd", "delta_ss_cmd"):
        assert np.all(np.abs(res[f"controller.{c}"]) <= FIN_MAX + 1e-12)


@pytest.mark.scenario
@pytest.mark.parametrize("name,current", [("docking-pid", 0.2), ("docking-pid", 0.1),
                                          ("homing-docking-pid", 0.2), ("docking-retry-pid", 0.2)])
def test_pid_docks(built, name, current):
    """The baseline docks too, judged by the station: at the first attempt from the docking
    and homing starts, after the go-around in the retry case."""
    import auvdock_plant.trim  # noqa: F401
    s = read_ssp(built[name])
    res = simulate(s, SimulationSettings(parameters=docking_current(current, name),
                                         stop_when="launcher.captured", stop_delay=1.0))
    m = SCENARIOS[name].metrics(res, s)
    assert m["captured"] and not m["judge_disagrees"]
    assert m["docking_attempts"] == (2 if name == "docking-retry-pid" else 1)
