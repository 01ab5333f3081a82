"""What several test modules share that is not a fixture: FMU stepping, the recorded run's
parameters, campaign pairs and the C hosts (imported as ``helpers``, beside the tests)."""
from pathlib import Path

from auvdock.fmu_instance import FmuInstance

# the recorded run plans with a small work budget per step, so that a plan spans steps
# (the state tests save the controller mid-plan)
RECORDING_OVERRIDES = {"slice_work": 2}


def recording_controller_parameters(built):
    """The controller's parameters in the recorded run: the docking SSP's, plus RECORDING_OVERRIDES."""
    from auvdock.ssp import read_ssp
    return {**read_ssp(built["docking"]).component("controller").parameters, **RECORDING_OVERRIDES}



def stepped(inst, t0, h, inputs, names):
    """Feed inputs[k] and step from t0 + k h, for every k; the outputs after each step."""
    get = inst.getter(names)
    out = []
    for k, values in enumerate(inputs):
        t = t0 + k * h
        inst.set_values(values, t)
        inst.call("fmi2DoStep", t, inst.fmu.doStep, currentCommunicationPoint=t,
                  communicationStepSize=h)
        out.append(get(t + h))
    return out


def started(fmu_path, name, parameters=None, t0=0.0):
    """An FmuInstance instantiated, set up, given parameters and initialised at t0."""
    inst = FmuInstance(name, fmu_path)
    inst.instantiate(t0)
    inst.fmu.setupExperiment(startTime=t0)
    if parameters:
        inst.set_values(parameters, t0)
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()
    return inst


def docking_campaign_pair(built, tmp_path_factory, spec, overrides):
    """The docking-start campaign ``spec`` (TOML text) flown once per entry of ``overrides``
    (name -> TOML lines of an [overrides] table, empty for none), the same draws each time:
    name -> rows."""
    from auvdock.campaign import load_spec, run_campaign
    rows = {}
    for name, lines in overrides.items():
        path = tmp_path_factory.mktemp("campaign") / "spec.toml"
        path.write_text(spec + (f"\n[overrides]\n{lines}\n" if lines else ""))
        rows[name] = run_campaign(load_spec(path), path.parent / "out", {"docking": built["docking"]},
                                  workers=2, progress=False)
    return rows


def compiled_c_host(source, folder):
    """A C host of tests/c_host/ (``source``) compiled with gcc into ``folder``: the executable."""
    import shutil
    import subprocess
    gcc = shutil.which("gcc")
    assert gcc, f"gcc is needed to build the C host ({source})"
    exe = Path(folder) / Path(source).stem
    subprocess.run([gcc, "-O1", "-Wall", "-o", str(exe), str(source), "-ldl"], check=True)
    return exe
