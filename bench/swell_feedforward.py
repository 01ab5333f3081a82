"""Docking in a swell with the water's acceleration fed forward (``follow_flow``) and without.

    python bench/swell_feedforward.py [--build DIR] [--runs N] [--seed S]

A 0.5 m swell of 6-9 s from any direction and nothing else (no heave, no
current, no drift, the nominal plant): docking starts 10 m in front (heading
+-5 deg, depth +-0.3 m) and homing starts 40-100 m away with any heading.
The same draws are flown with the controller's ``follow_flow`` true and false,
on the local process pool; judged by the launcher.  Prints one table of the
first-attempt nose miss, and the ratio of the medians measured in this run.
"""
import argparse
import os
from pathlib import Path
import sys
import tempfile

import numpy as np

SPEC = """
[campaign]
name = "swell-{start}"
system = "docking"
runs = {runs}
seed = {seed}

[inputs]
start = "{start}"
heave_amplitude = 0.0
wave_amplitude = 0.5
wave_period = {{uniform = [6.0, 9.0]}}
wave_direction_deg = {{uniform = [-180.0, 180.0]}}
start_heading_deg = {{uniform = [-5.0, 5.0]}}
start_depth_offset = {{uniform = [-0.3, 0.3]}}
homing_distance = {{uniform = [40.0, 100.0]}}
homing_bearing_deg = {{uniform = [-180.0, 180.0]}}
homing_heading_deg = {{uniform = [-180.0, 180.0]}}

[overrides]
"controller.follow_flow" = {follow}
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", help="folder of built SSPs (default: build into a temporary folder)")
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--seed", type=int, default=21)
    args = ap.parse_args()
    from auvdock.campaign import load_spec, run_campaign
    from auvdock.scenarios import build_all
    build = Path(args.build) if args.build else Path(tempfile.mkdtemp(prefix="swell_"))
    names = ("docking", "homing-docking")
    if not all((build / f"{n}.ssp").exists() for n in names):
        build_all(build, fmus=["AuvPlant", "SmcController", "Launcher"], scenarios=list(names))
    ssps = {n: build / f"{n}.ssp" for n in names}
    work = Path(tempfile.mkdtemp(prefix="swell_runs_"))
    print("| start | follow_flow | runs | first attempt | median miss | p90 | max | within 5 cm |")
    print("|---|---|---|---|---|---|---|---|")
    for start in ("docking", "homing"):
        medians = {}
        for follow in ("true", "false"):
            path = work / f"{start}-{follow}.toml"
            path.write_text(SPEC.format(start=start, runs=args.runs, seed=args.seed, follow=follow))
            rows = run_campaign(load_spec(path), work / f"{start}-{follow}", ssps, workers=2, progress=False)
            miss = np.array([np.nan if r["first_nose_miss"] is None else r["first_nose_miss"] for r in rows])
            first = np.mean([bool(r["first_attempt_captured"]) for r in rows])
            medians[follow] = np.nanmedian(miss)
            print(f"| {start} | {follow} | {len(rows)} | {100 * first:.0f} % "
                  f"| {100 * medians[follow]:.1f} cm | {100 * np.nanpercentile(miss, 90):.1f} cm "
                  f"| {100 * np.nanmax(miss):.1f} cm "
                  f"| {100 * np.mean(miss <= 0.05):.0f} % |", flush=True)
        print(f"| {start} | ratio of medians, without / with | | | "
              f"{medians['false'] / medians['true']:.2f} | | | |", flush=True)
    sys.stdout.flush()
    os._exit(0)       # pythonfmu's exit-time destructor (see auvdock.cli.console)


if __name__ == "__main__":
    main()
