# fossen_remus100_fmu.py - pythonfmu shell of Fossen's REMUS 100 behind AuvPlant's variable names
"""FossenRemus100 FMU: the port of PythonVehicleSimulator's remus100.py (MIT), RK4 sub-steps.

Its inputs, outputs and initial-state parameters have AuvPlant's names and
units, so a system built for AuvPlant flies it unchanged: a user's own
vehicle, as the retargeting is meant to meet it.
"""
import math

from fossen_remus100.model import INPUT_NAMES, STATE_NAMES, FossenRemusModel, clip_actuators, state_derivative
import numpy as np
from pythonfmu import DefaultExperiment, Fmi2Causality

from auvdock_fmu_base.checked_slave import CheckedSlave, StepRejected
from auvdock_fmu_base.integration import rk4_step
from auvdock_fmu_base.signals import SIGNAL_UNITS

IN, OUT, PAR = Fmi2Causality.input, Fmi2Causality.output, Fmi2Causality.parameter
_UNITS = {**SIGNAL_UNITS, "n": "1/s", "delta_r": "rad", "delta_sp": "rad", "delta_ss": "rad",
          "n_cmd": "1/s", "delta_r_cmd": "rad", "delta_sp_cmd": "rad", "delta_ss_cmd": "rad"}
_TEXT = {"n": "actual propeller speed [rps]", "delta_r": "actual rudder angle (+ turns the nose to port)",
         "delta_sp": "actual stern-plane angle (+ pitches the nose down; one plane, both halves)",
         "delta_ss": "actual stern-plane angle (the same plane as delta_sp)",
         "n_cmd": "propeller speed command [rps], saturated at 25.4 rps (1525 rpm)",
         "delta_r_cmd": "rudder command, saturated at +-15 deg",
         "delta_sp_cmd": "port stern-plane command: the one plane takes the mean of the two",
         "delta_ss_cmd": "starboard stern-plane command: the one plane takes the mean of the two"}
_MODEL = FossenRemusModel.from_parameters()
_HALVES = [STATE_NAMES.index("delta_sp"), STATE_NAMES.index("delta_ss")]


def _water_ramped(u, dt):
    """The inputs dt into the step, the water velocity advanced by its rate (first-order hold)."""
    u = u.copy()
    u[4:7] += dt * u[7:10]
    return u


def _unit(name):
    base = name[:-2] if name.endswith("_0") else name
    return _UNITS.get(base, "m/s2" if "_dot_" in base else "m/s")


def _variables(slave):
    """(name, causality, add_variable keywords) of every variable but the sub-step, in the
    order AuvPlant's interface lists them: inputs, state outputs, their start values."""
    rows = [(name, IN, {"description": _TEXT.get(name, f"{name.replace('_', ' ')}, NED earth frame")})
            for name in INPUT_NAMES]
    rows += [(name, OUT, {"description": _TEXT.get(name, f"{name}, body frame (u..r) or NED (X..psi)"),
                          "depends_on": [f"{name}_0"], "getter": (lambda i=i: slave._x[i])})
             for i, name in enumerate(STATE_NAMES)]
    rows += [(f"{name}_0", PAR, {"description": f"initial {name}"}) for name in STATE_NAMES]
    return rows


class FossenRemus100(CheckedSlave):
    """Fossen's REMUS 100 (spheroid hull, one stern plane, fins +-15 deg) as AuvPlant's interface."""

    author = "port of T. I. Fossen's PythonVehicleSimulator remus100.py (MIT licence)"
    description = ("REMUS 100 after Fossen (2021) and Allen et al. (2000), nonlinear 6-DOF, "
                   "NED earth frame, body frame, SI units, rad, rps")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=100.0, step_size=0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._x = np.zeros(len(STATE_NAMES))
        for name, causality, extra in _variables(self):
            if causality != OUT:
                setattr(self, name, 0.0)
            self.add_variable(name, causality=causality, unit=_unit(name), **extra)
        self.sub_step = 0.02
        self.add_variable("sub_step", causality=PAR, unit="s", vmin=1e-4, vmax=0.1,
                          description="RK4 integration sub-step inside each communication step")

    def initialize(self, start_time):
        x = np.array([getattr(self, f"{name}_0") for name in STATE_NAMES], dtype=float)
        x[_HALVES] = x[_HALVES].mean()              # one stern plane, one position
        x[12:16] = clip_actuators(_MODEL.p, x[12:16])
        self._x = x

    def advance(self, t, h):
        u = np.array([getattr(self, name) for name in INPUT_NAMES], dtype=float)
        n = max(1, math.ceil(h / self.sub_step - 1e-9))
        dt, x = h / n, self._x
        for k in range(n):
            if abs(math.cos(x[10])) < 1e-3:
                raise StepRejected(f"theta = {x[10]:.4f} rad: the Euler angles are singular")
            x = rk4_step(lambda tau, y: state_derivative(tau, y, _water_ramped(u, tau - t), _MODEL),
                         t + k * dt, x, dt)
            x[12:16] = clip_actuators(_MODEL.p, x[12:16])
        bad = [name for name, value in zip(STATE_NAMES, x) if not math.isfinite(value)]
        if bad:
            raise StepRejected(f"the state diverged ({', '.join(bad)} not finite)")
        self._x = x
