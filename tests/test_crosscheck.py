"""The shipped FMI cross-check artefacts (crosscheck/<Model>/) re-simulated through fmpy.

The references were made by ``auvdock crosscheck`` from these FMUs; re-running the input
tables with the options files must reproduce them.  The tolerance is rounding-level (the
same code, numpy and scipy): relative 1e-9 of each column's range, which a change to the
model (a coefficient, the integrator, a gain) would exceed by orders of magnitude.
"""
from pathlib import Path

import numpy as np
import pytest

from auvdock.crosscheck import CROSSCHECK_INPUTS, rerun_crosscheck

pytestmark = pytest.mark.fmu

ROOT = Path(__file__).parents[1] / "crosscheck"


@pytest.mark.parametrize("name", sorted(CROSSCHECK_INPUTS))
def test_reference_is_reproduced(built, name):
    folder = ROOT / name
    assert {p.name for p in folder.iterdir()} >= {f"{name}_in.csv", f"{name}_ref.csv",
                                                  f"{name}_ref.opt"}
    names, ref, new = rerun_crosscheck(built[name], folder)
    assert new.shape == ref.shape and ref.shape[0] == 301 and np.isfinite(ref).all()
    scale = np.maximum(np.ptp(ref, axis=0), 1.0)
    worst = np.max(np.abs(new - ref) / scale, axis=0)
    assert worst.max() <= 1e-9, dict(zip(names, worst))
    assert np.ptp(ref, axis=0).max() > 1.0          # the reference does something
