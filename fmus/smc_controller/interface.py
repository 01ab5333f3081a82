# interface.py - the SmcController FMU's variable table (auvdock_fmu_base.variables)
"""Every variable of the SmcController FMU: the autopilots' shared rows
(:mod:`auvdock_guidance.autopilot_interface`), then the sliding-mode law's own: its sliding
variables (outputs), then its gains (parameters), mode by mode.

:func:`smc_variables` makes the law's rows from an :class:`SmcGains`, so that the FMU's
defaults are whatever gains it is given."""
from auvdock_fmu_base.variables import Causality, Variable
from auvdock_guidance.autopilot_interface import autopilot_variables, shared_count
from auvdock_guidance.parameters import GuidanceParams

from .parameters import DEFAULT_GAINS, ModeGains, SmcGains

__all__ = ["VARIABLES", "SURFACES", "smc_variables"]

OUT, PAR = Causality.OUTPUT, Causality.PARAMETER
# the sliding modes, each with the unit of its sliding variable s
SURFACES = (("surge", "m/s"), ("dive", "rad/s"), ("steer", "rad/s"), ("roll", "rad/s"))
_DESIGN = (("u_design", "design speed of the linearisation", "m/s", 0.5, 2.6),
           ("e_max", "cross-track errors enter s clipped to this", "m", 0.1, 50.0),
           ("e_int", "integrals run only inside this error band", "m", 0.0, 10.0))
_MODE_GAINS = (("lam", "reaching rate (Phi = -lam)", "1/s"), ("r", "switching gain, eq. 3.12", None),
               ("phi", "boundary-layer half-width", None))
_APPROACH = ("of the dive mode on an approach down the docking axis from the run-in, "
             "before any go-around")


def _poles(prefix: str, poles: tuple, text: str) -> list:
    return [(f"{prefix}_pole{k + 1}", f"sliding-dynamics pole {k + 1} {text}", "1/s", -10.0, 10.0, pole)
            for k, pole in enumerate(poles)]


def _mode(prefix: str, mg: ModeGains, text: str) -> list:
    return [(f"{prefix}_{attr}", f"{what} {text}", unit, 0.0, 100.0, getattr(mg, attr))
            for attr, what, unit in _MODE_GAINS]


def smc_variables(gains: SmcGains, first_vr: int) -> tuple:
    """The sliding-mode law's rows from value reference ``first_vr`` on, starting at ``gains``:
    the sliding variables s_<mode>, then the design point and error guards, then per mode its
    sliding poles (the steer mode's after a go-around beside them) and its reaching law, and
    the dive mode's gains of an approach down the axis."""
    outputs = [Variable(first_vr + i, f"s_{mode}", OUT, f"sliding variable of the {mode} mode", unit=unit)
               for i, (mode, unit) in enumerate(SURFACES)]
    rows = [(name, text, unit, lo, hi, getattr(gains, name)) for name, text, unit, lo, hi in _DESIGN]
    for mode, _ in SURFACES:
        rows += _poles(mode, gains.mode(mode).poles, f"of the {mode} mode")
        if mode == "steer":
            rows += _poles("retry_steer", gains.retry_steer_poles, "of the steer mode after a go-around")
        rows += _mode(mode, gains.mode(mode), f"of the {mode} mode")
    rows += _poles("approach_dive", gains.approach_dive.poles, _APPROACH)
    rows += _mode("approach_dive", gains.approach_dive, _APPROACH)
    first = first_vr + len(outputs)
    return tuple(outputs) + tuple(Variable(first + i, name, PAR, text, unit=unit, min=lo, max=hi, start=start)
                                  for i, (name, text, unit, lo, hi, start) in enumerate(rows))


VARIABLES = (autopilot_variables(u_ref=DEFAULT_GAINS.u_design, follow_flow=True,
                                 pursuit_time=GuidanceParams().pursuit_time)
             + smc_variables(DEFAULT_GAINS, shared_count()))
