"""The docking run on every Python this machine has, each in a fresh venv, against the first.

Run:  python bench/bench_python_versions.py [--versions 3.10,3.11,3.12,3.13] [--json FILE]

For each version found (pyenv's ~/.pyenv/versions/*/bin/python3, then python3.N on PATH):
a new venv, ``pip install`` of this checkout (as scripts/setup.sh does, not editable), and
``auvdock run docking``.  A version that pyproject's requires-python excludes must be
refused by pip.  Each run's capture (time, nose miss) and plant trajectory are compared
with those of the first version that ran (3.11 by default).  Standard library only, so
any Python 3 runs it.
"""
import argparse
import csv
import glob
import json
from pathlib import Path
import shutil
import subprocess
import tempfile
import time

ROOT = Path(__file__).resolve().parent.parent
POSITION = ("plant.X", "plant.Y", "plant.Z")


def interpreters(versions):
    """version -> path of a python3 executable, for every requested version found."""
    found = {}
    candidates = sorted(glob.glob(str(Path.home() / ".pyenv/versions/*/bin/python3")))
    candidates += [p for v in versions if (p := shutil.which(f"python{v}"))]
    for exe in candidates:
        out = subprocess.run([exe, "-c", "import sys; print('%d.%d' % sys.version_info[:2])"],
                             capture_output=True, text=True)
        version = out.stdout.strip()
        if out.returncode == 0 and version in versions and version not in found:
            found[version] = exe
    return {v: found[v] for v in versions if v in found}


def run(cmd, cwd=None):
    """(exit status, the last lines of stderr, seconds) of a command."""
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    lines = [line for line in proc.stderr.splitlines() if line.strip() and "is ignored" not in line]
    return proc.returncode, lines[-3:], time.perf_counter() - start


def positions(path):
    """The plant's X, Y, Z columns [m] of a run's CSV."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    index = [rows[0].index(c) for c in POSITION]
    return [[float(r[i]) for i in index] for r in rows[1:]]


def try_version(version, exe, work):
    """Install and run docking on one Python; a dict of what happened."""
    venv = work / f"venv-{version}"
    out = {"python": version, "interpreter": exe}
    rc, said, _ = run([exe, "-m", "venv", str(venv)])
    if rc:
        return {**out, "result": "venv failed", "said": said}
    py = venv / "bin" / "python"
    rc, said, t_install = run([str(py), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                               str(ROOT)])
    out["install_s"] = round(t_install, 1)
    if rc:
        return {**out, "result": "pip install refused", "said": said}
    probe = "import sys, numpy, scipy; print(sys.version.split()[0], numpy.__version__, scipy.__version__)"
    out["python_patch"], out["numpy"], out["scipy"] = subprocess.run(
        [str(py), "-c", probe], capture_output=True, text=True).stdout.split()
    rc, said, t_run = run([str(venv / "bin" / "auvdock"), "run", "docking", "--out", str(work / version)])
    out["run_s"] = round(t_run, 1)
    if rc:
        return {**out, "result": f"run docking exited {rc}", "said": said}
    summary = json.loads((work / version / "summary.json").read_text())
    return {**out, "result": "ran", "captured": summary["captured"],
            "t_captured_s": summary.get("t_captured_s"), "nose_miss_m": summary.get("nose_miss_m"),
            "csv": str(work / version / "docking.csv")}


def compare(rows):
    """Add to each run the largest position difference from the first run, and whether the
    whole CSV is the same bytes."""
    ran = [r for r in rows if r["result"] == "ran"]
    if not ran:
        return
    ref = ran[0]
    ref_pos = positions(ref["csv"])
    for r in ran:
        pos = positions(r["csv"])
        r["reference"] = ref["python"]
        r["same_length"] = len(pos) == len(ref_pos)
        r["max_position_difference_m"] = max(
            (sum((a - b) ** 2 for a, b in zip(p, q)) ** 0.5 for p, q in zip(pos, ref_pos)), default=None)
        r["same_csv_bytes"] = Path(r["csv"]).read_bytes() == Path(ref["csv"]).read_bytes()
        r["capture_time_difference_s"] = (r["t_captured_s"] - ref["t_captured_s"]
                                          if r["captured"] and ref["captured"] else None)


def table(rows):
    """The rows as a Markdown table."""
    lines = ["| Python | numpy | scipy | install | `auvdock run docking` | capture time [s] | "
             "capture time - the first's [s] | nose miss [m] | largest position difference from the "
             "first [m] | same CSV bytes |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["result"] != "ran":
            said = r.get("said") or [""]
            lines.append(f"| {r['python']} | | | {r['result']}: `{said[-1][:120]}` | | | | | | |")
            continue
        lines.append(f"| {r['python_patch']} | {r['numpy']} | {r['scipy']} | ok ({r['install_s']:.0f} s) | "
                     f"captured: {r['captured']} ({r['run_s']:.0f} s) | {r['t_captured_s']:.6f} | "
                     f"{r['capture_time_difference_s']:.2g} | {r['nose_miss_m']:.4f} | "
                     f"{r['max_position_difference_m']:.3g} | {r['same_csv_bytes']} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--versions", default="3.10,3.11,3.12,3.13",
                    help="Python versions to try, in order; the first that runs is the reference")
    ap.add_argument("--json", help="also write the rows here")
    ap.add_argument("--keep", action="store_true", help="keep the venvs and runs (printed folder)")
    args = ap.parse_args()
    versions = args.versions.split(",")
    found = interpreters(versions)
    work = Path(tempfile.mkdtemp(prefix="auvdock_pythons_"))
    try:
        rows = []
        for v in versions:
            if v not in found:
                rows.append({"python": v, "result": "not found on this machine"})
                continue
            print(f"Python {v} ({found[v]}) ...", flush=True)
            rows.append(try_version(v, found[v], work))
        compare(rows)
        print(table(rows))
        if args.json:
            Path(args.json).write_text(json.dumps(rows, indent=2))
    finally:
        if args.keep:
            print(f"kept {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
