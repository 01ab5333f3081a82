"""The controller FMU in a host that is not Python: tests/c_host/fmi2_host.c, compiled with gcc.

It dlopens the binary and goes fmi2Instantiate ... fmi2DoStep ... fmi2FreeInstance, fed the
inputs the controller had in an fmpy docking run; its outputs must be the fmpy run's.  The
environment is exactly what ``auvdock host-env`` prints (the README's recipe).
"""
from pathlib import Path
import subprocess

from fmpy import extract, read_model_description
import numpy as np
import pytest

from auvdock.host_env import python_host_env

from helpers import compiled_c_host, recording_controller_parameters

pytestmark = pytest.mark.fmu

HOST_C = Path(__file__).parent / "c_host" / "fmi2_host.c"


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    return compiled_c_host(HOST_C, tmp_path_factory.mktemp("c_host"))


def test_c_host_reproduces_the_fmpy_run(host, built, controller_recording, tmp_path):
    inputs, outputs, times = controller_recording
    unzip = Path(extract(str(built["SmcController"]), str(tmp_path / "fmu")))
    md = read_model_description(str(built["SmcController"]))
    var = {v.name: v for v in md.modelVariables}
    in_names = list(inputs[0])          # the wired inputs; the others keep their start values
    real_out = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    int_out = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Integer"]
    lines = [f"binary {unzip / 'binaries' / 'linux64' / (md.coSimulation.modelIdentifier + '.so')}",
             f"guid {md.guid}", f"resources {(unzip / 'resources').as_uri()}", "instance controller"]
    for name, value in recording_controller_parameters(built).items():
        kind = var[name].type.lower()
        text = repr(int(value)) if kind in ("integer", "boolean") else repr(float(value))
        lines.append(f"{kind} {var[name].valueReference} {text}")
    lines.append(f"inputs {len(in_names)} " + " ".join(str(var[n].valueReference) for n in in_names))
    lines.append(f"outputs {len(real_out)} " + " ".join(str(var[n].valueReference) for n in real_out))
    lines.append(f"int_outputs {len(int_out)} " + " ".join(str(var[n].valueReference) for n in int_out))
    lines.append(f"steps {len(inputs)} {float(times[0])!r} 0.1")
    lines += [" ".join(repr(row[n]) for n in in_names) for row in inputs]
    script = tmp_path / "script.txt"
    script.write_text("\n".join(lines) + "\n")

    env = dict(python_host_env(), PATH="/usr/bin:/bin")
    proc = subprocess.run([str(host), str(script)], capture_output=True, text=True, env=env,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    got = np.array([[float(x) for x in line.split()] for line in proc.stdout.splitlines()])
    expected = np.array([[float(times[0]) + (k + 1) * 0.1] + [outputs[k][n] for n in real_out + int_out]
                         for k in range(len(inputs))])
    assert got.shape == expected.shape
    # the same code on the same interpreter and numpy: the same bits
    np.testing.assert_array_equal(got, expected)
    phase = got[:, 1 + (real_out + int_out).index("phase")].astype(int)
    assert set(phase) >= {2, 3, 4}          # the run docked in the C host


def test_without_libpython_the_host_fails_cleanly(host, built, tmp_path):
    """The documented failure: no LD_PRELOAD, the .so cannot resolve CPython's symbols."""
    unzip = Path(extract(str(built["SmcController"]), str(tmp_path / "fmu")))
    md = read_model_description(str(built["SmcController"]))
    script = tmp_path / "script.txt"
    script.write_text(f"binary {unzip / 'binaries' / 'linux64' / (md.coSimulation.modelIdentifier + '.so')}\n"
                      f"guid {md.guid}\nresources {(unzip / 'resources').as_uri()}\nsteps 1 0 0.1\n")
    proc = subprocess.run([str(host), str(script)], capture_output=True, text=True,
                          env={"PATH": "/usr/bin:/bin"}, timeout=120)
    assert proc.returncode == 3 and "undefined symbol" in proc.stderr
