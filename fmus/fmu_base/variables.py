# variables.py - the declarative variable table every auvdock FMU registers, and what follows from it
"""One table per FMU: every variable's name, causality, variability, type, unit, range, start,
description and value reference, in the order the FMU registers them.

The table is the one source of an FMU's interface.  ``CheckedSlave.register_variables``
registers it (inputs and parameters become attributes at their start values, outputs read
through the getters the shell gives); the SSP connectors (:func:`connectors`) and the
OSP-IS variable groups (:func:`osp_groups`) of the scenarios are read from it, not from a
built FMU; the FMU pages' interface tables are generated from the modelDescription it makes.

Value references are explicit: pythonfmu numbers the variables 0, 1, 2, ... in the order
they are registered, and registration refuses a row whose ``vr`` is not that number, so a
table that does not say what the FMU does fails the build.  The order is deliberate and the
same in every FMU: the inputs, in the order of :mod:`auvdock_fmu_base.signals`, then the
outputs, then the parameters (an autopilot puts its control law's own outputs and
parameters after the shared interface, so that both autopilots have the shared variables at
the same value references).
"""
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import StrEnum
import math
from typing import Optional, Union

from .signals import OSP_GROUPS

__all__ = ["Variable", "Causality", "UNITS", "TYPES", "VariableTableError", "table_problems", "connectors",
           "osp_groups"]

# Unit name -> SI base-unit exponents for <UnitDefinitions>.
UNITS = {
    "m": {"m": "1"},
    "m/s": {"m": "1", "s": "-1"},
    "m/s2": {"m": "1", "s": "-2"},
    "rad": {"rad": "1"},
    "rad/s": {"rad": "1", "s": "-1"},
    "1/s": {"s": "-1"},
    "s": {"s": "1"},
    "1": {},
}
TYPES = ("Real", "Integer", "Boolean")
_VARIABILITIES = ("fixed", "tunable", "discrete", "continuous")


class Causality(StrEnum):
    """FMI 2.0 causality of a variable (the three our FMUs have)."""

    INPUT = "input"
    OUTPUT = "output"
    PARAMETER = "parameter"


class VariableTableError(ValueError):
    """A variable table that does not describe what the FMU registers."""


@dataclass(frozen=True)
class Variable:
    """One row of an FMU's variable table.

    Attributes
    ----------
    vr : int                 value reference: the row's place in the registration order
    name : str
    causality : Causality
    description : str        frame and unit in words too (tools show it)
    type : str               'Real', 'Integer' or 'Boolean'
    unit : str, optional     a key of :data:`UNITS` (Real only)
    min, max : float, optional   declared range; a value set outside it is rejected
    start : optional         inputs and parameters: the value at instantiation; outputs: None
    variability : str, optional  FMI 2.0 variability; None: fixed for a parameter, continuous
                             for a Real, discrete otherwise
    depends_on : tuple of str    outputs: the inputs they depend on directly and, for the
                             initial unknowns, the parameters they are computed from
    """

    vr: int
    name: str
    causality: Causality
    description: str
    type: str = "Real"
    unit: Optional[str] = None
    min: Optional[float] = None
    max: Optional[float] = None
    start: Union[float, int, bool, None] = None
    variability: Optional[str] = None
    depends_on: tuple = ()

    @property
    def fmi_variability(self) -> str:
        """The variability the FMU declares (the default of the causality and type where None)."""
        if self.variability is not None:
            return self.variability
        if self.causality == Causality.PARAMETER:
            return "fixed"
        return "continuous" if self.type == "Real" else "discrete"


def table_problems(table: Sequence[Variable]) -> list:
    """What makes ``table`` wrong, one line each (empty if nothing): value references not 0, 1,
    2, ... in order, a name twice, a type, unit or variability FMI does not have, a start
    value missing, of the wrong type or outside the range, an output with a start, a
    dependency on no variable of the table."""
    out, names = [], {v.name for v in table}
    seen = set()
    for i, v in enumerate(table):
        where = f"{v.name} (vr {v.vr})"
        if v.vr != i:
            out.append(f"{where}: registered as number {i}, so its value reference is {i}")
        if v.name in seen:
            out.append(f"{where}: declared twice")
        seen.add(v.name)
        if v.causality not in tuple(Causality):
            out.append(f"{where}: causality {v.causality!r}")
        if v.type not in TYPES:
            out.append(f"{where}: type {v.type!r} is not one of {', '.join(TYPES)}")
        if v.unit is not None and (v.unit not in UNITS or v.type != "Real"):
            out.append(f"{where}: unit {v.unit!r} (a key of UNITS, on a Real)")
        if v.variability is not None and v.variability not in _VARIABILITIES:
            out.append(f"{where}: variability {v.variability!r}")
        out += [f"{where}: depends on {d!r}, which is not in the table"
                for d in v.depends_on if d not in names]
        if v.causality == Causality.OUTPUT:
            if v.start is not None:
                out.append(f"{where}: an output has no start value")
            continue
        kind = {"Real": (int, float), "Integer": (int,), "Boolean": (bool,)}.get(v.type, ())
        wrong_bool = v.type != "Boolean" and isinstance(v.start, bool)
        if v.start is None or not isinstance(v.start, kind) or wrong_bool:
            out.append(f"{where}: start {v.start!r} is not a {v.type}")
        elif v.type != "Boolean":
            if isinstance(v.start, float) and not math.isfinite(v.start):
                out.append(f"{where}: start {v.start!r} is not finite")
            if (v.min is not None and v.start < v.min) or (v.max is not None and v.start > v.max):
                out.append(f"{where}: start {v.start!r} is outside [{v.min}, {v.max}]")
    return out


def connectors(table: Iterable[Variable]) -> dict:
    """The SSP connectors of an FMU, name -> (kind, type), in the table's order."""
    return {v.name: (str(v.causality), v.type) for v in table}


def osp_groups(table: Iterable[Variable]) -> tuple:
    """The OSP-IS variable groups (type, name, variables) that the FMU's variables fill, in the
    order their first variable comes in the table; a group takes the members the FMU has
    (:data:`auvdock_fmu_base.signals.OSP_GROUPS`)."""
    names = [v.name for v in table]
    groups = [(names.index(next(m for m in members if m in names)), kind, group,
               tuple(m for m in members if m in names))
              for kind, group, members in OSP_GROUPS if any(m in names for m in members)]
    return tuple((kind, group, members) for _, kind, group, members in sorted(groups))
