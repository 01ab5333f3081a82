# auvdock_launcher_fmu.py - pythonfmu shell of the launcher and ocean-current model
"""Launcher FMU: the moving docking point and the water velocity at the vehicle."""
from dataclasses import dataclass
from typing import Annotated

from pythonfmu import DefaultExperiment

from auvdock_fmu_base.checked_slave import CheckedSlave
from auvdock_fmu_base.signals import CURRENT, CURRENT_RATE
from auvdock_fmu_base.state_codec import Keys, restore_into, snapshot
from auvdock_launcher.capture import CaptureJudge, JudgeState, StationGeometry
from auvdock_launcher.current import CurrentField, water_acceleration, water_velocity
from auvdock_launcher.interface import CURRENT_FIELD, JUDGEMENT, MOTION, STATION, STATION_OUTPUTS, VARIABLES
from auvdock_launcher.motion import LauncherMotion, docking_point, docking_velocity


@dataclass
class LauncherModelState:
    """What the launcher carries between steps: the time its outputs are for [s], the station's
    outputs then, and the capture judge (its motion and current are rebuilt from the parameters)."""

    t: float
    out: Annotated[dict[str, float], Keys(STATION_OUTPUTS)]
    judge: JudgeState


class Launcher(CheckedSlave):
    """Mother-ship launcher: drifting, heaving docking point, and the current at the AUV."""

    author = "auvdock"
    description = ("Launcher docking point (constant drift + sinusoidal heave), ocean current "
                   "(uniform + optional wave orbital velocity), and the station's capture judgement "
                   "from the vehicle's true state; NED earth frame, SI units, rad")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._out = dict.fromkeys(STATION_OUTPUTS, 0.0)
        self._motion, self._field = LauncherMotion(), CurrentField()
        self._t = 0.0
        self._judge = CaptureJudge()
        # the water at the vehicle is evaluated when read (a direct feed-through of the vehicle
        # position), so that its value at t0 follows the position set in initialisation
        getters = {**{n: (lambda n=n: self._out[n]) for n in STATION_OUTPUTS},
                   "launcher_Z_mean": lambda: self._motion.Z0,
                   **{n: (lambda k=k: self._current()[k]) for k, n in enumerate(CURRENT)},
                   **{n: (lambda k=k: self._current_rate()[k]) for k, n in enumerate(CURRENT_RATE)},
                   **{n: (lambda a=attr: getattr(self._judge, a)) for n, (*_, attr) in JUDGEMENT.items()}}
        self.register_variables(VARIABLES, getters)

    def _current(self):
        return water_velocity(self._field, self._t, self.X, self.Y, self.Z)

    def _current_rate(self):
        return water_acceleration(self._field, self._t, self.X, self.Y, self.Z)

    def _evaluate(self, t):
        p, v = docking_point(self._motion, t), docking_velocity(self._motion, t)
        self._t = t
        self._out.update(launcher_X=p[0], launcher_Y=p[1], launcher_Z=p[2], launcher_vx=v[0],
                         launcher_vy=v[1], launcher_vz=v[2], launcher_psi=self._motion.psi)

    def initialize(self, start_time):
        self._motion = LauncherMotion(**{f: getattr(self, k) for k, (f, *_) in MOTION.items()},
                                      t0=start_time)
        self._field = CurrentField(**{f: getattr(self, k) for k, (f, *_) in CURRENT_FIELD.items()})
        geometry = StationGeometry(**{f: getattr(self, k) for k, (f, *_) in STATION.items()})
        problems = geometry.problems()
        if problems:
            raise ValueError("; ".join(problems))
        self._judge = CaptureJudge(geometry)
        self._evaluate(start_time)

    def model_state_spec(self):
        return LauncherModelState

    def model_state(self):
        return LauncherModelState(self._t, dict(self._out), snapshot(self._judge, JudgeState))

    def set_model_state(self, state):
        judge = CaptureJudge(self._judge.g)
        restore_into(judge, state.judge)
        self._t, self._out, self._judge = state.t, state.out, judge

    def advance(self, t, h):
        # the inputs hold the vehicle's state at t (the last exchange): judge it
        # against the station at t, then move the station to t + h
        self._judge.update(t, (self.X, self.Y, self.Z, self.phi, self.theta, self.psi),
                           (self.u, self.v, self.w, self.p, self.q, self.r),
                           docking_point(self._motion, t), docking_velocity(self._motion, t),
                           self._motion.psi)
        self._evaluate(t + h)
