# auvdock_plant_fmu.py - pythonfmu shell of the REMUS 100 plant; no physics here
"""AuvPlant FMU: 6-DOF REMUS 100, RK4 sub-steps inside each communication step."""
from dataclasses import dataclass, replace
import math
from typing import Annotated

import numpy as np
from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Variability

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
from auvdock_plant.integration import DEFAULT_SUB_STEP, integrate_fixed
from auvdock_plant.parameters import COEFFICIENT_SETS, REMUS100, toward_unadjusted

IN, OUT, PAR = Fmi2Causality.input, Fmi2Causality.output, Fmi2Causality.parameter
_FIN = REMUS100.fin_max
# the largest propeller limit ``n_max`` may be given [rps]
_N_LIMIT = 30.0

# name, unit, description of each state output (the order of STATE_NAMES)
_STATES = {
    "u": ("m/s", "surge velocity, body frame"),
    "v": ("m/s", "sway velocity, body frame"),
    "w": ("m/s", "heave velocity, body frame"),
    "p": ("rad/s", "roll rate, body frame"),
    "q": ("rad/s", "pitch rate, body frame"),
    "r": ("rad/s", "yaw rate, body frame"),
    "X": ("m", "north position of the CB, NED earth frame"),
    "Y": ("m", "east position of the CB, NED earth frame"),
    "Z": ("m", "depth of the CB, NED earth frame (positive down)"),
    "phi": ("rad", "roll angle, ZYX Euler, NED"),
    "theta": ("rad", "pitch angle, ZYX Euler, NED (positive nose up)"),
    "psi": ("rad", "heading, ZYX Euler, NED, continuous (not wrapped)"),
    "n": ("1/s", "actual propeller speed [rps]"),
    "delta_r": ("rad", "actual rudder angle (+ turns the nose to port)"),
    "delta_sp": ("rad", "actual port stern-plane angle (+ pitches the nose down)"),
    "delta_ss": ("rad", "actual starboard stern-plane angle (+ pitches the nose down)"),
}
# declared ranges of the initial-state parameters <state>_0
_RANGES = dict(u=(-5, 5), v=(-5, 5), w=(-5, 5), p=(-math.pi, math.pi), q=(-math.pi, math.pi),
               r=(-math.pi, math.pi), X=(-1e6, 1e6), Y=(-1e6, 1e6), Z=(-1e3, 1.1e4),
               phi=(-math.pi, math.pi), theta=(-math.radians(85), math.radians(85)),
               psi=(-2 * math.pi, 2 * math.pi), n=(-_N_LIMIT, _N_LIMIT),
               delta_r=(-_FIN, _FIN), delta_sp=(-_FIN, _FIN), delta_ss=(-_FIN, _FIN))
_INPUTS = {
    "n_cmd": ("1/s", "propeller speed command [rps], saturated at +-n_max (20 rps by default)", None),
    "delta_r_cmd": ("rad", "rudder command, saturated at +-fin_max (30 deg by default)", None),
    "delta_sp_cmd": ("rad", "port stern-plane command, saturated at +-fin_max (30 deg by default)", None),
    "delta_ss_cmd": ("rad", "starboard stern-plane command, saturated at +-fin_max (30 deg by default)",
                     None),
    "current_x": ("m/s", "ocean current toward north, NED earth frame", (-5, 5)),
    "current_y": ("m/s", "ocean current toward east, NED earth frame", (-5, 5)),
    "current_z": ("m/s", "ocean current downward, NED earth frame", (-5, 5)),
    "current_dot_x": ("m/s2", "rate of the water velocity toward north, NED earth frame "
                      "(0 for a steady current; a wave's orbital acceleration)", (-10, 10)),
    "current_dot_y": ("m/s2", "rate of the water velocity toward east, NED earth frame", (-10, 10)),
    "current_dot_z": ("m/s2", "rate of the water velocity downward, NED earth frame", (-10, 10)),
}
# the water's rate was added later: registered last, so the value references
# of the first variables stay as they were
_LATER = ("current_dot_x", "current_dot_y", "current_dot_z")
_SCALES = ("added_mass", "damping", "lift", "thrust")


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
        for name in (n for n in INPUT_NAMES if n not in _LATER):
            self._add_input(name)
        for i, name in enumerate(STATE_NAMES):
            unit, text = _STATES[name]
            self.add_variable(name, causality=OUT, unit=unit, description=text,
                              depends_on=[f"{name}_0"], getter=lambda i=i: self._x[i])
        for name in STATE_NAMES:
            unit, text = _STATES[name]
            setattr(self, f"{name}_0", 0.0)
            self.add_variable(f"{name}_0", causality=PAR, unit=unit,
                              description=f"initial {text}",
                              vmin=_RANGES[name][0], vmax=_RANGES[name][1])
        for group in _SCALES:
            setattr(self, f"scale_{group}", 1.0)
            self.add_variable(f"scale_{group}", causality=PAR, unit="1", vmin=0.5, vmax=2.0,
                              description=f"uncertainty multiplier on the {group.replace('_', ' ')} "
                                          "coefficients (1 = nominal REMUS)")
        self.sub_step = DEFAULT_SUB_STEP
        self.add_variable("sub_step", causality=PAR, unit="s", vmin=1e-4, vmax=0.1,
                          description="RK4 integration sub-step inside each communication step")
        for name in _LATER:
            self._add_input(name)
        self.coefficient_set = 0
        self.add_variable("coefficient_set", "Integer", causality=PAR, vmin=0, vmax=2,
                          variability=Fmi2Variability.fixed,
                          description="0: Prestero (2001) adjusted coefficients, App. B/C (default); "
                                      "1: his unadjusted Tables 4.2/4.3 (less damped: sway, heave, "
                                      "roll, pitch, yaw resistance); 2: Hall and Anstee's DSTO-TR-2576 "
                                      "file (axial drag c_d 0.2, fin post at -0.6827 m, B = 302.3 N)")
        self.unadjusted_fraction = 0.0
        self.add_variable("unadjusted_fraction", causality=PAR, unit="1", vmin=0.0, vmax=1.0,
                          variability=Fmi2Variability.fixed,
                          description="how far the set's sway, heave, roll, pitch and yaw resistance "
                                      "go toward Prestero's unadjusted values: each Table 8.2 factor "
                                      "undone to this power (0 = none, default; 1 with set 0 = set 1)")
        # the actuator envelope, registered after the rest so that the value references
        # above stay as they were; the defaults are the paper's vehicle
        self.fin_max = REMUS100.fin_max
        self.add_variable("fin_max", causality=PAR, unit="rad", vmin=math.radians(1.0), vmax=_FIN,
                          description="deflection limit of every fin (30 deg by default, the paper's)")
        self.n_max = REMUS100.n_max
        self.add_variable("n_max", causality=PAR, unit="1/s", vmin=1.0, vmax=_N_LIMIT,
                          description="propeller speed limit [rps] (20 by default, the paper's)")
        self.split_stern_plane = REMUS100.split_stern_plane
        self.add_variable("split_stern_plane", "Boolean", causality=PAR,
                          variability=Fmi2Variability.fixed,
                          description="true (default): port and starboard stern-plane halves on their "
                                      "own servos, their difference rolls the vehicle; false: one stern "
                                      "plane, both halves at the mean of their commands, no roll authority")

    def _add_input(self, name):
        unit, text, rng = _INPUTS[name]
        setattr(self, name, 0.0)
        self.add_variable(name, causality=IN, unit=unit, description=text,
                          vmin=rng and rng[0], vmax=rng and rng[1])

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
        self._model = PlantModel.from_parameters(p, **{g: getattr(self, f"scale_{g}") for g in _SCALES})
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
