"""A missed approach comes in again on gentler steering, through the FMUs.

The five runs of ``campaigns/envelope.toml`` (seed 10) that the first approach's steering
does not bring in within three attempts: all in the heavy, low-lift corner (added mass x1.1-1.2, lift
x0.81-0.94) in a 6-8 s swell, where the steer mode's poles drive the hull into a yaw limit
cycle at the fins' stall limits.  Each is flown twice, judged by the launcher: with the
shipped ``retry_steer_pole1..3`` and with them set to the first approach's poles.
"""
from pathlib import Path

import pytest

from auvdock.campaign import load_spec, run_indices
from auvdock_smc.parameters import DEFAULT_GAINS

pytestmark = pytest.mark.scenario

SPEC = Path(__file__).resolve().parents[1] / "campaigns" / "envelope.toml"
HARD = (178, 296, 828, 882, 997)


def _within_3(row):
    return bool(row["captured"]) and row["attempts"] <= 3


def test_gentler_go_around_captures_the_heavy_corner_within_three_attempts(built):
    spec = load_spec(SPEC)
    ssps = {n: str(built[n]) for n in ("docking", "homing-docking")}
    same = {f"controller.retry_steer_pole{k + 1}": p for k, p in enumerate(DEFAULT_GAINS.steer.poles)}
    # the gentler poles' own effect is measured without the terminal pursuit, which the
    # shipped autopilot flies too
    off = {"controller.pursuit_time": 0.0}
    results = {}
    for name, over in (("shipped", {}), ("gentle", off), ("same", {**same, **off})):
        rows = run_indices(spec, ssps, HARD, seed=10, overrides=over)
        assert all(r["error"] == "" for r in rows), [r["error"] for r in rows]
        results[name] = {r["index"]: r for r in rows}
    within = {name: sum(_within_3(r) for r in rows.values()) for name, rows in results.items()}
    # the first approaches are the same flights; only what follows a go-around differs
    for i in HARD:
        assert results["gentle"][i]["first_attempt_captured"] == results["same"][i]["first_attempt_captured"]
    # on the first approach's poles two of the five come in within three attempts; the
    # gentler poles bring in at least four, and at least two more than the first approach's
    # poles do
    assert within["gentle"] >= 4 and within["gentle"] - within["same"] >= 2, within
    # with the pursuit too, as shipped, at least four of the five (measured: four; the pursuit
    # alone, on the first approach's poles, also brings in four)
    assert within["shipped"] >= 4, within
