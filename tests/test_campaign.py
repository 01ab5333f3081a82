"""Campaigns: specs, sampling, the local pool against Dask, the outputs, and the rerun of one run."""
import json
import math

import numpy as np
import pytest

from auvdock.campaign import draw, load_spec, read_runs, rerun, run_campaign, wilson_interval

SPEC = """
[campaign]
name = "small"
system = "docking"
runs = 3
seed = 7

[inputs]
start = {choice = ["docking"]}
heave_phase_deg = {uniform = [-180.0, 180.0]}
current_speed = {uniform = [0.1, 0.2]}
current_direction_deg = -90.0
current_down = {ref = "current_speed", factor = -1.0}
drift_speed = {ref = "current_speed"}
drift_direction_deg = 90.0
start_heading_deg = {normal = [0.0, 3.0], clip = [-5.0, 5.0]}
stop_time = 12.0
"""


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "small.toml"
    path.write_text(SPEC)
    return load_spec(path)


@pytest.fixture(scope="module")
def ssps(built):
    return {"docking": built["docking"], "homing-docking": built["homing-docking"]}


@pytest.fixture(scope="module")
def local_run(spec, ssps, tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    return out, run_campaign(spec, out, ssps, workers=2, progress=False)


def _comparable(row):
    # NaN (a figure a run without capture has not) as None, so that equal rows compare equal
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()
            if k != "wall_time_s"}


@pytest.mark.unit
def test_draws_are_reproducible_per_index_and_follow_the_spec(spec):
    a = [draw(spec.inputs, 7, i) for i in range(200)]
    assert draw(spec.inputs, 7, 5) == a[5] and draw(spec.inputs, 8, 5) != a[5]
    cur = np.array([r["current_speed"] for r in a])
    assert cur.min() >= 0.1 and cur.max() <= 0.2
    assert all(r["current_down"] == -r["current_speed"] and r["drift_speed"] == r["current_speed"]
               for r in a)
    heading = np.array([r["start_heading_deg"] for r in a])
    assert np.abs(heading).max() <= 5.0 and 2.0 < heading.std() < 3.5   # clipped N(0, 3)


@pytest.mark.unit
def test_bad_spec_names_the_input(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[campaign]\nsystem = "docking"\n[inputs]\ncurrent_speed = {uniform = [1.0]}\n')
    with pytest.raises(ValueError, match="current_speed uniform"):
        load_spec(path)
    path.write_text('[campaign]\nsystem = "docking"\n[inputs]\ndrift_speed = {ref = "current_speed"}\n')
    with pytest.raises(ValueError, match="ref 'current_speed'"):
        load_spec(path)


@pytest.mark.unit
def test_wilson_interval():
    # closed form for k = n: [n / (n + z^2), 1]
    lo, hi = wilson_interval(100, 100)
    assert hi == 1.0 and lo == pytest.approx(100 / (100 + 1.959963984540054 ** 2), rel=1e-12)
    lo, hi = wilson_interval(50, 100)
    assert (lo + hi) / 2 == pytest.approx(0.5) and 0.09 < hi - lo < 0.2


@pytest.mark.scenario
def test_local_pool_writes_the_outputs_and_judges_by_the_launcher(local_run):
    out, rows = local_run
    assert [r["index"] for r in rows] == [0, 1, 2] and not any(r["error"] for r in rows)
    stored = read_runs(out)
    assert [_comparable(a) for a in stored] == [_comparable(b) for b in rows]
    summary = json.loads((out / "summary.json").read_text())
    k = sum(r["first_attempt_captured"] for r in rows)
    assert summary["rates"]["first_attempt_captured"]["count"] == k
    assert (summary["rates"]["first_attempt_captured"]["wilson95"]
            == pytest.approx(list(wilson_interval(k, 3))))
    for f in ("envelope.png", "failures.csv", "spec.toml"):
        assert (out / f).stat().st_size > 0
    for r in rows:
        # a captured run ended 1 s after the launcher reported the capture, not at the stop
        # time: the crossing is judged from the samples either side of it, and the flag is
        # an output of the step after (two 0.1 s steps at most)
        if r["captured"]:
            assert 1.0 <= r["t_end"] - r["capture_time"] <= 1.2 + 1e-9
            assert 0.0 <= r["nose_miss"] <= 0.5 and r["hull_angle"] <= math.atan(0.375)


@pytest.mark.scenario
def test_dask_local_cluster_gives_identical_rows(local_run, spec, ssps, tmp_path):
    _, rows = local_run
    dask_rows = run_campaign(spec, tmp_path, ssps, workers=2, dask=True, progress=False)
    assert [_comparable(r) for r in dask_rows] == [_comparable(r) for r in rows]


@pytest.mark.scenario
def test_rerun_reproduces_its_row(local_run, tmp_path):
    out, rows = local_run
    row, stored = rerun(out, 1, tmp_path)
    assert _comparable({k: v for k, v in row.items() if k != "figures"}) == _comparable(stored)
    assert (tmp_path / "run_1.csv").stat().st_size > 0 and (tmp_path / "docking_3d.png").exists()


@pytest.mark.scenario
def test_a_failing_run_is_recorded_and_the_campaign_goes_on(spec, ssps, tmp_path):
    spec.inputs = dict(spec.inputs, scale_thrust=5.0)       # above the plant's declared maximum 2.0
    rows = run_campaign(spec, tmp_path, ssps, runs=2, workers=1, progress=False)
    assert len(rows) == 2 and all("scale_thrust" in r["error"] for r in rows)
    assert json.loads((tmp_path / "summary.json").read_text())["rates"]["errors"]["count"] == 2


@pytest.mark.scenario
def test_command_line_campaign_and_rerun(built, tmp_path, capsys):
    from auvdock.cli import main
    spec = tmp_path / "small.toml"
    spec.write_text(SPEC)
    build = str(built["docking"].parent)
    assert main(["campaign", str(spec), "--out", str(tmp_path / "c"), "--runs", "2", "--workers", "1",
                 "--build", build]) == 0
    assert "first_attempt_captured" in capsys.readouterr().out
    assert len(read_runs(tmp_path / "c")) == 2
    # exit status 0 only if the rerun reproduces the stored row
    assert main(["campaign", "rerun", str(tmp_path / "c"), "0", "--out", str(tmp_path / "r")]) == 0
    # a shipped campaign (docs/campaigns) no longer has the build it recorded: --build stands in
    for record in ("summary.json", "campaign.json"):
        meta = json.loads((tmp_path / "c" / record).read_text())
        meta["ssps"] = "built by auvdock build"
        (tmp_path / "c" / record).write_text(json.dumps(meta))
    with pytest.raises(FileNotFoundError, match="SSPs"):
        rerun(tmp_path / "c", 1, tmp_path / "r1")
    assert main(["campaign", "rerun", str(tmp_path / "c"), "1", "--out", str(tmp_path / "r1"),
                 "--build", build]) == 0
    # nor its rows (docs/campaigns keeps summaries): the run is drawn again from its spec and index
    rows = read_runs(tmp_path / "c")
    (tmp_path / "c" / "runs.parquet").unlink()
    capsys.readouterr()
    assert main(["campaign", "rerun", str(tmp_path / "c"), "1", "--out", str(tmp_path / "r2"),
                 "--build", build]) == 0
    assert "keeps no row of run 1" in capsys.readouterr().err
    again = json.loads((tmp_path / "r2" / "row.json").read_text())
    assert again["nose_miss"] == rows[1]["nose_miss"]
    assert main(["campaign", "rerun", str(tmp_path / "c"), "2", "--out", str(tmp_path / "r3"),
                 "--build", build]) == 2       # 2 runs: 0 and 1


@pytest.mark.scenario
def test_command_line_set_reaches_every_run_and_its_rerun(built, local_run, tmp_path):
    """``--set`` overrides a parameter in every run and is written into the stored spec, so
    that ``campaign rerun`` flies the same plant: here Hall and Anstee's REMUS, whose higher
    drag changes the approach (the same draw as the default plant's run lands elsewhere)."""
    import tomllib

    from auvdock.cli import main
    spec = tmp_path / "small.toml"
    spec.write_text(SPEC + '\n[overrides]\n"plant.coefficient_set" = 1\n')
    out = tmp_path / "c"
    assert main(["campaign", str(spec), "--out", str(out), "--runs", "1", "--workers", "1",
                 "--build", str(built["docking"].parent), "--set", "plant.coefficient_set=2"]) == 0
    stored = tomllib.loads((out / "spec.toml").read_text())
    assert stored["overrides"] == {"plant.coefficient_set": 2}    # --set wins over the spec's own
    row, default_row = read_runs(out)[0], local_run[1][0]
    assert row["captured"] and abs(row["nose_miss"] - default_row["nose_miss"]) > 1e-4
    assert main(["campaign", "rerun", str(out), "0", "--out", str(tmp_path / "r")]) == 0


@pytest.mark.scenario
def test_both_controllers_side_by_side(built, tmp_path, capsys):
    """``--controller both``: the same draws flown by the SMC and by the PID, each judged by
    the station, and a comparison table and heatmaps beside them."""
    from auvdock.cli import main
    spec = tmp_path / "small.toml"
    spec.write_text(SPEC)
    assert main(["campaign", str(spec), "--out", str(tmp_path / "c"), "--runs", "2", "--workers", "1",
                 "--build", str(built["docking"].parent), "--controller", "both"]) == 0
    smc, pid = read_runs(tmp_path / "c" / "smc"), read_runs(tmp_path / "c" / "pid")
    assert [r["controller"] for r in smc] == ["smc"] * 2 and [r["controller"] for r in pid] == ["pid"] * 2
    # the same sampled conditions, different autopilots: different misses
    for a, b in zip(smc, pid):
        assert a["heave_phase_deg"] == b["heave_phase_deg"] and a["current_speed"] == b["current_speed"]
        assert a["captured"] and b["captured"] and a["nose_miss"] != b["nose_miss"]
    table = (tmp_path / "c" / "comparison.md").read_text()
    assert "| first attempt captured |" in table and "smc" in table and "pid" in table
    assert (tmp_path / "c" / "comparison.png").stat().st_size > 10_000


@pytest.mark.unit
@pytest.mark.parametrize("navigation, controller, wave, told", [
    ("sensors", "smc", 0.5, True), ("sensors", "pid", 0.5, True), ("sensors", "smc", 0.0, False),
    ("perfect", "smc", 0.5, False)])
def test_a_navigated_run_in_a_swell_is_told_its_sea_state(navigation, controller, wave, told):
    """On the sensors in a swell the navigation gets the swell's period and direction (a
    sea-state report, as the heave's period), and the SMC then feeds the water's rate forward;
    the PID never does (a disturbance to its loops), and the truth feed is left as it was."""
    from auvdock.scenarios import CAMPAIGN_SYSTEMS
    sample = {"start": "homing", "navigation": navigation, "controller": controller,
              "wave_amplitude": wave, "wave_period": 7.5, "wave_direction_deg": -120.0}
    over = CAMPAIGN_SYSTEMS["docking"].configure(sample).overrides
    assert ("navigation.wave_period" in over) == told
    if told:
        assert over["navigation.wave_period"] == over["launcher.wave_period"] == 7.5
        assert over["navigation.wave_direction"] == pytest.approx(math.radians(240.0))
    assert over.get("controller.follow_flow", False) == (told and controller == "smc")


@pytest.mark.unit
@pytest.mark.parametrize("start, wave, prior", [("docking", 0.5, True), ("homing", 0.5, False),
                                                ("docking", 0.0, False)])
def test_a_docking_start_on_the_sensors_has_the_swell_a_homing_leaves(start, wave, prior):
    """A docking start stands for a homing's end: on the sensors in a swell its navigation
    starts from the mean water velocity the run's current has (the launcher's), within the
    2 cm/s prior.  A homing start finds it on the way, and without a swell there is none."""
    from auvdock.scenarios import CAMPAIGN_SYSTEMS
    sample = {"start": start, "navigation": "sensors", "wave_amplitude": wave, "wave_period": 7.5,
              "current_speed": 0.2, "current_direction_deg": 30.0, "current_down": -0.05}
    over = CAMPAIGN_SYSTEMS["docking"].configure(sample).overrides
    assert ("navigation.water_prior" in over) == prior
    if prior:
        assert over["navigation.water_prior"] == pytest.approx(0.02)
        mean = [over[f"navigation.water_mean_{a}"] for a in "xyz"]
        assert mean == pytest.approx([over["launcher.current_north"], over["launcher.current_east"],
                                      over["launcher.current_down"]])
        assert mean[0] == pytest.approx(0.2 * math.cos(math.radians(30.0)))


@pytest.mark.unit
def test_every_shipped_spec_passes_the_schema():
    """campaigns/*.toml and the specs stored beside the shipped results (docs/campaigns), which
    campaign rerun reads back."""
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    paths = sorted(root.glob("campaigns/*.toml")) + sorted(root.glob("docs/campaigns/*/spec.toml"))
    assert len(paths) >= 10
    for path in paths:
        assert load_spec(path).system == "docking"


@pytest.mark.scenario
def test_a_million_runs_are_drawn_a_few_at_a_time(spec, ssps, tmp_path):
    """The runner takes tasks from a generator as workers free up: when the first row of a
    10^6-run campaign is in, no more than two tasks per worker (and the one replacing the
    finished) have been made."""
    from auvdock.campaign import campaign_tasks, run_on_dask

    class Enough(Exception):
        pass

    made = []

    def counted():
        paths = {k: str(v) for k, v in ssps.items()}
        for task in campaign_tasks(spec, paths, range(10 ** 6), spec.seed, tmp_path):
            made.append(task["index"])
            yield task

    def first_row(row):
        raise Enough

    with pytest.raises(Enough):
        run_on_dask(counted(), 1, first_row, scratch=tmp_path / "dask")
    assert 1 <= len(made) <= 2 * 1 + 1
