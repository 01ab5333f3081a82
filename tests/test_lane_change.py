"""The paper's lane change (5.1) flown by the plant and controller FMUs through the master at 10 Hz."""
import math
import re

from fmpy import read_model_description
from fmpy.validation import validate_fmu
import numpy as np
import pytest

from auvdock.exceptions import CosimError
from auvdock.master import SimulationSettings, simulate
from auvdock.metrics import lane_change_metrics, total_variation
from auvdock.ssp import read_ssp
from auvdock_fmu_base.signals import RIGID_BODY_STATES
from auvdock_smc.parameters import DEFAULT_GAINS

REFS = {"u": 2.0, "Y": 2.0, "Z": 12.0}
FIN_MAX = math.radians(30.0)


def run(built, stop=80.0, **overrides):
    res = simulate(read_ssp(built["lane-change"]),
                   SimulationSettings(stop_time=stop, parameters=overrides, time_steps=True))
    refs = dict(REFS)
    for k in ("u", "Y", "Z"):
        refs[k] = overrides.get(f"controller.{k}_ref", refs[k])
    return res, lane_change_metrics(res, refs)


@pytest.fixture(scope="module")
def nominal(built):
    return run(built)


@pytest.mark.fmu
def test_controller_fmu_validates_and_wires_by_name(built):
    assert validate_fmu(str(built["SmcController"])) == []
    md = read_model_description(str(built["SmcController"]))
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    assert set(RIGID_BODY_STATES) <= inputs
    # commands come from the last step's inputs: no direct feed-through, no algebraic loop
    assert all(o.dependencies == [] for o in md.outputs)
    system = read_ssp(built["lane-change"])
    assert {(c.start_connector == c.end_connector) for c in system.connections} == {True}
    assert len(system.connections) == 12 + 4


@pytest.mark.scenario
def test_lane_change_targets(nominal):
    res, m = nominal
    # no controller step near a stall (a guard; bench/bench_step_times.py measures the figures)
    assert res.step_times["controller"].max() < 0.2
    assert m["max_abs_e_Y_after_40s"] <= 0.01
    assert m["max_abs_e_Z_after_40s"] <= 0.01
    # 1.25 % of u_ref: the fin drag of the manoeuvre is in the identified design model, not
    # known exactly (measured 0.021 m/s; 0.019 with the plant's own model)
    assert m["max_abs_e_u"] <= 0.025
    assert m["overshoot_Y"] <= 0.10 and m["overshoot_Z"] <= 0.10
    # it did move: the lane change is done within 30 s
    t = res.time
    assert abs(res["plant.Y"][t >= 30][0] - 2.0) < 0.05


@pytest.mark.scenario
def test_commands_within_limits(nominal):
    res, _ = nominal
    assert np.all(np.abs(res["controller.n_cmd"]) <= 20.0 + 1e-12)
    for c in ("delta_r_cmd", "delta_sp_cmd", "delta_ss_cmd"):
        assert np.all(np.abs(res[f"controller.{c}"]) <= FIN_MAX + 1e-12)


@pytest.mark.scenario
def test_sliding_variables_stay_in_their_layers_once_reached(nominal):
    res, _ = nominal
    for mode in ("surge", "dive", "steer", "roll"):
        s = res[f"controller.s_{mode}"]
        phi = DEFAULT_GAINS.mode(mode).phi
        inside = np.abs(s) <= phi
        first = np.argmax(inside)
        assert inside[first], mode
        assert np.all(inside[first:]), mode
        assert np.abs(s[res.time >= 40]).max() < 1e-3 * phi + 1e-6   # and it settles on s = 0


@pytest.mark.scenario
def test_boundary_layer_prevents_chattering(built, nominal):
    """A layer 20x thinner (same r) leaves the fins chattering; the shipped one keeps them smooth."""
    _, m = nominal
    thin = {f"controller.{mode}_phi": DEFAULT_GAINS.mode(mode).phi / 20
            for mode in ("dive", "steer", "roll")}
    res_thin, m_thin = run(built, stop=40.0, **thin)
    for c in ("delta_r_cmd", "delta_sp_cmd", "delta_ss_cmd"):
        smooth = m[f"total_variation_{c}"]
        assert smooth < 2.0                     # rad over 80 s: a few deflections, no chatter
        assert m_thin[f"total_variation_{c}"] > 10 * smooth


@pytest.mark.scenario
@pytest.mark.parametrize("scale", [0.8, 1.2])
def test_robust_to_20_percent_model_error(built, scale):
    """Plant coefficients all off by the same +-20 %; the controller keeps its nominal model."""
    over = {f"plant.scale_{g}": scale for g in ("added_mass", "damping", "lift", "thrust")}
    _, m = run(built, **over)
    assert m["max_abs_e_Y_after_40s"] <= 0.03
    assert m["max_abs_e_Z_after_40s"] <= 0.03


@pytest.mark.scenario
def test_flies_a_remus_it_was_not_identified_on(built):
    """Hall and Anstee's REMUS file (``coefficient_set`` = 2): more drag, a longer fin arm, less
    buoyancy.  The lane change settles to the same 3 cm as under +-20 % of every group."""
    _, m = run(built, **{"plant.coefficient_set": 2})
    assert m["max_abs_e_Y_after_40s"] <= 0.03
    assert m["max_abs_e_Z_after_40s"] <= 0.03
    assert m["max_abs_e_u_after_40s"] <= 0.03


@pytest.mark.scenario
def test_saturation_recovers_without_overshoot(built):
    """A 15 m lane change with e_max = 5 m holds the rudder at its limit for seconds, then recovers.

    The limit is +-30 deg narrowed to the deflections within the stall (plus its margin) of
    the rudder's local flow angle, atan2(v + r x_fin, u), from the state the command was
    computed from (one step earlier)."""
    from auvdock_plant.parameters import REMUS100 as P
    res, m = run(built, stop=100.0, **{"controller.Y_ref": 15.0, "controller.e_max": 5.0})
    flow = np.arctan2(res["plant.v"] + res["plant.r"] * P.x_fin, res["plant.u"])[:-1]
    reach = P.fin_stall + DEFAULT_GAINS.stall_margin
    lo, hi = np.maximum(flow - reach, -FIN_MAX), np.minimum(flow + reach, FIN_MAX)
    cmd = res["controller.delta_r_cmd"][1:]
    assert np.all((cmd >= lo - 1e-9) & (cmd <= hi + 1e-9))
    saturated = (np.abs(cmd - lo) < 1e-9) | (np.abs(cmd - hi) < 1e-9)
    assert saturated.sum() * 0.1 >= 1.0          # at least a second at the limit
    assert m["overshoot_Y"] <= 0.10
    assert abs(res["plant.Y"][-1] - 15.0) < 0.01


@pytest.mark.scenario
def test_controller_rejects_bad_parameters_without_fatal(built):
    """A zero boundary layer and a mode out of range: the controller answers Discard or Error (never
    Fatal), the master names the component, and the log the parameter."""
    for key, value in (("controller.dive_phi", 0.0), ("controller.mode", 2)):
        with pytest.raises(CosimError) as err:
            run(built, stop=1.0, **{key: value})
        assert err.value.status in ("DISCARD", "ERROR") and err.value.component == "controller"
        name = key.split(".")[1]
        assert any(re.search(rf"\b{name}\b", m) for m in err.value.messages)


@pytest.mark.unit
def test_total_variation():
    assert total_variation([0, 1, 0, 1]) == 3.0
