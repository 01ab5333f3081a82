"""Wall time per simulated second of the plant: through the FMU (fmpy master) vs in-process.

Run:  python bench/bench_plant.py [--seconds 60]
Both routes integrate the same turning manoeuvre with the same RK4 sub-step and
are timed in this one run, so the ratio is meaningful on a noisy machine.
"""
from common import compare, initial_state
import numpy as np

from auvdock_fmu_base.signals import COMMANDS, CURRENT
from auvdock_plant.dynamics import PlantModel, state_derivative
from auvdock_plant.integration import DEFAULT_SUB_STEP, integrate_fixed


def in_process(system, seconds, h=0.1):
    params = system.component("plant").parameters
    x = initial_state(system)
    u = np.array([params.get(k, 0.0) for k in COMMANDS + CURRENT])
    model = PlantModel.from_parameters()
    for k in range(round(seconds / h)):
        x = integrate_fixed(state_derivative, k * h, x, h, DEFAULT_SUB_STEP, u, model)
    return x


if __name__ == "__main__":
    compare("turning-circle", in_process, "13.6 deg turning circle, plant alone", 60.0)
