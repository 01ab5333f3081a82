"""Cost per simulated second of the docking run: plant + controller + launcher FMUs vs in-process.

Run:  python bench/bench_docking.py [--seconds 60]
The in-process loop runs the same plant, SMC, guidance and launcher code with
the same Jacobi coupling (everything from t_k, exchanged after the step).
"""
from dataclasses import replace

from common import compare, initial_state
import numpy as np

from auvdock_guidance.guidance import DockingGuidance, GuidanceParams, LauncherState, Phase
from auvdock_launcher.current import CurrentField, water_velocity
from auvdock_launcher.motion import LauncherMotion, docking_point, docking_velocity
from auvdock_plant.dynamics import PlantModel, state_derivative
from auvdock_plant.integration import DEFAULT_SUB_STEP, integrate_fixed
from auvdock_smc.parameters import DEFAULT_GAINS
from auvdock_smc.sliding_mode import SlidingModeController


def in_process(system, seconds, h=0.1):
    cp = system.component("controller").parameters
    lp = system.component("launcher").parameters
    x = initial_state(system)
    model = PlantModel.from_parameters()
    ctrl = SlidingModeController(replace(DEFAULT_GAINS, e_int=cp["e_int"]))
    guidance = DockingGuidance(replace(GuidanceParams(), u_dock=cp["u_dock"]), Phase(cp["start_phase"]))
    motion = LauncherMotion(X0=lp["launcher_X0"], Z0=lp["launcher_Z0"], vy=lp["drift_vy"])
    field = CurrentField(current_y=lp["current_east"], current_z=lp["current_down"])
    cmd = ctrl.applied.copy()
    current = water_velocity(field, 0.0, *x[6:9])
    for k in range(round(seconds / h)):
        t = k * h
        launcher = LauncherState(docking_point(motion, t), docking_velocity(motion, t), motion.psi)
        ref = guidance.step(x[:12], launcher, h, current).reference
        new_cmd, _ = ctrl.update(x[:12], ref, h, current)
        x = integrate_fixed(state_derivative, t, x, h, DEFAULT_SUB_STEP, np.r_[cmd, current], model)
        cmd, current = new_cmd, water_velocity(field, t + h, *x[6:9])
    return x


if __name__ == "__main__":
    compare("docking", in_process, "docking at 0.2 m/s, plant + SMC/guidance + launcher", 60.0)
