# ecos_runner.py - run an SSP system in NTNU's ecos (ecospy), in a child process
"""The same SSP archive, run by a co-simulation engine we did not write: ecos.

ecos reads the archive itself (components, connections, ``.ssv`` parameter
bindings) and applies the bindings of the one parameter set named at
``init``, :data:`auvdock.ssp.PARAMETER_SET`, which every ``.ssv`` file we
write carries.  It steps every component from t_k, then transfers the
outputs (Jacobi), as our master does by default.  Results come back in the
master's layout (``time``, then ``instance.variable`` for every output,
components in SSP order), from t0 on.

ecos runs in a child process, ``python -m auvdock.ecos_runner``:

- its library links the tbb wheel's ``libtbb.so.12``, which is not on the
  loader's search path; ``LD_LIBRARY_PATH`` is read only when a process
  starts, so the child is started with it (:func:`ecos_environment`);
- a crash in native code (ecos segfaults, for one, when the FMUs cannot
  import scipy) then fails the run with a :class:`CosimError` naming the
  child's exit, and leaves the caller alive.

The child inherits the caller's environment as it is when the run starts.
BLAS reads its thread count from it (``OPENBLAS_NUM_THREADS`` and the like)
when numpy and scipy load it, and the count changes the last bits of its
sums, and through SLSQP a plan: a campaign, which sets one thread for its
workers, leaves its process computing with the count it loaded and its
children with one.  Runs compare bit for bit when they are made in
processes with the same variables.
"""
import argparse
from collections.abc import Mapping
import importlib.metadata
import json
import math
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import tempfile
from typing import Optional, Union

from fmpy import read_model_description

from .exceptions import CosimError, WiringError
from .master import SimulationSettings, step_count
from .results import CsvRecorder, Results, read_csv
from .ssp import PARAMETER_SET, apply_overrides, read_ssp, unpack_ssp, write_ssp

__all__ = ["simulate_ecos", "ecos_environment"]

ECOS = "ecos"             # the component name a failure of the engine itself is reported under


def tbb_library_dir() -> Optional[Path]:
    """The folder holding the tbb wheel's ``libtbb.so.12``, which ecos's library links;
    None if the wheel is not installed (the child then fails to load ecos, and says so)."""
    try:
        dist = importlib.metadata.distribution("tbb")
    except importlib.metadata.PackageNotFoundError:
        return None
    lib = next((f for f in dist.files or () if f.name == "libtbb.so.12"), None)
    return Path(dist.locate_file(lib)).resolve().parent if lib else None


def ecos_environment(base: Optional[Mapping[str, str]] = None) -> dict:
    """``base`` (default: this process's environment) with the tbb library folder first on
    ``LD_LIBRARY_PATH``: the environment a process that loads ecos needs."""
    env = dict(os.environ if base is None else base)
    env["LD_LIBRARY_PATH"] = os.pathsep.join(
        str(p) for p in (tbb_library_dir(), env.get("LD_LIBRARY_PATH")) if p)
    return env


def _outputs(system):
    """[(column, ecos identifier, FMI type)] of every output, components in SSP order."""
    out = []
    for comp in system.components:
        md = read_model_description(str(system.fmu_path(comp)))
        out += [(f"{comp.name}.{v.name}", f"{comp.name}::{v.name}", v.type)
                for v in md.modelVariables if v.causality == "output"]
    return out


def _with_overrides(system, path, parameters, workdir):
    """``path`` itself, or a copy whose parameter files hold ``parameters`` over the SSP's own.

    ecos applies the parameter set while it initialises, after anything set through
    its API, so an override has to be in the set.
    """
    if not parameters:
        return Path(path)
    apply_overrides(system, parameters)
    for key in parameters:
        cname, var = key.split(".", 1)
        md = read_model_description(str(system.fmu_path(system.component(cname))))
        if var not in {v.name for v in md.modelVariables}:
            raise WiringError(f"parameter override {key!r}: {cname} has no variable {var!r}")
    fmus = {c.source: system.fmu_path(c) for c in system.components}
    return write_ssp(system, Path(workdir) / Path(path).name, fmus)


def _exit_text(returncode):
    if returncode < 0:
        return f"killed by {signal.Signals(-returncode).name}"
    return f"exit status {returncode}"


def simulate_ecos(path: Union[str, Path], settings: SimulationSettings) -> Results:
    """Run ``path`` in ecos with the step, start and stop time, overrides, ``stop_when`` and CSV
    of ``settings``.

    Parameters
    ----------
    path : path-like
        An SSP archive as written by :func:`auvdock.ssp.write_ssp`.
    settings : SimulationSettings
        ``step_size``, ``start_time``, ``stop_time``, ``parameters``, ``stop_when``,
        ``stop_delay`` and ``output`` are used; the coupling is ecos's own (Jacobi), and
        ``progress`` is not called (the child reports only at the end).

    Returns
    -------
    Results

    Raises
    ------
    CosimError
        When ecos fails, an output is not finite, or the child process dies;
        ``error.results`` holds the rows recorded.
    """
    if settings.coupling != "jacobi":
        raise ValueError("ecos couples with its fixed-step (Jacobi) algorithm only")
    workdir = tempfile.mkdtemp(prefix="auvdock_ecos_")
    try:
        system = read_ssp(unpack_ssp(path, Path(workdir) / "ssp"))
        t0 = system.start_time if settings.start_time is None else settings.start_time
        t_stop = system.stop_time if settings.stop_time is None else settings.stop_time
        step_count(t0, t_stop, settings.step_size)          # a whole number of steps, or ValueError
        outputs = _outputs(system)
        if settings.stop_when and settings.stop_when not in [c for c, _, _ in outputs]:
            raise WiringError(f"stop_when {settings.stop_when!r}: no such output")
        csv = Path(settings.output) if settings.output else Path(workdir) / "results.csv"
        run = {"ssp": str(_with_overrides(system, path, settings.parameters, workdir)),
               "csv": str(csv), "outputs": outputs, "step_size": float(settings.step_size),
               "start_time": float(t0), "stop_time": float(t_stop),
               "stop_when": settings.stop_when, "stop_delay": float(settings.stop_delay)}
        proc = subprocess.run([sys.executable, "-m", "auvdock.ecos_runner", json.dumps(run)],
                              env=ecos_environment(), capture_output=True, text=True)
        results = read_csv(csv) if csv.exists() and csv.stat().st_size else None
        if proc.returncode != 0:
            said = [line for line in (proc.stderr or "").splitlines() if line.strip()][-5:]
            t_fail = float(results.time[-1]) if results is not None and len(results) else t0
            exc = CosimError(ECOS, "run", t_fail, said, status=_exit_text(proc.returncode))
            exc.results = results
            raise exc
        return results
    finally:
        shutil.rmtree(workdir, ignore_errors=True)


def _run(run):
    """The child: build the ecos simulation, record every output at t0 and after each step."""
    from ecospy import EcosLib, EcosSimulation
    EcosLib.set_log_level("warn")
    h, t0 = run["step_size"], run["start_time"]
    n_steps = step_count(t0, run["stop_time"], h)
    columns = [column for column, _, _ in run["outputs"]]
    sim = EcosSimulation(step_size=h, ssp_path=run["ssp"])
    getters = {"Real": sim.get_real, "Integer": sim.get_integer, "Boolean": sim.get_bool}
    readers = [(getters[typ], ident) for _, ident, typ in run["outputs"]]
    watch = columns.index(run["stop_when"]) if run["stop_when"] else None
    recorder = CsvRecorder(["time"] + columns, run["csv"])
    try:
        if not sim.init(start_time=t0, parameter_set=PARAMETER_SET):
            raise RuntimeError(f"ecos init failed: {EcosLib.get_last_error()}")
        deadline = math.inf
        for k in range(n_steps + 1):
            if k:
                sim.step()
            t = t0 + k * h          # ecos adds h up; the row's time is computed, as the master's
            row = [float(get(ident)) for get, ident in readers]
            recorder.record([t] + row)
            bad = next((c for c, v in zip(columns, row) if not math.isfinite(v)), None)
            if bad:                 # as the master: a non-finite output ends the run
                raise RuntimeError(f"output {bad} = {row[columns.index(bad)]} at t = {t:.6g} s")
            if watch is not None:
                if deadline == math.inf and row[watch] != 0.0:
                    deadline = t + run["stop_delay"]
                if t >= deadline - 1e-9 * h:
                    break
        sim.terminate()
    finally:
        recorder.close()
        sim.free()


def main(argv: Optional[list] = None) -> int:
    """``python -m auvdock.ecos_runner RUN_JSON``: the child process of :func:`simulate_ecos`."""
    ap = argparse.ArgumentParser(prog="auvdock.ecos_runner", description=main.__doc__)
    ap.add_argument("run", help="JSON: ssp, csv, outputs, step_size, start_time, stop_time, "
                                "stop_when, stop_delay")
    try:
        _run(json.loads(ap.parse_args(argv).run))
        rc = 0
    except Exception as exc:            # reported to the parent on stderr, as the last line
        print(f"{type(exc).__name__}: {exc}", file=sys.stderr)
        rc = 1
    sys.stdout.flush()
    sys.stderr.flush()
    # the FMUs' exit-time destructor may abort a finished process (auvdock.cli.console)
    os._exit(rc)


if __name__ == "__main__":
    main()
