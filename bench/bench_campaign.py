"""Campaign throughput: runs per minute on 2 workers, local process pool against a Dask LocalCluster.

Run:  python bench/bench_campaign.py [--runs 24] [--workers 2] [--spec campaigns/paper.toml]

Both runners do the same tasks (the first ``--runs`` indices of the spec) in
the same session, on SSPs built once; the rows must agree, and the ratio of
their rates is printed.  Start-up (pool spawn, cluster start) is included:
it is what a user waits for.
"""
import argparse
import os
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--spec", default=str(ROOT / "campaigns" / "paper.toml"))
    args = ap.parse_args()
    from auvdock.campaign import load_spec, run_campaign
    from auvdock.scenarios import CAMPAIGN_SYSTEMS, build_all
    spec = load_spec(args.spec)
    with tempfile.TemporaryDirectory(prefix="bench_campaign_") as tmp:
        names = list(CAMPAIGN_SYSTEMS[spec.system].ssps)
        built = build_all(Path(tmp) / "build", fmus=["AuvPlant", "SmcController", "Launcher"], scenarios=names)
        ssps = {n: built[n] for n in names}
        rates, rows = {}, {}
        for runner, kw in (("process pool", {}), ("dask LocalCluster", {"dask": True})):
            start = time.perf_counter()
            rows[runner] = run_campaign(spec, Path(tmp) / runner.replace(" ", "_"), ssps, runs=args.runs,
                                        workers=args.workers, progress=False, **kw)
            wall = time.perf_counter() - start
            rates[runner] = 60.0 * args.runs / wall
            sim = sum(r["t_end"] for r in rows[runner] if "t_end" in r)
            print(f"{runner:>18}: {args.runs} runs in {wall:6.1f} s = {rates[runner]:6.1f} runs/min "
                  f"({sim / wall:5.1f} simulated s per wall s, {args.workers} workers)")
    strip = lambda rs: [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rs]  # noqa: E731
    print(f"rows identical: {strip(rows['process pool']) == strip(rows['dask LocalCluster'])}")
    print(f"dask / pool rate ratio: {rates['dask LocalCluster'] / rates['process pool']:.2f}")
    os._exit(0)


if __name__ == "__main__":
    main()
