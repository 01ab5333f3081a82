# interface.py - the Navigation FMU's variable table (auvdock_fmu_base.variables)
"""Every variable of the Navigation FMU, in registration order: the inputs (the true signals,
named as the plant's and the launcher's outputs), the outputs (each signal's estimate,
``<name>_nav``, the fix counts and the filter's own belief), then the parameters (the switch
to the truth, the seed and the sensor figures of :class:`NavigationParams`)."""
from dataclasses import fields

from auvdock_fmu_base.signals import (
    CURRENT,
    CURRENT_RATE,
    LAUNCHER,
    NAVIGATED,
    RIGID_BODY_STATES,
    SIGNAL_UNITS,
    navigated,
)
from auvdock_fmu_base.variables import Causality, Variable

from .parameters import MAX_WATER, PARAMETER_DOCS, SIGNED, NavigationParams

__all__ = ["VARIABLES", "COUNTS"]

IN, OUT, PAR = Causality.INPUT, Causality.OUTPUT, Causality.PARAMETER
_SOURCE = {**dict.fromkeys(RIGID_BODY_STATES, "plant"),
           **dict.fromkeys(CURRENT + CURRENT_RATE + LAUNCHER, "launcher")}
# the count outputs: name -> (key of Navigator.counts, description)
COUNTS = {"lbl_fixes": ("lbl", "LBL fixes taken into the filter (the homing re-plans at each)"),
          "usbl_fixes": ("usbl", "USBL/SSBL fixes of the station taken into the filter"),
          "camera_fixes": ("camera", "camera fixes of the station taken into the filter"),
          "rejected_fixes": ("rejected", "measurements refused by the 5-sigma innovation gate")}
_N = len(NAVIGATED)
_OUT = 2 * _N                    # the first output after the estimates
_PAR = _OUT + len(COUNTS) + 2    # the first parameter


def _figure(vr, f):
    """The parameter row of the NavigationParams field ``f`` (a sensor figure, or a switch)."""
    unit, text = PARAMETER_DOCS[f.name]
    if isinstance(f.default, bool):
        return Variable(vr, f.name, PAR, text, type="Boolean", start=f.default, variability="fixed")
    lo, hi = (-MAX_WATER, MAX_WATER) if f.name in SIGNED else (0.0, None)
    return Variable(vr, f.name, PAR, text, unit=unit if unit != "1" else None, min=lo, max=hi,
                    start=float(f.default), variability="fixed")


VARIABLES = (
    tuple(Variable(i, name, IN, f"true {name} (from the {_SOURCE[name]} output {name})",
                   unit=SIGNAL_UNITS[name], start=0.0)
          for i, name in enumerate(NAVIGATED))
    # direct feed-through: the sensors sample the inputs at this communication point
    + tuple(Variable(_N + i, navigated(name), OUT,
                     f"navigation estimate of {name} (feeds the controller input {name})",
                     unit=SIGNAL_UNITS[name], depends_on=NAVIGATED)
            for i, name in enumerate(NAVIGATED))
    + tuple(Variable(_OUT + i, name, OUT, text, type="Integer", depends_on=NAVIGATED)
            for i, (name, (_, text)) in enumerate(COUNTS.items()))
    + (Variable(_OUT + 4, "position_sigma", OUT, "1-sigma horizontal position error the filter believes",
                unit="m", depends_on=NAVIGATED),
       Variable(_OUT + 5, "relative_sigma", OUT,
                "1-sigma error of the station relative to the vehicle the filter believes", unit="m",
                depends_on=NAVIGATED),
       Variable(_PAR, "perfect", PAR, "true: the outputs are the true inputs (no sensors, no filter)",
                type="Boolean", start=False, variability="fixed"),
       Variable(_PAR + 1, "seed", PAR, "seed of every sensor's noise and bias", type="Integer", min=0,
                max=2 ** 31 - 1, start=0, variability="fixed"))
    + tuple(_figure(_PAR + 2 + i, f) for i, f in enumerate(fields(NavigationParams)))
)
