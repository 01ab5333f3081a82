"""Instantiate/free cycles of every FMU in one process, then a normal exit: fmpy and a C host.

Run:  python bench/bench_host_safety.py [--cycles 1000] [--control-cycles 20]

For each FMU, ``--cycles`` cycles (instantiate, set up, initialise, one step, terminate,
free) in one fmpy process and in one C host process (tests/c_host/fmi2_cycles.c, libpython
preloaded), each followed by a normal exit; the exit status must be 0.  As a control, the
same FMU with the binary as pythonfmu 0.7.0 ships it (the exit-time double release not
patched out, docs/host-safety.md) runs ``--control-cycles`` cycles in the C host (whether
it aborts depends on the heap's layout), and one cycle of each, patched and not, runs in
fmpy under valgrind, which reports the read of freed memory whenever it happens.
"""
import argparse
from pathlib import Path
import subprocess
import sys
import tempfile
import time
import zipfile

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def unpatched_copy(fmu, shipped, dest):
    """``fmu`` with its Linux binary replaced by the binary pythonfmu ships."""
    from auvdock.host_safety import LINUX_BINARY
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(dest, "w") as dst:
        for info in src.infolist():
            is_binary = info.filename.startswith(LINUX_BINARY) and info.filename.endswith(".so")
            dst.writestr(info, shipped if is_binary else src.read(info))
    return dest


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=1000)
    ap.add_argument("--control-cycles", type=int, default=20)
    args = ap.parse_args()
    from test_host_safety import CYCLES, CYCLES_C, FMUS, SHIPPED, c_cycles, valgrind_fmu_errors

    from auvdock.scenarios import build_all

    from helpers import compiled_c_host
    failures = 0
    with tempfile.TemporaryDirectory(prefix="bench_host_") as tmp:
        tmp = Path(tmp)
        built = build_all(tmp / "build", scenarios=[])
        exe = compiled_c_host(CYCLES_C, tmp)
        script = tmp / "cycles.py"
        script.write_text(CYCLES)
        print(f"| FMU | fmpy, {args.cycles} cycles: exit [s] | C host, {args.cycles} cycles: exit [s] "
              f"| C host, as pythonfmu ships it, {args.control_cycles} cycles: exit "
              f"| valgrind, 1 cycle: invalid accesses in the FMU binary, patched / as shipped |")
        print("|---|---|---|---|---|")
        for name in FMUS:
            t = time.perf_counter()
            py = subprocess.run([sys.executable, str(script), str(args.cycles), str(built[name])],
                                capture_output=True, text=True)
            t_py = time.perf_counter() - t
            t = time.perf_counter()
            c = c_cycles(exe, built[name], args.cycles, tmp / f"{name}-c")
            t_c = time.perf_counter() - t
            shipped = unpatched_copy(built[name], SHIPPED.read_bytes(), tmp / f"{name}-shipped.fmu")
            control = c_cycles(exe, shipped, args.control_cycles, tmp / f"{name}-shipped")
            seen = [len(valgrind_fmu_errors(script, fmu)[0]) for fmu in (built[name], shipped)]
            failures += py.returncode != 0 or c.returncode != 0 or seen[0] != 0
            note = "" if control.returncode == 0 else f" ({control.stderr.strip().splitlines()[-1][:40]})"
            print(f"| {name} | {py.returncode} ({t_py:.0f}) | {c.returncode} ({t_c:.0f}) "
                  f"| {control.returncode}{note} | {seen[0]} / {seen[1]} |", flush=True)
    print(f"{failures} patched FMUs did not exit 0 or showed an invalid access")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
