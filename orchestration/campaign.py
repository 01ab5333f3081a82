# campaign.py - Monte Carlo campaigns of SSP systems through the master, on a process pool or Dask
"""Sampled runs of built SSP systems, each reproducible from (spec, seed, index).

A campaign spec (TOML) names a *campaign system* (a key of
:data:`auvdock.scenarios.CAMPAIGN_SYSTEMS`, which turns one sample into an
SSP, parameter overrides and a stop time, and one result into a row) and the
distributions of its inputs::

    [campaign]
    name = "paper"
    system = "docking"
    runs = 100
    seed = 1

    [inputs]
    heave_phase_deg = {uniform = [-180, 180]}
    current_speed = {choice = [0.1, 0.2]}
    current_down = {ref = "current_speed", factor = -1.0}
    start_speed = {normal = [2.0, 0.1], clip = [1.5, 2.5]}
    heave_amplitude = 0.25

    [overrides]                 # optional: "instance.variable" = number or true/false, in every run
    "controller.u_dock" = 2.0

Distributions: ``uniform = [low, high]``, ``normal = [mean, std]`` (optionally
``clip = [low, high]``), ``choice = [a, b, ...]``, a constant (number or
string), or ``ref`` to
an input drawn earlier times ``factor`` (default 1).  Run ``index`` draws its
inputs in the spec's order from ``numpy.random.default_rng([seed, index])``,
so any run can be redrawn alone.

Runners: a local process pool (default), or Dask distributed, on a
LocalCluster (``dask=True``) or an existing scheduler (``scheduler=ADDRESS``;
its workers need auvdock installed and the campaign folder on a shared path).
Both run the same function on the same tasks, so they give identical rows.
"""
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace
import json
import math
import multiprocessing
import os
from pathlib import Path
import platform
import sys
import time
import tomllib

import numpy as np

__all__ = ["CampaignSpec", "load_spec", "with_overrides", "draw", "run_campaign", "run_task", "wilson_interval",
           "summarise", "read_runs", "rerun"]


@dataclass
class CampaignSpec:
    """A parsed campaign spec: the system, the run count and seed, the input distributions."""

    name: str
    system: str
    runs: int
    seed: int
    inputs: dict        # name -> distribution table or constant, in the spec's order
    text: str           # the TOML as written, kept beside the results
    overrides: dict = None   # "instance.variable" -> value, applied to every run


def _check_distribution(name, d, earlier):
    if isinstance(d, (int, float, str)) and not isinstance(d, bool):
        return
    if not isinstance(d, dict):
        raise ValueError(f"input {name!r}: expected a number or a table, got {d!r}")
    kinds = [k for k in ("uniform", "normal", "choice", "ref") if k in d]
    if len(kinds) != 1:
        raise ValueError(f"input {name!r}: give exactly one of uniform, normal, choice, ref")
    k = kinds[0]
    if k in ("uniform", "normal") and not (isinstance(d[k], list) and len(d[k]) == 2):
        raise ValueError(f"input {name!r}: {k} takes [two numbers]")
    if k == "uniform" and not d[k][0] <= d[k][1]:
        raise ValueError(f"input {name!r}: uniform needs low <= high")
    if k == "normal" and not d[k][1] >= 0:
        raise ValueError(f"input {name!r}: normal needs std >= 0")
    if k == "choice" and not (isinstance(d[k], list) and d[k]):
        raise ValueError(f"input {name!r}: choice takes a non-empty list")
    if k == "ref" and d[k] not in earlier:
        raise ValueError(f"input {name!r}: ref {d[k]!r} must name an input listed before it")


def load_spec(path):
    """Read and check a campaign spec (TOML).  ValueError names what is wrong."""
    text = Path(path).read_text()
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: {exc}") from None
    camp, inputs, overrides = doc.get("campaign", {}), doc.get("inputs", {}), doc.get("overrides", {})
    for key, value in overrides.items():
        if "." not in key or not isinstance(value, (int, float)):
            raise ValueError(f"{path}: override {key!r} = {value!r}: expected "
                             f"\"instance.variable\" = a number or true/false")
    for key in ("system",):
        if key not in camp:
            raise ValueError(f"{path}: [campaign] needs {key!r}")
    for i, (name, d) in enumerate(inputs.items()):
        _check_distribution(name, d, list(inputs)[:i])
    return CampaignSpec(name=camp.get("name", Path(path).stem), system=camp["system"],
                        runs=int(camp.get("runs", 100)), seed=int(camp.get("seed", 0)),
                        inputs=dict(inputs), text=text, overrides=dict(overrides))


NAVIGATION_MODES = ("perfect", "sensors")
CONTROLLERS = ("smc", "pid")


def _amended_table(text, table, keys, lines):
    """``text`` with the ``[table]`` lines of ``keys`` replaced by ``lines`` at the table's end (a key
    given twice would not parse); the table is appended if the text has none."""
    old = text.splitlines()
    start = next((i for i, line in enumerate(old) if line.strip() == f"[{table}]"), None)
    if start is None:
        old += ["", f"[{table}]"]
        start = len(old) - 1
    end = next((i for i in range(start + 1, len(old)) if old[i].lstrip().startswith("[")), len(old))
    body = [line for line in old[start + 1:end] if line.split("=")[0].strip().strip('"') not in keys]
    return "\n".join(old[:start + 1] + body + lines + old[end:]) + "\n"


def _with_inputs(spec, added, lines):
    """The spec with ``added`` inputs at the end of ``[inputs]`` (so that every other input
    draws as before), its text amended with ``lines`` so that ``campaign rerun`` repeats it."""
    inputs = {k: v for k, v in spec.inputs.items() if k not in added}
    inputs.update(added)
    return replace(spec, inputs=inputs, text=_amended_table(spec.text, "inputs", added, lines))


def with_navigation(spec, mode):
    """The spec with every run flown on ``mode`` navigation: ``perfect`` (the truth fed to the
    controller) or ``sensors`` (the Navigation FMU, its noise seeded per run by the added
    input ``navigation_seed``)."""
    if mode not in NAVIGATION_MODES:
        raise ValueError(f"navigation must be one of {NAVIGATION_MODES}, not {mode!r}")
    added = {"navigation": mode}
    lines = [f'navigation = "{mode}"                       # auvdock campaign --navigation']
    if "navigation_seed" not in spec.inputs:
        added["navigation_seed"] = {"uniform": [0.0, 2147483647.0]}
        lines.append("navigation_seed = {uniform = [0.0, 2147483647.0]}   # the sensors' noise, per run")
    return _with_inputs(spec, added, lines)


def with_controller(spec, controller):
    """The spec with every run flown by ``controller``: ``smc`` or ``pid`` (the baseline)."""
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, not {controller!r}")
    return _with_inputs(spec, {"controller": controller},
                        [f'controller = "{controller}"                       # auvdock campaign --controller'])


def with_overrides(spec, overrides):
    """The spec with ``overrides`` ("instance.variable" -> value) applied to every run, on top of
    its own ``[overrides]``; its text amended so that ``campaign rerun`` repeats them."""
    if not overrides:
        return spec
    lines = [f'"{k}" = {str(v).lower() if isinstance(v, bool) else v}      # auvdock campaign --set'
             for k, v in overrides.items()]
    return replace(spec, overrides={**(spec.overrides or {}), **overrides},
                   text=_amended_table(spec.text, "overrides", overrides, lines))


def draw(inputs, seed, index):
    """The inputs of run ``index``: one draw per input, in order, from rng([seed, index])."""
    rng = np.random.default_rng([int(seed), int(index)])
    out = {}
    for name, d in inputs.items():
        if not isinstance(d, dict):
            out[name] = d if isinstance(d, str) else float(d)
        elif "uniform" in d:
            out[name] = float(rng.uniform(*d["uniform"]))
        elif "normal" in d:
            x = float(rng.normal(*d["normal"]))
            out[name] = float(np.clip(x, *d["clip"])) if "clip" in d else x
        elif "choice" in d:
            c = d["choice"][int(rng.integers(len(d["choice"])))]
            out[name] = c if isinstance(c, str) else float(c)
        else:
            out[name] = out[d["ref"]] * float(d.get("factor", 1.0))
    return out


# ---------------------------------------------------------------------------- one run
_SSP_CACHE = {}


def _worker_setup():
    # pythonfmu 0.7's exit-time destructor can abort a process that loaded our
    # FMUs (see auvdock.cli.console): a worker leaves without it
    if not getattr(_worker_setup, "done", False):
        import atexit
        atexit.register(os._exit, 0)
        _worker_setup.done = True


def run_task(task):
    """Run one campaign task; always returns a row (an exception becomes its ``error``).

    ``task`` = dict(system, inputs, seed, index, ssps, overrides={}, output=None, figures_dir=None).
    """
    _worker_setup()
    from .exceptions import CosimError
    from .master import SimulationSettings, simulate
    from .scenarios import CAMPAIGN_SYSTEMS
    from .ssp import read_ssp
    start = time.perf_counter()
    sample = draw(task["inputs"], task["seed"], task["index"])
    row = {"index": task["index"], "seed": task["seed"], **sample}
    try:
        csys = CAMPAIGN_SYSTEMS[task["system"]]
        cfg = csys.configure(sample)
        ssp = task["ssps"][cfg.ssp]
        if ssp not in _SSP_CACHE:
            _SSP_CACHE[ssp] = read_ssp(ssp)
        settings = SimulationSettings(stop_time=cfg.stop_time,
                                      parameters={**cfg.overrides, **task.get("overrides", {})},
                                      stop_when=cfg.stop_when, stop_delay=cfg.stop_delay,
                                      output=task.get("output"))
        try:
            res = simulate(_SSP_CACHE[ssp], settings)
        except CosimError as exc:       # judged on what was recorded, and the error kept
            row["error"] = str(exc)
            res = exc.results
        if res is not None and len(res) > 1:
            row.update(csys.evaluate(res))
            if task.get("figures_dir"):
                row["figures"] = [str(p) for p in csys.figures(res, task["figures_dir"])]
    except Exception as exc:  # noqa: BLE001 - one run's failure must not end the campaign
        row["error"] = f"{type(exc).__name__}: {exc}"
    row.setdefault("error", "")
    row["wall_time_s"] = time.perf_counter() - start
    return row


# ---------------------------------------------------------------------------- runners
def _tasks(spec, ssps, indices, seed, overrides=None):
    return [dict(system=spec.system, inputs=spec.inputs, seed=seed, index=int(i), ssps=ssps,
                 overrides={**(spec.overrides or {}), **(overrides or {})}) for i in indices]


class _Progress:
    """One status line on stderr: runs done, capture rate so far, ETA."""

    def __init__(self, total, key, stream=sys.stderr):
        self.total, self.key, self.stream = total, key, stream
        self.done = self.good = 0
        self.start = time.monotonic()

    def __call__(self, row):
        self.done += 1
        self.good += bool(row.get(self.key))
        tty = self.stream.isatty()
        # a log file gets a line every 10 %, a terminal one line redrawn
        if not tty and self.done != self.total and self.done % max(1, self.total // 10):
            return
        el = time.monotonic() - self.start
        eta = el / self.done * (self.total - self.done)
        bar = "#" * int(30 * self.done / self.total)
        cr = "\r" if tty else ""
        self.stream.write(f"{cr}[{bar:<30}] {self.done}/{self.total} runs, {self.key} "
                          f"{100 * self.good / self.done:5.1f} %, ETA {eta / 60:5.1f} min ")
        if self.done == self.total or not tty:
            self.stream.write("\n")
        self.stream.flush()


def _one_blas_thread():
    # one BLAS thread per worker process: the workers are the parallelism,
    # OpenBLAS threads make SLSQP's small QPs slow, and the thread count
    # changes the last bits of BLAS sums: every run must see the same
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def _run_local(tasks, workers, on_row):
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = [pool.submit(run_task, t) for t in tasks]
        for f in as_completed(futures):
            on_row(f.result())


def _run_dask(tasks, workers, on_row, scheduler=None):
    from distributed import Client, LocalCluster, as_completed as dask_completed
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        futures = client.map(run_task, tasks, pure=False)
        for f in dask_completed(futures):
            on_row(f.result())
    finally:
        client.close()
        if cluster:
            cluster.close()


def run_indices(spec, ssps, indices, seed=None, overrides=None, workers=2):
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
        Processes of the local pool.
    """
    seed = spec.seed if seed is None else int(seed)
    _one_blas_thread()     # as run_campaign: the same flights bit for bit
    rows = []
    _run_local(_tasks(spec, {k: str(v) for k, v in ssps.items()}, indices, seed, overrides),
               workers, rows.append)
    return sorted(rows, key=lambda r: r["index"])


def run_campaign(spec, out_dir, ssps, runs=None, workers=2, dask=False, scheduler=None, seed=None,
                 progress=True):
    """Run a campaign; write runs.parquet, summary.json, failures.csv, envelope.png into ``out_dir``.

    Parameters
    ----------
    spec : CampaignSpec
    ssps : dict
        SSP name -> path of the built archives the campaign system uses.
    runs, seed : int, optional
        Override the spec's.
    workers : int
        Processes (local pool or LocalCluster workers).
    dask, scheduler
        Run on a Dask LocalCluster, or on the scheduler at this address.

    Returns
    -------
    list of dict
        The rows, in index order.
    """
    from .scenarios import CAMPAIGN_SYSTEMS
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = spec.runs if runs is None else int(runs)
    seed = spec.seed if seed is None else int(seed)
    _one_blas_thread()
    (out_dir / "spec.toml").write_text(spec.text)
    meta = {"name": spec.name, "system": spec.system, "runs": runs, "seed": seed,
            "ssps": {k: str(Path(v).resolve()) for k, v in ssps.items()},
            "runner": "dask-scheduler" if scheduler else ("dask-local" if dask else "process-pool"),
            "workers": workers, "machine": _machine()}
    tasks = _tasks(spec, meta["ssps"], range(runs), seed)
    rows = []
    bar = _Progress(runs, CAMPAIGN_SYSTEMS[spec.system].success) if progress else None

    def on_row(row):
        rows.append(row)
        if bar:
            bar(row)
    start = time.perf_counter()
    try:
        if dask or scheduler:
            _run_dask(tasks, workers, on_row, scheduler)
        else:
            _run_local(tasks, workers, on_row)
    finally:                   # whatever finished is written, also after an interrupt
        meta["wall_time_s"] = time.perf_counter() - start
        rows.sort(key=lambda r: r["index"])
        _write_outputs(rows, out_dir, meta, CAMPAIGN_SYSTEMS[spec.system])
    return rows


def _machine():
    return {"platform": platform.platform(), "python": platform.python_version(),
            "cpus": os.cpu_count()}


# ---------------------------------------------------------------------------- outputs
def wilson_interval(k, n, z=1.959963984540054):
    """Wilson score interval of a proportion k/n (95 % by default): (low, high)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, mid - half), min(1.0, mid + half))


def summarise(rows, csys, meta=None):
    """Rates with Wilson 95 % intervals and the medians of the row figures."""
    n = len(rows)
    out = {"runs": n, **(meta or {})}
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


def _write_outputs(rows, out_dir, meta, csys):
    import pyarrow as pa
    import pyarrow.parquet as pq
    cols = _columns(rows)
    flat = [{c: (json.dumps(r[c]) if isinstance(r.get(c), (list, dict)) else r.get(c)) for c in cols}
            for r in rows]
    pq.write_table(pa.Table.from_pylist(flat), out_dir / "runs.parquet")
    (out_dir / "summary.json").write_text(json.dumps(summarise(rows, csys, meta), indent=2))
    import csv
    with open(out_dir / "failures.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in flat:
            if not csys.rates[csys.success](r) or r.get("error"):
                w.writerow(r)
    if rows:
        from .plots import plot_envelope
        plot_envelope(rows, out_dir / "envelope.png", csys)


def compare_campaigns(dirs, out_dir):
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
    md = out_dir / "comparison.md"
    md.write_text("\n".join(lines) + "\n")
    png = plot_envelope_comparison({n: read_runs(d) for n, d in dirs.items()}, out_dir / "comparison.png", csys)
    return md, png


def read_runs(out_dir):
    """The rows of a campaign folder's runs.parquet, as a list of dicts in index order."""
    import pyarrow.parquet as pq
    return pq.read_table(Path(out_dir) / "runs.parquet").to_pylist()


def stored_ssps(campaign_dir):
    """(system, {name: SSP path}) recorded by a campaign, with None for the paths if any is gone."""
    return _stored_ssps(json.loads((Path(campaign_dir) / "summary.json").read_text()))


def _stored_ssps(meta):
    ssps = meta.get("ssps")
    if not isinstance(ssps, dict) or not all(Path(p).exists() for p in ssps.values()):
        ssps = None
    return meta["system"], ssps


def rerun(campaign_dir, index, out_dir, ssps=None):
    """Rerun one run of a finished campaign, with its CSV and figures; returns (new row, stored row).

    ``ssps`` ({name: path}) replaces the SSPs the campaign recorded, for a campaign whose build is gone.
    """
    campaign_dir, out_dir = Path(campaign_dir), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    meta = json.loads((campaign_dir / "summary.json").read_text())
    if ssps is None:
        ssps = _stored_ssps(meta)[1]
    if ssps is None:
        raise FileNotFoundError(f"{campaign_dir}: the SSPs this campaign recorded are gone; pass ssps")
    spec = tomllib.loads((campaign_dir / "spec.toml").read_text())
    stored = next((r for r in read_runs(campaign_dir) if r["index"] == int(index)), None)
    task = dict(system=meta["system"], inputs=spec.get("inputs", {}), overrides=spec.get("overrides", {}),
                seed=meta["seed"],
                index=int(index), ssps={k: str(v) for k, v in ssps.items()}, output=out_dir / f"run_{int(index)}.csv",
                figures_dir=out_dir)
    # in a fresh worker process like the campaign's, so the row is bit for bit the same
    _one_blas_thread()
    rows = []
    _run_local([task], 1, rows.append)
    row = rows[0]
    (out_dir / "row.json").write_text(json.dumps(row, indent=2, default=str))
    return row, stored
