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
* saves and restores the whole instance state (fmi2Get/SetFMUstate and its
  serialisation): every attribute of the instance but pythonfmu's plumbing,
  in an explicit, versioned format of JSON and raw arrays
  (:mod:`auvdock_fmu_base.state_codec`), so the integrator, actuators,
  guidance phase and planned path come back exactly, and foreign bytes are
  refused without running anything.

Subclasses declare variables with :meth:`add_variable` and implement
:meth:`initialize` (at exitInitializationMode) and :meth:`advance`.
"""
import math
from xml.etree.ElementTree import SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

from .state_codec import StateFormatError, decode_state, encode_state

__all__ = ["CheckedSlave", "StepRejected", "UNITS"]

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

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean}

# FMI 2.0 co-simulation states (spec sec. 4.2.4).
INSTANTIATED = "instantiated"
INITIALIZATION = "initializationMode"
STEP_COMPLETE = "stepComplete"
TERMINATED = "terminated"


# pythonfmu's own attributes: the variable table holds the getter closures and
# is rebuilt with the object; the rest is identity and logging
_NOT_STATE = frozenset(("vars", "log_queue", "_meta", "instance_name", "resources", "visible",
                        "guid", "author", "license", "version", "copyright", "modelName",
                        "description", "default_experiment"))


# the modules whose classes and functions a saved state may name: the FMUs' own
_STATE_MODULES = ("auvdock_",)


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

    # ------------------------------------------------------------------ declaration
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
            setter = self._checked_setter(name, kind, vmin, vmax, variability)
        var = _TYPES[kind](name, causality=causality, description=description,
                           variability=variability, initial=initial, getter=getter,
                           setter=setter)
        self.register_variable(var, nested=False)
        self._meta[name] = dict(unit=unit, vmin=vmin, vmax=vmax, depends_on=depends_on)

    def _checked_setter(self, name, kind, vmin, vmax, variability):
        def setter(value):
            problem = self._value_problem(name, kind, value, vmin, vmax, variability)
            if problem:
                self._reject(f"{name} = {value!r} rejected: {problem}; "
                             f"keeping {getattr(self, name)!r}")
            else:
                setattr(self, name, value)
                if variability != Fmi2Variability.continuous:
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

    # ------------------------------------------------------------------ modelDescription
    # -- FMU state ---------------------------------------------------------------
    def _get_fmu_state(self):
        return encode_state({k: v for k, v in self.__dict__.items() if k not in _NOT_STATE},
                            _STATE_MODULES)

    def _set_fmu_state(self, state):
        try:
            restored = decode_state(state, _STATE_MODULES)
        except (StateFormatError, ValueError, TypeError, KeyError) as exc:
            # a foreign or corrupt byte string: refuse it, keep the state
            self._reject(f"fmi2SetFMUstate: not a state of this FMU ({exc})")
            return
        self.__dict__.update(restored)

    @staticmethod
    def _fmu_state_to_bytes(state):
        return state

    @staticmethod
    def _fmu_state_from_bytes(state):
        return bytes(state)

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
