# fmu_instance.py - one FMU2Slave instance, addressed by variable name
"""An FMI 2.0 co-simulation instance with name-based, batched get/set and its own log."""
import shutil
import tempfile

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from .exceptions import CosimError, WiringError

__all__ = ["FmuInstance", "FMICallException"]

_STATUS = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"]


class FmuInstance:
    """One instance of an FMU, with its variables resolved from modelDescription.xml.

    Parameters
    ----------
    name : str
        Instance name (used in messages and result columns).
    fmu_path : path-like
    unzip_dir : path-like, optional
        An already extracted copy of the FMU to share between instances.
    """

    def __init__(self, name, fmu_path, unzip_dir=None):
        self.name = name
        self.md = read_model_description(str(fmu_path))
        if self.md.coSimulation is None:
            raise WiringError(f"{fmu_path}: no co-simulation interface")
        self._own_dir = unzip_dir is None
        self.unzip_dir = unzip_dir or extract(str(fmu_path), tempfile.mkdtemp(prefix=f"{name}_"))
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.log = []            # (status, message) as logged by the FMU
        self._log_mark = 0
        try:
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip_dir,
                                 modelIdentifier=self.md.coSimulation.modelIdentifier,
                                 instanceName=name)
        except BaseException:    # no instance to close(): the extracted copy goes now
            if self._own_dir:
                shutil.rmtree(self.unzip_dir, ignore_errors=True)
            raise
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._logger)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # No fmpy.logging.addLoggerProxy: it keeps one logger for the whole
        # process (the last registered), so in a multi-FMU run every message
        # went to the last instance.  Our FMUs pass finished messages, which
        # need no printf expansion.

    def instantiate(self, t=0.0):
        """fmi2Instantiate with logging on, the FMU's messages going to :attr:`log`."""
        self.call("fmi2Instantiate", t, self.fmu.instantiate, loggingOn=True,
                  callbacks=self._callbacks)

    def _logger(self, env, instance, status, category, message):
        self.log.append((_STATUS[status] if 0 <= status < 6 else str(status),
                         message.decode("utf-8", "replace")))

    def new_messages(self):
        """Messages logged since the last call of this method."""
        msgs = [f"[{s}] {m}" for s, m in self.log[self._log_mark:]]
        self._log_mark = len(self.log)
        return msgs

    def variable(self, name, causality=None):
        """The ModelVariable ``name``, checked for causality."""
        try:
            v = self.variables[name]
        except KeyError:
            raise WiringError(f"component {self.name!r} has no variable {name!r}") from None
        if causality and v.causality not in causality:
            raise WiringError(f"{self.name}.{name} is {v.causality}, expected {' or '.join(causality)}")
        return v

    def feedthrough_inputs(self):
        """Inputs that some output depends on directly (ModelStructure/Outputs; an output
        without a ``dependencies`` attribute depends on every input, FMI 2.0 sec. 2.2.8)."""
        inputs = {v.name for v in self.md.modelVariables if v.causality == "input"}
        direct = set()
        for unknown in self.md.outputs:
            if unknown.dependencies is None:
                return inputs
            direct.update(v.name for v in unknown.dependencies if v.name in inputs)
        return direct

    def names(self, causality):
        """Names of the variables of that causality, in modelDescription order."""
        return [v.name for v in self.md.modelVariables if v.causality == causality]

    def call(self, what, t, fn, *args, **kwargs):
        """Run an FMI call; turn a failure into CosimError naming this instance, the call and t."""
        try:
            return fn(*args, **kwargs)
        except FMICallException as exc:
            msgs = self.new_messages() or [str(exc)]
            status = _STATUS[exc.status] if 0 <= exc.status < len(_STATUS) else str(exc.status)
            raise CosimError(self.name, what, t, msgs, status=status) from None

    def set_values(self, values, t):
        """Set {name: value}, batched per type."""
        by_type = {}
        for name, value in values.items():
            v = self.variable(name, ("input", "parameter"))
            by_type.setdefault(v.type, ([], []))
            by_type[v.type][0].append(v.valueReference)
            by_type[v.type][1].append(value)
        for typ, (vrs, vals) in by_type.items():
            fn = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger,
                  "Boolean": self.fmu.setBoolean, "String": self.fmu.setString}[typ]
            if typ == "Integer":
                vals = [int(x) for x in vals]
            elif typ == "Boolean":
                vals = [bool(x) for x in vals]
            self.call(f"fmi2Set{typ}", t, fn, vrs, vals)

    def getter(self, names):
        """A function returning the values of ``names`` (batched per type) at time t."""
        groups = {}
        for i, name in enumerate(names):
            v = self.variable(name)
            groups.setdefault(v.type, ([], []))
            groups[v.type][0].append(i)
            groups[v.type][1].append(v.valueReference)
        fns = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
               "Boolean": self.fmu.getBoolean}
        plan = [(idx, vrs, fns[typ], f"fmi2Get{typ}") for typ, (idx, vrs) in groups.items()]
        n = len(names)

        def get(t):
            out = [0.0] * n
            for idx, vrs, fn, what in plan:
                for i, value in zip(idx, self.call(what, t, fn, vrs)):
                    out[i] = float(value)
            return out
        return get

    def close(self):
        """Terminate-free and remove the extracted copy if it is ours."""
        try:
            self.fmu.freeInstance()
        except Exception:  # noqa: BLE001 - freeing a failed instance must not mask the error
            pass
        if self._own_dir:
            shutil.rmtree(self.unzip_dir, ignore_errors=True)
