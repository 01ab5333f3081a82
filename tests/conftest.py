"""Session fixtures: the FMUs and SSP archives are built once, by the product's own build."""
from pathlib import Path

import pytest

from auvdock.build import build_fmu
from auvdock.fmu_instance import FmuInstance
from auvdock.scenarios import build_all

HERE = Path(__file__).parent


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    """name -> path of every FMU and SSP that ``auvdock build`` makes."""
    return build_all(tmp_path_factory.mktemp("build"))


@pytest.fixture(scope="session")
def toy_fmus(tmp_path_factory):
    """Two small test FMUs on the same FMI base as the product's."""
    out = tmp_path_factory.mktemp("toys")
    return {name: build_fmu(HERE / "toy_fmus" / f"{script}.py", ["auvdock_fmu_base"], out)
            for name, script in (("ToyClock", "toy_clock_fmu"), ("ToyFollower", "toy_follower_fmu"))}


@pytest.fixture(scope="session")
def fossen_remus100(tmp_path_factory):
    """The FossenRemus100 fixture FMU (tests/vehicles): a REMUS the project did not write."""
    from vehicles import build_fossen_remus100
    return build_fossen_remus100(tmp_path_factory.mktemp("fossen_remus100"))


@pytest.fixture
def plant_instance(built):
    """An instantiated AuvPlant (fmpy FMU2Slave, logging on) in setup state; freed afterwards."""
    inst = FmuInstance("plant", built["AuvPlant"])
    inst.instantiate()
    inst.fmu.setupExperiment(startTime=0.0)
    yield inst
    inst.close()


# the recorded run plans with a small work budget per step, so that a plan spans steps
# (the state tests save the controller mid-plan)
RECORDING_OVERRIDES = {"slice_work": 2}


def recording_controller_parameters(built):
    """The controller's parameters in the recorded run: the docking SSP's, plus RECORDING_OVERRIDES."""
    from auvdock.ssp import read_ssp
    return {**read_ssp(built["docking"]).component("controller").parameters, **RECORDING_OVERRIDES}


@pytest.fixture(scope="session")
def controller_recording(built):
    """A 10 s fmpy docking run at 0.2 m/s, as the controller saw it.

    Returns (inputs, outputs, times): inputs[k] = {input: value} that the
    controller was given at t_k (the feeding outputs at t_k, Jacobi);
    outputs[k] = its outputs after the step from t_k.
    """
    from auvdock.master import SimulationSettings, simulate
    from auvdock.ssp import read_ssp
    system = read_ssp(built["docking"])
    res = simulate(system, SimulationSettings(
        stop_time=10.0, parameters={f"controller.{k}": v for k, v in RECORDING_OVERRIDES.items()}))
    feeds = {c.end_connector: f"{c.start_element}.{c.start_connector}"
             for c in system.connections if c.end_element == "controller"}
    n = len(res) - 1
    inputs = [{inp: float(res[src][k]) for inp, src in feeds.items()} for k in range(n)]
    out_names = [name.split(".", 1)[1] for name in res.names if name.startswith("controller.")]
    outputs = [{v: float(res[f"controller.{v}"][k + 1]) for v in out_names} for k in range(n)]
    return inputs, outputs, list(res.time[:n])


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
