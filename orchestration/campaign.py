# campaign.py - Monte Carlo campaigns of SSP systems through the master, on Dask, kept row by row
"""Sampled runs of built SSP systems, each reproducible from (spec, seed, index).

The spec (TOML, :mod:`auvdock.campaign_spec`) names a *campaign system* (a key of
:data:`auvdock.scenarios.CAMPAIGN_SYSTEMS`, which turns one sample into an SSP,
parameter overrides and a stop time, and one result into a row) and the
distributions of its inputs.

Runs go to Dask distributed: a LocalCluster of worker processes (the default), or an
existing scheduler (``scheduler=ADDRESS``; its workers need auvdock installed and the
campaign folder on a shared path).  Both run the same function on the same tasks, so
they give identical rows.  What a campaign folder holds, and why it survives a crash:

``campaign.json``
    Written first: the spec's canonical form and its SHA-256, the run count and seed,
    and each built system's path and content digest.  ``resume`` refuses a spec or a
    system that differs.
``runs.jsonl``
    One row per finished run, appended, flushed and fsynced as it arrives: a kill -9
    of the main process loses only the runs in flight.
``runs.parquet``, ``summary.json``, ``failures.csv``, ``envelope.png``
    The table, the rates, the failures and the figure, each written to a temporary
    file and renamed into place, at the end (and after an interrupt, without the
    figure).  ``summary.json`` says whether the campaign is complete, with the counts
    requested, done and errored.

A worker that dies (killed, out of memory) has its run retried once on another
worker; a second death records the run as an error row and the campaign goes on.
An interrupt (SIGINT) kills the local workers at once, drops the pending runs and
keeps the rows done.  Tasks are made lazily, a few per worker ahead.
"""
import atexit
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
import hashlib
from itertools import product
import json
import logging
import math
import os
from pathlib import Path
import platform
import re
import shutil
import signal
import sys
import tempfile
import threading
import time
from typing import Any, Optional
import uuid
import zipfile

import numpy as np

from .campaign_spec import (
    CONTROLLERS,
    NAVIGATION_MODES,
    CampaignSpec,
    canonical_form,
    check_runs,
    check_seed,
    draw,
    load_spec,
    parse_spec,
    spec_differences,
    spec_digest,
    with_controller,
    with_navigation,
    with_overrides,
)
from .exceptions import InputError
from .safe_io import (
    PathLike,
    RowLog,
    atomic_output,
    atomic_write_text,
    read_row_log,
    redirected_tempdir,
    remove_partials,
)

__all__ = ["CampaignSpec", "load_spec", "with_navigation", "with_controller", "with_overrides", "draw",
           "run_campaign", "run_indices", "run_task", "wilson_interval", "summarise", "read_runs",
           "stored_runs", "rerun", "campaign_tasks", "run_on_dask", "stored_ssps", "compare_campaigns",
           "campaign_variables", "system_digest", "read_manifest", "NoWorkersError", "NAVIGATION_MODES",
           "CONTROLLERS", "MANIFEST", "ROW_LOG", "OUTPUTS"]

MANIFEST = "campaign.json"
ROW_LOG = "runs.jsonl"
SPEC_COPY = "spec.toml"
LOCK = ".lock"                # held by the process running the campaign
OUTPUTS = ("runs.parquet", "summary.json", "failures.csv", "envelope.png")
SCRATCH = ".scratch"          # the workers' extracted SSPs and FMUs, removed when the campaign ends
WORKER_DIED = "WorkerDied"    # the error of a run whose worker died on each of its two attempts


class NoWorkersError(RuntimeError):
    """The Dask scheduler has had no workers for longer than the campaign waits."""


# ---------------------------------------------------------------------------- identity of a campaign
_BUILD_STAMPS = re.compile(rb'\s(?:guid|generationDateAndTime)="[^"]*"')


def _digest_archive(z, h):
    for name in sorted(z.namelist()):
        data = z.read(name)
        if name.lower().endswith(".fmu"):
            import io
            with zipfile.ZipFile(io.BytesIO(data)) as inner:
                sub = hashlib.sha256()
                _digest_archive(inner, sub)
                data = sub.digest()
        elif name.endswith("modelDescription.xml"):
            data = _BUILD_STAMPS.sub(b"", data)
        h.update(name.encode() + b"\0" + hashlib.sha256(data).digest())


def system_digest(path: PathLike) -> str:
    """SHA-256 of what a built SSP archive holds, the build's stamps left out.

    Each member (an FMU's members in turn) is hashed by name and content; the GUID and
    generation time pythonfmu writes into each modelDescription.xml are not content, so
    the same code and parameters built twice give the same digest.
    """
    h = hashlib.sha256()
    with zipfile.ZipFile(path) as z:
        _digest_archive(z, h)
    return h.hexdigest()


def _word_values(spec, words):
    """The values a word input can take in ``spec``: its constant or its choices (None if absent)."""
    d = spec.inputs.get(words)
    if d is None:
        return [None]
    return list(d["choice"]) if isinstance(d, dict) else [d]


def reachable_ssps(spec: CampaignSpec) -> list:
    """Names of the built SSPs the spec's runs can use.

    Each combination of the values its word inputs can take (a start, a navigation, a
    controller) is configured on the draw of run 0; the SSP it picks is one the runs use.
    """
    from .scenarios import CAMPAIGN_SYSTEMS
    key = spec_digest(spec)
    if key in _REACHABLE:              # configuring a run solves a trim: once per spec is enough
        return list(_REACHABLE[key])
    csys = CAMPAIGN_SYSTEMS[spec.system]
    words = [name for name, kind in csys.inputs.items() if kind is not None]
    base = draw(spec.inputs, spec.seed, 0)
    names = set()
    for combo in product(*(_word_values(spec, w) for w in words)):
        sample = {k: v for k, v in base.items() if k not in words}
        sample.update({w: v for w, v in zip(words, combo) if v is not None})
        try:
            names.add(csys.configure(sample).ssp)
        except (ValueError, ArithmeticError) as exc:
            raise InputError(f"spec {spec.name!r}: run 0 cannot be configured ({exc})") from None
    _REACHABLE[key] = sorted(names)
    return sorted(names)


_REACHABLE = {}


def campaign_variables(spec: CampaignSpec, ssps: dict) -> dict:
    """{SSP name: its components' variables} of every SSP the spec's runs can use.

    Raises InputError if one of them is not in ``ssps`` or is not a readable SSP.
    """
    from .overrides import system_variables
    out = {}
    for name in reachable_ssps(spec):
        if name not in ssps:
            raise InputError(f"spec {spec.name!r}: its runs need the built system {name!r}, "
                             "which was not given")
        out[name] = system_variables(ssps[name])
    return out


def _checked_overrides(spec, ssps):
    from .overrides import resolve_overrides
    if not spec.overrides:
        return {}
    return resolve_overrides(spec.overrides, campaign_variables(spec, ssps))


def read_manifest(folder: PathLike) -> dict:
    """The ``campaign.json`` of a campaign folder; InputError if it is not one."""
    path = Path(folder) / MANIFEST
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{folder}: not a campaign folder (no {MANIFEST})") from None
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: unreadable ({exc})") from None


def _check_resumable(manifest, identity, folder):
    if manifest.get("spec_sha256") != identity["spec_sha256"]:
        diff = spec_differences(manifest["spec"], identity["spec"]) or ["its canonical form"]
        raise InputError(f"{folder}: cannot resume: the spec differs from the campaign's ({'; '.join(diff)})")
    for key in ("runs", "seed"):
        if manifest.get(key) != identity[key]:
            raise InputError(f"{folder}: cannot resume: {key} {identity[key]} differs from the campaign's "
                             f"{manifest.get(key)}")
    old, new = manifest.get("systems", {}), identity["systems"]
    for name in sorted(set(old) | set(new)):
        if old.get(name) != new.get(name):
            why = ("is not given now" if name not in new else "was not in the campaign" if name not in old
                   else f"has digest {new[name][:12]}, the campaign's {old[name][:12]}")
            raise InputError(f"{folder}: cannot resume: the built system {name!r} differs ({why})")


def _claim(out_dir, force):
    """Make ``out_dir`` ready for a new campaign: refuse one that holds results unless ``force``,
    then remove the old campaign's files (never anything else)."""
    ours = [out_dir / n for n in (MANIFEST, ROW_LOG, SPEC_COPY, *OUTPUTS)]
    found = [p.name for p in ours if p.exists()]
    if found and not force:
        raise InputError(f"{out_dir}: holds a campaign ({', '.join(found)}); resume it with --resume or "
                         f"replace it with --force")
    for p in ours:
        p.unlink(missing_ok=True)


# ---------------------------------------------------------------------------- one run
_WORKER = {}     # per worker process: its folder under the campaign's scratch, and the SSPs read there
_WORKER_LOCK = threading.Lock()


def _worker_systems(scratch):
    """The systems this worker process has read, kept under ``scratch`` for its later runs."""
    folder = Path(scratch) / f"worker-{os.getpid()}"
    if _WORKER.get("folder") != folder:
        _WORKER.clear()
        _WORKER.update(folder=folder, systems={})
        folder.mkdir(parents=True, exist_ok=True)
        atexit.register(shutil.rmtree, folder, True)
    return _WORKER


def run_task(task: dict) -> dict:
    """Run one campaign task; always returns a row (an exception becomes its ``error``).

    ``task`` = dict(system, inputs, seed, index, ssps, scratch, overrides={}, output=None,
    figures_dir=None).  The SSPs are extracted into ``scratch`` (a folder the campaign
    removes), once per worker process, and every temporary folder of the run goes there.
    """
    from .exceptions import CosimError
    from .master import SimulationSettings, simulate
    from .scenarios import CAMPAIGN_SYSTEMS
    from .ssp import read_ssp, unpack_ssp
    start = time.perf_counter()
    sample = draw(task["inputs"], task["seed"], task["index"])
    row = {"index": task["index"], "seed": task["seed"], **sample}
    flying = None
    try:
        worker = _worker_systems(task["scratch"])
        # the run a worker is on, in its scratch folder: what a dead worker was doing
        flying = worker["folder"] / f"run-{task['index']}"
        flying.touch()
        with redirected_tempdir(worker["folder"] / "tmp"):
            csys = CAMPAIGN_SYSTEMS[task["system"]]
            cfg = csys.configure(sample)
            ssp = task["ssps"][cfg.ssp]
            with _WORKER_LOCK:         # a worker of several threads extracts each SSP once
                if ssp not in worker["systems"]:
                    into = worker["folder"] / f"ssp-{len(worker['systems'])}"
                    worker["systems"][ssp] = read_ssp(unpack_ssp(ssp, into=into))
            settings = SimulationSettings(stop_time=cfg.stop_time,
                                          parameters={**cfg.overrides, **task.get("overrides", {})},
                                          stop_when=cfg.stop_when, stop_delay=cfg.stop_delay,
                                          output=task.get("output"))
            try:
                res = simulate(worker["systems"][ssp], settings)
            except CosimError as exc:       # judged on what was recorded, and the error kept
                row["error"] = str(exc)
                res = exc.results
            if res is not None and len(res) > 1:
                row.update(csys.evaluate(res))
                if task.get("figures_dir"):
                    row["figures"] = [str(p) for p in csys.figures(res, task["figures_dir"])]
    except Exception as exc:  # noqa: BLE001 - one run's failure must not end the campaign
        row["error"] = f"{type(exc).__name__}: {exc}"
    finally:
        if flying is not None:
            flying.unlink(missing_ok=True)
    row.setdefault("error", "")
    row["wall_time_s"] = time.perf_counter() - start
    return row


def _worker_died_row(task, why):
    row = {"index": task["index"], "seed": task["seed"], **draw(task["inputs"], task["seed"], task["index"])}
    row.update(error=f"{WORKER_DIED}: {why}", wall_time_s=math.nan)
    return row


def _died(row):
    return str(row.get("error", "")).startswith(WORKER_DIED)


# ---------------------------------------------------------------------------- the runner
def _one_blas_thread():
    # one BLAS thread per worker process: the workers are the parallelism,
    # OpenBLAS threads make SLSQP's small QPs slow, and the thread count
    # changes the last bits of BLAS sums: every run must see the same
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def _kill_local_workers(cluster):
    """SIGKILL the worker processes of a LocalCluster (their nannies told not to restart them):
    a run in the middle of a step cannot be asked to stop, and its row is not wanted."""
    for nanny in list(cluster.workers.values()):
        nanny.auto_restart = False
        proc = getattr(getattr(nanny, "process", None), "process", None)
        pid = getattr(proc, "pid", None)
        if pid:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def _row_of(future, task):
    from distributed import KilledWorker
    try:
        return future.result()
    except KilledWorker:
        return _worker_died_row(task, "the worker running it died, and again on the retry")
    except Exception as exc:  # noqa: BLE001 - a task that could not run is one errored row
        return _worker_died_row(task, f"{type(exc).__name__}: {exc}")


def run_on_dask(tasks: Iterator[dict], workers: int, on_row: Callable[[dict], None],
                scheduler: Optional[str] = None, no_worker_timeout: float = 60.0,
                scratch: Optional[PathLike] = None) -> None:
    """Run the ``tasks`` (an iterator, drawn a few per worker ahead) and call ``on_row`` with each
    row as its run finishes.

    A LocalCluster of ``workers`` processes, or the scheduler at ``scheduler``.  A task whose
    worker dies is retried once (the scheduler's ``allowed-failures``; a scheduler of your own
    takes its own setting).  With no worker for ``no_worker_timeout`` seconds,
    :class:`NoWorkersError`.  On any exception (an interrupt) the local workers are killed and
    the pending tasks cancelled before it propagates.  The LocalCluster's own files go into
    ``scratch`` (default: the temporary folder).
    """
    import dask
    from distributed import Client, LocalCluster, wait
    cluster = None
    # one task sent to a worker per thread (the rest wait at the scheduler): a worker that dies
    # takes only the run it was flying with it
    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.scheduler.worker-saturation": 1.0,
                          "temporary-directory": str(scratch) if scratch else None}):
        if scheduler:
            client = Client(scheduler, timeout="30s")
        else:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.CRITICAL,
                                   local_directory=str(scratch) if scratch else None)
            try:
                client = Client(cluster)
            except BaseException:
                cluster.close()
                raise
    pending = {}
    try:
        window = 2 * max(workers, sum(client.nthreads().values()))

        def top_up():
            while len(pending) < window:
                task = next(tasks, None)
                if task is None:
                    return
                key = f"run-{task['index']}-{uuid.uuid4().hex[:12]}"
                pending[client.submit(run_task, task, key=key, pure=False)] = task

        top_up()
        seen = time.monotonic()
        while pending:
            try:
                done = wait(list(pending), timeout=1.0, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                done = ()
            for f in done:
                on_row(_row_of(f, pending.pop(f)))
            if done or client.nthreads():
                seen = time.monotonic()
            elif time.monotonic() - seen > no_worker_timeout:
                where = scheduler or "the LocalCluster"
                raise NoWorkersError(f"no Dask workers at {where} for {no_worker_timeout:g} s; "
                                     f"{len(pending)} runs were waiting")
            top_up()
    except BaseException:
        if cluster is not None:
            _kill_local_workers(cluster)
        try:
            client.cancel(list(pending), force=True)
        except Exception:  # noqa: BLE001 - the scheduler may be gone; nothing left to cancel
            pass
        raise
    finally:
        for closing in (client, cluster):
            if closing is not None:
                try:
                    closing.close(timeout=5)
                except Exception:  # noqa: BLE001 - a cluster that will not close in time is left to die
                    pass


class _Progress:
    """One status line on stderr: runs done, capture rate so far, ETA."""

    def __init__(self, total, key, done=0, good=0, stream=sys.stderr):
        self.total, self.key, self.stream = total, key, stream
        self.done, self.good = done, good
        self.first, self.start = done, time.monotonic()

    def __call__(self, row):
        self.done += 1
        self.good += bool(row.get(self.key))
        tty = self.stream.isatty()
        # a log file gets a line every 10 %, a terminal one line redrawn
        if not tty and self.done != self.total and self.done % max(1, self.total // 10):
            return
        el = time.monotonic() - self.start
        eta = el / (self.done - self.first) * (self.total - self.done)
        bar = "#" * int(30 * self.done / self.total)
        cr = "\r" if tty else ""
        self.stream.write(f"{cr}[{bar:<30}] {self.done}/{self.total} runs, {self.key} "
                          f"{100 * self.good / self.done:5.1f} %, ETA {eta / 60:5.1f} min ")
        if self.done == self.total or not tty:
            self.stream.write("\n")
        self.stream.flush()


def campaign_tasks(spec: CampaignSpec, ssps: dict, indices: Iterable[int], seed: int, scratch: PathLike,
                   overrides: Optional[dict] = None, **extra: Any) -> Iterator[dict]:
    """One task (the keyword arguments of :func:`run_task`) per index, made as the runner asks for it."""
    for i in indices:
        yield dict(system=spec.system, inputs=spec.inputs, seed=seed, index=int(i), ssps=ssps,
                   scratch=str(scratch), overrides=overrides or {}, **extra)


def _checked_workers(workers):
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers: {workers!r} is not an integer >= 1")
    return workers


def run_indices(spec: CampaignSpec, ssps: dict, indices: Iterable[int], seed: Optional[int] = None,
                overrides: Optional[dict] = None, workers: int = 2) -> list:
    """Run some of a campaign's runs, each as the campaign would; returns their rows in index order.

    Parameters
    ----------
    spec : CampaignSpec
    ssps : dict
        SSP name -> path of the built archives the campaign system uses.
    indices : iterable of int
        The runs: each is reproducible from (spec, seed, index).
    seed : int, optional
        Overrides the spec's.
    overrides : dict, optional
        ``instance.variable`` -> value, on top of the spec's ``[overrides]``.
    workers : int
        Worker processes of the LocalCluster.
    """
    seed = spec.seed if seed is None else check_seed("seed", seed)
    spec = with_overrides(spec, overrides or {})
    ssps = {k: str(Path(v).resolve()) for k, v in ssps.items()}
    typed = _checked_overrides(spec, ssps)
    _one_blas_thread()     # as run_campaign: the same flights bit for bit
    rows = []
    with tempfile.TemporaryDirectory(prefix="auvdock_runs_") as scratch:
        scratch = Path(scratch).resolve()
        run_on_dask(campaign_tasks(spec, ssps, indices, seed, scratch, typed), _checked_workers(workers),
                     rows.append, scratch=scratch / "dask")
    return sorted(rows, key=lambda r: r["index"])


def run_campaign(spec: CampaignSpec, out_dir: PathLike, ssps: dict, runs: Optional[int] = None,
                 workers: int = 2, dask: bool = True, scheduler: Optional[str] = None,
                 seed: Optional[int] = None,
                 progress: bool = True, resume: bool = False, force: bool = False,
                 no_worker_timeout: float = 60.0) -> list:
    """Run a campaign into ``out_dir``, or finish one there; returns the rows in index order.

    Parameters
    ----------
    spec : CampaignSpec
    out_dir : path-like
    ssps : dict
        SSP name -> path of the built archives the campaign system uses.
    runs, seed : int, optional
        Override the spec's (1 to 10**6 runs, seed >= 0).
    workers : int
        Worker processes of the LocalCluster (>= 1).
    dask : bool
        Ignored (every campaign runs on Dask); accepted for the callers that ask for it.
    scheduler : str, optional
        Run on the Dask scheduler at this address instead of a LocalCluster.
    resume : bool
        Finish the campaign in ``out_dir`` from the rows it has: refused (InputError naming
        what differs) unless the spec, the run count, the seed and the built systems are
        the campaign's.  Runs whose worker died are run again.
    force : bool
        Replace a campaign already in ``out_dir`` (refused otherwise).
    no_worker_timeout : float
        Seconds without any Dask worker before :class:`NoWorkersError` [s].

    Raises
    ------
    InputError
        Before anything is written: bad counts, an override that does not resolve in the
        built systems, a folder holding a campaign (without ``resume`` or ``force``), a
        resume that does not match.
    KeyboardInterrupt, NoWorkersError
        After the rows done are written, with ``summary.json`` saying incomplete.
    """
    from .scenarios import CAMPAIGN_SYSTEMS
    out_dir = Path(out_dir)
    csys = CAMPAIGN_SYSTEMS[spec.system]
    manifest = read_manifest(out_dir) if resume else {}
    runs = manifest.get("runs", spec.runs) if runs is None else check_runs("runs", runs)
    seed = manifest.get("seed", spec.seed) if seed is None else check_seed("seed", seed)
    workers = _checked_workers(workers)
    ssps = {k: str(Path(v).resolve()) for k, v in ssps.items()}
    overrides = _checked_overrides(spec, ssps)
    identity = {"spec": canonical_form(spec), "spec_sha256": spec_digest(spec), "runs": runs, "seed": seed,
                "systems": {name: system_digest(ssps[name]) for name in reachable_ssps(spec)}}
    if resume:
        _check_resumable(manifest, identity, out_dir)
    else:
        out_dir.mkdir(parents=True, exist_ok=True)
    with _locked(out_dir):
        if not resume:
            _claim(out_dir, force)
        remove_partials(out_dir)
        shutil.rmtree(out_dir / SCRATCH, ignore_errors=True)
        meta = {"name": spec.name, "system": spec.system, "seed": seed, "ssps": ssps,
                "runner": "dask-scheduler" if scheduler else "dask-local", "workers": workers,
                "machine": _machine()}
        if not resume:
            atomic_write_text(out_dir / SPEC_COPY, spec.text)
            atomic_write_text(out_dir / MANIFEST, json.dumps({**identity, **meta}, indent=2))
        done = {i: r for i, r in read_row_log(out_dir / ROW_LOG).items() if not _died(r)}
        _one_blas_thread()
        todo = (i for i in range(runs) if i not in done)
        tasks = campaign_tasks(spec, ssps, todo, seed, (out_dir / SCRATCH).resolve(), overrides)
        bar = (_Progress(runs, csys.success, len(done), sum(bool(r.get(csys.success)) for r in done.values()))
               if progress else None)
        start, stopped = time.perf_counter(), False
        try:
            with RowLog(out_dir / ROW_LOG) as log:
                def on_row(row):
                    log.append(row)
                    if bar:
                        bar(row)
                if len(done) < runs:
                    run_on_dask(tasks, workers, on_row, scheduler, no_worker_timeout,
                                 (out_dir / SCRATCH / "dask").resolve())
        except BaseException:
            stopped = True
            raise
        finally:                   # whatever finished is written, also after an interrupt
            shutil.rmtree(out_dir / SCRATCH, ignore_errors=True)
            rows = sorted((r for r in read_row_log(out_dir / ROW_LOG).values() if r["index"] < runs),
                          key=lambda r: r["index"])
            meta["wall_time_s"] = _previous_wall_time(out_dir) + time.perf_counter() - start
            _write_outputs(rows, out_dir, meta, csys, requested=runs, figure=not stopped)
    return rows


def _previous_wall_time(out_dir):
    try:
        return float(json.loads((out_dir / "summary.json").read_text()).get("wall_time_s", 0.0))
    except (OSError, ValueError, AttributeError):
        return 0.0


@contextmanager
def _locked(out_dir):
    """An exclusive lock on the campaign folder while the block runs (the kernel drops it when the
    process dies, however it dies); InputError if another process holds it."""
    import fcntl
    with open(out_dir / LOCK, "a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise InputError(f"{out_dir}: a campaign is running in it (another process holds "
                             f"{LOCK})") from None
        yield


def _machine():
    return {"platform": platform.platform(), "python": platform.python_version(),
            "cpus": os.cpu_count()}


# ---------------------------------------------------------------------------- outputs
def wilson_interval(k: int, n: int, z: float = 1.959963984540054) -> tuple:
    """Wilson score interval of a proportion k/n (95 % by default): (low, high)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, mid - half), min(1.0, mid + half))


def summarise(rows: list, csys: object, meta: Optional[dict] = None, requested: Optional[int] = None) -> dict:
    """Rates with Wilson 95 % intervals and the medians of the row figures.

    ``runs`` is the number of rows; with ``requested`` (the runs asked for), ``complete``
    says whether each has its row, and ``counts`` gives requested, done and errored.
    """
    n = len(rows)
    out = {**(meta or {}), "runs": n}
    if requested is not None:
        errored = sum(bool(r.get("error")) for r in rows)
        out["complete"] = n == requested and {r["index"] for r in rows} == set(range(requested))
        out["counts"] = {"requested": requested, "done": n, "errored": errored}
    rates = {}
    for name, test in csys.rates.items():
        k = sum(bool(test(r)) for r in rows)
        lo, hi = wilson_interval(k, n)
        rates[name] = {"count": k, "rate": k / n if n else math.nan, "wilson95": [lo, hi]}
    out["rates"] = rates
    stats = {}
    for name in csys.statistics:
        vals = np.array([r[name] for r in rows if isinstance(r.get(name), (int, float))
                         and math.isfinite(r[name]) and r[name] >= 0], float)
        if vals.size:
            stats[name] = {"median": float(np.median(vals)), "p90": float(np.quantile(vals, 0.9)),
                           "max": float(vals.max()), "n": int(vals.size)}
    out["statistics"] = stats
    out["errors"] = [{"index": r["index"], "error": r["error"]} for r in rows if r.get("error")]
    return out


def _columns(rows):
    cols = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    return cols


def _write_outputs(rows, out_dir, meta, csys, requested=None, figure=True):
    import csv

    import pyarrow as pa
    import pyarrow.parquet as pq
    cols = _columns(rows)
    flat = [{c: (json.dumps(r[c]) if isinstance(r.get(c), (list, dict)) else r.get(c)) for c in cols}
            for r in rows]
    with atomic_output(out_dir / "runs.parquet") as tmp:
        pq.write_table(pa.Table.from_pylist(flat), tmp)
    atomic_write_text(out_dir / "summary.json", json.dumps(summarise(rows, csys, meta, requested), indent=2))
    with atomic_output(out_dir / "failures.csv") as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in flat:
            if not csys.rates[csys.success](r) or r.get("error"):
                w.writerow(r)
    if rows and figure:
        from .plots import plot_envelope
        with atomic_output(out_dir / "envelope.png") as tmp:
            plot_envelope(rows, tmp, csys)


def compare_campaigns(dirs: dict, out_dir: PathLike) -> tuple:
    """Side by side: campaigns of one spec (``dirs``: name -> folder, e.g. smc and pid).

    Writes ``comparison.md`` (every rate with its Wilson interval, and the medians) and
    ``comparison.png`` (the heatmaps, a row per campaign) into ``out_dir``; returns their paths.
    """
    from .plots import plot_envelope_comparison
    from .scenarios import CAMPAIGN_SYSTEMS
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    summaries = {n: json.loads((Path(d) / "summary.json").read_text()) for n, d in dirs.items()}
    first = next(iter(summaries.values()))
    csys = CAMPAIGN_SYSTEMS[first["system"]]
    names = list(dirs)
    lines = [f"# {first['name']}: {' against '.join(names)}", "",
             "| | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for rate in first["rates"]:
        cells = []
        for n in names:
            r = summaries[n]["rates"][rate]
            lo, hi = r["wilson95"]
            cells.append(f"{100 * r['rate']:.1f} % ({100 * lo:.1f}–{100 * hi:.1f})")
        lines.append(f"| {rate.replace('_', ' ')} | " + " | ".join(cells) + " |")
    for stat in first["statistics"]:
        lines.append(f"| median {stat.replace('_', ' ')} | "
                     + " | ".join(f"{summaries[n]['statistics'][stat]['median']:.4g}" for n in names) + " |")
    lines.append("| runs | " + " | ".join(str(summaries[n]["runs"]) for n in names) + " |")
    md = atomic_write_text(out_dir / "comparison.md", "\n".join(lines) + "\n")
    with atomic_output(out_dir / "comparison.png") as tmp:
        plot_envelope_comparison({n: read_runs(d) for n, d in dirs.items()}, tmp, csys)
    return md, out_dir / "comparison.png"


def read_runs(out_dir: PathLike) -> list:
    """The rows of a campaign folder's runs.parquet, as a list of dicts in index order."""
    import pyarrow.parquet as pq
    return pq.read_table(Path(out_dir) / "runs.parquet").to_pylist()


def stored_runs(campaign_dir: PathLike) -> tuple:
    """(run count, {index: row}) of what a campaign folder kept of its runs.

    A campaign's own folder has every row (runs.parquet); a shipped one keeps
    only its summary and the rows of its failures (failures.csv), so a run
    without a stored row can still be rerun, from the spec, seed and index
    that drew it, but not compared.
    """
    campaign_dir = Path(campaign_dir)
    count = int(_campaign_record(campaign_dir)["runs"])
    if (campaign_dir / "runs.parquet").exists():
        return count, {int(r["index"]): r for r in read_runs(campaign_dir)}
    failures = campaign_dir / "failures.csv"
    if not failures.exists():
        return count, {}
    import csv
    with failures.open(newline="") as f:
        return count, {int(r["index"]): {k: _csv_value(v) for k, v in r.items()} for r in csv.DictReader(f)}


def _csv_value(text):
    """A failures.csv cell as the row held it: bool, int, float, '' for None, or the text."""
    if text in ("True", "False"):
        return text == "True"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return None if text == "" else text


def _campaign_record(campaign_dir):
    """What a campaign folder recorded of its runs: its manifest, or the summary.json of a
    campaign from before manifests (the shipped ones)."""
    campaign_dir = Path(campaign_dir)
    for name in (MANIFEST, "summary.json"):
        path = campaign_dir / name
        if path.exists():
            try:
                return json.loads(path.read_text())
            except (OSError, json.JSONDecodeError) as exc:
                raise InputError(f"{path}: unreadable ({exc})") from None
    raise InputError(f"{campaign_dir}: not a campaign folder (no {MANIFEST} or summary.json)")


def stored_ssps(campaign_dir: PathLike) -> tuple:
    """(system, {name: SSP path}) recorded by a campaign, with None for the paths if any is gone."""
    return _stored_ssps(_campaign_record(campaign_dir))


def _stored_ssps(meta):
    ssps = meta.get("ssps")
    if not isinstance(ssps, dict) or not all(Path(p).exists() for p in ssps.values()):
        ssps = None
    return meta["system"], ssps


def rerun(campaign_dir: PathLike, index: int, out_dir: PathLike, ssps: Optional[dict] = None) -> tuple:
    """Rerun one run of a finished campaign, with its CSV and figures; returns (new row, stored row).

    ``ssps`` ({name: path}) replaces the SSPs the campaign recorded, for a campaign whose build is gone.
    """
    campaign_dir, out_dir = Path(campaign_dir), Path(out_dir)
    meta = _campaign_record(campaign_dir)
    if ssps is None:
        ssps = _stored_ssps(meta)[1]
    if ssps is None:
        raise FileNotFoundError(f"{campaign_dir}: the SSPs this campaign recorded are gone; pass ssps")
    spec = parse_spec((campaign_dir / SPEC_COPY).read_text(), str(campaign_dir / SPEC_COPY))
    stored = stored_runs(campaign_dir)[1].get(int(index))
    ssps = {k: str(Path(v).resolve()) for k, v in ssps.items()}
    out_dir.mkdir(parents=True, exist_ok=True)
    # in a fresh worker process like the campaign's, so the row is bit for bit the same
    _one_blas_thread()
    rows = []
    with tempfile.TemporaryDirectory(prefix="auvdock_rerun_") as scratch:
        scratch = Path(scratch).resolve()
        tasks = campaign_tasks(spec, ssps, [int(index)], meta["seed"], scratch,
                       _checked_overrides(spec, ssps), output=str(out_dir / f"run_{int(index)}.csv"),
                       figures_dir=str(out_dir))
        run_on_dask(tasks, 1, rows.append, scratch=scratch / "dask")
    row = rows[0]
    atomic_write_text(out_dir / "row.json", json.dumps(row, indent=2, default=str))
    return row, stored
