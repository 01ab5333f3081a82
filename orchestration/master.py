# master.py - fixed-step co-simulation of an SSP system on fmpy's FMU2Slave
"""A generic master: it knows FMI and SSP, nothing about vehicles.

Coupling
--------
``jacobi`` (default) is OSP libcosim's fixed-step algorithm: at every
communication point t_k = t0 + k h all components step from t_k in parallel
(no one sees another's new outputs), then every output is copied to the inputs
it feeds.  At t0 the outputs are propagated through the connections
``initial_passes`` times inside initialisation mode, so chains of direct
feed-through settle before the first step.

Direct feed-through is resolved at every communication point: a component
with an output that depends directly on a connected input (its
ModelStructure says so) gets its inputs at t_k and is read again, in the
order of the feed-through chain, before anything is recorded or stepped.  A
sampled filter fed by the plant (a navigation FMU) then hands the estimate of
t_k to the controller at t_k, not one step late.  (Engines that do not
resolve it, such as libcosim's fixed-step algorithm, add one step of latency
per feed-through link.)

``gauss-seidel`` steps the components one after another in ``order``; each
one's inputs are refreshed from the outputs just computed, so a component later
in the order sees the others' values at t_{k+1}.
"""
from dataclasses import dataclass, field
import math
from pathlib import Path
import shutil
import tempfile
import time as _time
from typing import Optional

from fmpy import extract
import numpy as np

from .exceptions import CosimError, WiringError
from .fmu_instance import FmuInstance
from .results import CsvRecorder, Results
from .ssp import System, split_qualified

__all__ = ["SimulationSettings", "simulate", "step_count"]


def step_count(t0: float, t_stop: float, h: float) -> int:
    """Number of fixed steps h from t0 to t_stop; ValueError unless it is a whole number >= 1."""
    n_steps = round((t_stop - t0) / h) if h > 0 else 0
    if n_steps < 1 or not math.isclose(t0 + n_steps * h, t_stop, rel_tol=0,
                                       abs_tol=1e-9 * max(1.0, abs(t_stop))):
        raise ValueError(f"the run {t0}..{t_stop} s is not a whole number of {h} s steps")
    return n_steps


@dataclass
class SimulationSettings:
    """Options of :func:`simulate`.

    Attributes
    ----------
    step_size : float
        Communication step h [s]; 0.1 s is the paper's 10 Hz.
    start_time, stop_time : float, optional
        Override the SSP's default experiment [s].
    coupling : {'jacobi', 'gauss-seidel'}
    order : sequence of str, optional
        Gauss-Seidel order of the component names (default: SSP order).
    output : path-like, optional
        CSV file, written row by row as the run goes.
    parameters : dict
        ``"instance.variable" -> value``, applied over the SSP bindings.
    initial_passes : int, optional
        Output-to-input propagation passes at t0 (default: number of components).
    progress : callable, optional
        ``progress(t, t_stop)``, called about once a second of wall time and at the end.
    stop_when : str, optional
        ``"instance.output"``: end the run early, ``stop_delay`` seconds after
        the first communication point at which this output is nonzero (a
        latched event such as a capture), instead of at the stop time.
    stop_delay : float
        See ``stop_when`` [s].
    time_steps : bool
        Record the wall time of every ``fmi2DoStep`` per component, as
        ``results.step_times[name]`` (seconds, one per step), and the wall
        time of the set-up (instantiation to the end of initialisation) and of
        the stepping loop as ``results.wall_times`` [s], for real-time budgets.
    """

    step_size: float = 0.1
    start_time: float = None
    stop_time: float = None
    coupling: str = "jacobi"
    order: tuple = None
    output: Path = None
    parameters: dict = field(default_factory=dict)
    initial_passes: int = None
    progress: object = None
    stop_when: str = None
    stop_delay: float = 0.0
    time_steps: bool = False


def _open_instances(system, workdir):
    extracted, instances = {}, {}
    for comp in system.components:
        src = system.fmu_path(comp)
        if src not in extracted:
            extracted[src] = extract(str(src), tempfile.mkdtemp(dir=workdir))
        instances[comp.name] = FmuInstance(comp.name, src, unzip_dir=extracted[src])
    return instances


def _wiring(system, instances):
    """Per connection (source instance, output, target instance, input); checked."""
    fed = {}
    wiring = []
    for c in system.connections:
        src, dst = instances[c.start_element], instances[c.end_element]
        out = src.variable(c.start_connector, ("output",))
        inp = dst.variable(c.end_connector, ("input",))
        if out.type != inp.type:
            raise WiringError(f"{c.start_element}.{c.start_connector} ({out.type}) cannot feed "
                              f"{c.end_element}.{c.end_connector} ({inp.type})")
        key = (c.end_element, c.end_connector)
        if key in fed:
            raise WiringError(f"{key[0]}.{key[1]} is fed twice ({fed[key]} and "
                              f"{c.start_element}.{c.start_connector})")
        fed[key] = f"{c.start_element}.{c.start_connector}"
        wiring.append((c.start_element, c.start_connector, c.end_element, c.end_connector))
    return wiring


def _feedthrough_order(instances, wiring, order):
    """Components whose outputs depend directly on a connected input, in the order of the
    feed-through chain (a component after those that feed it); SSP order in a loop."""
    connected = {}
    for _, _, e, ei in wiring:
        connected.setdefault(e, set()).add(ei)
    direct = [n for n in order if instances[n].feedthrough_inputs() & connected.get(n, set())]
    feeders = {n: {s for s, _, e, _ in wiring if e == n and s in direct and s != n} for n in direct}
    out = []
    while len(out) < len(direct):
        ready = [n for n in direct if n not in out and feeders[n] <= set(out)]
        out.extend(ready or [n for n in direct if n not in out])
    return out


def _bindings(system, settings):
    values = {c.name: dict(c.parameters) for c in system.components}
    for key, value in settings.parameters.items():
        cname, var = split_qualified(key, values)
        values[cname][var] = value
    return values


def _with_step_times(results, step_times, walls, settings):
    if settings.time_steps:
        results.step_times = {name: np.array(v) for name, v in step_times.items()}
        results.wall_times = dict(walls)
    return results


def simulate(system: System, settings: Optional["SimulationSettings"] = None) -> Results:
    """Co-simulate ``system`` at a fixed step; return the recorded :class:`Results`.

    Every output of every component is recorded at t0 and after each step.

    Raises
    ------
    CosimError
        When a component fails (FMI status above warning) or produces a
        non-finite output.  It names the component, the call or variable and
        the time; the CSV (if any) holds every row up to the failure, and the
        results so far are attached as ``error.results``.
    WiringError
        For connections or parameters that do not match the FMUs.
    """
    settings = settings or SimulationSettings()
    t0 = system.start_time if settings.start_time is None else settings.start_time
    t_stop = system.stop_time if settings.stop_time is None else settings.stop_time
    h = float(settings.step_size)
    n_steps = step_count(t0, t_stop, h)
    if settings.coupling not in ("jacobi", "gauss-seidel"):
        raise ValueError(f"coupling must be 'jacobi' or 'gauss-seidel', not {settings.coupling!r}")

    walls = {"start": _time.perf_counter()}
    workdir = tempfile.mkdtemp(prefix="auvdock_run_")
    instances = _open_instances(system, workdir)
    recorder = None
    try:
        wiring = _wiring(system, instances)
        order = list(settings.order or [c.name for c in system.components])
        if sorted(order) != sorted(instances):
            raise WiringError(f"order {order} must name each component once")
        bindings = _bindings(system, settings)
        outputs = {name: inst.names("output") for name, inst in instances.items()}
        getters = {name: inst.getter(outputs[name]) for name, inst in instances.items()}
        index = {(name, v): i for name in instances for i, v in enumerate(outputs[name])}
        feeds = {name: [(s, so, ei) for s, so, e, ei in wiring if e == name] for name in instances}
        direct = _feedthrough_order(instances, wiring, order)
        columns = ["time"] + [f"{name}.{v}" for name in order for v in outputs[name]]
        recorder = CsvRecorder(columns, settings.output)
        watch = None
        if settings.stop_when:
            wname, wvar = split_qualified(settings.stop_when, instances, "stop_when")
            if (wname, wvar) not in index:
                raise WiringError(f"stop_when {settings.stop_when!r}: no such output")
            watch, deadline = (wname, index[(wname, wvar)]), math.inf
        values = {}
        step_times = {name: [] for name in order}

        def step(name, t):
            inst = instances[name]
            start = _time.perf_counter()
            inst.call("fmi2DoStep", t, inst.fmu.doStep,
                      currentCommunicationPoint=t, communicationStepSize=h)
            if settings.time_steps:
                step_times[name].append(_time.perf_counter() - start)

        def read(name, t):
            vals = getters[name](t)
            for var, val in zip(outputs[name], vals):
                if not math.isfinite(val):
                    raise CosimError(name, "output", t, instances[name].new_messages(), variable=var)
            values[name] = vals

        def transfer(name, t):
            if feeds[name]:
                instances[name].set_values(
                    {ei: values[s][index[(s, so)]] for s, so, ei in feeds[name]}, t)

        for name, inst in instances.items():
            inst.instantiate(t0)
            inst.call("fmi2SetupExperiment", t0, inst.fmu.setupExperiment,
                      startTime=t0, stopTime=t_stop)
            if bindings[name]:
                inst.set_values(bindings[name], t0)
            inst.call("fmi2EnterInitializationMode", t0, inst.fmu.enterInitializationMode)
        def resolve(t):
            # direct feed-through: inputs at t, then read again, along the chain
            for name in direct:
                transfer(name, t)
                read(name, t)

        for _ in range(settings.initial_passes or len(instances)):
            for name in order:
                read(name, t0)
            for name in order:
                transfer(name, t0)
        for inst in instances.values():
            inst.call("fmi2ExitInitializationMode", t0, inst.fmu.exitInitializationMode)
        for name in order:
            read(name, t0)
        resolve(t0)
        recorder.record([t0] + [x for name in order for x in values[name]])

        walls["setup"] = _time.perf_counter() - walls.pop("start")
        loop_start = _time.perf_counter()
        wall = _time.monotonic()
        for k in range(n_steps):
            t = t0 + k * h
            if settings.coupling == "jacobi":
                for name in order:
                    if name not in direct:    # those got their inputs of t in resolve(t)
                        transfer(name, t)
                for name in order:
                    step(name, t)
                t_next = t0 + (k + 1) * h
                for name in order:
                    if name not in direct:    # read in resolve, on their inputs of t_next
                        read(name, t_next)
                resolve(t_next)
            else:
                t_next = t0 + (k + 1) * h
                for name in order:
                    transfer(name, t)
                    step(name, t)
                    read(name, t_next)
            recorder.record([t_next] + [x for name in order for x in values[name]])
            if settings.progress and _time.monotonic() - wall > 1.0:
                wall = _time.monotonic()
                settings.progress(t_next, t_stop)
            if watch:
                if deadline == math.inf and values[watch[0]][watch[1]] != 0.0:
                    deadline = t_next + settings.stop_delay
                if t_next >= deadline - 1e-9 * h:
                    break
        t_end = t_next                  # the stop time, or earlier after stop_when
        walls["loop"] = _time.perf_counter() - loop_start
        if settings.progress:
            settings.progress(t_end, t_stop)
        for inst in instances.values():
            inst.call("fmi2Terminate", t_end, inst.fmu.terminate)
        return _with_step_times(recorder.results(), step_times, walls, settings)
    except CosimError as exc:
        exc.results = _with_step_times(recorder.results(), step_times, walls, settings) if recorder else None
        raise
    finally:
        if recorder:
            recorder.close()
        for inst in instances.values():
            inst.close()
        shutil.rmtree(workdir, ignore_errors=True)
