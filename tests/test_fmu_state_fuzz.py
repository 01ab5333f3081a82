"""Random mutations of valid states of every FMU, through fmpy on the built FMUs: no code runs, no
call returns fmi2Fatal, nothing crashes, and the valid state still restores exactly.

Each FMU's mutations run in a process of their own (``bench/bench_state_fuzz.py``; a crash
would end it, not the test session).  The suite runs MUTATIONS per FMU; the bench runs 10,000
(``python bench/bench_state_fuzz.py``), measured in the docs.
"""
import json
from pathlib import Path
import subprocess
import sys

import pytest

pytestmark = pytest.mark.fmu

BENCH = Path(__file__).resolve().parents[1] / "bench" / "bench_state_fuzz.py"
MUTATIONS = 500
FMUS = ("AuvPlant", "SmcController", "PidController", "Launcher", "Navigation")


@pytest.mark.parametrize("fmu", FMUS)
def test_random_mutations_of_a_valid_state_never_run_code_give_fatal_or_crash(built, tmp_path, fmu):
    out = tmp_path / "summary.json"
    proc = subprocess.run([sys.executable, str(BENCH), "--fmu", fmu, "--mutations", str(MUTATIONS),
                           "--build", str(Path(built[fmu]).parent), "--seed", "7", "--json", str(out)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode in (0, 1), proc.stderr[-2000:]          # not killed by a signal
    (summary,) = json.loads(out.read_text())
    assert summary["mutations"] == MUTATIONS
    assert summary["fatal"] == 0 and not summary["code_ran"], summary
    assert summary["problems"] == [], summary["problems"]
    assert proc.returncode == 0
    counts = summary["counts"]
    # every kind of mutation was tried, and the refused ones each gave a reason
    assert len(counts) == 12 and all(sum(row.values()) > 0 for row in counts.values())
    refused = sum(row["refused"] for row in counts.values())
    assert refused >= MUTATIONS // 2, counts
    # a refused state is answered at the next step with fmi2Discard, as a bad value is
    assert all(row["step_discard"] >= row["refused"] for row in counts.values()), counts
    # keys in another order are the same state
    assert counts["reorder"]["refused"] == 0 and counts["reorder"]["taken"] > 0
