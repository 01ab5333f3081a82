"""Wall time per simulated second of the plant: through the FMU (fmpy master) vs in-process.

Run:  python bench/bench_plant.py [--seconds 60]
Both loops integrate the same turning manoeuvre with the same RK4 sub-step and
are timed in this one run, so the ratio is meaningful on a noisy machine.
"""
import argparse
import math
import tempfile
import time

import numpy as np

from auvdock.master import SimulationSettings, simulate
from auvdock.scenarios import build_all
from auvdock.ssp import read_ssp
from auvdock_plant.dynamics import PlantModel, state_derivative
from auvdock_plant.integration import integrate_fixed


def in_process(system, seconds, h=0.1):
    params = system.component("plant").parameters
    names = ("u", "v", "w", "p", "q", "r", "X", "Y", "Z", "phi", "theta", "psi",
             "n", "delta_r", "delta_sp", "delta_ss")
    x = np.array([params.get(f"{n}_0", 0.0) for n in names])
    u = np.array([params.get(k, 0.0) for k in ("n_cmd", "delta_r_cmd", "delta_sp_cmd",
                                                "delta_ss_cmd", "current_x", "current_y", "current_z")])
    model = PlantModel.from_parameters()
    for k in range(round(seconds / h)):
        x = integrate_fixed(state_derivative, k * h, x, h, 0.01, u, model)
    return x


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=60.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        built = build_all(tmp, scenarios=["turning-circle"])
        system = read_ssp(built["turning-circle"])
        t = time.perf_counter()
        res = simulate(system, SimulationSettings(stop_time=args.seconds))
        t_fmu = (time.perf_counter() - t) / args.seconds
        t = time.perf_counter()
        x = in_process(system, args.seconds)
        t_py = (time.perf_counter() - t) / args.seconds
    drift = math.hypot(res["plant.X"][-1] - x[6], res["plant.Y"][-1] - x[7])
    print(f"simulated {args.seconds:.0f} s of the 13.6 deg turning circle, RK4 sub-step 0.01 s, 10 Hz")
    print(f"through the FMU (fmpy master): {1e3 * t_fmu:8.2f} ms per simulated second")
    print(f"in-process (same model code) : {1e3 * t_py:8.2f} ms per simulated second")
    print(f"ratio FMU / in-process       : {t_fmu / t_py:8.3f}")
    print(f"real-time factor via FMU     : {1 / t_fmu:8.1f} x")
    print(f"end-position difference      : {drift:.2e} m (same model, same steps: should be ~0)")


if __name__ == "__main__":
    main()
