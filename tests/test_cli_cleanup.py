"""Temporary folders go when a command ends: on success, on an error, on a failed run, on an interrupt.

Each command runs as a separate process with TMPDIR pointed at an empty folder of its own,
which must be empty again afterwards (every extracted SSP and FMU, fmpy's and Dask's
folders included); nothing may be left beside the output folder either.
"""
import os
import signal
import subprocess
import sys
import time

import pytest
from test_campaign_crash import SPEC

pytestmark = pytest.mark.scenario


def auvdock(tmpdir, *args, cwd=None):
    env = dict(os.environ, TMPDIR=str(tmpdir))
    return subprocess.Popen([sys.executable, "-m", "auvdock", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.fixture
def tmpdir_(tmp_path):
    folder = tmp_path / "tmp"
    folder.mkdir()
    return folder


@pytest.mark.parametrize("case, extra, status", [
    ("success", ["--stop-time", "2"], 0),
    ("bad input", ["--set", "plant.nosuch=1"], 2),
    ("failed run", ["--set", "plant.delta_sp_cmd=0.5", "--set", "plant.delta_ss_cmd=0.5",
                    "--set", "plant.delta_r_cmd=0"], 2)])
def test_a_run_leaves_no_temporary_folder(built, tmp_path, tmpdir_, case, extra, status):
    ssp = "turning-circle" if case == "failed run" else "docking"
    proc = auvdock(tmpdir_, "run", ssp, "--ssp", str(built[ssp]), "--out", "out", *extra, cwd=tmp_path)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == status, err[-2000:]
    assert list(tmpdir_.iterdir()) == []
    kept = ["out", "tmp"] if status == 0 or case == "failed run" else ["tmp"]
    assert sorted(p.name for p in tmp_path.iterdir()) == kept


def test_an_interrupted_run_leaves_the_folder_as_it_was_and_no_temporary_folder(built, tmp_path, tmpdir_):
    """SIGTERM (as SIGINT) while the FMUs step: the interrupt is taken between steps, not inside
    an FMU (where it would become the FMU's fatal error), and nothing is moved in."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text('{"captured": true}')
    proc = auvdock(tmpdir_, "run", "homing-docking", "--ssp", str(built["homing-docking"]), "--out", str(out),
                   "--force")
    deadline = time.monotonic() + 300
    while not any(tmp_path.glob(".out.staging-*/homing-docking.csv")):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.1)
    time.sleep(2.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip().splitlines()[-1] == "interrupted", err[-2000:]
    assert [p.name for p in out.iterdir()] == ["summary.json"]
    assert (out / "summary.json").read_text() == '{"captured": true}'
    assert list(tmpdir_.iterdir()) == [] and sorted(p.name for p in tmp_path.iterdir()) == ["out", "tmp"]


@pytest.mark.parametrize("interrupt", [False, True])
def test_a_campaign_leaves_no_temporary_folder(built, tmp_path, tmpdir_, interrupt):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    out = tmp_path / "c"
    proc = auvdock(tmpdir_, "campaign", str(spec), "--out", str(out), "--build", str(built["docking"].parent),
                   "--runs", "6")
    if interrupt:
        deadline = time.monotonic() + 300
        while not (out / "runs.jsonl").exists() or not (out / "runs.jsonl").read_text():
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == (130 if interrupt else 0), err[-2000:]
    assert list(tmpdir_.iterdir()) == []
    assert not (out / ".scratch").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c", "spec.toml", "tmp"]
