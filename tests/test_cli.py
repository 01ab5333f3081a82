"""The auvdock command line, run as a separate process like a user would."""
import json
import subprocess
import sys
import zipfile

import pytest

from auvdock.results import read_csv


def auvdock(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "auvdock", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.fmu
def test_build_makes_self_contained_ssp(tmp_path):
    proc = auvdock("build", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    with zipfile.ZipFile(tmp_path / "turning-circle.ssp") as z:
        names = set(z.namelist())
    assert {"SystemStructure.ssd", "resources/AuvPlant.fmu", "resources/plant.ssv"} <= names
    assert auvdock("validate", str(tmp_path / "AuvPlant.fmu")).returncode == 0


@pytest.mark.fmu
def test_run_turning_circle_writes_csv_figures_and_summary(tmp_path):
    proc = auvdock("run", "turning-circle", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert "%" in proc.stderr                       # progress was shown
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["radius_m"] == pytest.approx(6.0, rel=0.15)
    res = read_csv(tmp_path / "turning-circle.csv")
    assert res.names[0] == "time" and "plant.psi" in res.names and len(res) == 1201
    for png in ("track.png", "speed_roll_pitch.png"):
        data = (tmp_path / png).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


@pytest.mark.scenario
def test_run_builds_and_flies_the_pid_variant_on_its_own(tmp_path):
    """`auvdock run docking --controller pid` into an empty folder builds only the FMUs the
    PID system needs (no SmcController) and docks, judged by the launcher."""
    proc = auvdock("run", "docking", "--controller", "pid", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert not (tmp_path / "SmcController.fmu").exists()
    with zipfile.ZipFile(tmp_path / "docking-pid.ssp") as z:
        assert "resources/PidController.fmu" in z.namelist()
    summary = json.loads((tmp_path / "summary.json").read_text())
    # the PID docks the paper's case at the first attempt, 0.3 m off the axis (README)
    assert summary["captured"] and summary["first_attempt_captured"]
    assert summary["nose_miss_m"] < 0.5                 # inside the funnel's mouth


@pytest.mark.scenario
def test_set_takes_a_boolean_parameter(built, tmp_path):
    """--set INSTANCE.VAR=false reaches a Boolean parameter; a word that is neither is refused.

    In a 0.5 m swell from the beam, follow_flow false leaves the wave to the feedback, so
    the flight differs from the default (true) run of the same SSP.
    """
    swell = ("--set", "launcher.wave_amplitude=0.5", "--set", "launcher.wave_direction=1.5708")
    runs = {}
    for tag, extra in (("default", ()), ("off", ("--set", "controller.follow_flow=false"))):
        out = tmp_path / tag
        proc = auvdock("run", "docking", "--ssp", str(built["docking"]), "--out", str(out), *swell, *extra)
        assert proc.returncode == 0, proc.stderr
        assert json.loads((out / "summary.json").read_text())["captured"]
        runs[tag] = read_csv(out / "docking.csv")
    # the feed-forward moves the track by centimetres (tests/test_swell.py), not by rounding
    assert max(abs(a - b) for a, b in zip(runs["default"]["plant.Y"], runs["off"]["plant.Y"])) > 0.01
    bad = auvdock("run", "docking", "--ssp", str(built["docking"]), "--out", str(tmp_path / "bad"),
                  "--set", "controller.follow_flow=maybe")
    assert bad.returncode == 2
    assert "controller.follow_flow is a Boolean: give true or false, not 'maybe'" in bad.stderr


@pytest.mark.fmu
def test_bad_stop_time_is_refused_before_anything_runs(tmp_path):
    """A stop time that is not on the 0.1 s grid is refused before anything runs."""
    proc = auvdock("run", "turning-circle", "--out", str(tmp_path), "--stop-time", "1.05")
    assert proc.returncode == 2 and "error:" in proc.stderr and "whole number" in proc.stderr


@pytest.mark.unit
@pytest.mark.parametrize("args, other", [(["--plant-set", "3"], "--unadjusted-fraction"),
                                         (["--unadjusted-fraction", "1.5"], "--plant-set")])
def test_analyse_refuses_a_plant_the_plant_fmu_has_not(args, other):
    """A parameter set the plant does not have, or a fraction past the unadjusted set, is refused
    (it would otherwise be extrapolated): the message names that option and its value, not the
    other one."""
    proc = auvdock("analyse", *args)
    assert proc.returncode == 2 and "error:" in proc.stderr
    assert f"{args[0]} {args[1]}" in proc.stderr and other not in proc.stderr


@pytest.mark.fmu
def test_run_failure_is_reported_with_component_variable_and_time(built, tmp_path):
    """Both stern planes hard over pitch the vehicle into a loop: at 85 deg of pitch the plant
    discards the step. The command exits 2 and names the component, the call, the time and the
    variable; the good result already in the folder is untouched, and the failed run's CSV,
    beside it in failed/, keeps every row up to the failure."""
    good = tmp_path / "turning-circle.csv"
    good.write_text("time\n0.0\n")
    proc = auvdock("run", "turning-circle", "--ssp", str(built["turning-circle"]), "--out", str(tmp_path),
                   "--force", "--set", "plant.delta_sp_cmd=0.5", "--set", "plant.delta_ss_cmd=0.5",
                   "--set", "plant.delta_r_cmd=0")
    assert proc.returncode == 2
    err = proc.stderr
    assert "component 'plant' failed in fmi2DoStep at t = " in err and "DISCARD" in err
    assert "theta" in err and "results up to the failure are in" in err
    assert good.read_text() == "time\n0.0\n" and sorted(p.name for p in tmp_path.iterdir()) == [
        "failed", "turning-circle.csv"]
    t_fail = float(err.split("at t = ")[1].split(" s")[0])
    res = read_csv(tmp_path / "failed" / "turning-circle.csv")
    assert 1.0 < t_fail < 20.0 and res.time[-1] == pytest.approx(t_fail)
    assert abs(res["plant.theta"][-1]) > 1.3          # it was on its way past 85 deg


@pytest.mark.unit
def test_paths_command_writes_figures_and_comparison(tmp_path):
    proc = auvdock("paths", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    rows = json.loads((tmp_path / "dubins_comparison.json").read_text())
    assert all(1.0 - 1e-6 <= r["ratio"] <= 1.10 and r["min_radius_m"] >= 6.0 * (1 - 1e-3) for r in rows)
    for png in ("homing_candidates.png", "failure_judgement.png"):
        assert (tmp_path / png).read_bytes()[:4] == b"\x89PNG"


@pytest.mark.scenario
@pytest.mark.parametrize("engine", ["fmpy", "libcosim"])
def test_two_runs_write_bit_identical_csvs(built, tmp_path, engine):
    """Determinism: the same scenario, run twice in two processes, gives the same bytes."""
    csvs = []
    for i in range(2):
        out = tmp_path / f"run{i}"
        proc = auvdock("run", "docking", "--ssp", str(built["docking"]), "--out", str(out),
                       "--stop-time", "8", "--engine", engine)
        assert proc.returncode == 0, proc.stderr + proc.stdout[-300:]
        csvs.append((out / "docking.csv").read_bytes())
    assert len(csvs[0]) > 10_000 and csvs[0] == csvs[1]


@pytest.mark.unit
def test_floor_reports_the_lbl_floor_and_refuses_an_unknown_figure():
    """`auvdock floor`: the shipped 1 m fixes every 5 s leave about half a metre across (no
    filter beats it), 5 cm fixes each second under 2 cm; a figure the navigation has not,
    or a bad one, is refused by name."""
    import re
    shipped = auvdock("floor")
    precise = auvdock("floor", "--set", "lbl_noise=0.05", "--set", "lbl_period=1")
    assert shipped.returncode == 0 and precise.returncode == 0, shipped.stderr + precise.stderr
    floor = r"floor from 40 to 80 s at 2 m/s: ([\d.]+)-([\d.]+) cm"
    lo, hi = map(float, re.search(floor, shipped.stdout).groups())
    assert 35.0 < lo <= hi < 55.0
    lo, hi = map(float, re.search(floor, precise.stdout).groups())
    assert 1.0 < lo <= hi < 2.0
    assert "depth floor: 5.0 cm" in shipped.stdout
    bad = auvdock("floor", "--set", "lbl_noize=0.05")
    assert bad.returncode == 2 and "'lbl_noize'" in bad.stderr
    bad = auvdock("floor", "--set", "station=0")        # a switch, not a figure
    assert bad.returncode == 2 and "'station'" in bad.stderr
    bad = auvdock("floor", "--set", "lbl_period=0")
    assert bad.returncode == 2 and "lbl_period" in bad.stderr


@pytest.mark.scenario
def test_force_replaces_an_earlier_result_only_once_the_run_has_succeeded(built, tmp_path):
    """--force over a folder with a result and a failed run's leftovers: the new CSV and summary
    replace the old, and failed/ (superseded) goes; no staging folder is left beside it."""
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "summary.json").write_text('{"old": true}')
    (tmp_path / "out" / "failed").mkdir()
    proc = auvdock("run", "docking", "--ssp", str(built["docking"]), "--out", str(tmp_path / "out"),
                   "--force", "--stop-time", "2")
    assert proc.returncode == 0, proc.stderr
    assert "old" not in json.loads((tmp_path / "out" / "summary.json").read_text())
    assert not (tmp_path / "out" / "failed").exists()
    assert len(read_csv(tmp_path / "out" / "docking.csv")) == 21        # t = 0 and 20 steps of 0.1 s
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
