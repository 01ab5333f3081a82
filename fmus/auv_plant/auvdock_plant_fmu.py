# auvdock_plant_fmu.py - pythonfmu shell of the REMUS 100 plant; no physics here
"""AuvPlant FMU: 6-DOF REMUS 100, RK4 sub-steps inside each communication step."""
from dataclasses import dataclass, replace
import math
from typing import Annotated

import numpy as np
from pythonfmu import DefaultExperiment

from auvdock_fmu_base.checked_slave import CheckedSlave, StepRejected
from auvdock_fmu_base.state_codec import Shape
from auvdock_plant.dynamics import (
    INPUT_NAMES,
    STATE_NAMES,
    KinematicSingularity,
    PlantModel,
    inputs_after,
    state_derivative,
)
from auvdock_plant.integration import integrate_fixed
from auvdock_plant.interface import SCALES, VARIABLES
from auvdock_plant.parameters import COEFFICIENT_SETS, toward_unadjusted


@dataclass
class PlantState:
    """What the plant carries between steps: its state vector, in the order of STATE_NAMES (the
    rigid body and the actuators; the coefficients are rebuilt from the parameters)."""

    x: Annotated[np.ndarray, Shape((len(STATE_NAMES),))]


class AuvPlant(CheckedSlave):
    """REMUS 100 after Prestero (2001) with a split stern plane, in rps and rad."""

    author = "auvdock"
    description = ("REMUS 100 AUV, nonlinear 6-DOF (Fossen form, Prestero 2001 coefficients), "
                   "NED earth frame, body frame, SI units, rad, rps")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=100.0, step_size=0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._x = np.zeros(len(STATE_NAMES))
        self._model = None
        self.register_variables(VARIABLES, {name: (lambda i=i: self._x[i])
                                            for i, name in enumerate(STATE_NAMES)})

    def initialize(self, start_time):
        # the initial actuators' declared ranges are the widest envelope; this one's are narrower
        for name, limit in (("n_0", "n_max"), ("delta_r_0", "fin_max"), ("delta_sp_0", "fin_max"),
                            ("delta_ss_0", "fin_max")):
            if abs(getattr(self, name)) > getattr(self, limit):
                raise ValueError(f"{name} = {getattr(self, name)!r} rejected: past {limit} = "
                                 f"{getattr(self, limit)!r}")
        p = toward_unadjusted(COEFFICIENT_SETS[int(self.coefficient_set)], float(self.unadjusted_fraction))
        p = replace(p, fin_max=float(self.fin_max), n_max=float(self.n_max),
                    split_stern_plane=bool(self.split_stern_plane))
        self._model = PlantModel.from_parameters(p, **{g: getattr(self, f"scale_{g}") for g in SCALES})
        self._x = np.array([getattr(self, f"{name}_0") for name in STATE_NAMES], dtype=float)
        if not p.split_stern_plane:      # one plane has one position
            halves = [STATE_NAMES.index("delta_sp"), STATE_NAMES.index("delta_ss")]
            self._x[halves] = self._x[halves].mean()

    def model_state_spec(self):
        return PlantState

    def model_state(self):
        return PlantState(self._x)

    def set_model_state(self, state):
        self._x = state.x

    def advance(self, t, h):
        u = np.array([getattr(self, name) for name in INPUT_NAMES], dtype=float)
        try:
            x = integrate_fixed(
                lambda tau, x: state_derivative(tau, x, inputs_after(u, tau - t), self._model),
                t, self._x, h, self.sub_step)
        except KinematicSingularity as exc:
            raise StepRejected(f"theta: {exc}") from None
        bad = [name for name, value in zip(STATE_NAMES, x) if not math.isfinite(value)]
        if bad:
            raise StepRejected(f"the state diverged ({', '.join(bad)} not finite)")
        self._x = x
