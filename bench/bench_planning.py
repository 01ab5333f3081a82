"""Homing-path planning: plan time, length against the Dubins bound, feasibility; anytime slices.

Run:  python bench/bench_planning.py [--baseline REF | --no-baseline] [--random N]

* the 8 standard poses (``auvdock paths``) and N random poses (seeded, 10-150 m
  away, any bearing and heading): median and worst plan time, length / Dubins
  (mean and max), infeasible plans and Dubins fallbacks;
* the whole stage-1 prediction of the docking run and the homing prediction of
  the homing-docking run (paper Fig. 5, every re-plan included);
* the plans sliced as the controller runs them (``slice_work`` per 10 Hz step):
  steps per plan and the worst step's planning time;
* the baseline revision (default: the one without anytime planning) on the
  8 standard poses, in a subprocess, in the same run.

Targets (plans spread over 10 Hz steps): median <= 20 ms and worst <= 100 ms per plan, a stage-1
prediction <= 100 ms, lengths no worse than the baseline's.
"""
import argparse
import json
import math
import statistics
import sys
import tempfile
import time

from baseline import BASELINE_REF, exit_now, export_revision, print_checks, run_json
import numpy as np


def _rows_json(rows):
    return [{k: r[k] for k in ("goal", "ratio", "min_radius_m", "plan_time_s", "feasible")} for r in rows]


def _summary(name, rows):
    t = np.array([r["plan_time_s"] for r in rows]) * 1e3
    ratios = [r["ratio"] for r in rows]
    infeasible = sum(not r["feasible"] for r in rows)
    fallbacks = sum(r.get("fallback", False) for r in rows)
    print(f"{name:>30}: {len(rows)} plans, time median {np.median(t):6.1f} ms, worst {t.max():6.1f} ms; "
          f"length / Dubins mean {statistics.mean(ratios):.4f}, max {max(ratios):.4f}; "
          f"infeasible {infeasible}, Dubins fallbacks {fallbacks}")
    return {"median_ms": float(np.median(t)), "worst_ms": float(t.max()),
            "ratio_mean": statistics.mean(ratios), "ratio_max": max(ratios), "infeasible": infeasible}


def predictions():
    """Wall time of whole Fig. 5 predictions as the guidance starts them, unsliced."""
    from auvdock_guidance.guidance import DockingGuidance, GuidanceParams, LauncherState, Phase
    from auvdock_launcher.motion import LauncherMotion, docking_point, docking_velocity
    out = {}
    cases = {"stage 1 (docking, 10 m out)": (Phase.STAGE1, [0.0, 0.0, 10.0], [2.2, 0.2, 0.05], 10.0),
             "homing (112 m, facing away)": (Phase.HOMING, [-90.0, -50.0, 10.0],
                                             [2.0 * math.cos(math.radians(200)),
                                              2.0 * math.sin(math.radians(200)), 0.0], 0.0)}
    for name, (phase, pos, vel, x0) in cases.items():
        times = []
        v = np.asarray(vel, float)
        speed = float(np.linalg.norm(v))
        # the measured state flying at vel: body surge, pitched and turned onto it
        y = np.r_[speed, np.zeros(5), pos, 0.0, -math.asin(v[2] / speed), math.atan2(v[1], v[0])]
        current = np.array([0.0, -0.2, -0.2])
        for _ in range(5):
            g = DockingGuidance(GuidanceParams(u_dock=2.2, slice_work=10 ** 9), phase)
            lm = LauncherMotion(X0=x0, Z0=10.0, vy=0.2)
            launcher = [LauncherState(docking_point(lm, t), docking_velocity(lm, t), 0.0) for t in (0.0, 0.1)]
            g.step(y, launcher[0], 0.1, current)       # the heave's mean takes two samples
            start = time.perf_counter()
            g.step(y, launcher[1], 0.1, current)       # judges and plans, the whole plan at once
            g.finish_planning()
            times.append(time.perf_counter() - start)
        iterations = (g.log.replans or [None])[-1]
        out[name] = {"median_ms": 1e3 * statistics.median(times), "worst_ms": 1e3 * max(times),
                     "length_m": g.state.follower.path.length, "iterations": iterations}
        print(f"{name:>30}: median {out[name]['median_ms']:6.1f} ms, worst {out[name]['worst_ms']:6.1f} ms "
              f"over 5 runs (path {out[name]['length_m']:.1f} m)")
    return out


def sliced(poses, work):
    """Plans run as the controller runs them: ``work`` units per step."""
    from auvdock_guidance.homing_path import HomingPathPlanner, PlannerSettings, unit_vector
    steps, worst = [], 0.0
    for x, y, h in poses:
        planner = HomingPathPlanner([0, 0, 10], [1, 0, 0], [x, y, 10], unit_vector(math.radians(h)),
                                    PlannerSettings())
        n = 0
        while not planner.done:
            t = time.perf_counter()
            planner.step(work)
            worst = max(worst, time.perf_counter() - t)
            n += 1
        steps.append(n)
    print(f"{'sliced, ' + str(work) + ' units per step':>30}: steps per plan median "
          f"{statistics.median(steps):.0f}, max {max(steps)}; worst step {1e3 * worst:.1f} ms")
    return {"steps_median": statistics.median(steps), "steps_max": max(steps), "worst_step_ms": 1e3 * worst}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE_REF)
    ap.add_argument("--no-baseline", action="store_true")
    ap.add_argument("--random", type=int, default=200, help="random poses (default 200)")
    ap.add_argument("--standard-only", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    from auvdock.planning import BENCH_POSES, dubins_comparison
    if args.standard_only:           # the baseline's subprocess: its own planner on the 8 poses
        print(json.dumps(_rows_json(dubins_comparison(BENCH_POSES))))
        exit_now()

    rows = dubins_comparison(BENCH_POSES)
    print(f"{'goal (x, y, hdg)':>22} {'SQP [m]':>9} {'Dubins [m]':>10} {'ratio':>7} {'R_min':>6} "
          f"{'seg':>3} {'t [ms]':>7}")
    for r in rows:
        print(f"{str(tuple(r['goal'])):>22} {r['sqp_length_m']:9.2f} {r['dubins_m']:10.2f} "
              f"{r['ratio']:7.4f} {r['min_radius_m']:6.2f} {r['segments']:3d} {1e3 * r['plan_time_s']:7.1f}")
    report = {"standard": _summary("8 standard poses", rows)}
    if not args.no_baseline:
        with tempfile.TemporaryDirectory(prefix="bench_plan_") as tmp:
            pkgs = export_revision(args.baseline, tmp)
            base = run_json([sys.executable, __file__, "--standard-only"], pythonpath=pkgs)
        report["baseline"] = _summary(f"baseline {args.baseline}, 8 poses", base)
        report["speedup_median"] = report["baseline"]["median_ms"] / report["standard"]["median_ms"]
        print(f"{'':>30}  median plan time, baseline / now: {report['speedup_median']:.0f}x")
    from auvdock.planning import random_poses
    random = random_poses(args.random)
    report["random"] = _summary(f"{args.random} random poses", dubins_comparison(random))
    report["predictions"] = predictions()
    report["sliced"] = sliced(random[:50], 12)
    print()
    checks = [("median plan <= 20 ms", report["random"]["median_ms"] <= 20.0),
              ("worst plan <= 100 ms", report["random"]["worst_ms"] <= 100.0),
              ("stage-1 prediction <= 100 ms",
               report["predictions"]["stage 1 (docking, 10 m out)"]["worst_ms"] <= 100.0),
              ("no infeasible plan",
               report["random"]["infeasible"] == 0 and report["standard"]["infeasible"] == 0)]
    if "baseline" in report:
        checks.append(("8-pose lengths no worse than the baseline's (mean and max)",
                       report["standard"]["ratio_mean"] <= report["baseline"]["ratio_mean"] + 1e-9
                       and report["standard"]["ratio_max"] <= report["baseline"]["ratio_max"] + 1e-9))
    print_checks(checks)
    exit_now()


if __name__ == "__main__":
    main()
