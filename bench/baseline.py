"""Build another revision's FMUs and SSPs, so that a bench can time them beside today's in one run.

The revision is exported with ``git archive`` and its folders are laid out
under their installed import names (``[tool.setuptools.package-dir]`` of its
own pyproject.toml), then that revision's ``auvdock build`` runs in a
subprocess with only that tree on the path: nothing of the current code leaks
into the FMUs it builds.

pythonfmu cannot load two FMUs whose script modules share a name in one
process, and both revisions use the same names, so every timed run goes to a
subprocess of its own (see :func:`run_json`).
"""
import io
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tarfile
import tomllib

ROOT = Path(__file__).resolve().parent.parent

# The revision without anytime planning or the vectorised plant, against which the benches
# measure their speed-ups (the ratios in the README).
BASELINE_REF = "d614854"


def export_revision(ref, dest):
    """The packages of revision ``ref`` under their import names in ``dest``; returns ``dest``."""
    dest = Path(dest)
    src = dest / "src"
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref], check=True,
                             capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(src, filter="data")
    config = tomllib.loads((src / "pyproject.toml").read_text())
    pkgs = dest / "pkgs"
    for name, folder in config["tool"]["setuptools"]["package-dir"].items():
        shutil.copytree(src / folder, pkgs / name)
    return pkgs


def build_revision(ref, dest, scenarios):
    """Build revision ``ref``'s FMUs and the given scenario SSPs into ``dest``; name -> path."""
    pkgs = export_revision(ref, Path(dest) / f"rev-{ref}")
    code = ("import json, sys; from auvdock.scenarios import build_all; "
            "print(json.dumps({k: str(v) for k, v in "
            "build_all(sys.argv[1], scenarios=sys.argv[2:]).items()}))")
    out = run_json([sys.executable, "-c", code, str(Path(dest) / f"build-{ref}"), *scenarios],
                   pythonpath=pkgs)
    return {k: Path(v) for k, v in out.items()}


def run_json(cmd, pythonpath=None):
    """Run ``cmd``; return the JSON object on the last line of its output."""
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd[:3]))} ... failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def print_checks(checks):
    """Print (text, met) pairs as 'met' / 'NOT MET' lines."""
    print()
    for text, ok in checks:
        print(f"{'met' if ok else 'NOT MET':>8}  {text}")


def exit_now(code=0):
    """Flush and leave without pythonfmu 0.7.0's exit-time destructor (see auvdock.cli.console)."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
