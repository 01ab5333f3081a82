"""An approach settled on the docking axis flies faster dive poles, through the FMUs.

A homing arrives on the docking axis with its errors small; what it then misses
by is the swell's residual, which the dive mode's sliding poles (-0.35 to -0.45
rad/s) leave largely in place at the swell's 0.8 rad/s.  On the approach the
dive mode slides on -0.5/-0.6/-0.7 instead (``approach_dive_*``).  Each run is
a homing start 40-60 m out in an 8 s, 0.5 m swell from any direction, flown
with the shipped approach gains and with them set to the dive mode's own;
judged by the launcher.
"""
import numpy as np
import pytest

from auvdock.campaign import load_spec, run_indices
from auvdock_smc.parameters import DEFAULT_GAINS

pytestmark = pytest.mark.scenario

SPEC = """
[campaign]
name = "approach"
system = "docking"
runs = 20
seed = 41

[inputs]
start = "homing"
heave_amplitude = 0.0
wave_amplitude = 0.5
wave_period = 8.0
wave_direction_deg = {uniform = [-180.0, 180.0]}
homing_distance = {uniform = [40.0, 60.0]}
homing_bearing_deg = {uniform = [150.0, 210.0]}
homing_heading_deg = {uniform = [-30.0, 30.0]}
"""


@pytest.fixture(scope="module")
def approach_runs(built, tmp_path_factory):
    path = tmp_path_factory.mktemp("approach") / "approach.toml"
    path.write_text(SPEC)
    spec = load_spec(path)
    d = DEFAULT_GAINS.dive
    same = {f"controller.approach_dive_pole{k + 1}": p for k, p in enumerate(d.poles)}
    same.update({f"controller.approach_dive_{a}": getattr(d, a) for a in ("lam", "r", "phi")})
    ssps = {"homing-docking": built["homing-docking"]}
    return {name: run_indices(spec, ssps, range(spec.runs), overrides=over)
            for name, over in (("approach", {}), ("same", same))}


def test_the_approach_gains_cut_the_swell_miss_of_a_homing(approach_runs):
    rows = approach_runs["approach"]
    assert not any(r["error"] for r in rows), [r["error"] for r in rows]
    assert all(r["first_attempt_captured"] for r in approach_runs["same"])
    assert all(r["first_attempt_captured"] for r in rows)
    fast = np.array([r["first_nose_miss"] for r in rows], float)
    same = np.array([r["first_nose_miss"] for r in approach_runs["same"]], float)
    # measured on these 20: median 1.7 against 2.4 cm, better in 15 of 20 (the campaign's
    # figures are in docs/design/tuning-rationale.md)
    assert np.median(fast) <= 0.85 * np.median(same), (fast, same)
    assert np.sum(fast < same) >= 12, (fast, same)
    assert np.all(fast <= 0.05)                     # paper-grade, every one
