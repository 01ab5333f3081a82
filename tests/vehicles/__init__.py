"""The vehicles the retargeting is tested on, and how to build their FMUs.

Each is a plant FMU with AuvPlant's variable names and the start values it is
flown with; ``truth`` holds what identification should find (the test knows
the plant, the identification does not).  None of them was used to tune the
identification procedure but the shipped AuvPlant.
"""
from dataclasses import dataclass, field
import math
import os
from pathlib import Path
import sys
from typing import Optional, Union

__all__ = ["Truth", "TestVehicle", "VEHICLES", "build_vehicle_fmus"]

HERE = Path(__file__).parent
_DEG = math.pi / 180.0


@dataclass(frozen=True)
class Truth:
    """The envelope of a test vehicle, from its own parameters."""

    fin_max: float            # [rad]
    n_max: float              # [rps]
    roll_authority: bool
    T_fin: float              # [s]
    T_prop: float             # [s]


@dataclass(frozen=True)
class TestVehicle:
    """A plant FMU and the start values that make it this vehicle."""

    fmu: str                  # AuvPlant or FossenRemus100
    parameters: dict = field(default_factory=dict)
    truth: Truth = None
    description: str = ""


_PAPER = Truth(fin_max=30.0 * _DEG, n_max=20.0, roll_authority=True, T_fin=0.1, T_prop=1.0)
VEHICLES = {
    "auvplant": TestVehicle("AuvPlant", {}, _PAPER, "the shipped plant: Prestero's adjusted set"),
    "prestero-unadjusted": TestVehicle("AuvPlant", {"coefficient_set": 1}, _PAPER,
                                       "Prestero's unadjusted Tables 4.2/4.3"),
    "dsto": TestVehicle("AuvPlant", {"coefficient_set": 2}, _PAPER, "Hall and Anstee's DSTO-TR-2576 file"),
    "limited": TestVehicle("AuvPlant", {"fin_max": 15.0 * _DEG, "n_max": 25.0, "split_stern_plane": False},
                           Truth(fin_max=15.0 * _DEG, n_max=25.0, roll_authority=False, T_fin=0.1,
                                 T_prop=1.0),
                           "the shipped hull with fins at +-15 deg, one stern plane, a 25 rps propeller"),
    "fossen-remus100": TestVehicle("FossenRemus100", {},
                                   Truth(fin_max=15.0 * _DEG, n_max=1525.0 / 60.0, roll_authority=False,
                                         T_fin=0.1, T_prop=1.0),
                                   "Fossen's REMUS 100 (PythonVehicleSimulator), ported"),
}


def build_fossen_remus100(out_dir: Union[str, os.PathLike]) -> Path:
    """The FossenRemus100 fixture FMU, built by the product's own build."""
    from auvdock.build import build_fmu
    if str(HERE) not in sys.path:        # the fixture's package, importable by its own name
        sys.path.insert(0, str(HERE))
    return build_fmu(HERE / "fossen_remus100" / "fossen_remus100_fmu.py",
                     ["fossen_remus100", "auvdock_fmu_base"], out_dir)


def build_vehicle_fmus(out_dir: Union[str, os.PathLike],
                       names: Optional[list[str]] = None) -> dict[str, tuple[Path, dict]]:
    """Build the FMUs of ``names`` (default all of :data:`VEHICLES`): name -> (fmu path, parameters)."""
    from auvdock.scenarios import build_all
    names = list(VEHICLES) if names is None else names
    fmus = {}
    for kind in {VEHICLES[n].fmu for n in names}:
        fmus[kind] = (build_fossen_remus100(out_dir) if kind == "FossenRemus100"
                      else build_all(out_dir, fmus=[kind], scenarios=[])[kind])
    return {n: (fmus[VEHICLES[n].fmu], dict(VEHICLES[n].parameters)) for n in names}
