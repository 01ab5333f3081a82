"""The lane-change figures follow the autopilot that flew: the SMC's sliding variables only
where a sliding-mode controller recorded them, so the PID/ILOS lane change plots too."""
import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.scenario

PNG = b"\x89PNG\r\n\x1a\n"


def test_run_lane_change_with_the_pid_plots_its_flight_and_exits_0(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "auvdock", "run", "lane-change", "--controller", "pid",
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for png in ("errors.png", "inputs.png"):
        data = (tmp_path / png).read_bytes()
        assert data[:8] == PNG and len(data) > 10_000, png
    # the PID has no sliding variables: no figure of them
    assert not (tmp_path / "sliding_surfaces.png").exists()
    assert not (tmp_path / "dive_sliding_plane.png").exists()
    summary = json.loads((tmp_path / "summary.json").read_text())
    # the steps of 2 m in Y and Z were flown: held to an eighth of the step after 40 s (a
    # check that the figures show a lane change, not a measure of the autopilot's accuracy)
    assert summary["max_abs_e_Y_after_40s"] < 0.25 and summary["max_abs_e_Z_after_40s"] < 0.25


def test_the_sliding_mode_lane_change_keeps_its_sliding_figures(built, tmp_path):
    from auvdock.master import SimulationSettings, simulate
    from auvdock.plots import plot_lane_change
    from auvdock.ssp import read_ssp
    res = simulate(read_ssp(built["lane-change"]), SimulationSettings(stop_time=5.0))
    files = plot_lane_change(res, tmp_path, {"u": 2.0, "Y": 2.0, "Z": 12.0})
    assert [f.name for f in files] == ["errors.png", "inputs.png", "sliding_surfaces.png",
                                       "dive_sliding_plane.png"]
    assert all(f.read_bytes()[:8] == PNG for f in files)
