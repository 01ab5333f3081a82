"""Bad input to the command line, case by case: exit 2, one line naming the input, nothing changed.

Every case runs ``auvdock`` with an output folder that already holds a good result (given
``--force``, so that the refusal is the input's, not the folder's) or that does not exist;
afterwards the folder, and the folder around it, must be byte for byte as before.  The
cases run in this process through :func:`auvdock.cli.main` (argparse exits 2 by
SystemExit); a few run as separate processes, as a user runs them.
"""
import shutil
import subprocess
import sys
import zipfile

import pytest

from auvdock.cli import main

BASE = '[campaign]\nsystem = "docking"\nruns = 2\n[inputs]\nstart = "docking"\nstop_time = 1.0\n'


def spec(extra="", base=BASE):
    """A spec's text: BASE with ``extra`` lines added to its end (in [inputs] unless they open a table)."""
    return base + extra + "\n"


def replace_in(text, old, new):
    assert old in text
    return text.replace(old, new)


# (case, argv template, the text that names the input in the message, spec text or None)
# SPEC, OUT, BUILD, SSP, CAMPAIGN are filled in per case
SPEC_CASES = [
    ("misspelt [campaign] key", spec(base=replace_in(BASE, "runs = 2", "rnus = 3")),
     "'rnus'; did you mean 'runs'"),
    ("misspelt table", spec('[overides]\n"controller.u_dock" = 2.0'), "'overides'; did you mean 'overrides'"),
    ("misspelt input", spec("heave_perod = 7.0"), "'heave_perod'; did you mean 'heave_period'"),
    ("runs = 0", spec(base=replace_in(BASE, "runs = 2", "runs = 0")), "runs: 0"),
    ("runs = -5", spec(base=replace_in(BASE, "runs = 2", "runs = -5")), "runs: -5"),
    ("runs = 2.7", spec(base=replace_in(BASE, "runs = 2", "runs = 2.7")), "runs: 2.7"),
    ("runs = 10^8", spec(base=replace_in(BASE, "runs = 2", "runs = 100000000")), "runs: 100000000"),
    ("runs = true", spec(base=replace_in(BASE, "runs = 2", "runs = true")), "runs: True"),
    ("seed = -1", spec(base=replace_in(BASE, "runs = 2", "runs = 2\nseed = -1")), "seed: -1"),
    ("unknown system", spec(base=replace_in(BASE, '"docking"\nruns', '"dockin"\nruns')),
     "'dockin'; did you mean 'docking'"),
    ("no system", spec(base=replace_in(BASE, 'system = "docking"\n', "")), "needs 'system'"),
    ("uniform not ordered", spec("heave_phase_deg = {uniform = [5.0, -5.0]}"), "heave_phase_deg uniform"),
    ("uniform with nan", spec("heave_phase_deg = {uniform = [nan, 5.0]}"), "heave_phase_deg uniform: nan"),
    ("uniform with inf", spec("current_speed = {uniform = [0.1, inf]}"), "current_speed uniform: inf"),
    ("uniform of one number", spec("current_speed = {uniform = [0.1]}"), "current_speed uniform"),
    ("normal with a negative std", spec("start_speed = {normal = [2.0, -0.1]}"), "start_speed normal"),
    ("clip not ordered", spec("start_speed = {normal = [2.0, 0.1], clip = [2.5, 1.5]}"), "start_speed clip"),
    ("empty choice", spec("current_speed = {choice = []}"), "current_speed choice"),
    ("ref to a later input", spec('drift_speed = {ref = "current_speed"}\ncurrent_speed = 0.1'),
     "ref 'current_speed'"),
    ("misspelt distribution", spec("heave_phase_deg = {unifrom = [1.0, 5.0]}"),
     "'unifrom'; did you mean 'uniform'"),
    ("misspelt option", spec("start_speed = {normal = [2.0, 0.1], clp = [1.5, 2.5]}"),
     "'clp'; did you mean 'clip'"),
    ("a word the input has not", spec('navigation = "sensor"'), "'sensor'; did you mean 'sensors'"),
    ("a word for a number", spec('heave_period = "seven"'), "heave_period: 'seven'"),
    ("an infinite constant", spec("heave_amplitude = inf"), "heave_amplitude: inf"),
    ("not TOML", "[campaign\nsystem = docking\n", "not valid TOML"),
    ("override of an unknown component", spec('[overrides]\n"contrller.u_dock" = 2.0'),
     "'contrller'; did you mean 'controller'"),
    ("override of an unknown variable", spec('[overrides]\n"controller.u_dok" = 2.0'),
     "'u_dok'; did you mean 'u_dock'"),
    ("override above its maximum", spec('[overrides]\n"controller.u_dock" = 5.0'),
     "controller.u_dock = 5.0 is above"),
    ("override of a Boolean by 1", spec('[overrides]\n"controller.follow_flow" = 1'),
     "controller.follow_flow is a Boolean"),
    ("override of an Integer by 1.5", spec('[overrides]\n"plant.coefficient_set" = 1.5'),
     "plant.coefficient_set is an Integer"),
    ("override of an output", spec('[overrides]\n"plant.X" = 1.0'), "plant.X is output"),
    ("override of a Real by a word", spec('[overrides]\n"controller.u_dock" = "fast"'), "controller.u_dock"),
    ("override without an instance", spec('[overrides]\nu_dock = 2.0'), "'u_dock': expected"),
    ("override of a component the runs lack", spec('[overrides]\n"navigation.seed" = 3'), "'navigation'"),
]

CAMPAIGN_ARGS = ["campaign", "SPEC", "--out", "OUT", "--force", "--build", "BUILD"]
RUN_ARGS = ["run", "docking", "--ssp", "SSP", "--out", "OUT", "--force"]
CLI_CASES = [
    ("--workers 0", [*CAMPAIGN_ARGS, "--workers", "0"], "--workers: '0'"),
    ("--workers two", [*CAMPAIGN_ARGS, "--workers", "two"], "--workers: 'two'"),
    ("--seed -1", [*CAMPAIGN_ARGS, "--seed", "-1"], "--seed: '-1'"),
    ("--runs 0", [*CAMPAIGN_ARGS, "--runs", "0"], "--runs: '0'"),
    ("--runs 2000000", [*CAMPAIGN_ARGS, "--runs", "2000000"], "--runs: '2000000'"),
    ("campaign --set Boolean 3", [*CAMPAIGN_ARGS, "--set", "controller.follow_flow=3"],
     "controller.follow_flow is a Boolean"),
    ("campaign --set Integer 1.9", [*CAMPAIGN_ARGS, "--set", "plant.coefficient_set=1.9"],
     "plant.coefficient_set is an Integer"),
    ("campaign --set Real true", [*CAMPAIGN_ARGS, "--set", "controller.u_dock=true"],
     "controller.u_dock is a Real"),
    ("--set without a value", [*CAMPAIGN_ARGS, "--set", "controller.u_dock"], "--set 'controller.u_dock'"),
    ("a campaign folder not empty", ["campaign", "SPEC", "--out", "OUT", "--build", "BUILD"],
     "not empty; give --force"),
    ("missing spec", ["campaign", "OUT/nosuch.toml", "--out", "OUT", "--force", "--build", "BUILD"],
     "nosuch.toml"),
    ("--resume of a folder that is no campaign", ["campaign", "--resume", "OUT"], "not a campaign folder"),
    ("rerun of a missing folder", ["campaign", "rerun", "OUT/nosuch", "3", "--out", "OUT", "--force"],
     "nosuch: no such campaign folder"),
    ("rerun with a word for the index", ["campaign", "rerun", "CAMPAIGN", "x", "--out", "OUT", "--force"],
     "INDEX 'x'"),
    ("rerun of a run the campaign has not",
     ["campaign", "rerun", "CAMPAIGN", "99", "--out", "OUT", "--force"],
     "INDEX 99"),
    ("run --ssp not a zip", ["run", "docking", "--ssp", "BAD_SSP", "--out", "OUT", "--force"],
     "not_a_zip.ssp"),
    ("run --ssp truncated", ["run", "docking", "--ssp", "CUT_SSP", "--out", "OUT", "--force"],
     "truncated.ssp"),
    ("run --ssp with a corrupt FMU", ["run", "docking", "--ssp", "BAD_FMU_SSP", "--out", "OUT", "--force"],
     "Launcher.fmu is not a readable FMU"),
    ("run --ssp missing", ["run", "docking", "--ssp", "OUT/nosuch.ssp", "--out", "OUT", "--force"],
     "nosuch.ssp: no such file"),
    ("run --current 3", [*RUN_ARGS, "--current", "3"], "--current 3"),
    ("run --current off docking",
     ["run", "turning-circle", "--ssp", "TC_SSP", "--out", "OUT", "--force", "--current", "0.1"],
     "--current 0.1"),
    ("run --step -1", [*RUN_ARGS, "--step", "-1"], "--step: '-1'"),
    ("run --stop-time off the grid", [*RUN_ARGS, "--stop-time", "1.05"], "--stop-time/--step"),
    ("run --set Boolean maybe", [*RUN_ARGS, "--set", "controller.follow_flow=maybe"],
     "controller.follow_flow is a Boolean"),
    ("run --set Integer 1.9", [*RUN_ARGS, "--set", "plant.coefficient_set=1.9"],
     "plant.coefficient_set is an Integer"),
    ("run --set Real true", [*RUN_ARGS, "--set", "plant.delta_r_cmd=true"], "plant.delta_r_cmd is a Real"),
    ("run --set unknown variable", [*RUN_ARGS, "--set", "plant.nosuch=1"], "'nosuch'"),
    ("run --set Real nan", [*RUN_ARGS, "--set", "plant.delta_r_cmd=nan"], "plant.delta_r_cmd is a Real"),
    ("run into a folder not empty", ["run", "docking", "--ssp", "SSP", "--out", "OUT"],
     "not empty; give --force"),
    ("validate a file that is no FMU", ["validate", "BAD_SSP"], "not_a_zip.ssp: not a readable FMU"),
    ("validate a missing file", ["validate", "OUT/nosuch.fmu"], "nosuch.fmu: no such file"),
    ("analyse --set unknown mode", ["analyse", "--set", "nosuch.x=1"], "'nosuch'"),
    ("analyse --set unknown gain", ["analyse", "--set", "dive.lamx=1"], "'lamx'; did you mean 'lam'"),
    ("analyse --set poles of the wrong count", ["analyse", "--set", "dive.poles=-0.3,-0.4"],
     "dive.poles: takes 3"),
    ("analyse --step -1", ["analyse", "--step", "-1"], "--step: '-1'"),
    ("analyse --step nan", ["analyse", "--step", "nan"], "--step: 'nan'"),
    ("analyse --uncertainty -1", ["analyse", "--uncertainty", "-1"], "--uncertainty: '-1'"),
    ("identify --seed -1", ["identify", "--out", "OUT/x.py", "--seed", "-1"], "--seed: '-1'"),
]


@pytest.fixture(scope="module")
def files(built, tmp_path_factory):
    """The bad archives, a small finished campaign, and the built SSPs."""
    from auvdock.campaign import load_spec, run_campaign
    root = tmp_path_factory.mktemp("bad_files")
    bad = root / "not_a_zip.ssp"
    bad.write_text("not a zip")
    cut = root / "truncated.ssp"
    cut.write_bytes(built["docking"].read_bytes()[:100_000])
    bad_fmu = root / "corrupt_fmu.ssp"
    with zipfile.ZipFile(built["docking"]) as src, zipfile.ZipFile(bad_fmu, "w") as dst:
        for info in src.infolist():
            data = b"garbage" if info.filename == "resources/Launcher.fmu" else src.read(info)
            dst.writestr(info, data)
    (root / "campaign.toml").write_text(spec())
    campaign = root / "campaign"
    run_campaign(load_spec(root / "campaign.toml"), campaign, {"docking": built["docking"]}, runs=1,
                 progress=False)
    return {"BAD_SSP": str(bad), "CUT_SSP": str(cut), "BAD_FMU_SSP": str(bad_fmu),
            "SSP": str(built["docking"]),
            "TC_SSP": str(built["turning-circle"]), "BUILD": str(built["docking"].parent),
            "CAMPAIGN": str(campaign)}


def snapshot(folder):
    """Every file under ``folder`` with its bytes, and every folder, relative to ``folder``."""
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


def run_case(argv, text, tmp_path, capsys, files, spec_text=None):
    """Run one case; check exit 2, one line on stderr naming ``text``, and nothing changed."""
    area = tmp_path / "area"
    out = area / "out"
    out.mkdir(parents=True)
    (out / "summary.json").write_text('{"captured": true}')      # a good earlier result
    (out / "docking.csv").write_text("time\n0.0\n")
    spec_file = area / "spec.toml"
    spec_file.write_text(spec_text or spec())
    subs = {**files, "SPEC": str(spec_file), "OUT": str(out)}
    args = [a.replace(a.split("/")[0], subs[a.split("/")[0]], 1) if a.split("/")[0] in subs else a
            for a in argv]
    before = snapshot(area)
    try:
        status = main(args)
    except SystemExit as exc:       # argparse
        status = exc.code
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert status == 2, captured.err
    assert len(lines) == 1 and lines[0].startswith("error:") and "Traceback" not in captured.err, captured.err
    assert text in lines[0], lines[0]
    assert snapshot(area) == before


@pytest.mark.scenario
@pytest.mark.parametrize("case, spec_text, text", SPEC_CASES, ids=[c[0] for c in SPEC_CASES])
def test_a_bad_spec_exits_2_naming_the_key_and_changes_nothing(case, spec_text, text, tmp_path, capsys,
                                                               files):
    run_case(CAMPAIGN_ARGS, text, tmp_path, capsys, files, spec_text)


@pytest.mark.scenario
@pytest.mark.parametrize("case, argv, text", CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_a_bad_option_exits_2_naming_it_and_changes_nothing(case, argv, text, tmp_path, capsys, files):
    run_case(argv, text, tmp_path, capsys, files)


@pytest.mark.unit
def test_there_are_at_least_forty_cases():
    assert len(SPEC_CASES) + len(CLI_CASES) >= 40


@pytest.mark.scenario
def test_a_fresh_output_folder_is_not_made_by_a_refused_command(files, tmp_path, capsys):
    out = tmp_path / "new"
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(spec('[overrides]\n"controller.u_dock" = 5.0'))
    assert main(["campaign", str(spec_file), "--out", str(out), "--build", files["BUILD"]]) == 2
    assert main(["run", "docking", "--ssp", files["SSP"], "--out", str(out), "--set", "plant.nosuch=1"]) == 2
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml"]
    capsys.readouterr()


@pytest.mark.scenario
@pytest.mark.parametrize("argv, text", [
    (["run", "docking", "--ssp", "BAD_SSP", "--out", "OUT"], "not_a_zip.ssp"),
    (["campaign", "SPEC", "--out", "OUT", "--workers", "0"], "--workers"),
    (["validate", "BAD_SSP"], "not a readable FMU")])
def test_as_a_separate_process_the_error_is_one_line_and_exit_2(argv, text, files, tmp_path):
    subs = {**files, "SPEC": str(tmp_path / "spec.toml"), "OUT": str(tmp_path / "out")}
    (tmp_path / "spec.toml").write_text(spec())
    proc = subprocess.run([sys.executable, "-m", "auvdock", *(subs.get(a, a) for a in argv)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and text in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "out").exists()
    shutil.rmtree(tmp_path / "spec.toml", ignore_errors=True)
