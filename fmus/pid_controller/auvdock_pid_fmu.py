# auvdock_pid_fmu.py - pythonfmu shell of the PID/ILOS autopilot; no control law here
"""PidController FMU: classical PID autopilots with integral line-of-sight guidance (10 Hz),
the same interface as SmcController."""
import copy
from dataclasses import fields

from pythonfmu import DefaultExperiment, Fmi2Causality

from auvdock_fmu_base.state_codec import restore_into, snapshot
from auvdock_guidance.autopilot_slave import AutopilotSlave
from auvdock_pid.pid_los import PidGains, PidLosAutopilot, PidState

PAR = Fmi2Causality.parameter
# gain name -> (unit, description); the names are PidGains' fields
_GAINS = {
    "u_design": ("m/s", "speed of the linearisation the gains come from (they are scheduled "
                        "with the square of the speed through the water)"),
    "n_per_speed": (None, "propeller speed of straight flight per speed, fed forward [rps/(m/s)]"),
    "surge_kp": (None, "surge PI proportional gain [rps/(m/s)]"),
    "surge_ki": (None, "surge PI integral gain [rps/m]"),
    "lookahead": ("m", "ILOS lookahead distance, horizontal"),
    "ilos_sigma": (None, "ILOS integral gain, horizontal"),
    "lookahead_z": ("m", "ILOS lookahead distance, vertical"),
    "ilos_sigma_z": (None, "ILOS integral gain, vertical"),
    "ilos_band": ("m", "the ILOS integrals run only within this of the path (anti-windup)"),
    "yaw_omega": ("rad/s", "heading loop: closed-loop poles at -yaw_omega (three-fold)"),
    "yaw_ki_share": (None, "share of the heading loop's pole-placement integral gain kept (0: PD; "
                           "the ILOS integral takes out the cross-track error)"),
    "pitch_omega": ("rad/s", "pitch loop: closed-loop poles at -pitch_omega (three-fold)"),
    "roll_zeta": (None, "roll loop: closed-loop damping ratio"),
}


class PidController(AutopilotSlave):
    """REMUS 100 autopilot: PID heading, pitch and roll loops, PI surge, ILOS guidance."""

    description = ("PID/ILOS autopilot (Fossen's classical baseline), the same interface as "
                   "SmcController; NED earth frame, body frame, SI units, rad, rps")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=80.0, step_size=0.1)
    # its loops take no rate references from the water's acceleration: a nose offset
    # swinging with a swell is a disturbance to them, and costs first attempts
    # (docs/design/tuning-rationale.md, the PID baseline)
    follow_flow_default = False
    # nor does the terminal pursuit help them: their miss is the loops' own steady error,
    # which the pursuit does not null (the same page)
    pursuit_time_default = 0.0

    def declare_control_parameters(self):
        g = PidGains()
        for name, (unit, text) in _GAINS.items():
            setattr(self, name, getattr(g, name))
            self.add_variable(name, causality=PAR, unit=unit, vmin=0.0, vmax=1000.0, description=text)

    def make_control_law(self):
        for name in ("u_design", "lookahead", "lookahead_z", "yaw_omega", "pitch_omega"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name} must be > 0")
        g = PidGains(**{f.name: getattr(self, f.name) for f in fields(PidGains) if f.name in _GAINS})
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
