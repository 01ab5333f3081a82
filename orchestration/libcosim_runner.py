# libcosim_runner.py - run an SSP system in DNV's OSP libcosim (libcosimpy)
"""The same SSP archive (or OSP configuration), run by a co-simulation engine we did not write.

libcosim reads the archive itself (components, connections, .ssv parameter
bindings, default experiment) and couples with its fixed-step algorithm:
every simulator steps from t_k, then outputs are transferred (Jacobi), the
coupling our master uses by default.  Results come back in the master's
layout (``time``, then ``instance.variable`` for every output, components in
SSP order), from t0 + h on: libcosim initialises inside its first step.
"""
import math
from pathlib import Path

from fmpy import read_model_description

from .exceptions import CosimError, WiringError
from .master import SimulationSettings, step_count
from .osp import read_osp_simulators
from .results import CsvRecorder, Results
from .safe_io import PathLike
from .ssp import read_ssp, split_qualified

__all__ = ["simulate_libcosim"]

_NS = 1_000_000_000


def _quiet():
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)


def _set_initial(execution, index, var, value):
    if var.type == "Real":
        ok = execution.real_initial_value(index, var.valueReference, float(value))
    elif var.type == "Integer":
        ok = execution.integer_initial_value(index, var.valueReference, int(value))
    elif var.type == "Boolean":
        ok = execution.boolean_initial_value(index, var.valueReference, bool(value))
    else:
        ok = execution.string_initial_value(index, var.valueReference, str(value))
    return ok


def _system(path, settings):
    """(start, stop, [(name, FMU path)], is an OSP folder) from an OSP folder or an SSP."""
    path = Path(path)
    if path.is_dir() and (path / "OspSystemStructure.xml").exists():
        start, step, sims = read_osp_simulators(path)
        if settings.stop_time is None:
            raise ValueError("an OSP configuration has no stop time: give settings.stop_time")
        if not math.isclose(step, settings.step_size, rel_tol=1e-12):
            raise ValueError(f"the OSP configuration steps at {step} s, not {settings.step_size} s")
        return start, settings.stop_time, sims, True
    system = read_ssp(path)
    sims = [(c.name, system.fmu_path(c)) for c in system.components]
    return system.start_time, system.stop_time if settings.stop_time is None else settings.stop_time, \
        sims, False


def simulate_libcosim(path: PathLike, settings: SimulationSettings) -> Results:
    """Run ``path`` in libcosim with the step, stop time, overrides and CSV of ``settings``.

    Parameters
    ----------
    path : path-like
        An SSP archive (or folder) as written by :func:`auvdock.ssp.write_ssp`, or
        an OSP configuration folder (:func:`auvdock.osp.write_osp_config`).
    settings : SimulationSettings
        ``step_size``, ``stop_time``, ``parameters`` and ``output`` are used;
        the coupling is libcosim's own (Jacobi).

    Returns
    -------
    Results
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    _quiet()
    if settings.coupling != "jacobi":
        raise ValueError("libcosim couples with its fixed-step (Jacobi) algorithm only")
    start, t_stop, sims, is_osp = _system(path, settings)
    h = float(settings.step_size)
    t0 = start if settings.start_time is None else settings.start_time
    n_steps = step_count(t0, t_stop, h)
    if is_osp:
        execution = CosimExecution.from_osp_config_file(osp_path=str(path))
    else:
        execution = CosimExecution.from_ssp_file(ssp_path=str(path), step_size=round(h * _NS))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)

    comps = {}
    for name, fmu in sims:
        md = read_model_description(str(fmu))
        variables = {v.name: v for v in md.modelVariables}
        outputs = [v for v in md.modelVariables if v.causality == "output"]
        comps[name] = (execution.slave_index_from_instance_name(name), variables, outputs)
    for key, value in settings.parameters.items():
        cname, var = split_qualified(key, comps)
        if var not in comps[cname][1]:
            raise WiringError(f"parameter override {key!r}: {cname} has no variable {var!r}")
        index, variables, _ = comps[cname]
        if not _set_initial(execution, index, variables[var], value):
            raise CosimError(cname, "initial value", t0, variable=var)

    columns = ["time"] + [f"{c}.{v.name}" for c, (_, _, outs) in comps.items() for v in outs]
    recorder = CsvRecorder(columns, settings.output)
    readers = {"Real": observer.last_real_values, "Integer": observer.last_integer_values,
               "Boolean": observer.last_boolean_values}
    try:
        for k in range(n_steps):
            if not execution.step():
                raise CosimError("libcosim", "step", t0 + k * h, [str(execution.status())])
            row = [t0 + (k + 1) * h]
            for index, _, outs in comps.values():
                by_type = {}
                for kind, read in readers.items():
                    refs = [v.valueReference for v in outs if v.type == kind]
                    if refs:
                        by_type[kind] = dict(zip(refs, read(index, refs)))
                row += [float(by_type[v.type][v.valueReference]) for v in outs]
            recorder.record(row)
        return recorder.results()
    except CosimError as exc:
        exc.results = recorder.results()
        raise
    finally:
        recorder.close()
        execution.stop()
