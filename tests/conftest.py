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


@pytest.fixture
def plant_instance(built):
    """An instantiated AuvPlant (fmpy FMU2Slave, logging on) in setup state; freed afterwards."""
    inst = FmuInstance("plant", built["AuvPlant"])
    inst.instantiate()
    inst.fmu.setupExperiment(startTime=0.0)
    yield inst
    inst.close()
