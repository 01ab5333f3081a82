# interface.py - the PidController FMU's variable table (auvdock_fmu_base.variables)
"""Every variable of the PidController FMU: the autopilots' shared rows
(:mod:`auvdock_guidance.autopilot_interface`), then the PID/ILOS law's gains (parameters).

:func:`pid_variables` makes the law's rows from a :class:`PidGains`, so that the FMU's
defaults are whatever gains it is given."""
from auvdock_fmu_base.variables import Causality, Variable
from auvdock_guidance.autopilot_interface import autopilot_variables, shared_count

from .pid_los import PidGains

__all__ = ["VARIABLES", "GAINS", "pid_variables"]

PAR = Causality.PARAMETER
# gain name -> (unit, description); the names are PidGains' fields
GAINS = {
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



def pid_variables(gains: PidGains, first_vr: int) -> tuple:
    """The PID/ILOS law's rows (its gains, in :data:`GAINS`' order) from value reference
    ``first_vr`` on, starting at ``gains``."""
    return tuple(Variable(first_vr + i, name, PAR, text, unit=unit, min=0.0, max=1000.0,
                          start=getattr(gains, name))
                 for i, (name, (unit, text)) in enumerate(GAINS.items()))


# its loops take no rate references from the water's acceleration: a nose offset swinging with
# a swell is a disturbance to them, and costs first attempts (follow_flow off); nor does the
# terminal pursuit help them: their miss is the loops' own steady error, which the pursuit does
# not null (pursuit_time 0).  docs/design/tuning-rationale.md, the PID baseline, has the figures.
VARIABLES = (autopilot_variables(u_ref=2.0, follow_flow=False, pursuit_time=0.0)
             + pid_variables(PidGains(), shared_count()))
