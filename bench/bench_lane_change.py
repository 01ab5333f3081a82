"""Cost per simulated second of the lane change: plant + SMC FMUs through the master vs in-process.

Run:  python bench/bench_lane_change.py [--seconds 40]
Both loops use the same model and controller code, the same 0.1 s step with
the Jacobi one-step delay, and are timed in this one run.
"""
import argparse
import tempfile
import time

import numpy as np

from auvdock.master import SimulationSettings, simulate
from auvdock.scenarios import build_all
from auvdock.ssp import read_ssp
from auvdock_plant.dynamics import PlantModel, state_derivative
from auvdock_plant.integration import integrate_fixed
from auvdock_smc.sliding_mode import LineReference, SlidingModeController


def in_process(system, seconds, h=0.1):
    pp = system.component("plant").parameters
    cp = system.component("controller").parameters
    names = ("u", "v", "w", "p", "q", "r", "X", "Y", "Z", "phi", "theta", "psi",
             "n", "delta_r", "delta_sp", "delta_ss")
    x = np.array([pp.get(f"{n}_0", 0.0) for n in names])
    model = PlantModel.from_parameters()
    ctrl = SlidingModeController()
    ref = LineReference(cp["u_ref"], cp["Y_ref"], cp["Z_ref"])
    cmd = ctrl.applied.copy()
    for k in range(round(seconds / h)):
        new_cmd, _ = ctrl.update(x[:12], ref, h)          # Jacobi: both from the same t_k
        x = integrate_fixed(state_derivative, k * h, x, h, 0.01, np.r_[cmd, 0.0, 0.0, 0.0], model)
        cmd = new_cmd
    return x


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=40.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        built = build_all(tmp, scenarios=["lane-change"])
        system = read_ssp(built["lane-change"])
        t = time.perf_counter()
        res = simulate(system, SimulationSettings(stop_time=args.seconds))
        t_fmu = (time.perf_counter() - t) / args.seconds
        t = time.perf_counter()
        x = in_process(system, args.seconds)
        t_py = (time.perf_counter() - t) / args.seconds
    diff = np.hypot(res["plant.Y"][-1] - x[7], res["plant.Z"][-1] - x[8])
    print(f"lane change, {args.seconds:.0f} s simulated, 10 Hz, plant RK4 sub-step 0.01 s")
    print(f"through the FMUs (fmpy master): {1e3 * t_fmu:8.2f} ms per simulated second")
    print(f"in-process (same code)        : {1e3 * t_py:8.2f} ms per simulated second")
    print(f"ratio FMU / in-process        : {t_fmu / t_py:8.3f}")
    print(f"real-time factor via FMUs     : {1 / t_fmu:8.1f} x")
    print(f"end-position difference       : {diff:.2e} m (same algorithm: should be ~0)")


if __name__ == "__main__":
    main()
