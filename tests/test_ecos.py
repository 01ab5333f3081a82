"""The docking systems in NTNU's ecos (an engine we did not write) against our fmpy master.

ecos reads the SSP itself and applies its one named parameter set; it couples with the
fixed-step Jacobi algorithm, as the master does by default, so the trajectories must agree
to rounding.  The bound is the issue's, 1 mm in position at the capture.  ecos runs in a
child process (auvdock.ecos_runner), so that a crash in its native code fails a test
instead of killing pytest.

The master is run as a user runs it, ``auvdock run``, in a process with the environment
ecos's child gets: BLAS takes its thread count from the environment when it loads, and the
count changes the last bits of its sums, enough to move the homing's capture by a step.
This process may have loaded BLAS before a campaign test set one thread in its environment.
"""
import subprocess
import sys

import numpy as np
import pytest

from auvdock.ecos_runner import ecos_environment, simulate_ecos, tbb_library_dir
from auvdock.exceptions import CosimError
from auvdock.master import SimulationSettings
from auvdock.results import read_csv

POSITION_BOUND = 1e-3     # m
# the capture is stamped by the launcher inside its step; both engines hand it the same
# communication points (ecos adds h up, which moves t by ~1e-14 s)
CAPTURE_TIME_BOUND = 1e-9  # s


def capture_row(res):
    """Index of the first communication point at which the launcher reports the capture."""
    captured = res["launcher.captured"] > 0.5
    assert captured.any(), "not captured"
    return int(np.argmax(captured))


def master_run(scenario, ssp, out):
    """`auvdock run SCENARIO --ssp SSP` in a child with ecos's child's environment; its results."""
    proc = subprocess.run([sys.executable, "-m", "auvdock", "run", scenario, "--ssp", str(ssp),
                           "--out", str(out)], env=ecos_environment(), capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return read_csv(out / f"{scenario}.csv")


@pytest.mark.scenario
@pytest.mark.parametrize("scenario", ["docking", "homing-docking"])
def test_ecos_runs_the_ssp_unchanged_and_captures_where_our_master_does(built, scenario, tmp_path):
    ours = master_run(scenario, built[scenario], tmp_path)
    theirs = simulate_ecos(built[scenario], SimulationSettings())
    assert theirs.names == ours.names            # every output, in the master's layout
    np.testing.assert_allclose(theirs.time, ours.time, rtol=0, atol=1e-9)
    k = capture_row(theirs)
    assert k == capture_row(ours)
    miss = np.sqrt(sum((theirs[f"plant.{c}"][k] - ours[f"plant.{c}"][k]) ** 2 for c in "XYZ"))
    assert miss <= POSITION_BOUND
    assert theirs["launcher.capture_time"][k] == pytest.approx(ours["launcher.capture_time"][k],
                                                               abs=CAPTURE_TIME_BOUND)
    # the discrete outputs agree exactly: the same phases and judgements throughout
    np.testing.assert_array_equal(theirs["controller.phase"], ours["controller.phase"])
    np.testing.assert_array_equal(theirs["launcher.capture_status"], ours["launcher.capture_status"])


@pytest.mark.scenario
def test_overrides_reach_ecos(built):
    """An override is written into the parameter set ecos applies: the launcher drifts at 0.1 m/s."""
    res = simulate_ecos(built["docking"], SimulationSettings(stop_time=2.0,
                                                             parameters={"launcher.drift_vy": 0.1}))
    np.testing.assert_allclose(np.diff(res["launcher.launcher_Y"]) / 0.1, 0.1, atol=1e-9)


@pytest.mark.unit
def test_the_child_finds_ecos_libraries_through_its_own_environment():
    lib = tbb_library_dir()
    assert lib is not None and (lib / "libtbb.so.12").exists()
    env = ecos_environment({"LD_LIBRARY_PATH": "/elsewhere"})
    assert env["LD_LIBRARY_PATH"].split(":") == [str(lib), "/elsewhere"]


@pytest.mark.scenario
def test_a_crash_in_ecos_is_an_error_of_the_run_not_of_the_caller(built, tmp_path, monkeypatch):
    """With scipy not importable, the FMUs cannot start and ecos dies in native code (SIGSEGV);
    the run reports it as a CosimError naming the engine, and this process goes on."""
    fake = tmp_path / "scipy"
    fake.mkdir()
    (fake / "__init__.py").write_text("raise ImportError('scipy is hidden from this host')\n")
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    with pytest.raises(CosimError, match="'ecos' failed in run"):
        simulate_ecos(built["docking"], SimulationSettings(stop_time=1.0))
