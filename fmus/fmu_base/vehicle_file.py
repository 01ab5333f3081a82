# vehicle_file.py - the vehicle file: what identification found, as versioned data
"""The vehicle file (``vehicle.json``): a plant FMU's identified model and envelope.

``auvdock identify`` writes it from trials of a plant FMU; the autopilots
carry it in their resources and design from it.  It is data, never code: a
JSON object whose schema is the dataclass :class:`VehicleFile` below, read by
:func:`read_vehicle_file` (which checks every field's type, shape, range and
the format version, and names the field it refuses) and written by
:func:`write_vehicle_file` (round trip exact: floats are written as their
shortest repr, which JSON reads back to the same double).

Units are SI: m, s, rad, and rps for the propeller; body frame.  The fields:

* ``source``: the plant FMU identified (file name, modelName, GUID, SHA-256)
  and the parameters it was given;
* ``identification``: the programme that was flown (seeds, lengths, sample
  step, number of captive tests);
* ``coefficients``: the design model, per degree of freedom the coefficient of
  each regressor of :data:`REGRESSORS` (the model form,
  ``auvdock_smc.design_model``), nu_r_dot[dof] = sum theta phi;
* ``fit``: per degree of freedom, R^2 and RMS residual on the fitted data and
  R^2 on a held-out programme, and whether the vehicle can actuate it;
* ``limits``: each actuator's position limits (lower, upper) and how each was
  found (identified from a named trial, or given by a flag);
* ``servo``: first-order lags and rate limits of the propeller and the fins;
* ``roll_authority``: whether the stern-plane halves roll the vehicle, with
  the measured differential effectiveness and its significance;
* ``speed_table``: the steady surge speed at each propeller speed tried;
* ``turning``: the steady turning radius at the rudder limit;
* ``recovery``: the largest yaw rate and pitch the vehicle was brought back from.
"""
from dataclasses import MISSING, dataclass, field, fields, is_dataclass
import json
import math
import os
from pathlib import Path
import typing
from typing import Any, Optional, Union

__all__ = ["FORMAT", "VERSION", "DOFS", "FEATURES", "REGRESSORS", "ACTUATORS", "VehicleFileError",
           "SourceFmu", "Programme", "DofFit", "Limit", "Servo", "RollAuthority", "SpeedPoint", "SpeedTable",
           "Turn", "Recovery", "VehicleFile", "ActuatorLimits", "fin_limit", "read_vehicle_file",
           "write_vehicle_file", "vehicle_from_json", "vehicle_to_json"]

FORMAT = "auvdock-vehicle"
VERSION = 1

DOFS = ("u", "v", "w", "p", "q", "r")

# The design model's regressors, by name: nu_r = (u v w p q r) through the water, d_r the
# rudder, d_s = d_sp + d_ss the stern-plane sum, d_rol = d_sp - d_ss their difference,
# n the propeller [rps].  The functions are auvdock_smc.design_model.features.
FEATURES = ("u|u|", "n|n|", "n+ u", "v r", "w q", "u2 d_r^2", "u2 (d_sp^2 + d_ss^2)", "sin theta",
            "u v", "u r", "u2 d_r", "v|v|", "r|r|", "u p", "cos theta sin phi",
            "u w", "u q", "u2 d_s", "w|w|", "q|q|", "cos theta cos phi",
            "p", "p|p|", "u2 d_rol", "p r", "p q", "v p", "w p", "q r",
            "u", "v", "w", "q", "r", "|v| r", "|w| q")

# The manoeuvring model's terms (Abkowitz 1964; Fossen 2021, sec. 6.4), in the
# plane each acts in.  Longitudinal: axial drag and thrust, heave and pitch lift
# (u w, u q), the stern planes, quadratic cross-flow drag (w|w|, q|q|) with its
# cross term |w| q (the drag of each strip goes with |w + x q| (w + x q), whose
# expansion for |x q| < |w| is w|w| + 2 |w| x q + ...: not the sum of a w and a
# q part; smooth at q = 0, so the model linearises at trim), linear damping that
# does not fade with speed (w, q; u), restoring terms and the Coriolis products.
# Lateral: the same for sway, roll and yaw, the rudder, the stern planes'
# difference, and the propeller's torque.
_LONGITUDINAL = ("u|u|", "n|n|", "n+ u", "v r", "w q", "u2 d_r^2", "u2 (d_sp^2 + d_ss^2)", "sin theta",
                 "u w", "u q", "u2 d_s", "w|w|", "q|q|", "cos theta cos phi", "v p", "p r",
                 "u", "w", "q", "|w| q")
_LATERAL = ("u v", "u r", "u2 d_r", "v|v|", "r|r|", "u p", "cos theta sin phi", "w p", "p",
            "u2 d_rol", "n|n|", "n+ u", "q r", "p q", "v", "r", "|v| r")

# The regressors of each degree of freedom: every term of its plane.  The
# accelerations are M^-1 times the forces, and M couples surge, heave and pitch
# (z_g, Z_qdot, M_wdot) and sway, roll and yaw (z_g, Y_rdot, N_vdot), so a term
# of any force of a plane reaches every acceleration of it.
REGRESSORS = {"u": _LONGITUDINAL, "w": _LONGITUDINAL, "q": _LONGITUDINAL,
              "v": _LATERAL, "p": _LATERAL, "r": _LATERAL}

# the plant's actuators, as its outputs name their actual positions
ACTUATORS = ("n", "delta_r", "delta_sp", "delta_ss")

_PI = math.pi


class VehicleFileError(ValueError):
    """A vehicle file that is not one: malformed, of another version, or out of range.

    Attributes
    ----------
    field : str
        The dotted path of the offending field (``limits.delta_r.upper``).
    """

    def __init__(self, field_path, problem):
        super().__init__(f"{field_path}: {problem}")
        self.field = field_path


def _range(lo=None, hi=None, unit=""):
    """Field metadata: the closed range a number must lie in, and its unit (for messages)."""
    return {"range": (lo, hi), "unit": unit}


@dataclass(frozen=True)
class SourceFmu:
    """The plant FMU identified."""

    file: str                 # its file name
    model_name: str           # modelDescription modelName
    guid: str                 # modelDescription guid
    sha256: str               # of the .fmu file
    parameters: dict[str, float]   # start values given to it for the trials (name -> value)


@dataclass(frozen=True)
class Programme:
    """The identification programme flown."""

    seed: int
    held_out_seed: int
    legs: tuple[float, ...] = field(metadata=_range(0.0, 1e3, "rps"))     # propeller speed of each leg
    leg_duration: float = field(metadata=_range(1.0, 3600.0, "s"))
    step: float = field(metadata=_range(1e-4, 1.0, "s"))
    fin_amplitude: float = field(metadata=_range(0.0, _PI / 2, "rad"))   # largest fin command flown
    excitation: float = field(metadata=_range(0.0, 1.0))     # of the full programme's zig-zags and steps
    captive_tests: int = field(metadata=_range(0, 10 ** 7))
    samples: int = field(metadata=_range(1, 10 ** 9))                    # rows of the fit


@dataclass(frozen=True)
class DofFit:
    """How well one degree of freedom's accelerations are fitted."""

    actuated: bool            # the vehicle can command this DOF (roll without roll authority: no)
    r2_fitted: float = field(metadata=_range(-1e9, 1.0))
    r2_held_out: float = field(metadata=_range(-1e9, 1.0))
    rms_residual: float = field(metadata=_range(0.0, 1e6, "m/s^2 or rad/s^2"))


@dataclass(frozen=True)
class Limit:
    """An actuator's position limits and how they were found."""

    lower: float              # [rad] or [rps]
    upper: float
    found: str                # 'identified' or 'given'
    how: str                  # the trial and what was seen, or the flag


@dataclass(frozen=True)
class Servo:
    """First-order lags with rate limits: x_dot = clip((sat(x_cmd) - x) / T, +-rate)."""

    T_prop: float = field(metadata=_range(0.0, 100.0, "s"))
    T_fin: float = field(metadata=_range(0.0, 100.0, "s"))
    prop_rate_max: float = field(metadata=_range(0.0, 1e4, "rps/s"))
    fin_rate_max: float = field(metadata=_range(0.0, 1e3, "rad/s"))
    how: str = ""


@dataclass(frozen=True)
class RollAuthority:
    """Whether a differential stern-plane deflection rolls the vehicle.

    ``effectiveness`` is dp/dt per u^2 (delta_sp - delta_ss) [rad/s^2 per (m/s)^2 rad],
    fitted on a differential-command trial; ``t_statistic`` is it over its standard
    error, and ``present`` is |t| above ``threshold`` with the achieved differential
    deflection at least ``min_differential``.
    """

    present: bool
    effectiveness: float
    t_statistic: float
    threshold: float = field(metadata=_range(0.0, 1e6))
    differential: float = field(metadata=_range(0.0, _PI, "rad"))   # largest achieved |d_sp - d_ss|
    min_differential: float = field(metadata=_range(0.0, _PI, "rad"))
    how: str = ""


@dataclass(frozen=True)
class SpeedPoint:
    """Steady straight-and-level surge speed at one propeller speed."""

    n: float = field(metadata=_range(-1e3, 1e3, "rps"))
    u: float = field(metadata=_range(-20.0, 20.0, "m/s"))


@dataclass(frozen=True)
class SpeedTable:
    """Steady speeds over the propeller's range, and how they were flown."""

    points: tuple[SpeedPoint, ...]
    how: str = ""


@dataclass(frozen=True)
class Turn:
    """A steady turn at the rudder limit."""

    radius: float = field(metadata=_range(0.0, 1e4, "m"))
    rudder: float = field(metadata=_range(-_PI / 2, _PI / 2, "rad"))
    n: float = field(metadata=_range(-1e3, 1e3, "rps"))
    u: float = field(metadata=_range(-20.0, 20.0, "m/s"))     # steady surge in the turn
    yaw_rate: float = field(metadata=_range(-10.0, 10.0, "rad/s"))
    how: str = ""


@dataclass(frozen=True)
class Recovery:
    """The largest yaw rate and pitch angle the vehicle was brought back from by a trials
    autopilot (None: from every level tried, up to the full-rudder turn's rate and the
    autopilot's largest pitch).  A hull that spins once it turns hard, or runs away in pitch
    once pitched far, has them; an autopilot must keep below them."""

    yaw_rate: Optional[float] = field(default=None, metadata=_range(0.0, 10.0, "rad/s"))
    pitch: Optional[float] = field(default=None, metadata=_range(0.0, _PI / 2, "rad"))
    how: str = ""


def fin_limit(limits: dict[str, "Limit"]) -> float:
    """The deflection every fin of ``limits`` (actuator -> Limit) reaches both ways [rad]."""
    return min(min(-limits[a].lower, limits[a].upper) for a in ACTUATORS[1:])


class ActuatorLimits:
    """``fin_max`` and ``n_max`` of a class with a ``limits`` table (actuator -> Limit)."""

    @property
    def fin_max(self) -> float:
        """The smallest fin limit, either side [rad]: every fin can reach +-fin_max."""
        return fin_limit(self.limits)

    @property
    def n_max(self) -> float:
        """The propeller's forward limit [rps]."""
        return self.limits["n"].upper


@dataclass(frozen=True)
class VehicleFile(ActuatorLimits):
    """Everything ``auvdock identify`` found about one plant FMU (module docstring)."""

    source: SourceFmu
    identification: Programme
    coefficients: dict[str, dict[str, float]]
    fit: dict[str, DofFit]
    limits: dict[str, Limit]
    servo: Servo
    roll_authority: RollAuthority
    speed_table: SpeedTable
    turning: Turn
    recovery: Recovery
    version: int = VERSION
    format: str = FORMAT
    notes: Optional[str] = None

    def __post_init__(self):
        _check_semantics(self)

    def theta(self, dof: str) -> tuple[float, ...]:
        """The coefficients of ``dof`` in the order of ``REGRESSORS[dof]``."""
        return tuple(self.coefficients[dof][name] for name in REGRESSORS[dof])



def _check_semantics(v):
    """The cross-field rules the types cannot say."""
    if v.format != FORMAT:
        raise VehicleFileError("format", f"{v.format!r} is not {FORMAT!r}")
    if v.version != VERSION:
        raise VehicleFileError("version", f"{v.version!r} is not {VERSION} (this reader reads "
                                          f"version {VERSION} files)")
    for what, table, names in (("coefficients", v.coefficients, DOFS), ("fit", v.fit, DOFS),
                               ("limits", v.limits, ACTUATORS)):
        missing = [k for k in names if k not in table]
        extra = [k for k in table if k not in names]
        if missing or extra:
            raise VehicleFileError(f"{what}.{(missing or extra)[0]}",
                                   "missing" if missing else f"not one of {', '.join(names)}")
    for dof in DOFS:
        have, want = v.coefficients[dof], REGRESSORS[dof]
        missing = [k for k in want if k not in have]
        extra = [k for k in have if k not in want]
        if missing or extra:
            raise VehicleFileError(f"coefficients.{dof}.{(missing or extra)[0]}",
                                   "missing" if missing else f"not a regressor of {dof} "
                                   f"({', '.join(want)})")
    for name in ACTUATORS:
        lim, path = v.limits[name], f"limits.{name}"
        if not lim.lower < 0.0 < lim.upper:
            raise VehicleFileError(path, f"lower {lim.lower!r} < 0 < upper {lim.upper!r} does not hold")
        top = 1e3 if name == "n" else _PI / 2
        if lim.upper > top or lim.lower < -top:
            raise VehicleFileError(path, f"beyond +-{top:g} {'rps' if name == 'n' else 'rad'}")
        if lim.found not in ("identified", "given"):
            raise VehicleFileError(f"{path}.found", f"{lim.found!r} is not 'identified' or 'given'")
    if not v.speed_table.points:
        raise VehicleFileError("speed_table.points", "empty")
    ns = [pt.n for pt in v.speed_table.points]
    if any(b <= a for a, b in zip(ns, ns[1:])):
        raise VehicleFileError("speed_table.points", "propeller speeds not strictly increasing")


# ---------------------------------------------------------------------------- JSON mapping
def _problem(path, expected, value):
    return VehicleFileError(path, f"expected {expected}, got {type(value).__name__} {value!r}"[:200])


def _read(tp, value, path, meta=None):
    """``value`` (decoded JSON) checked against the type ``tp``; returns the Python value."""
    origin = typing.get_origin(tp)
    if origin is typing.Union:                     # Optional[X]
        inner = [a for a in typing.get_args(tp) if a is not type(None)][0]
        return None if value is None else _read(inner, value, path, meta)
    if is_dataclass(tp):
        if not isinstance(value, dict):
            raise _problem(path, "an object", value)
        hints = typing.get_type_hints(tp)
        names = {f.name for f in fields(tp)}
        extra = [k for k in value if k not in names]
        if extra:
            raise VehicleFileError(f"{path}.{extra[0]}" if path else extra[0], "not a field of the format")
        kwargs = {}
        for f in fields(tp):
            sub = f"{path}.{f.name}" if path else f.name
            if f.name not in value:
                if f.default is MISSING:
                    raise VehicleFileError(sub, "missing")
                continue                             # an optional field: its default
            kwargs[f.name] = _read(hints[f.name], value[f.name], sub, f.metadata)
        return tp(**kwargs)
    if origin is dict:
        key_type, val_type = typing.get_args(tp)
        if not isinstance(value, dict):
            raise _problem(path, "an object", value)
        return {k: _read(val_type, v, f"{path}.{k}", meta) for k, v in value.items()}
    if origin is tuple:
        item_type = typing.get_args(tp)[0]
        if not isinstance(value, list):
            raise _problem(path, "an array", value)
        return tuple(_read(item_type, v, f"{path}[{i}]", meta) for i, v in enumerate(value))
    if tp is bool:
        if not isinstance(value, bool):
            raise _problem(path, "true or false", value)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise _problem(path, "a string", value)
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _problem(path, "an integer", value)
        return _in_range(value, path, meta)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _problem(path, "a number", value)
        if not math.isfinite(value):
            raise VehicleFileError(path, f"{value!r} is not finite")
        return _in_range(float(value), path, meta)
    raise TypeError(f"{path}: the schema has a type the reader does not know ({tp!r})")


def _in_range(value, path, meta):
    lo, hi = (meta or {}).get("range", (None, None))
    unit = (meta or {}).get("unit", "")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise VehicleFileError(path, f"{value!r} is outside [{lo:g}, {hi:g}]{' ' + unit if unit else ''}")
    return value


def _write(value):
    if is_dataclass(value):
        return {f.name: _write(getattr(value, f.name)) for f in fields(value)
                if not (f.name == "notes" and value.notes is None)}
    if isinstance(value, dict):
        return {k: _write(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_write(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"cannot write a non-finite number ({value!r})")
    return value


def vehicle_from_json(data: Any) -> VehicleFile:
    """A :class:`VehicleFile` from decoded JSON, every field checked (raises VehicleFileError)."""
    if not isinstance(data, dict):
        raise _problem("(file)", "a JSON object", data)
    if data.get("format") != FORMAT:
        raise VehicleFileError("format", f"{data.get('format')!r} is not {FORMAT!r}")
    if data.get("version") != VERSION:       # before the fields: another version may differ in them
        raise VehicleFileError("version", f"{data.get('version')!r} is not {VERSION} (this reader "
                                          f"reads version {VERSION} files)")
    return _read(VehicleFile, data, "")


def vehicle_to_json(vehicle: VehicleFile) -> dict:
    """The JSON object (dicts, lists, numbers) of a :class:`VehicleFile`."""
    return _write(vehicle)


def read_vehicle_file(path: Union[str, os.PathLike]) -> VehicleFile:
    """Read and check a vehicle file; raises VehicleFileError naming the field it refuses."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise VehicleFileError("(file)", f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        data = json.loads(text, parse_constant=lambda c: math.nan)
    except json.JSONDecodeError as exc:
        raise VehicleFileError("(file)", f"not JSON: {exc}") from None
    return vehicle_from_json(data)


def write_vehicle_file(path: Union[str, os.PathLike], vehicle: VehicleFile) -> Path:
    """Write ``vehicle`` as JSON (atomically: a failed write leaves an existing file as it was)."""
    path = Path(path)
    text = json.dumps(vehicle_to_json(vehicle), indent=1, allow_nan=False) + "\n"
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path
