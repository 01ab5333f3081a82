"""Campaigns that are killed, interrupted or lose their workers keep every finished row, and
``campaign --resume`` finishes them with the rows an uninterrupted campaign has.

The campaign is the docking start flown for 1 s (each run is the set-up and ten steps), so
that a trial costs seconds; ``bench/bench_campaign_crash.py`` runs the full stress (20 kill -9
trials of a 40-run campaign).  The command line runs as a separate process, as a user runs it.
"""
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from test_campaign import SPEC as CAMPAIGN_SPEC

from auvdock.campaign import ROW_LOG, SCRATCH, WORKER_DIED, load_spec, read_runs, run_campaign
from auvdock.safe_io import read_row_log, rows_equal

pytestmark = pytest.mark.scenario

# test_campaign's docking-start campaign, flown for 1 s
SPEC = CAMPAIGN_SPEC.replace("runs = 3", "runs = 12").replace("seed = 7", "seed = 5").replace(
    "stop_time = 12.0", "stop_time = 1.0")
IGNORED = ("wall_time_s",)      # the only field that depends on the machine's load


@pytest.fixture(scope="module")
def spec_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "short.toml"
    path.write_text(SPEC)
    return path


@pytest.fixture(scope="module")
def build(built):
    return built["docking"].parent


@pytest.fixture(scope="module")
def reference(spec_path, build, tmp_path_factory):
    """The rows of the campaign run through without interruption, by index."""
    out = tmp_path_factory.mktemp("reference")
    rows = run_campaign(load_spec(spec_path), out, {"docking": build / "docking.ssp"}, progress=False)
    assert len(rows) == 12 and not any(r["error"] for r in rows)
    return {r["index"]: r for r in rows}


def start(spec_path, out, build, *extra):
    return subprocess.Popen([sys.executable, "-m", "auvdock", "campaign", str(spec_path), "--out", str(out),
                             "--build", str(build), *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def rows_logged(out):
    return read_row_log(Path(out) / ROW_LOG)


def wait_for_rows(out, n, proc, timeout=300.0):
    deadline = time.monotonic() + timeout
    while len(rows_logged(out)) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, f"no {n} rows in {timeout} s"
        time.sleep(0.05)


def children(pid):
    """The pids of the processes whose parent is ``pid`` (the campaign's workers)."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def gone_within(pids, seconds):
    deadline = time.monotonic() + seconds
    while any(alive(p) for p in pids):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def resume(out):
    return subprocess.run([sys.executable, "-m", "auvdock", "campaign", "--resume", str(out)],
                          capture_output=True, text=True, timeout=600)


def assert_same_rows(rows, reference):
    for r in rows:
        assert rows_equal(r, reference[r["index"]], IGNORED), (r, reference[r["index"]])


@pytest.mark.parametrize("trial", [0, 1])
def test_kill_9_of_the_main_process_keeps_the_finished_rows_and_resume_finishes_them(
        spec_path, build, reference, tmp_path, trial):
    """kill -9 at a random moment after a random number of rows: the rows in the log are the
    reference's, the workers do not outlive the main process by more than 2 s (they watch it),
    and --resume brings the table to the reference's, row for row."""
    rng = np.random.default_rng(trial)
    out = tmp_path / "c"
    proc = start(spec_path, out, build)
    wait_for_rows(out, int(rng.integers(1, 9)), proc)
    time.sleep(float(rng.uniform(0.0, 1.0)))
    workers = children(proc.pid)
    proc.kill()
    proc.wait()
    assert workers and gone_within(workers, 2.0)
    kept = rows_logged(out)
    assert_same_rows(kept.values(), reference)
    done = resume(out)
    assert done.returncode == 0, done.stderr[-2000:]
    rows = read_runs(out)
    assert [r["index"] for r in rows] == list(range(12))
    assert_same_rows(rows, reference)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] and summary["counts"] == {"requested": 12, "done": 12, "errored": 0}
    assert not (out / SCRATCH).exists()


def test_sigint_cancels_the_pending_runs_within_2_s_and_says_the_campaign_is_incomplete(
        spec_path, build, reference, tmp_path):
    out = tmp_path / "c"
    proc = start(spec_path, out, build)
    wait_for_rows(out, 2, proc)
    workers = children(proc.pid)
    proc.send_signal(signal.SIGINT)
    sent = time.monotonic()
    assert workers and gone_within(workers, 2.0)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert err.strip().splitlines()[-1].endswith(f"finish with: auvdock campaign --resume {out}")
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    kept = rows_logged(out)
    assert not summary["complete"] and summary["runs"] == len(kept) < 12
    assert summary["counts"] == {"requested": 12, "done": len(kept), "errored": 0}
    assert len(read_runs(out)) == len(kept)
    assert_same_rows(kept.values(), reference)
    print(f"SIGINT: workers gone, {len(kept)} rows kept, exit after {time.monotonic() - sent:.2f} s")
    assert resume(out).returncode == 0
    rows = read_runs(out)
    assert len(rows) == 12
    assert_same_rows(rows, reference)


def test_a_worker_killed_twice_on_one_run_makes_an_error_row_and_the_campaign_goes_on(
        spec_path, build, reference, tmp_path):
    """One worker: run 0 is killed as soon as it has started (its marker appears in the
    worker's scratch folder), retried once on the restarted worker, killed again, and
    recorded as an error; the other runs are flown as in the reference."""
    out = tmp_path / "c"
    proc = start(spec_path, out, build, "--workers", "1", "--runs", "3")
    killed = []
    deadline = time.monotonic() + 300
    while len(killed) < 2:
        assert time.monotonic() < deadline and proc.poll() is None
        for marker in (out / SCRATCH).glob("worker-*/run-0"):
            pid = int(marker.parent.name.split("-")[1])
            if pid not in killed:
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
        time.sleep(0.02)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err[-2000:]
    rows = read_runs(out)
    assert [r["index"] for r in rows] == [0, 1, 2]
    assert rows[0]["error"].startswith(WORKER_DIED)
    assert_same_rows(rows[1:], reference)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] and summary["counts"] == {"requested": 3, "done": 3, "errored": 1}


def test_a_scheduler_without_workers_is_a_clear_error_not_a_hang(spec_path, build, tmp_path):
    import logging

    from distributed import LocalCluster

    from auvdock.campaign import NoWorkersError
    with LocalCluster(n_workers=0, dashboard_address=None, silence_logs=logging.CRITICAL) as cluster:
        begun = time.monotonic()
        with pytest.raises(NoWorkersError, match="no Dask workers"):
            run_campaign(load_spec(spec_path), tmp_path / "c", {"docking": build / "docking.ssp"},
                         scheduler=cluster.scheduler_address, no_worker_timeout=3.0, progress=False)
        assert time.monotonic() - begun < 30.0
    summary = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert not summary["complete"] and summary["counts"]["done"] == 0


def test_resume_refuses_a_changed_spec_or_system_and_names_it(spec_path, build, tmp_path, capsys):
    import shutil
    import zipfile

    from auvdock.cli import main
    out = tmp_path / "c"
    run_campaign(load_spec(spec_path), out, {"docking": build / "docking.ssp"}, runs=1, progress=False)
    stored = (out / "spec.toml").read_text()
    outputs = {name: (out / name).read_bytes() for name in ("runs.jsonl", "runs.parquet", "summary.json")}
    for edit, named in (("seed = 6", "[campaign] seed"), ("stop_time = 2.0", "[inputs] stop_time changed")):
        key = edit.split(" =")[0]
        (out / "spec.toml").write_text("\n".join(edit if line.startswith(f"{key} =") else line
                                                  for line in stored.splitlines()))
        assert main(["campaign", "--resume", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and named in err and "cannot resume" in err
    (out / "spec.toml").write_text(stored)
    # the same system name, built otherwise (a file more in the archive)
    other = tmp_path / "other"
    other.mkdir()
    for ssp in build.glob("*.ssp"):
        shutil.copy(ssp, other / ssp.name)
    with zipfile.ZipFile(other / "docking.ssp", "a") as z:
        z.writestr("resources/extra.txt", "not the campaign's")
    assert main(["campaign", "--resume", str(out), "--build", str(other)]) == 2
    err = capsys.readouterr().err.strip()
    assert "built system 'docking' differs" in err and len(err.splitlines()) == 1
    assert {name: (out / name).read_bytes() for name in outputs} == outputs
