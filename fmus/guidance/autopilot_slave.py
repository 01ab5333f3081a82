# autopilot_slave.py - the FMI interface every auvdock autopilot FMU shares; no control law here
"""The common shell of the autopilot FMUs (SmcController, PidController).

Both have the same inputs, outputs and guidance parameters, so that an SSP
swaps one for the other by changing only the component's source.  A subclass
adds its control law's own outputs and parameters through two hooks, called
at fixed places in the registration order (so the value references of the
first variables stay as they were), and implements :meth:`make_control_law`
and :meth:`control`.
"""
from dataclasses import dataclass, replace
from typing import Annotated, Optional

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Variability
from pythonfmu.enums import Fmi2Status

from auvdock_fmu_base.checked_slave import CheckedSlave
from auvdock_fmu_base.signals import COMMANDS, RIGID_BODY_STATES, SIGNAL_UNITS, phase_legend
from auvdock_fmu_base.state_codec import Count, Shape, record_of
from auvdock_guidance.guidance import DockingGuidance, GuidanceParams, LauncherState, Phase
from auvdock_guidance.guidance_state import ApproachContext, GuidanceMemory
from auvdock_guidance.reference import LineReference
from auvdock_guidance.resumable_slsqp import SLICEABLE

__all__ = ["AutopilotSlave", "MEASURED", "GUIDANCE_PARAMETERS"]

IN, OUT, PAR = Fmi2Causality.input, Fmi2Causality.output, Fmi2Causality.parameter
MEASURED = RIGID_BODY_STATES
_COMMANDS = tuple(zip(COMMANDS, ("propeller speed command [rps]", "rudder command",
                                   "port stern-plane command, (delta_s + delta_rol)/2",
                                   "starboard stern-plane command, (delta_s - delta_rol)/2")))
_MODES = {0: "setpoint tracking (lane change): line along +X at Y_ref, Z_ref, speed u_ref",
          1: "homing and docking to the launcher (inputs launcher_*)"}
_LAUNCHER = (("launcher_X", "m"), ("launcher_Y", "m"), ("launcher_Z", "m"), ("launcher_vx", "m/s"),
             ("launcher_vy", "m/s"), ("launcher_vz", "m/s"), ("launcher_psi", "rad"))
GUIDANCE_PARAMETERS = (
    ("u_home", "m/s", 0.8, 2.6, "homing speed"), ("u_dock", "m/s", 0.8, 2.6, "docking speed"),
    ("heave_period", "s", 0.5, 60.0, "known launcher heave period"),
    ("stage1_rho", "m", 1.0, 100.0, "minimum radius of curvature of the stage-1 path"),
    ("retry_rho", "m", 1.0, 100.0, "minimum radius of curvature of a go-around path"),
    ("retry_offset", "m", 10.0, 200.0, "a go-around aims this far in front of the launcher, on "
                                       "the docking axis; a straight run-in to 10 m follows"),
    ("stage2_offset", "m", 0.5, 50.0, "stage 2 (the docking axis tracked) starts this far "
                                      "in front of the docking point (paper: 5 m)"),
    ("capture_radius", "m", 0.01, 5.0, "docked (belief): the nose entered the funnel's mouth "
                                      "within this of the axis (the mouth radius)"),
    ("funnel_length", "m", 0.0, 20.0, "the funnel's mouth plane is this far in front of "
                                      "the docking point"),
    ("align_tol", "rad", 0.01, 1.5, "docked (belief): hull x axis within this of the "
                                    "docking axis at the docking plane (the cone's half-angle)"),
    ("pursuit_time", "s", 0.0, 60.0, "terminal pursuit: in docking stages 1 and 2 the reference "
                                      "turns from the path toward the line of sight to the "
                                      "docking aim point by 1 - t_go / pursuit_time (0: off)"),
    ("max_closing_speed", "m/s", 0.5, 10.0, "the station's largest closing speed: docked "
                                            "(belief) only below it, and the docking speed is "
                                            "lowered to keep 90 % of it"))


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
    u_ref_default = 2.0
    # follow_flow's default: whether the control law takes the water's turning of the
    # ground velocity out of its references, so that it can follow a nose offset that
    # swings with a wave (see the parameter's description)
    follow_flow_default = True
    # pursuit_time's default [s]: the guidance's (its terminal pursuit), or an
    # autopilot's own where its loops gain nothing from it
    pursuit_time_default = GuidanceParams().pursuit_time

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._ctrl = None
        self._cmd = np.zeros(4)
        for name in MEASURED:
            setattr(self, name, 0.0)
            self.add_variable(name, causality=IN, unit=SIGNAL_UNITS[name],
                              description=f"measured {name} (feed from the plant output {name})")
        for name, text in (("current_x", "north"), ("current_y", "east"), ("current_z", "down")):
            setattr(self, name, 0.0)
            self.add_variable(name, causality=IN, unit="m/s", vmin=-5.0, vmax=5.0,
                              description=f"measured ocean current, {text}, NED (e.g. DVL; 0 if unknown)")
        self.u_ref, self.Y_ref, self.Z_ref = self.u_ref_default, 0.0, 0.0
        self.add_variable("u_ref", causality=IN, unit="m/s", vmin=-3.0, vmax=3.0,
                          description="surge speed reference")
        self.add_variable("Y_ref", causality=IN, unit="m", description="east offset of the line, NED")
        self.add_variable("Z_ref", causality=IN, unit="m", description="depth of the line, NED")
        for i, (name, text) in enumerate(_COMMANDS):
            self.add_variable(name, causality=OUT, unit=SIGNAL_UNITS[name],
                              description=f"{text}, within the limits", getter=lambda i=i: self._cmd[i])
        self.declare_control_outputs()
        for name, unit in _LAUNCHER:
            setattr(self, name, 0.0)
            self.add_variable(name, causality=IN, unit=unit,
                              description=f"launcher docking point / axis (from the launcher output {name})")
        self._guidance = None
        self._phase, self._docked, self._path_error = 0, False, 0.0
        self._ref_point = (0.0, 0.0, 0.0)
        self.add_variable("phase", "Integer", causality=OUT, getter=lambda: self._phase,
                          description=phase_legend())
        self.add_variable("docked", "Boolean", causality=OUT, getter=lambda: self._docked,
                          description="nose in the cage within the capture tolerances")
        self.add_variable("path_error", causality=OUT, unit="m", getter=lambda: self._path_error,
                          description="distance to the active reference path (stage 2: to the docking axis)")
        self._plans, self._plan_fallbacks, self._planning = 0, 0, False
        self.add_variable("plans", "Integer", causality=OUT, getter=lambda: self._plans,
                          description="homing, docking and go-around paths planned so far")
        self.add_variable("plan_fallbacks", "Integer", causality=OUT, getter=lambda: self._plan_fallbacks,
                          description="plan iterations with no feasible cubic path (the Dubins path "
                                      "is flown instead; each is logged as a warning)")
        self.add_variable("planning", "Boolean", causality=OUT, getter=lambda: self._planning,
                          description="a path is being planned, a slice per step; the vehicle "
                                      "holds its course or the docking axis meanwhile")
        for i, name in enumerate(("X_ref", "Y_ref_out", "Z_ref_out")):
            self.add_variable(name, causality=OUT, unit="m", getter=lambda i=i: self._ref_point[i],
                              description="reference point tracked now, NED")
        self.mode = 0
        self.add_variable("mode", "Integer", causality=PAR, vmin=0, vmax=1,
                          variability=Fmi2Variability.fixed,
                          description="0: " + _MODES[0] + "; 1: " + _MODES[1])
        self.start_phase = int(Phase.HOMING)
        self.add_variable("start_phase", "Integer", causality=PAR, vmin=1, vmax=2,
                          variability=Fmi2Variability.fixed,
                          description="mode 1 starts with 1 homing or 2 docking stage 1")
        gp = GuidanceParams()
        for name, unit, lo, hi, text in GUIDANCE_PARAMETERS:
            setattr(self, name, getattr(gp, name))
            self.add_variable(name, causality=PAR, unit=unit, vmin=lo, vmax=hi, description=text)
        self.pursuit_time = self.pursuit_time_default
        self.stage1_maxiter = gp.stage1_maxiter
        self.add_variable("stage1_maxiter", "Integer", causality=PAR, vmin=1, vmax=10000,
                          variability=Fmi2Variability.fixed,
                          description="SLSQP iterations of a stage-1 path solve (the start "
                                      "line is flown until the path is ready)")
        self.slice_work = gp.slice_work
        self.add_variable("slice_work", "Integer", causality=PAR, vmin=1, vmax=10000,
                          variability=Fmi2Variability.fixed,
                          description="path planning per step: SLSQP iterations times path "
                                      "segments (bounds each step's work; a plan spreads over steps)")
        self.declare_control_parameters()
        # added later: registered last, so the first value references stay
        for name, text in (("current_dot_x", "north"), ("current_dot_y", "east"), ("current_dot_z", "down")):
            setattr(self, name, 0.0)
            self.add_variable(name, causality=IN, unit="m/s2", vmin=-10.0, vmax=10.0,
                              description=f"rate of the measured water velocity, {text}, NED "
                                          "(a wave's orbital acceleration; 0 if unknown)")
        self.launcher_Z_mean = 0.0
        self.add_variable("launcher_Z_mean", causality=IN, unit="m",
                          description="mean depth of the docking point's heave, NED (from the "
                                      "launcher or navigation output launcher_Z_mean); used if "
                                      "heave_mean_known")
        self.heave_mean_known = False
        self.add_variable("heave_mean_known", "Boolean", causality=PAR,
                          variability=Fmi2Variability.fixed,
                          description="true: the input launcher_Z_mean is wired; false: the heave's "
                                      "mean is reconstructed from launcher_vz and heave_period")
        self.lbl_fixes = 0
        self.add_variable("lbl_fixes", "Integer", causality=IN, vmin=0,
                          description="position fixes (LBL) the navigation has taken so far; in "
                                      "homing each new one re-plans the path (from the Navigation "
                                      "output lbl_fixes; 0 if unknown)")
        self.follow_flow = self.follow_flow_default
        self.add_variable("follow_flow", "Boolean", causality=PAR,
                          variability=Fmi2Variability.fixed,
                          description="true: the water's acceleration (inputs current_dot_*, a "
                                      "wave) is fed forward: the nose's offset across the docking "
                                      "axis follows the water's velocity, and the control law takes "
                                      "the turning it gives the ground velocity out of its rate "
                                      "references (where it can); false: both are left to the "
                                      f"feedback (default {str(self.follow_flow_default).lower()})")

    # -- the control law's part ---------------------------------------------------------
    def declare_control_outputs(self):
        """Register the control law's own outputs (after the commands)."""

    def declare_control_parameters(self):
        """Register the control law's own parameters (after the guidance's)."""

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
