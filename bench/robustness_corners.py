"""The lane change at the +-20 % corners of the plant's four coefficient groups (uniform and the
16 mixed ones), for an autopilot's lane-change SSP.

    python bench/robustness_corners.py BUILD/lane-change.ssp [TOLERANCE_M]

Prints the worst |e_Y|, |e_Z| from 40 s at each corner, and how many mixed corners settle
within the tolerance (default 3 cm).
"""
import itertools
import os
import sys

from auvdock.master import SimulationSettings, simulate
from auvdock.metrics import lane_change_metrics
from auvdock.ssp import read_ssp
import auvdock_plant.trim  # noqa: F401 - before the plant FMU's copy is loaded

ssp = sys.argv[1]
tol = float(sys.argv[2]) if len(sys.argv) > 2 else 0.03
REFS = {"u": 2.0, "Y": 2.0, "Z": 12.0}
G = ("added_mass", "damping", "lift", "thrust")
rows = []
for corner in [(0.8,)*4, (1.2,)*4] + list(itertools.product((0.8, 1.2), repeat=4)):
    over = {f"plant.scale_{g}": c for g, c in zip(G, corner)}
    try:
        res = simulate(read_ssp(ssp), SimulationSettings(stop_time=80.0, parameters=over))
        m = lane_change_metrics(res, REFS)
        e = max(m["max_abs_e_Y_after_40s"], m["max_abs_e_Z_after_40s"])
    except Exception:  # noqa: BLE001 - a failed run is a result here
        e = float("inf")
    rows.append((corner, e))
    print(corner, f"{e:.2e}", flush=True)
mixed = rows[2:]
print("uniform", [f"{e:.2e}" for _, e in rows[:2]], f"mixed settled (<= {tol} m)",
      sum(e <= tol for _, e in mixed), "of", len(mixed))
os._exit(0)
