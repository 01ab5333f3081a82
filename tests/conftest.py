"""Session fixtures (the FMUs and SSP archives are built once, by the product's own build) and the
check that every test is in exactly one tier.

The tiers (markers, registered in pyproject.toml): ``unit`` builds no FMU and flies no closed
loop (the numpy and scipy models, geometry, planning, codecs, specs, the CLI's refusals before a
build); ``fmu`` builds the FMUs and drives one at a time through fmpy (or checks the built
archives); ``scenario`` flies closed loops (of several FMUs, or of the controller and plant
models in the design analysis), campaigns and the other engines.  ``pytest -m unit`` is the
fast tier; the whole suite is ``bash scripts/test.sh``.
"""
from pathlib import Path

import pytest

from auvdock.build import build_fmu
from auvdock.fmu_instance import FmuInstance
from auvdock.scenarios import build_all

from helpers import RECORDING_OVERRIDES

HERE = Path(__file__).parent
TIERS = ("unit", "fmu", "scenario")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Refuse the collection if a test has no tier marker, or more than one (before ``-m``
    selects among them, so that an unmarked test cannot hide outside a selection)."""
    wrong = {item.nodeid: [t for t in TIERS if item.get_closest_marker(t)] for item in items}
    wrong = {k: v for k, v in wrong.items() if len(v) != 1}
    if wrong:
        lines = [f"  {k}: {', '.join(v) or 'none'}" for k, v in sorted(wrong.items())]
        raise pytest.UsageError(f"every test needs exactly one tier marker of {', '.join(TIERS)} "
                                "(pytestmark = pytest.mark.<tier> for a whole module):\n" + "\n".join(lines))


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

