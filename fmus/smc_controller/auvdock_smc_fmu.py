# auvdock_smc_fmu.py - pythonfmu shell of the sliding-mode autopilot; no control law here
"""SmcController FMU: four-mode SMC (paper sec. 3), one update per communication step (10 Hz)."""
from dataclasses import dataclass, replace
import math
from typing import Annotated

from pythonfmu import DefaultExperiment, Fmi2Causality

from auvdock_fmu_base.state_codec import Keys
from auvdock_guidance.autopilot_slave import AutopilotSlave
from auvdock_smc.parameters import DEFAULT_GAINS, ModeGains
from auvdock_smc.sliding_mode import SlidingModeController, SmcState

OUT, PAR = Fmi2Causality.output, Fmi2Causality.parameter
_SURFACES = (("surge", "m/s"), ("dive", "rad/s"), ("steer", "rad/s"), ("roll", "rad/s"))


@dataclass
class SmcControlState:
    """The SMC's state between steps, and its sliding variables (the s_* outputs)."""

    law: SmcState
    s: Annotated[dict[str, float], Keys(tuple(m for m, _ in _SURFACES))]


class SmcController(AutopilotSlave):
    """REMUS 100 autopilot: regular-form sliding-mode control in four decoupled modes."""

    description = ("Sliding-mode autopilot (regular form by QR, boundary layer), inputs wired by name "
                   "to the AuvPlant outputs; NED earth frame, body frame, SI units, rad, rps")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=80.0, step_size=0.1)
    u_ref_default = DEFAULT_GAINS.u_design

    def declare_control_outputs(self):
        self._s = dict.fromkeys((m for m, _ in _SURFACES), 0.0)
        for mode, unit in _SURFACES:
            self.add_variable(f"s_{mode}", causality=OUT, unit=unit,
                              description=f"sliding variable of the {mode} mode",
                              getter=lambda m=mode: self._s[m])

    def declare_control_parameters(self):
        g = DEFAULT_GAINS
        for name, text, unit, lo, hi in (
                ("u_design", "design speed of the linearisation", "m/s", 0.5, 2.6),
                ("e_max", "cross-track errors enter s clipped to this", "m", 0.1, 50.0),
                ("e_int", "integrals run only inside this error band", "m", 0.0, 10.0)):
            setattr(self, name, getattr(g, name))
            self.add_variable(name, causality=PAR, unit=unit, vmin=lo, vmax=hi, description=text)
        for mode, _ in _SURFACES:
            self._declare_poles(mode, g.mode(mode).poles, f"of the {mode} mode")
            if mode == "steer":
                self._declare_poles("retry_steer", g.retry_steer_poles,
                                    "of the steer mode after a go-around")
            self._declare_mode_gains(mode, g.mode(mode), f"of the {mode} mode")
        # the dive mode of an approach down the docking axis from the run-in
        text = ("of the dive mode on an approach down the docking axis from the run-in, "
                "before any go-around")
        self._declare_poles("approach_dive", g.approach_dive.poles, text)
        self._declare_mode_gains("approach_dive", g.approach_dive, text)

    def _declare_poles(self, prefix, poles, text):
        for k, pole in enumerate(poles):
            setattr(self, f"{prefix}_pole{k + 1}", pole)
            self.add_variable(f"{prefix}_pole{k + 1}", causality=PAR, unit="1/s", vmin=-10.0,
                              vmax=10.0, description=f"sliding-dynamics pole {k + 1} {text}")

    def _declare_mode_gains(self, prefix, mg, text):
        for attr, what, unit in (("lam", "reaching rate (Phi = -lam)", "1/s"),
                                 ("r", "switching gain, eq. 3.12", None),
                                 ("phi", "boundary-layer half-width", None)):
            setattr(self, f"{prefix}_{attr}", getattr(mg, attr))
            self.add_variable(f"{prefix}_{attr}", causality=PAR, unit=unit, vmin=0.0, vmax=100.0,
                              description=f"{what} {text}")

    def _mode_gains(self, prefix, mg):
        poles = tuple(getattr(self, f"{prefix}_pole{k + 1}") for k in range(len(mg.poles)))
        return ModeGains(poles, getattr(self, f"{prefix}_lam"), getattr(self, f"{prefix}_r"),
                         getattr(self, f"{prefix}_phi"), mg.integral)

    def _gains(self):
        g = replace(DEFAULT_GAINS, u_design=self.u_design, e_max=self.e_max, e_int=self.e_int,
                    flow_turn_feedforward=bool(self.follow_flow))
        g = replace(g, approach_dive=self._mode_gains("approach_dive", g.approach_dive),
                    **{mode: self._mode_gains(mode, g.mode(mode)) for mode, _ in _SURFACES})
        return replace(g, retry_steer_poles=tuple(getattr(self, f"retry_steer_pole{k + 1}")
                                                  for k in range(len(g.retry_steer_poles))))

    def make_control_law(self):
        for mode in [m for m, _ in _SURFACES] + ["approach_dive"]:
            if getattr(self, f"{mode}_phi") <= 0.0:
                raise ValueError(f"{mode}_phi must be > 0")
        return SlidingModeController(self._gains())

    def initial_commands(self):
        return self._ctrl.applied.copy()

    def control_state_spec(self):
        return SmcControlState

    def control_state(self):
        return SmcControlState(self._ctrl.saved_state(), dict(self._s))

    def set_control_state(self, state):
        self._ctrl, self._s = self._ctrl.restored(state.law), dict(state.s)

    def trim_angle_of_attack(self, u):
        trim = self._ctrl.model.trim_at_speed(u)
        return math.atan2(trim.w, trim.u)

    def control(self, y, ref, h, current, current_rate, context):
        # a missed approach: the next one comes in on the gentler steer poles
        # and an approach down the docking axis, settled on it, on the faster dive poles
        self._ctrl.after_go_around = context.go_arounds > 0
        self._ctrl.axis_approach = context.axis_approach
        # each approach gathers its own integral states
        self._ctrl.approach = context.attempts
        cmd, self._s = self._ctrl.update(y, ref, h, current, current_rate)
        return cmd
