"""Real-time budget: the wall time of every fmi2DoStep, per FMU and scenario, today's code against a baseline.

Run:  python bench/bench_step_times.py [--baseline REF | --no-baseline] [--scenarios NAME ...]

For each scenario it prints, per FMU, the median, 99th percentile and worst
doStep, and the real-time factor of the run: simulated seconds per wall second
of the stepping loop (master, data exchange and all FMUs included; the set-up,
from instantiation to the end of initialisation, is printed beside it).  The baseline (default: the revision
without anytime planning, bench/baseline.py) is built from git and timed in the same run, so the
ratios compare like with like on a shared, noisy machine.  Each run goes to a
subprocess of its own: two builds of our FMUs cannot share one process.

Targets (a 10 Hz controller's budget): controller worst <= 20 ms and p99 <= 5 ms; plant alone >= 60x
real time, docking >= 40x, the whole homing-docking >= 30x.
"""
import argparse
import json
from pathlib import Path
import sys
import tempfile

from baseline import BASELINE_REF, build_revision, exit_now, print_checks, run_json
import numpy as np

SCENARIOS = ("turning-circle", "lane-change", "docking", "docking-retry", "homing-docking")
# on the Navigation FMU or the PID autopilot, which the baseline revision does not have:
# time them with --no-baseline
NAVIGATED = ("lane-change-nav", "docking-nav", "homing-docking-nav", "lane-change-pid", "docking-pid",
             "homing-docking-pid")
CONTROLLER_WORST, CONTROLLER_P99 = 0.020, 0.005
REALTIME = {"turning-circle": 60.0, "docking": 40.0, "homing-docking": 30.0, "docking-nav": 40.0,
            "homing-docking-nav": 30.0, "docking-pid": 40.0, "homing-docking-pid": 30.0}


def time_ssp(ssp):
    """Run one SSP (its whole default experiment) through the master with step timing; the
    statistics as a dict (in this process)."""
    from auvdock.master import SimulationSettings, simulate
    from auvdock.ssp import read_ssp
    system = read_ssp(ssp)
    seconds = system.stop_time - system.start_time
    res = simulate(system, SimulationSettings(time_steps=True))
    stats = {name: {"median": float(np.median(t)), "p99": float(np.percentile(t, 99)),
                    "worst": float(np.max(t)), "steps": int(t.size)}
             for name, t in res.step_times.items()}
    loop = res.wall_times["loop"]
    return {"setup_s": res.wall_times["setup"], "loop_s": loop, "seconds": seconds,
            "realtime": seconds / loop, "fmus": stats}


def _timed(ssp):
    return run_json([sys.executable, __file__, "--time-ssp", str(ssp)])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE_REF, help=f"git revision to compare with "
                                                             f"(default {BASELINE_REF})")
    ap.add_argument("--no-baseline", action="store_true")
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), choices=SCENARIOS + NAVIGATED)
    ap.add_argument("--time-ssp", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.time_ssp:
        print(json.dumps(time_ssp(args.time_ssp)))
        exit_now()

    from auvdock.scenarios import build_all
    with tempfile.TemporaryDirectory(prefix="bench_steps_") as tmp:
        variants = {"now": build_all(Path(tmp) / "now", scenarios=args.scenarios)}
        if not args.no_baseline:
            variants["base"] = build_revision(args.baseline, tmp, args.scenarios)
        print(f"doStep wall times [ms] per FMU; real-time factor of the stepping loop "
              f"(now = the installed auvdock, base = {args.baseline})")
        print(f"{'scenario':>15} {'code':>4} {'FMU':>11} {'median':>8} {'p99':>8} {'worst':>9} "
              f"{'RT factor':>10} {'set-up':>7}")
        verdicts = []
        for name in args.scenarios:
            # alternate the variants scenario by scenario, so load drift hits both alike
            results = {v: _timed(built[name]) for v, built in variants.items()}
            for v, r in results.items():
                for k, (fmu, s) in enumerate(r["fmus"].items()):
                    rt = f"{r['realtime']:9.1f}x {r['setup_s']:6.2f}s" if k == 0 else ""
                    print(f"{name if k == 0 else '':>15} {v if k == 0 else '':>4} {fmu:>11} "
                          f"{1e3 * s['median']:8.2f} {1e3 * s['p99']:8.2f} {1e3 * s['worst']:9.2f} {rt:>18}")
            now = results["now"]
            if "base" in results:
                print(f"{'':>15} speed-up now / base: {now['realtime'] / results['base']['realtime']:.2f}x")
            ctrl = now["fmus"].get("controller")
            if ctrl:
                verdicts.append((f"{name}: controller worst {1e3 * ctrl['worst']:.1f} ms <= 20, "
                                 f"p99 {1e3 * ctrl['p99']:.2f} ms <= 5",
                                 ctrl["worst"] <= CONTROLLER_WORST and ctrl["p99"] <= CONTROLLER_P99))
            if name in REALTIME:
                verdicts.append((f"{name}: {now['realtime']:.1f}x real time >= {REALTIME[name]:.0f}x",
                                 now["realtime"] >= REALTIME[name]))
        print_checks(verdicts)
    exit_now()


if __name__ == "__main__":
    main()
