"""The docking run in our fmpy master against OSP libcosim, on the same SSP, in one run.

Run:  python bench/bench_engines.py [--seconds 60]
Prints each engine's wall time per simulated second, their ratio, and the largest
difference in the plant's position between the two trajectories.
"""
import argparse
import tempfile
import time

import numpy as np

from auvdock.libcosim_runner import simulate_libcosim
from auvdock.master import SimulationSettings, simulate
from auvdock.scenarios import build_all
from auvdock.ssp import read_ssp

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=60.0)
    seconds = ap.parse_args().seconds
    with tempfile.TemporaryDirectory() as tmp:
        ssp = build_all(tmp, scenarios=["docking"])["docking"]
        settings = SimulationSettings(stop_time=seconds)
        t = time.perf_counter()
        a = simulate(read_ssp(ssp), settings)
        t_fmpy = (time.perf_counter() - t) / seconds
        t = time.perf_counter()
        b = simulate_libcosim(ssp, settings)
        t_lc = (time.perf_counter() - t) / seconds
    d = np.sqrt(sum((a[f"plant.{c}"][1:] - b[f"plant.{c}"]) ** 2 for c in "XYZ"))
    print(f"docking at 0.2 m/s, {seconds:.0f} s simulated, 10 Hz, three FMUs")
    print(f"fmpy master   : {1e3 * t_fmpy:8.2f} ms per simulated second")
    print(f"OSP libcosim  : {1e3 * t_lc:8.2f} ms per simulated second")
    print(f"ratio libcosim / fmpy : {t_lc / t_fmpy:6.3f}")
    print(f"largest position difference over the run: {d.max():.3g} m")
