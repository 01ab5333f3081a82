# auvdock_smc_fmu.py - pythonfmu shell of the sliding-mode autopilot; no control law here
"""SmcController FMU: four-mode SMC (paper sec. 3), one update per communication step (10 Hz)."""
from dataclasses import dataclass, replace
import math
from typing import Annotated

from pythonfmu import DefaultExperiment

from auvdock_fmu_base.state_codec import Keys
from auvdock_guidance.autopilot_slave import AutopilotSlave
from auvdock_smc.interface import SURFACES, VARIABLES
from auvdock_smc.parameters import DEFAULT_GAINS, ModeGains
from auvdock_smc.sliding_mode import SlidingModeController, SmcState

_MODES = tuple(m for m, _ in SURFACES)


@dataclass
class SmcControlState:
    """The SMC's state between steps, and its sliding variables (the s_* outputs)."""

    law: SmcState
    s: Annotated[dict[str, float], Keys(_MODES)]


class SmcController(AutopilotSlave):
    """REMUS 100 autopilot: regular-form sliding-mode control in four decoupled modes."""

    description = ("Sliding-mode autopilot (regular form by QR, boundary layer), inputs wired by name "
                   "to the AuvPlant outputs; NED earth frame, body frame, SI units, rad, rps")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=80.0, step_size=0.1)
    variables = VARIABLES

    def __init__(self, **kwargs):
        self._s = dict.fromkeys(_MODES, 0.0)       # the sliding variables (the outputs s_<mode>)
        super().__init__(**kwargs)

    def control_getters(self):
        return {f"s_{mode}": (lambda m=mode: self._s[m]) for mode in _MODES}

    def _mode_gains(self, prefix, mg):
        poles = tuple(getattr(self, f"{prefix}_pole{k + 1}") for k in range(len(mg.poles)))
        return ModeGains(poles, getattr(self, f"{prefix}_lam"), getattr(self, f"{prefix}_r"),
                         getattr(self, f"{prefix}_phi"), mg.integral)

    def _gains(self):
        g = replace(DEFAULT_GAINS, u_design=self.u_design, e_max=self.e_max, e_int=self.e_int,
                    flow_turn_feedforward=bool(self.follow_flow))
        g = replace(g, approach_dive=self._mode_gains("approach_dive", g.approach_dive),
                    **{mode: self._mode_gains(mode, g.mode(mode)) for mode in _MODES})
        return replace(g, retry_steer_poles=tuple(getattr(self, f"retry_steer_pole{k + 1}")
                                                  for k in range(len(g.retry_steer_poles))))

    def make_control_law(self):
        for mode in _MODES + ("approach_dive",):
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
