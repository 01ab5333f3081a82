"""The launcher FMU through the master: drift, heave, docking axis, current and wave orbital velocity."""
import math

from fmpy.validation import validate_fmu
import numpy as np
import pytest

from auvdock.exceptions import CosimError
from auvdock.master import SimulationSettings, simulate
from auvdock.scenarios import fmu_connectors
from auvdock.ssp import Component, System, read_ssp, write_ssp

pytestmark = pytest.mark.fmu


def run_launcher(built, tmp_path, stop=21.0, **params):
    comp = Component("launcher", "resources/Launcher.fmu", fmu_connectors(built["Launcher"]), params)
    path = write_ssp(System("launcher-only", [comp], [], 0.0, stop), tmp_path / "l.ssp",
                     {"resources/Launcher.fmu": built["Launcher"]})
    return simulate(read_ssp(path), SimulationSettings())


def test_validates(built):
    assert validate_fmu(str(built["Launcher"])) == []


def test_drift_and_heave_match_the_paper_defaults(built, tmp_path):
    """7 s, 0.25 m heave about Z0 and a constant drift, checked against the closed form."""
    res = run_launcher(built, tmp_path, launcher_X0=10.0, launcher_Z0=20.0, drift_vy=0.2,
                       docking_heading=math.pi)
    t = res.time
    np.testing.assert_allclose(res["launcher.launcher_X"], 10.0, atol=1e-12)
    np.testing.assert_allclose(res["launcher.launcher_Y"], 0.2 * t, atol=1e-12)
    np.testing.assert_allclose(res["launcher.launcher_Z"], 20.0 + 0.25 * np.sin(2 * np.pi * t / 7.0),
                               atol=1e-12)
    np.testing.assert_allclose(res["launcher.launcher_vz"],
                               0.25 * 2 * np.pi / 7.0 * np.cos(2 * np.pi * t / 7.0), atol=1e-12)
    # the recorded heave itself has 0.25 m amplitude and a 7 s period
    z = res["launcher.launcher_Z"] - 20.0
    assert z.max() == pytest.approx(0.25, abs=2e-3) and z.min() == pytest.approx(-0.25, abs=2e-3)
    peaks = t[1:-1][(z[1:-1] > z[:-2]) & (z[1:-1] >= z[2:])]
    assert len(peaks) == 3 and np.diff(peaks) == pytest.approx(7.0, abs=0.11)
    np.testing.assert_allclose(res["launcher.launcher_psi"], math.pi)
    # velocity is the derivative of position (central differences, O(h^2))
    dz = np.gradient(res["launcher.launcher_Z"], t)
    assert np.abs(dz[1:-1] - res["launcher.launcher_vz"][1:-1]).max() < 2e-3


def test_uniform_current_passes_through(built, tmp_path):
    res = run_launcher(built, tmp_path, stop=1.0, current_east=-0.1414, current_down=-0.1414)
    np.testing.assert_allclose(res["launcher.current_y"], -0.1414)
    np.testing.assert_allclose(res["launcher.current_z"], -0.1414)
    np.testing.assert_allclose(res["launcher.current_x"], 0.0)


def test_wave_orbital_velocity_decays_with_depth(built, tmp_path):
    """Airy deep-water wave: speed a*omega*exp(-kZ), k = omega^2 / g, circular orbits."""
    a, T = 0.5, 7.0
    omega = 2 * math.pi / T
    k = omega ** 2 / 9.81
    speeds = {}
    for Z in (5.0, 15.0):
        res = run_launcher(built, tmp_path, stop=14.0, wave_amplitude=a, wave_period=T, Z=Z)
        sp = np.hypot(res["launcher.current_x"], res["launcher.current_z"])
        np.testing.assert_allclose(sp, a * omega * math.exp(-k * Z), rtol=1e-9)   # circular
        speeds[Z] = sp.mean()
    assert speeds[15.0] / speeds[5.0] == pytest.approx(math.exp(-k * 10.0), rel=1e-9)


def test_bad_parameter_is_discarded(built, tmp_path):
    with pytest.raises(CosimError) as err:
        run_launcher(built, tmp_path, stop=1.0, heave_period=0.0)
    assert err.value.status == "DISCARD" and err.value.component == "launcher"
    assert any("heave_period = 0.0 rejected" in m for m in err.value.messages)


def test_wave_current_at_t0_is_at_the_vehicle(built):
    """The vehicle position reaches the launcher in initialisation: the current at t0 is the
    orbital velocity at the vehicle's start depth, not at the surface (once 0.52 m/s, not 0.17)."""
    from auvdock_launcher.current import CurrentField, water_velocity
    a, T, beta = 0.5, 6.0, math.pi / 2
    res = simulate(read_ssp(built["docking"]), SimulationSettings(
        stop_time=0.2, parameters={"launcher.wave_amplitude": a, "launcher.wave_period": T,
                                   "launcher.wave_direction": beta}))
    field = CurrentField(current_y=-0.2, current_z=-0.2, wave_amplitude=a, wave_period=T,
                         wave_direction=beta)
    expect = water_velocity(field, 0.0, res["plant.X"][0], res["plant.Y"][0], res["plant.Z"][0])
    np.testing.assert_allclose([res[f"launcher.current_{c}"][0] for c in "xyz"], expect, atol=1e-12)


def test_wave_current_rate_is_the_time_derivative(built, tmp_path):
    """current_dot is d/dt of current at a fixed point: central differences of the recorded
    current agree to O(h^2), (omega h)^2 / 6 = 0.2 % of the amplitude at 6 s and h = 0.1 s."""
    a, T, Z = 0.5, 6.0, 10.0
    res = run_launcher(built, tmp_path, stop=12.0, wave_amplitude=a, wave_period=T,
                       wave_direction=0.7, current_east=0.2, Z=Z)
    t = res.time
    omega = 2 * math.pi / T
    amp = a * omega * omega * math.exp(-omega ** 2 / 9.81 * Z)
    for c in "xyz":
        rate = res[f"launcher.current_dot_{c}"]
        fd = np.gradient(res[f"launcher.current_{c}"], t)
        assert np.abs(fd[1:-1] - rate[1:-1]).max() < 0.01 * amp
    # the acceleration is the velocity's amplitude times omega, a quarter period ahead
    acc = np.sqrt(sum(res[f"launcher.current_dot_{c}"] ** 2 for c in "xyz"))
    np.testing.assert_allclose(acc, amp, rtol=1e-9)
