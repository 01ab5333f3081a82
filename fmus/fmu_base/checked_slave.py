# checked_slave.py - the FMI plumbing shared by every auvdock FMU
"""A pythonfmu base class that checks what the Reference-FMUs check, in one place.

pythonfmu 0.7 turns any exception that leaves a callback into fmi2Fatal and
ignores what the initialisation callbacks return; the only non-fatal failure
it can report is fmi2Discard from fmi2DoStep.  So this class

* never lets an exception escape a callback;
* holds a bad value back (NaN, +-inf, out of [min, max], a wrong value
  reference, a parameter set in the wrong state), logs an error that names the
  variable, and answers the next fmi2DoStep with fmi2Discard (the rejected
  value is never used, the state is not advanced, nothing is lost);
* tracks the FMI 2.0 co-simulation state machine and answers a doStep in the
  wrong state, at the wrong communication point, with a step size <= 0 or past
  the stop time with fmi2Discard and a message;
* writes units, min/max and the true ModelStructure into modelDescription.xml;
* saves and restores the instance's state (fmi2Get/SetFMUstate and its
  serialisation) as declared plain data (:mod:`auvdock_fmu_base.state_codec`):
  where it is in the FMI state machine, the value of every input and
  parameter (checked against its declared type and range), and the model's
  own state, which each subclass declares (:meth:`model_state_spec`).  The
  integrator, actuators, guidance and a plan paused mid-solve come back
  exactly.  What is derived from the parameters (a control law's design, a
  plant's coefficients) is not saved: it is rebuilt by :meth:`initialize`
  where the parameters differ from those it was built from.

  pythonfmu 0.7 turns an exception in fmi2SetFMUstate or
  fmi2DeSerializeFMUstate into fmi2Fatal and has no other failure status for
  them, so a state that is refused (bytes of another format or FMU, a field
  of the wrong type, shape or range, parameters the model cannot be built
  from) is answered as a bad value is: an error logged that names the field,
  the instance's state kept, and fmi2Discard at the next fmi2DoStep.

Subclasses register their variable table (:mod:`auvdock_fmu_base.variables`) with
:meth:`register_variables` (a test FMU may call :meth:`add_variable` itself) and implement
:meth:`initialize` (at exitInitializationMode) and :meth:`advance`; one with
state between steps declares it with :meth:`model_state_spec`,
:meth:`model_state` and :meth:`set_model_state`.
"""
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
import math
from typing import Annotated, Optional
from xml.etree.ElementTree import SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

from .state_codec import (
    Count,
    Items,
    Num,
    StateFormatError,
    Text,
    decode_state,
    encode_state,
    optional,
    record_of,
)
from .variables import UNITS, Causality, Variable, VariableTableError, table_problems

__all__ = ["CheckedSlave", "StepRejected", "UNITS", "VariableTableError"]

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean}
_CAUSALITIES = {Causality.INPUT: Fmi2Causality.input, Causality.OUTPUT: Fmi2Causality.output,
                Causality.PARAMETER: Fmi2Causality.parameter}

# FMI 2.0 co-simulation states (spec sec. 4.2.4).
INSTANTIATED = "instantiated"
INITIALIZATION = "initializationMode"
STEP_COMPLETE = "stepComplete"
TERMINATED = "terminated"
_FMI_STATES = (INSTANTIATED, INITIALIZATION, STEP_COMPLETE, TERMINATED)
_INT_RANGE = (-2 ** 31, 2 ** 31 - 1)      # fmi2Integer


@dataclass
class FmiProgress:
    """Where an instance is: its FMI state, its time grid, and the calls rejected since the last step."""

    fmi_state: Annotated[str, Text(choices=_FMI_STATES)]
    start_time: float
    stop_time: Optional[float]
    next_time: Optional[float]
    initialized: bool
    faults: Annotated[list[Annotated[str, Text(max_len=8192)]], Items(1000)]


class StepRejected(Exception):
    """Raised by :meth:`CheckedSlave.advance` for a step the model cannot take."""


class CheckedSlave(Fmi2Slave):
    """Fmi2Slave with call-sequence and value checks (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._meta = {}          # name -> unit, min, max, output dependencies
        self._faults = []        # rejected calls and values, reported at the next doStep
        self._fmi_state = INSTANTIATED
        self._start_time = 0.0
        self._stop_time = None
        self._next_time = None   # the communication point the next doStep must start at
        self._initialized = False  # initialize() has run with the current parameters
        self._built_from = None    # (start time, parameter values) the model was last built from
        self._declared_state = None   # the declared type of the FMU state, once asked for

    # ------------------------------------------------------------------ declaration
    def register_variables(self, table: Sequence[Variable], getters: Mapping[str, Callable]) -> None:
        """Register every variable of the FMU's ``table`` (:mod:`auvdock_fmu_base.variables`), in
        its order: inputs and parameters become attributes at their start values, each output
        reads through ``getters[name]``.

        Raises
        ------
        VariableTableError
            Where the table is not what the FMU registers: a row whose value reference is not
            the one pythonfmu assigns it (its place in the registration order), an output
            without a getter (or a getter for no output), or any of
            :func:`~auvdock_fmu_base.variables.table_problems`.  The builder instantiates the
            slave to write its modelDescription, so such a table fails ``auvdock build``.
        """
        outputs = {v.name for v in table if v.causality == Causality.OUTPUT}
        problems = (table_problems(table)
                    + [f"{n}: an output without a getter" for n in outputs - set(getters)]
                    + [f"{n}: a getter, but no output of that name" for n in set(getters) - outputs])
        if problems:
            raise VariableTableError(f"{type(self).__name__}'s variable table: " + "; ".join(problems))
        for v in table:
            if v.causality != Causality.OUTPUT:
                setattr(self, v.name, v.start)
            self.add_variable(v.name, v.type, causality=_CAUSALITIES[v.causality], description=v.description,
                              unit=v.unit, vmin=v.min, vmax=v.max,
                              variability=Fmi2Variability[v.fmi_variability],
                              depends_on=list(v.depends_on) or None, getter=getters.get(v.name))
            assigned = self.vars[len(self.vars) - 1].value_reference
            if assigned != v.vr:
                raise VariableTableError(f"{type(self).__name__}: {v.name} is declared with value reference "
                                         f"{v.vr}, but pythonfmu assigned it {assigned}")

    def add_variable(self, name, kind="Real", *, causality, description, unit=None,
                     vmin=None, vmax=None, variability=None, initial=None,
                     depends_on=None, getter=None):
        """Register a variable; inputs and parameters are stored as attributes of that name.

        Parameters
        ----------
        name : str
        kind : {'Real', 'Integer', 'Boolean'}
        causality : Fmi2Causality
        description : str
            Put the frame and unit in words here too; tools show it.
        unit : str, optional
            A key of :data:`UNITS`.
        vmin, vmax : float, optional
            Declared range; a value set outside it is rejected.
        variability, initial : optional
            As in FMI 2.0; parameters default to fixed, outputs to calculated.
        depends_on : sequence of str, optional
            For outputs: the inputs they depend on directly (default: none) and,
            for initial unknowns, the parameters they are computed from.
        getter : callable, optional
            For outputs computed from internal state.
        """
        if variability is None:
            variability = {Fmi2Causality.parameter: Fmi2Variability.fixed}.get(
                causality, Fmi2Variability.continuous if kind == "Real" else Fmi2Variability.discrete)
        if causality == Fmi2Causality.output and initial is None:
            initial = Fmi2Initial.calculated
        setter = None
        if causality in (Fmi2Causality.input, Fmi2Causality.parameter):
            setter = self._checked_setter(name, kind, vmin, vmax, variability,
                                          causality == Fmi2Causality.parameter)
        var = _TYPES[kind](name, causality=causality, description=description,
                           variability=variability, initial=initial, getter=getter,
                           setter=setter)
        self.register_variable(var, nested=False)
        self._meta[name] = dict(unit=unit, vmin=vmin, vmax=vmax, depends_on=depends_on)

    def _checked_setter(self, name, kind, vmin, vmax, variability, parameter):
        def setter(value):
            problem = self._value_problem(name, kind, value, vmin, vmax, variability)
            if problem:
                self._reject(f"{name} = {value!r} rejected: {problem}; "
                             f"keeping {getattr(self, name)!r}")
            else:
                setattr(self, name, value)
                if parameter:
                    # the model follows its parameters (a discrete input, such as a count
                    # of fixes, is read at each step and needs no new model)
                    self._initialized = False
        return setter

    def _value_problem(self, name, kind, value, vmin, vmax, variability):
        if variability == Fmi2Variability.fixed and self._fmi_state not in (INSTANTIATED, INITIALIZATION):
            return f"a fixed parameter cannot be set in state {self._fmi_state}"
        if kind == "Real":
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                return f"not a number ({type(value).__name__})"
            if not math.isfinite(value):
                return "not finite"
        if vmin is not None and value < vmin:
            return f"below its minimum {vmin}"
        if vmax is not None and value > vmax:
            return f"above its maximum {vmax}"
        return None

    def _reject(self, message):
        self._faults.append(message)
        self.log(message, Fmi2Status.error)

    # ------------------------------------------------------------------ FMI callbacks
    def setup_experiment(self, start_time, stop_time, tolerance):
        if self._fmi_state != INSTANTIATED:
            self._reject(f"fmi2SetupExperiment: illegal call sequence in state {self._fmi_state}")
            return
        self._start_time = float(start_time)
        self._stop_time = None if stop_time is None else float(stop_time)

    def enter_initialization_mode(self):
        if self._fmi_state != INSTANTIATED:
            self._reject(f"fmi2EnterInitializationMode: illegal call sequence in state {self._fmi_state}")
            return
        self._fmi_state = INITIALIZATION

    def exit_initialization_mode(self):
        if self._fmi_state != INITIALIZATION:
            self._reject(f"fmi2ExitInitializationMode: illegal call sequence in state {self._fmi_state}")
            return
        self._ensure_initialized("fmi2ExitInitializationMode")
        self._fmi_state = STEP_COMPLETE
        self._next_time = self._start_time

    def _ensure_initialized(self, call):
        # Outputs read in initialization mode must already follow the
        # parameters, so the model is set up on demand and again whenever a
        # parameter changes before exitInitializationMode.
        if self._initialized:
            return
        try:
            self.initialize(self._start_time)
            self._initialized = True
            self._built_from = self._build_key()
        except Exception as exc:  # noqa: BLE001 - anything escaping here is fmi2Fatal
            self._reject(f"{call}: {exc}")

    def do_step(self, current_time, step_size):
        try:
            problem = self._step_problem(current_time, step_size)
            if problem:
                self.log(f"fmi2DoStep(t={current_time}, h={step_size}): {problem}", Fmi2Status.error)
                return False
            if self._faults:
                self.log(f"fmi2DoStep(t={current_time}) discarded, {len(self._faults)} rejected "
                         f"call(s) since the last step: " + "; ".join(self._faults), Fmi2Status.error)
                self._faults.clear()
                return False
            self.advance(current_time, step_size)
        except StepRejected as exc:
            self.log(f"fmi2DoStep(t={current_time}, h={step_size}): {exc}", Fmi2Status.error)
            return False
        except Exception as exc:  # noqa: BLE001 - anything escaping here is fmi2Fatal
            self.log(f"fmi2DoStep(t={current_time}, h={step_size}): internal error "
                     f"{type(exc).__name__}: {exc}", Fmi2Status.error)
            return False
        self._next_time = current_time + step_size
        return True

    def _step_problem(self, t, h):
        if self._fmi_state != STEP_COMPLETE:
            return f"illegal call sequence in state {self._fmi_state}"
        if not (math.isfinite(t) and math.isfinite(h)):
            return "communication point and step size must be finite"
        if h <= 0.0:
            return "communicationStepSize must be > 0"
        tol = 1e-9 * max(1.0, abs(t))
        if abs(t - self._next_time) > tol:
            return f"expected currentCommunicationPoint {self._next_time!r}"
        if self._stop_time is not None and t + h > self._stop_time + tol:
            return f"the step would pass stopTime {self._stop_time!r}"
        return None

    def terminate(self):
        if self._fmi_state not in (STEP_COMPLETE, INITIALIZATION):
            self._reject(f"fmi2Terminate: illegal call sequence in state {self._fmi_state}")
            return
        self._fmi_state = TERMINATED

    # pythonfmu raises (-> Fatal) for an unknown value reference or a wrong type.
    def _set(self, cls, fname, vrs, values):
        for vr, value in zip(vrs, values):
            var = self.vars.get(vr)
            if var is None:
                self._reject(f"{fname}: no variable has value reference {vr}")
            elif not isinstance(var, cls):
                self._reject(f"{fname}: {var.name} (value reference {vr}) is a "
                             f"{type(var).__name__}, not a {cls.__name__}; rejected")
            elif var.setter is None:
                self._reject(f"{fname}: {var.name} is an output and cannot be set")
            else:
                var.setter(value)

    def _get(self, cls, fname, vrs, default):
        if self._fmi_state == INITIALIZATION:
            self._ensure_initialized(fname)
        values = []
        for vr in vrs:
            var = self.vars.get(vr)
            if isinstance(var, cls):
                try:
                    values.append(var.getter())
                    continue
                except Exception as exc:  # noqa: BLE001
                    self._reject(f"{fname}: {var.name}: {exc}")
            elif var is None:
                self._reject(f"{fname}: no variable has value reference {vr}")
            else:
                self._reject(f"{fname}: {var.name} (value reference {vr}) is a "
                             f"{type(var).__name__}, not a {cls.__name__}")
            values.append(default)
        return values

    def set_real(self, vrs, values):
        self._set(Real, "fmi2SetReal", vrs, values)

    def set_integer(self, vrs, values):
        self._set(Integer, "fmi2SetInteger", vrs, values)

    def set_boolean(self, vrs, values):
        self._set(Boolean, "fmi2SetBoolean", vrs, values)

    def get_real(self, vrs):
        return [float(v) for v in self._get(Real, "fmi2GetReal", vrs, math.nan)]

    def get_integer(self, vrs):
        return [int(v) for v in self._get(Integer, "fmi2GetInteger", vrs, 0)]

    def get_boolean(self, vrs):
        return [bool(v) for v in self._get(Boolean, "fmi2GetBoolean", vrs, False)]

    # ------------------------------------------------------------------ model hooks
    def initialize(self, start_time):
        """Set up the model from the parameters (at exitInitializationMode)."""

    def advance(self, t, h):
        """Advance the model from t to t + h; raise StepRejected to discard the step."""
        raise NotImplementedError

    # ------------------------------------------------------------------ FMU state
    def model_state_spec(self):
        """The declared type of the model's state between steps (None: it has none).

        A dataclass of plain data (see :mod:`auvdock_fmu_base.state_codec`), or a spec
        composed with :func:`~auvdock_fmu_base.state_codec.record_of`.
        """
        return None

    def model_state(self):
        """The model's state, of the declared type (called only once initialised)."""
        return None

    def set_model_state(self, state):
        """Take the model's state back (after :meth:`initialize` where the parameters changed).

        Raise ValueError for a state the model cannot take; the instance is then left as it was.
        """

    def _variables(self):
        """The inputs and parameters: the values a state restores."""
        return [v for v in self.vars.values()
                if v.causality in (Fmi2Causality.input, Fmi2Causality.parameter)]

    def _build_key(self):
        return self._start_time, tuple(getattr(self, v.name) for v in self._variables()
                                       if v.causality == Fmi2Causality.parameter)

    def _state_spec(self):
        """The declared type of the whole state (built once: the variables are registered by then)."""
        if self._declared_state is None:
            self._declared_state = self._declare_state()
        return self._declared_state

    def _declare_state(self):
        specs = {}
        for v in self._variables():
            meta = self._meta[v.name]
            if isinstance(v, Real):
                specs[v.name] = Annotated[float, Num(-math.inf if meta["vmin"] is None else meta["vmin"],
                                                     math.inf if meta["vmax"] is None else meta["vmax"])]
            elif isinstance(v, Integer):
                lo, hi = (_INT_RANGE[0] if meta["vmin"] is None else meta["vmin"],
                          _INT_RANGE[1] if meta["vmax"] is None else meta["vmax"])
                specs[v.name] = Annotated[int, Count(int(lo), int(hi))]
            else:
                specs[v.name] = bool
        model = self.model_state_spec()
        return record_of({"fmi": FmiProgress, "variables": record_of(specs),
                          "model": optional(model) if model is not None else type(None)})

    def _get_fmu_state(self):
        try:
            progress = FmiProgress(self._fmi_state, self._start_time, self._stop_time, self._next_time,
                                   self._initialized, list(self._faults))
            values = {v.name: getattr(self, v.name) for v in self._variables()}
            model = self.model_state() if self._initialized else None
            return encode_state(self._state_spec(), {"fmi": progress, "variables": values, "model": model},
                                type(self).__name__)
        except Exception as exc:  # noqa: BLE001 - anything escaping here is fmi2Fatal
            # a state that does not meet its own declaration: none is saved (the empty
            # bytes are refused by fmi2SetFMUstate), and the instance goes on
            self.log(f"fmi2GetFMUstate: the state could not be saved: {exc}", Fmi2Status.error)
            return b""

    def _set_fmu_state(self, state):
        try:
            saved = decode_state(state, self._state_spec(), type(self).__name__)
        except StateFormatError as exc:
            # a foreign or corrupt byte string: refuse it, keep the state
            self._reject(f"fmi2SetFMUstate: refused, the state is kept: {exc}")
            return
        before = dict(self.__dict__)
        try:
            self._restore(saved)
        except Exception as exc:  # noqa: BLE001 - a state the model cannot take, whatever it is
            self.__dict__.clear()
            self.__dict__.update(before)
            self._reject(f"fmi2SetFMUstate: refused, the state is kept: model: {exc}")

    def _restore(self, saved):
        """Take a decoded state: the variables, the FMI progress, and the model (rebuilt from the
        parameters first, unless it already was built from them)."""
        for name, value in saved["variables"].items():
            setattr(self, name, value)
        p = saved["fmi"]
        self._fmi_state, self._start_time, self._stop_time = p.fmi_state, p.start_time, p.stop_time
        self._next_time, self._faults, self._initialized = p.next_time, list(p.faults), p.initialized
        if saved["model"] is not None and not p.initialized:
            raise ValueError("a model state in a state that is not initialised")
        if p.initialized:
            if saved["model"] is None and self.model_state_spec() is not None:
                raise ValueError("an initialised state without its model's state")
            if self._built_from != self._build_key():
                self.initialize(self._start_time)
                self._built_from = self._build_key()
            self.set_model_state(saved["model"])

    @staticmethod
    def _fmu_state_to_bytes(state):
        return state

    @staticmethod
    def _fmu_state_from_bytes(state):
        return bytes(state)

    # ------------------------------------------------------------------ modelDescription
    def to_xml(self, model_options=dict()):  # noqa: B006 - pythonfmu's signature
        root = super().to_xml(model_options)
        index = {v.name: i + 1 for i, v in enumerate(self.vars.values())}
        used = sorted({m["unit"] for m in self._meta.values() if m["unit"]})
        units = SubElement(root, "UnitDefinitions")
        for name in used:
            unit = SubElement(units, "Unit", name=name)
            SubElement(unit, "BaseUnit", UNITS[name])
        # <UnitDefinitions> must come right after <CoSimulation> (FMI 2.0 schema).
        root.remove(units)
        root.insert(list(root).index(root.find("CoSimulation")) + 1, units)

        for sv in root.find("ModelVariables"):
            meta = self._meta[sv.get("name")]
            typed = sv[0]
            for key, attr in (("unit", "unit"), ("vmin", "min"), ("vmax", "max")):
                if meta[key] is not None and typed.tag in ("Real", "Integer"):
                    if key == "unit" and typed.tag != "Real":
                        continue
                    typed.set(attr, f"{meta[key]:.16g}" if key != "unit" else meta[key])

        structure = root.find("ModelStructure")
        for child in list(structure):
            structure.remove(child)
        outputs = [v for v in self.vars.values() if v.causality == Fmi2Causality.output]
        if outputs:
            node = SubElement(structure, "Outputs")
            for v in outputs:
                deps = [d for d in (self._meta[v.name]["depends_on"] or ())
                        if self.vars[index[d] - 1].causality == Fmi2Causality.input]
                SubElement(node, "Unknown", index=str(index[v.name]),
                           dependencies=" ".join(str(index[d]) for d in deps))
            node = SubElement(structure, "InitialUnknowns")
            for v in outputs:
                deps = self._meta[v.name]["depends_on"] or ()
                SubElement(node, "Unknown", index=str(index[v.name]),
                           dependencies=" ".join(str(index[d]) for d in deps))
        return root
