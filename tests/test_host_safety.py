"""A process that loaded our FMUs exits cleanly (docs/host-safety.md).

pythonfmu 0.7.0's binary releases its interpreter handle twice at exit; the build patches
its ``onLibraryUnload`` into a plain return.  Checked on the bytes, under valgrind, and by
instantiate/free cycles in fmpy and in a C host followed by a normal exit.
"""
from pathlib import Path
import re
import shutil
import subprocess
import sys
import zipfile

from fmpy import extract, read_model_description
import pytest

from auvdock.host_env import python_host_env
from auvdock.host_safety import LINUX_BINARY, exit_destructor_state

from helpers import compiled_c_host

pytestmark = pytest.mark.fmu

FMUS = ("AuvPlant", "SmcController", "PidController", "Launcher", "Navigation")
CYCLES_C = Path(__file__).parent / "c_host" / "fmi2_cycles.c"
SHIPPED = Path(__import__("pythonfmu").__file__).parent / "resources" / "binaries" / "linux64" / \
    "libpythonfmu-export.so"

CYCLES = """
import sys, tempfile
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
cycles = int(sys.argv[1])
for path in sys.argv[2:]:
    md = read_model_description(path)
    folder = extract(path, tempfile.mkdtemp())
    for _ in range(cycles):
        s = FMU2Slave(guid=md.guid, unzipDirectory=folder, instanceName="cycle",
                      modelIdentifier=md.coSimulation.modelIdentifier)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
        s.terminate()
        s.freeInstance()
print("cycled", flush=True)
"""


def _binary(fmu):
    with zipfile.ZipFile(fmu) as z:
        return z.read(next(n for n in z.namelist() if n.startswith(LINUX_BINARY) and n.endswith(".so")))


def test_the_build_patches_the_double_release_out_of_every_fmu(built):
    # the shipped binary has it (so the patch is needed), ours have not
    assert exit_destructor_state(SHIPPED.read_bytes()) == "unpatched"
    assert ({name: exit_destructor_state(_binary(built[name])) for name in FMUS}
            == dict.fromkeys(FMUS, "patched"))


def test_an_fmpy_process_cycles_every_fmu_and_exits_normally(built, tmp_path):
    script = tmp_path / "cycles.py"
    script.write_text(CYCLES)
    proc = subprocess.run([sys.executable, str(script), "20", *(str(built[n]) for n in FMUS)],
                          capture_output=True, text=True, timeout=900)
    # a normal exit: the exit handlers and the libraries' destructors ran, and nothing aborted
    assert proc.returncode == 0 and "cycled" in proc.stdout, proc.stderr[-2000:]
    assert "corrupted" not in proc.stderr and "double free" not in proc.stderr


@pytest.fixture(scope="module")
def cycles_host(tmp_path_factory):
    return compiled_c_host(CYCLES_C, tmp_path_factory.mktemp("c_cycles"))


def c_cycles(exe, fmu, cycles, folder):
    """Run ``cycles`` instantiate/free cycles of ``fmu`` in the C host; the finished process."""
    md = read_model_description(str(fmu))
    unzip = Path(extract(str(fmu), str(folder)))
    binary = unzip / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    env = dict(python_host_env(), PATH="/usr/bin:/bin")
    return subprocess.run([str(exe), str(binary), md.guid, (unzip / "resources").as_uri(), str(cycles)],
                          capture_output=True, text=True, env=env, timeout=900)


@pytest.mark.parametrize("name", FMUS)
def test_a_c_host_cycles_each_fmu_and_exits_normally(cycles_host, built, name, tmp_path):
    """In a C host the interpreter is finalised at exit before the second release, which then
    often meets a block in a bin: with the binary as pythonfmu ships it, 10 or 20 cycles of
    the Launcher aborted in most of our runs ("free(): corrupted unsorted chunks", SIGABRT;
    it depends on the heap's layout, bench/bench_host_safety.py counts it)."""
    proc = c_cycles(cycles_host, built[name], 20, tmp_path / "fmu")
    assert proc.returncode == 0 and proc.stdout.strip() == "20 cycles", proc.stderr[-2000:]


def valgrind_fmu_errors(script, fmu, cycles=1):
    """valgrind's reports of invalid accesses whose stack passes through an FMU binary, for
    ``cycles`` cycles of ``fmu`` in an fmpy process (the CYCLES script at ``script``); and
    the finished process."""
    proc = subprocess.run(["valgrind", "--error-limit=no", sys.executable, str(script), str(cycles),
                           str(fmu)], capture_output=True, text=True, timeout=1800)
    blocks = re.split(r"\n==\d+== \n", proc.stderr)       # valgrind ends each report with an empty line
    return [b for b in blocks
            if re.search(r"Invalid|uninitialised|free'd", b) and "binaries/linux64" in b], proc


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_valgrind_sees_no_invalid_access_in_the_fmu_binary_at_exit(built, tmp_path):
    """The one-instance run valgrind reported an invalid read in finalizePythonInterpreter for
    (docs/host-safety.md); any error whose stack passes through an FMU binary fails here."""
    script = tmp_path / "cycles.py"
    script.write_text(CYCLES)
    ours, proc = valgrind_fmu_errors(script, built["Launcher"])
    assert proc.returncode == 0 and "cycled" in proc.stdout, proc.stderr[-2000:]
    assert "ERROR SUMMARY" in proc.stderr and ours == [], ours[:2]
