# auvdock_pid_fmu.py - pythonfmu shell of the PID/ILOS autopilot; no control law here
"""PidController FMU: classical PID autopilots with integral line-of-sight guidance (10 Hz),
the same interface as SmcController."""
import copy
from dataclasses import fields

from pythonfmu import DefaultExperiment

from auvdock_fmu_base.state_codec import restore_into, snapshot
from auvdock_guidance.autopilot_slave import AutopilotSlave
from auvdock_pid.interface import GAINS, VARIABLES
from auvdock_pid.pid_los import PidGains, PidLosAutopilot, PidState


class PidController(AutopilotSlave):
    """REMUS 100 autopilot: PID heading, pitch and roll loops, PI surge, ILOS guidance."""

    description = ("PID/ILOS autopilot (Fossen's classical baseline), the same interface as "
                   "SmcController; NED earth frame, body frame, SI units, rad, rps")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=80.0, step_size=0.1)
    variables = VARIABLES

    def make_control_law(self):
        for name in ("u_design", "lookahead", "lookahead_z", "yaw_omega", "pitch_omega"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name} must be > 0")
        g = PidGains(**{f.name: getattr(self, f.name) for f in fields(PidGains) if f.name in GAINS})
        return PidLosAutopilot(g)

    def control_state_spec(self):
        return PidState

    def control_state(self):
        return snapshot(self._ctrl, PidState)

    def set_control_state(self, state):
        ctrl = copy.copy(self._ctrl)
        restore_into(ctrl, state)
        self._ctrl = ctrl

    def control(self, y, ref, h, current, current_rate, context):
        # the PID loops fly every approach alike
        return self._ctrl.update(y, ref, h, current, current_rate)
