# autopilot_slave.py - the FMI interface every auvdock autopilot FMU shares; no control law here
"""The common shell of the autopilot FMUs (SmcController, PidController).

Both have the same inputs, outputs and guidance parameters, so that an SSP
swaps one for the other by changing only the component's source.  A subclass
names its variable table (:attr:`AutopilotSlave.variables`: the shared rows of
:mod:`auvdock_guidance.autopilot_interface`, then its control law's), gives the
getters of its law's outputs (:meth:`control_getters`), and implements
:meth:`make_control_law` and :meth:`control`.
"""
from dataclasses import dataclass, replace
from typing import Annotated, Optional

import numpy as np
from pythonfmu.enums import Fmi2Status

from auvdock_fmu_base.checked_slave import CheckedSlave
from auvdock_fmu_base.signals import COMMANDS, RIGID_BODY_STATES
from auvdock_fmu_base.state_codec import Count, Shape, record_of
from auvdock_guidance.autopilot_interface import GUIDANCE_PARAMETERS
from auvdock_guidance.guidance import DockingGuidance, GuidanceParams, LauncherState, Phase
from auvdock_guidance.guidance_state import ApproachContext, GuidanceMemory
from auvdock_guidance.reference import LineReference
from auvdock_guidance.resumable_slsqp import SLICEABLE

__all__ = ["AutopilotSlave", "MEASURED"]

MEASURED = RIGID_BODY_STATES


@dataclass
class AutopilotOutputs:
    """The shell's outputs between steps: the commands [rps, rad], the guidance's phase and
    belief, the path error [m], the plans, and the reference point tracked [m, NED]."""

    cmd: Annotated[np.ndarray, Shape((4,))]
    phase: Annotated[int, Count(min(Phase), max(Phase))]
    docked: bool
    path_error: float
    plans: Annotated[int, Count(0)]
    plan_fallbacks: Annotated[int, Count(0)]
    planning: bool
    ref_point: tuple[float, float, float]


class AutopilotSlave(CheckedSlave):
    """Measured state, references and launcher in; commands and the guidance's state out."""

    author = "auvdock"
    # the FMU's variable table (auvdock_fmu_base.variables): autopilot_variables(...) and then
    # the control law's own rows
    variables: tuple = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._ctrl = None
        self._cmd = np.zeros(4)
        self._guidance = None
        self._phase, self._docked, self._path_error = 0, False, 0.0
        self._ref_point = (0.0, 0.0, 0.0)
        self._plans, self._plan_fallbacks, self._planning = 0, 0, False
        getters = {**{name: (lambda i=i: self._cmd[i]) for i, name in enumerate(COMMANDS)},
                   "phase": lambda: self._phase, "docked": lambda: self._docked,
                   "path_error": lambda: self._path_error, "plans": lambda: self._plans,
                   "plan_fallbacks": lambda: self._plan_fallbacks, "planning": lambda: self._planning,
                   **{name: (lambda i=i: self._ref_point[i])
                      for i, name in enumerate(("X_ref", "Y_ref_out", "Z_ref_out"))}}
        self.register_variables(self.variables, {**getters, **self.control_getters()})

    # -- the control law's part ---------------------------------------------------------
    def control_getters(self):
        """name -> getter of each of the control law's own outputs (none by default)."""
        return {}

    def make_control_law(self):
        """The control law, from the parameters (at initialisation); raise ValueError for bad ones."""
        raise NotImplementedError

    def control(self, y, ref, h, current, current_rate, context):
        """Commands [n, delta_r, delta_sp, delta_ss] for the measured state and the reference;
        ``context`` (an ApproachContext) is what the guidance tells of the approach."""
        raise NotImplementedError

    def initial_commands(self):
        """The commands before the first step."""
        return np.zeros(4)

    def control_state_spec(self):
        """The declared type of the control law's state between steps."""
        raise NotImplementedError

    def control_state(self):
        """The control law's state between steps, of the declared type."""
        raise NotImplementedError

    def set_control_state(self, state):
        """Take the control law's state back: a new control law (its design the present one's)
        in ``state``, not the present one changed."""
        raise NotImplementedError

    def trim_angle_of_attack(self, u):
        """The hull's angle of attack in straight level trim at u [m/s] by the autopilot's own
        design model, atan2(w, u) [rad] (the guidance puts the nose on the axis with it); 0 if
        the control law has no such model."""
        return 0.0

    def guidance_params(self):
        """The guidance's constants from the parameters (the trim angle of attack from the
        control law, which :meth:`initialize` makes first)."""
        return replace(GuidanceParams(), slice_work=int(self.slice_work),
                       stage1_maxiter=int(self.stage1_maxiter), nose_follows_flow=bool(self.follow_flow),
                       trim_alpha=self.trim_angle_of_attack(self.u_dock),
                       **{n: getattr(self, n) for n, *_ in GUIDANCE_PARAMETERS})

    # -- FMI model hooks ------------------------------------------------------------------
    def initialize(self, start_time):
        self._ctrl = self.make_control_law()
        self._cmd = np.array(self.initial_commands(), dtype=float)
        self._guidance = None
        if self.mode == 1:
            self._guidance = DockingGuidance(self.guidance_params(), Phase(self.start_phase))
            self._phase = self.start_phase
            if not SLICEABLE:
                self.log("this host's scipy is older than 1.16: each path plan is done in one "
                         "step (correct, but a step can take tens of milliseconds)", Fmi2Status.warning)

    # -- FMU state ------------------------------------------------------------------------
    def model_state_spec(self):
        return record_of({"outputs": AutopilotOutputs, "control": self.control_state_spec(),
                          "guidance": Optional[GuidanceMemory]})

    def model_state(self):
        return {"outputs": AutopilotOutputs(self._cmd, self._phase, self._docked, self._path_error,
                                            self._plans, self._plan_fallbacks, self._planning,
                                            self._ref_point),
                "control": self.control_state(),
                "guidance": None if self._guidance is None else self._guidance.memory()}

    def set_model_state(self, state):
        if (state["guidance"] is None) != (self._guidance is None):
            raise ValueError(f"guidance: mode {self.mode} "
                             + ("has none" if self._guidance is None else "has one"))
        self.set_control_state(state["control"])
        if self._guidance is not None:
            guidance = DockingGuidance(self._guidance.p)
            guidance.restore(state["guidance"])
            self._guidance = guidance
        o = state["outputs"]
        self._cmd, self._phase, self._docked, self._path_error = o.cmd, o.phase, o.docked, o.path_error
        self._plans, self._plan_fallbacks, self._planning, self._ref_point = (o.plans, o.plan_fallbacks,
                                                                            o.planning, o.ref_point)

    def advance(self, t, h):
        y = np.array([getattr(self, name) for name in MEASURED], dtype=float)
        current = (self.current_x, self.current_y, self.current_z)
        current_rate = (self.current_dot_x, self.current_dot_y, self.current_dot_z)
        if self._guidance is None:
            ref, context = LineReference(self.u_ref, self.Y_ref, self.Z_ref), ApproachContext()
            self._path_error = float(np.hypot(y[7] - self.Y_ref, y[8] - self.Z_ref))
        else:
            launcher = LauncherState(np.array([self.launcher_X, self.launcher_Y, self.launcher_Z]),
                                     np.array([self.launcher_vx, self.launcher_vy, self.launcher_vz]),
                                     self.launcher_psi,
                                     self.launcher_Z_mean if self.heave_mean_known else None)
            guided = self._guidance.step(y, launcher, h, current, self.lbl_fixes, current_rate)
            ref, context = guided.reference, guided.context
            g, log = self._guidance, self._guidance.log
            self._phase, self._docked, self._path_error = int(context.phase), g.docked, log.path_error
            self._plans, self._plan_fallbacks, self._planning = log.plans, log.plan_fallbacks, g.planning
            while log.events:
                self.log(f"t = {t:.1f} s: {log.events.pop(0)}", Fmi2Status.warning)
        self._ref_point = tuple(float(v) for v in ref.point)
        self._cmd = np.asarray(self.control(y, ref, h, current, current_rate, context), dtype=float)
