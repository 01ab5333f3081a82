"""The generic master on two toy FMUs: coupling semantics, recording, failures, SSP errors."""
import math
import zipfile

import numpy as np
import pytest

from auvdock.exceptions import CosimError, SspError, WiringError
from auvdock.master import SimulationSettings, simulate
from auvdock.results import read_csv
from auvdock.scenarios import fmu_connectors
from auvdock.ssp import Component, Connection, System, read_ssp, write_ssp


def toy_system(toy_fmus, tmp_path, clock_params=None, stop=1.0):
    system = System("toy", [
        Component("clock", "resources/ToyClock.fmu", fmu_connectors(toy_fmus["ToyClock"]),
                  dict(clock_params or {})),
        Component("follower", "resources/ToyFollower.fmu", fmu_connectors(toy_fmus["ToyFollower"])),
    ], [Connection("clock", "t_out", "follower", "x")], 0.0, stop)
    path = write_ssp(system, tmp_path / "toy.ssp",
                     {"resources/ToyClock.fmu": toy_fmus["ToyClock"],
                      "resources/ToyFollower.fmu": toy_fmus["ToyFollower"]})
    return read_ssp(path)


@pytest.mark.scenario
def test_jacobi_delays_by_one_step(toy_fmus, tmp_path):
    """libcosim's fixed-step coupling: the follower sees the clock's t_k while stepping to t_{k+1}."""
    res = simulate(toy_system(toy_fmus, tmp_path), SimulationSettings(step_size=0.1))
    np.testing.assert_array_equal(res.time, np.arange(11) * 0.1)
    np.testing.assert_allclose(res["clock.t_out"], res.time, atol=1e-12)
    np.testing.assert_allclose(res["follower.y"][1:], res.time[:-1], atol=1e-12)


@pytest.mark.scenario
def test_gauss_seidel_sees_the_new_value(toy_fmus, tmp_path):
    res = simulate(toy_system(toy_fmus, tmp_path),
                   SimulationSettings(step_size=0.1, coupling="gauss-seidel",
                                      order=("clock", "follower")))
    np.testing.assert_allclose(res["follower.y"][1:], res.time[1:], atol=1e-12)


@pytest.mark.scenario
def test_time_is_counted_not_accumulated(toy_fmus, tmp_path):
    system = toy_system(toy_fmus, tmp_path, stop=100.0)
    system.components.pop()            # the clock alone (the follower caps x at 1.55)
    system.connections.clear()
    res = simulate(system, SimulationSettings(step_size=0.1))
    assert res.time[-1] == 100.0 and res.time[777] == 0.1 * 777


@pytest.mark.scenario
def test_csv_columns_and_round_trip(toy_fmus, tmp_path):
    out = tmp_path / "run.csv"
    res = simulate(toy_system(toy_fmus, tmp_path), SimulationSettings(output=out))
    back = read_csv(out)
    assert back.names == ["time", "clock.t_out", "follower.y"]
    np.testing.assert_array_equal(back.data, res.data)     # repr() floats round-trip exactly


@pytest.mark.scenario
def test_discarded_step_names_component_variable_and_time_and_keeps_csv(toy_fmus, tmp_path):
    """follower.x is declared <= 1.55: the clock passes it at t = 1.6 s."""
    out = tmp_path / "fail.csv"
    with pytest.raises(CosimError) as err:
        simulate(toy_system(toy_fmus, tmp_path, stop=3.0), SimulationSettings(output=out))
    e = err.value
    assert e.component == "follower" and e.call == "fmi2DoStep"
    assert e.time == pytest.approx(1.6)
    assert any("x = 1.6" in m and "above its maximum" in m for m in e.messages)
    kept = read_csv(out)
    assert kept.time[-1] == pytest.approx(1.6) and len(kept) == 17
    assert len(e.results) == 17


@pytest.mark.scenario
def test_non_finite_output_is_reported(toy_fmus, tmp_path):
    with pytest.raises(CosimError) as err:
        simulate(toy_system(toy_fmus, tmp_path, {"nan_from": 0.55}), SimulationSettings())
    assert err.value.variable == "t_out" and err.value.component == "clock"
    assert err.value.time == pytest.approx(0.6)
    assert "clock" in str(err.value) and "t_out" in str(err.value)


@pytest.mark.scenario
def test_parameter_bindings_are_applied(toy_fmus, tmp_path):
    system = toy_system(toy_fmus, tmp_path, {"nan_from": 0.25})
    assert system.component("clock").parameters == {"nan_from": 0.25}
    with pytest.raises(CosimError):
        simulate(system)
    # an override on the command line side replaces the binding
    res = simulate(system, SimulationSettings(parameters={"clock.nan_from": 1e6}))
    assert math.isfinite(res["clock.t_out"][-1])


@pytest.mark.scenario
def test_wiring_errors(toy_fmus, tmp_path):
    system = toy_system(toy_fmus, tmp_path)
    system.connections.append(Connection("follower", "y", "follower", "x"))
    with pytest.raises(WiringError, match="fed twice"):
        simulate(system)
    system.connections[-1] = Connection("follower", "x", "clock", "t_out")
    with pytest.raises(WiringError, match="input"):
        simulate(system)
    with pytest.raises(WiringError, match="instance.variable"):
        simulate(toy_system(toy_fmus, tmp_path), SimulationSettings(parameters={"nope": 1.0}))
    with pytest.raises(ValueError, match="whole number"):
        simulate(toy_system(toy_fmus, tmp_path), SimulationSettings(step_size=0.3))


@pytest.mark.unit
def test_malformed_ssp(tmp_path):
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("SystemStructure.ssd", "<not xml")
    with pytest.raises(SspError):
        read_ssp(bad)
    (tmp_path / "x.ssp").write_text("plain text")
    with pytest.raises(SspError, match="not an SSP"):
        read_ssp(tmp_path / "x.ssp")
