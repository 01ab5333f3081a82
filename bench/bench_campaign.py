"""Campaign throughput: runs per minute on a Dask LocalCluster, each row persisted as it finishes.

Run:  python bench/bench_campaign.py [--runs 24] [--workers 2] [--spec campaigns/paper.toml]

The campaign (the first ``--runs`` indices of the spec) is run twice in the same session,
on SSPs built once; the rows of the two must agree (wall time aside).  Start-up (cluster
start, the checks against the model descriptions) is included: it is what a user waits for.
"""
import argparse
from pathlib import Path
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--spec", default=str(ROOT / "campaigns" / "paper.toml"))
    args = ap.parse_args()
    from auvdock.campaign import load_spec, run_campaign
    from auvdock.safe_io import rows_equal
    from auvdock.scenarios import CAMPAIGN_SYSTEMS, SCENARIOS, build_all
    spec = load_spec(args.spec)
    with tempfile.TemporaryDirectory(prefix="bench_campaign_") as tmp:
        names = list(CAMPAIGN_SYSTEMS[spec.system].ssps)
        fmus = sorted({f for n in names for f in SCENARIOS[n].fmus})
        built = build_all(Path(tmp) / "build", fmus=fmus, scenarios=names)
        ssps = {n: built[n] for n in names}
        rates, rows = {}, {}
        for attempt in ("first", "second"):
            start = time.perf_counter()
            rows[attempt] = run_campaign(spec, Path(tmp) / attempt, ssps, runs=args.runs,
                                         workers=args.workers, progress=False)
            wall = time.perf_counter() - start
            rates[attempt] = 60.0 * args.runs / wall
            sim = sum(r["t_end"] for r in rows[attempt] if "t_end" in r)
            print(f"{attempt:>6}: {args.runs} runs in {wall:6.1f} s = {rates[attempt]:6.1f} runs/min "
                  f"({sim / wall:5.1f} simulated s per wall s, {args.workers} workers)")
    same = all(rows_equal(a, b, ("wall_time_s",)) for a, b in zip(rows["first"], rows["second"]))
    print(f"rows identical: {same and len(rows['first']) == len(rows['second'])}")


if __name__ == "__main__":
    main()
