"""The docking system in DNV's OSP libcosim (an engine we did not write) against our fmpy master.

Both couple with the fixed-step Jacobi algorithm, so the trajectories must agree to rounding;
the issue's bound is 1 mm in position over the whole run.
"""
import numpy as np
import pytest

from auvdock.libcosim_runner import simulate_libcosim
from auvdock.master import SimulationSettings, simulate
from auvdock.ssp import read_ssp

pytestmark = pytest.mark.scenario

POSITION_BOUND = 1e-3     # m


def position_difference(a, b):
    """Largest distance between the plant positions of two runs; b starts at t0 + h (libcosim)."""
    assert len(a) == len(b) + 1
    np.testing.assert_allclose(a.time[1:], b.time, rtol=0, atol=1e-9)
    return float(np.sqrt(sum((a[f"plant.{c}"][1:] - b[f"plant.{c}"]) ** 2 for c in "XYZ")).max())


@pytest.fixture(scope="module")
def fmpy_run(built):
    return simulate(read_ssp(built["docking"]), SimulationSettings())


def test_same_ssp_same_trajectory_over_the_whole_run(built, fmpy_run, tmp_path):
    res = simulate_libcosim(built["docking"], SimulationSettings(output=tmp_path / "lc.csv"))
    assert res.time[-1] == pytest.approx(60.0)
    assert position_difference(fmpy_run, res) <= POSITION_BOUND
    # the discrete outputs agree exactly: the same phases and the same docking step
    np.testing.assert_array_equal(fmpy_run["controller.phase"][1:], res["controller.phase"])
    np.testing.assert_array_equal(fmpy_run["launcher.capture_status"][1:], res["launcher.capture_status"])
    assert res["launcher.captured"].max() == 1.0
    assert res["launcher.capture_time"][-1] == pytest.approx(fmpy_run["launcher.capture_time"][-1], abs=1e-6)


def test_osp_system_structure_runs_the_same_system(built, fmpy_run):
    res = simulate_libcosim(built["docking-osp"], SimulationSettings(stop_time=20.0))
    n = len(res) + 1
    sub = type(fmpy_run)(fmpy_run.names, fmpy_run.data[:n])
    assert position_difference(sub, res) <= POSITION_BOUND
    with pytest.raises(ValueError, match="steps at 0.1"):     # its BaseStepSize is the step
        simulate_libcosim(built["docking-osp"], SimulationSettings(stop_time=1.0, step_size=0.05))


def test_overrides_reach_libcosim(built):
    """--current 0.1 through libcosim's initial values: the launcher drifts at 0.1 m/s."""
    res = simulate_libcosim(built["docking"], SimulationSettings(
        stop_time=2.0, parameters={"launcher.drift_vy": 0.1}))
    np.testing.assert_allclose(np.diff(res["launcher.launcher_Y"]) / 0.1, 0.1, atol=1e-9)


def test_osp_model_descriptions_name_real_variables_with_their_units(built):
    """Each <FMU>_OspModelDescription.xml beside the FMUs: every group variable exists, with the
    FMU's own unit, and every unit it uses is defined (libcosim loads the folder with them)."""
    import xml.etree.ElementTree as ET

    from fmpy import read_model_description
    ns = {"o": "https://open-simulation-platform.com/OspModelDescription/1.0.0"}
    folder = built["docking-osp"]
    for name in ("AuvPlant", "SmcController", "Launcher"):
        md = {v.name: v for v in read_model_description(str(folder / f"{name}.fmu")).modelVariables}
        root = ET.parse(folder / f"{name}_OspModelDescription.xml").getroot()
        defined = {u.get("name") for u in root.iterfind("o:UnitDefinitions/o:Unit", ns)}
        refs = list(root.iterfind("o:VariableGroups/*/o:Variable", ns))
        assert len(refs) >= 12
        for v in refs:
            assert v.get("ref") in md
            assert v.get("unit") == md[v.get("ref")].unit and v.get("unit") in defined
