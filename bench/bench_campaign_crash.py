"""kill -9 of a running campaign at random moments: what each trial keeps, and what --resume makes of it.

Run:  python bench/bench_campaign_crash.py [--trials 20] [--runs 40] [--workers 2] [--seed 0]

One uninterrupted campaign gives the reference rows.  Each trial starts ``auvdock campaign``
as a separate process, kills it with SIGKILL after a random number of finished rows
(0 .. runs - 1) and a further random 0-1 s, and then checks that

* the worker processes are gone within 2 s (they watch their parent);
* every row in the folder's row log is the reference's (wall time aside);
* ``auvdock campaign --resume`` exits 0 and the table equals the reference, row for row.

The campaign is tests/test_campaign_crash.py's (a docking start flown for 1 s) with
``--runs`` runs.
"""
import argparse
from pathlib import Path
import sys
import tempfile
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    from test_campaign_crash import (
        IGNORED,
        SPEC,
        children,
        gone_within,
        resume,
        rows_logged,
        start,
        wait_for_rows,
    )

    from auvdock.campaign import load_spec, read_runs, run_campaign
    from auvdock.safe_io import rows_equal
    from auvdock.scenarios import build_all
    rng = np.random.default_rng(args.seed)
    with tempfile.TemporaryDirectory(prefix="bench_crash_") as tmp:
        tmp = Path(tmp)
        build = tmp / "build"
        build_all(build, fmus=["AuvPlant", "SmcController", "Launcher"], scenarios=["docking"])
        spec_path = tmp / "crash.toml"
        spec_path.write_text(SPEC.replace("runs = 12", f"runs = {args.runs}"))
        t0 = time.perf_counter()
        reference = {r["index"]: r for r in run_campaign(load_spec(spec_path), tmp / "reference",
                                                         {"docking": build / "docking.ssp"},
                                                         workers=args.workers, progress=False)}
        print(f"reference: {args.runs} runs in {time.perf_counter() - t0:.1f} s, "
              f"{sum(bool(r['error']) for r in reference.values())} errored")
        print("| trial | rows when killed | rows kept, as the reference's | workers gone in 2 s "
              "| resume exit | rows after resume, as the reference's | resume time [s] |")
        print("|---|---|---|---|---|---|---|")
        failures = 0
        for trial in range(args.trials):
            out = tmp / f"trial-{trial}"
            proc = start(spec_path, out, build, "--workers", str(args.workers))
            target = int(rng.integers(0, args.runs))
            if target:
                wait_for_rows(out, target, proc)
            time.sleep(float(rng.uniform(0.0, 1.0)) if target else float(rng.uniform(2.0, 10.0)))
            workers = children(proc.pid)
            proc.kill()
            proc.wait()
            gone = gone_within(workers, 2.0)
            kept = rows_logged(out)
            kept_ok = all(rows_equal(r, reference[i], IGNORED) for i, r in kept.items())
            t1 = time.perf_counter()
            done = resume(out) if (out / "campaign.json").exists() else None
            took = time.perf_counter() - t1
            rows = read_runs(out) if done is not None and done.returncode == 0 else []
            same = (len(rows) == args.runs
                    and all(rows_equal(r, reference[r["index"]], IGNORED) for r in rows))
            ok = gone and kept_ok and (done is None or (done.returncode == 0 and same))
            failures += not ok
            status = "(killed before the campaign started)" if done is None else done.returncode
            print(f"| {trial} | {target} | {len(kept)}, {kept_ok} | {gone} | {status} | {len(rows)}, {same} "
                  f"| {took:.1f} |", flush=True)
        print(f"{args.trials} trials, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
