"""Cost per simulated second of the lane change: plant + SMC FMUs through the master vs in-process.

Run:  python bench/bench_lane_change.py [--seconds 40]
Both routes use the same model and controller code, the same 0.1 s step with
the Jacobi one-step delay, and are timed in this one run.
"""
from common import compare, initial_state
import numpy as np

from auvdock_plant.dynamics import PlantModel, state_derivative
from auvdock_plant.integration import DEFAULT_SUB_STEP, integrate_fixed
from auvdock_smc.sliding_mode import LineReference, SlidingModeController


def in_process(system, seconds, h=0.1):
    cp = system.component("controller").parameters
    x = initial_state(system)
    model = PlantModel.from_parameters()
    ctrl = SlidingModeController()
    ref = LineReference(cp["u_ref"], cp["Y_ref"], cp["Z_ref"])
    cmd = ctrl.applied.copy()
    for k in range(round(seconds / h)):
        new_cmd, _ = ctrl.update(x[:12], ref, h)          # Jacobi: both from the same t_k
        x = integrate_fixed(state_derivative, k * h, x, h, DEFAULT_SUB_STEP, np.r_[cmd, 0.0, 0.0, 0.0], model)
        cmd = new_cmd
    return x


if __name__ == "__main__":
    compare("lane-change", in_process, "lane change, plant + SMC", 40.0)
