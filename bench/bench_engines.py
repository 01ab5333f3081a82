"""Every SSP that ``auvdock build`` writes, run unchanged by every engine we can run here,
against our fmpy master.

Run:  python bench/bench_engines.py [--scenarios docking,...] [--seconds T] [--write docs/engines.md]

Engines: our fmpy master (Jacobi, the reference), DNV's OSP libcosim (libcosimpy) and
NTNU's ecos (ecospy), each on the same archive, and the C host (tests/c_host), which
runs the controller FMU alone on inputs recorded from the master.  For each SSP and
engine: the result (captured, and when, or the time run to), the largest distance of the
plant's position from the master's over the run, and the wall time.  The table is printed
as Markdown; ``--write`` puts it into a file between the markers
``<!-- bench_engines: begin -->`` and ``<!-- bench_engines: end -->``.
"""
import argparse
from pathlib import Path
import subprocess
import sys
import tempfile
import time

import numpy as np

from auvdock.ecos_runner import simulate_ecos
from auvdock.exceptions import CosimError
from auvdock.libcosim_runner import simulate_libcosim
from auvdock.master import SimulationSettings, simulate
from auvdock.scenarios import SCENARIOS, build_all
from auvdock.ssp import identifier, read_ssp

ROOT = Path(__file__).resolve().parent.parent
BEGIN, END = "<!-- bench_engines: begin -->", "<!-- bench_engines: end -->"
ENGINES = {"fmpy": lambda ssp, settings: simulate(read_ssp(ssp), settings),
           "libcosim": simulate_libcosim,
           "ecos": simulate_ecos}


def by_step(res, h=0.1):
    """Row index of each communication point, keyed by its step number k (t = k h)."""
    return {int(round(t / h)): i for i, t in enumerate(res.time)}


def deviation(ours, theirs):
    """Largest distance [m] between the plant positions of two runs, over their common points."""
    a, b = by_step(ours), by_step(theirs)
    common = sorted(set(a) & set(b))
    ia, ib = [a[k] for k in common], [b[k] for k in common]
    return float(np.sqrt(sum((ours[f"plant.{c}"][ia] - theirs[f"plant.{c}"][ib]) ** 2
                             for c in "XYZ")).max())


def outcome(res):
    """'captured at T s' (the launcher's capture time), 'not captured', or 'ran to T s'."""
    if "launcher.captured" not in res:
        return f"ran to {res.time[-1]:.0f} s"
    captured = res["launcher.captured"] > 0.5
    if not captured.any():
        return "not captured"
    return f"captured at {res['launcher.capture_time'][int(np.argmax(captured))]:.4f} s"


def run_engines(ssps, stop_time=None):
    """name -> engine -> (outcome, deviation from fmpy [m], wall time [s]) or (error text,);
    every run to ``stop_time`` [s] if given, else to its SSP's."""
    table = {}
    for name, ssp in ssps.items():
        runs, table[name] = {}, {}
        for engine, run in ENGINES.items():
            start = time.perf_counter()
            try:
                runs[engine] = run(ssp, SimulationSettings(stop_time=stop_time))
            except CosimError as exc:
                table[name][engine] = (f"failed: {exc}"[:120],)
                continue
            wall = time.perf_counter() - start
            dev = 0.0 if engine == "fmpy" else deviation(runs["fmpy"], runs[engine])
            table[name][engine] = (outcome(runs[engine]), dev, wall)
            print(f"{name:>24} {engine:>9}: {outcome(runs[engine]):>22}, {dev:9.3g} m, {wall:5.1f} s",
                  file=sys.stderr, flush=True)
    return table


def c_host():
    """(passed, seconds) of tests/test_c_host.py: the controller FMU in a C host, bit for bit."""
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "tests/test_c_host.py"], cwd=ROOT,
                          capture_output=True, text=True)
    return proc.returncode == 0, time.perf_counter() - start


def command(engine, name):
    return f"`auvdock run {name}`" if engine == "fmpy" else f"`auvdock run {name} --engine {engine}`"


def omsimulator_commands(names):
    """OMSimulator's command line for each SSP: it takes the stop time from --stopTime only."""
    lines = ["| SSP | OMSimulator command line |", "|---|---|"]
    for name in names:
        stop = SCENARIOS[name].stop_time
        lines.append(f"| `{name}.ssp` | `OMSimulator --stepSize=0.1 --stopTime={stop:g} "
                     f"--resultFile={identifier(name)}_res.mat {name}.ssp` |")
    return lines


def markdown(table, host):
    lines = ["| SSP | " + " | ".join(f"{e}: result; largest deviation [m]; wall [s]" for e in ENGINES) + " |",
             "|---|" + "---|" * len(ENGINES)]
    for name, row in table.items():
        cells = []
        for engine in ENGINES:
            r = row[engine]
            cells.append(r[0] if len(r) == 1 else
                         f"{r[0]}; {'reference' if engine == 'fmpy' else f'{r[1]:.2g}'}; {r[2]:.1f}")
        lines.append(f"| `{name}.ssp` | " + " | ".join(cells) + " |")
    lines += ["", "Commands (on `docking`; every SSP the same way, by its scenario name): "
              + ", ".join(command(e, "docking") for e in ENGINES) + ".", ""]
    passed, seconds = host
    lines.append(f"C host (`python -m pytest tests/test_c_host.py`): the controller FMU, fed the inputs "
                 f"of a 10 s fmpy docking run, {'gives the same outputs bit for bit' if passed else 'FAILED'}"
                 f" ({seconds:.0f} s, with the build).")
    return "\n".join(lines + ["", *omsimulator_commands(table)])


def write_between_markers(path, text):
    doc = Path(path).read_text()
    head, begin, rest = doc.partition(BEGIN)
    _, end, tail = rest.partition(END)
    if not begin or not end:
        raise SystemExit(f"{path} has no {BEGIN} ... {END} block")
    Path(path).write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", help="comma-separated SSP names (default: every scenario)")
    ap.add_argument("--seconds", type=float, help="run every SSP this long [s] (default: its stop time)")
    ap.add_argument("--write", help="put the table into this file, between the markers")
    args = ap.parse_args()
    names = args.scenarios.split(",") if args.scenarios else list(SCENARIOS)
    with tempfile.TemporaryDirectory(prefix="auvdock_engines_") as tmp:
        built = build_all(tmp, scenarios=names)
        table = run_engines({n: built[n] for n in names}, args.seconds)
    text = markdown(table, c_host())
    print(text)
    if args.write:
        write_between_markers(args.write, text)


if __name__ == "__main__":
    main()
