"""Homing-path planning: time of one SQP plan, and length against the Dubins bound on fixed poses.

Run:  python bench/bench_planning.py
"""
import math
import statistics
import time

from auvdock.planning import BENCH_POSES, dubins_comparison
from auvdock_smc.homing_path import plan_homing_path, unit_vector


def main():
    # one typical homing plan, repeated: 100 m out, facing away at 135 deg
    times = []
    for _ in range(5):
        t = time.perf_counter()
        plan_homing_path([0, 0, 10], unit_vector(math.radians(135)), [80, 40, 12], [1, 0, 0])
        times.append(time.perf_counter() - t)
    print(f"one SQP homing path (start facing 135 deg away, ~90 m): median {statistics.median(times):.2f} s "
          f"(min {min(times):.2f}, max {max(times):.2f}) over 5 runs")
    rows = dubins_comparison(BENCH_POSES)
    print(f"{'goal (x, y, hdg)':>22} {'SQP [m]':>9} {'Dubins [m]':>10} {'ratio':>7} {'t [s]':>6}")
    for r in rows:
        print(f"{str(tuple(r['goal'])):>22} {r['sqp_length_m']:9.2f} {r['dubins_m']:10.2f} "
              f"{r['ratio']:7.4f} {r['plan_time_s']:6.2f}")
    ratios = [r["ratio"] for r in rows]
    print(f"length / Dubins: mean {statistics.mean(ratios):.4f}, max {max(ratios):.4f} "
          f"over {len(rows)} poses")


if __name__ == "__main__":
    main()
