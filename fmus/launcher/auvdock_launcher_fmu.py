# auvdock_launcher_fmu.py - pythonfmu shell of the launcher and ocean-current model
"""Launcher FMU: the moving docking point and the water velocity at the vehicle."""
from dataclasses import dataclass
import math
from typing import Annotated

from pythonfmu import DefaultExperiment, Fmi2Causality

from auvdock_fmu_base.checked_slave import CheckedSlave
from auvdock_fmu_base.state_codec import Keys, restore_into, snapshot
from auvdock_launcher.capture import CaptureJudge, JudgeState, StationGeometry
from auvdock_launcher.current import CurrentField, water_acceleration, water_velocity
from auvdock_launcher.motion import LauncherMotion, docking_point, docking_velocity

IN, OUT, PAR = Fmi2Causality.input, Fmi2Causality.output, Fmi2Causality.parameter

# parameter name -> (field of LauncherMotion/CurrentField, unit, range, description)
_MOTION = {
    "launcher_X0": ("X0", "m", (-1e6, 1e6), "docking point at t0, north, NED"),
    "launcher_Y0": ("Y0", "m", (-1e6, 1e6), "docking point at t0, east, NED"),
    "launcher_Z0": ("Z0", "m", (0.0, 1.1e4), "mean depth of the docking point, NED"),
    "drift_vx": ("vx", "m/s", (-5.0, 5.0), "horizontal drift velocity of the launcher, north"),
    "drift_vy": ("vy", "m/s", (-5.0, 5.0), "horizontal drift velocity of the launcher, east"),
    "heave_amplitude": ("heave_amplitude", "m", (0.0, 5.0),
                        "heave amplitude (paper: 0.25 m; JAMSTEC measured 0.15 m under 2.2 m ship heave)"),
    "heave_period": ("heave_period", "s", (0.5, 60.0), "heave period (paper: 7 s)"),
    "heave_phase": ("heave_phase", "rad", (-2 * math.pi, 2 * math.pi), "heave phase at t0"),
    "docking_heading": ("psi", "rad", (-2 * math.pi, 2 * math.pi),
                        "heading of the docking axis: the AUV enters moving along it, NED"),
}
_CURRENT = {
    "current_north": ("current_x", "m/s", (-5.0, 5.0), "uniform ocean current toward north, NED"),
    "current_east": ("current_y", "m/s", (-5.0, 5.0), "uniform ocean current toward east, NED"),
    "current_down": ("current_z", "m/s", (-5.0, 5.0), "uniform ocean current downward, NED"),
    "wave_amplitude": ("wave_amplitude", "m", (0.0, 10.0),
                       "regular wave amplitude for the orbital velocity (0: no wave)"),
    "wave_period": ("wave_period", "s", (1.0, 30.0), "regular wave period"),
    "wave_direction": ("wave_direction", "rad", (-2 * math.pi, 2 * math.pi),
                       "direction the wave travels toward, NED"),
}
# parameter name -> (field of StationGeometry, unit, range, description); the sources of the
# defaults are in auvdock_fmu_base.funnel and capture.py
_STATION = {
    "mouth_radius": ("mouth_radius", "m", (0.01, 10.0),
                     "funnel mouth radius (a design value, auvdock_fmu_base.funnel)"),
    "funnel_length": ("funnel_length", "m", (0.0, 20.0),
                      "funnel length, mouth plane to the docking plane along the axis"),
    "throat_radius": ("throat_radius", "m", (0.01, 5.0), "cage (tube) inner radius at the docking point"),
    "max_hull_angle": ("max_hull_angle", "rad", (0.0, math.pi / 2),
                       "largest angle between hull x axis and docking axis taken at entry "
                       "(default: the cone's half-angle)"),
    "max_closing_speed": ("max_closing_speed", "m/s", (0.0, 10.0),
                          "largest nose speed along the axis relative to the cage taken at entry"),
    "nose_offset": ("nose_offset", "m", (0.0, 10.0), "vehicle nose ahead of its body origin, body x"),
    "pass_radius": ("pass_radius", "m", (0.01, 100.0),
                    "a mouth-plane crossing farther than this off the axis is a pass, not an attempt"),
}
# vehicle state inputs, from the plant outputs of the same names
_VEHICLE = (("phi", "rad", "vehicle roll angle, zyx Euler"), ("theta", "rad", "vehicle pitch angle"),
            ("psi", "rad", "vehicle heading, NED"), ("u", "m/s", "vehicle surge velocity, body frame"),
            ("v", "m/s", "vehicle sway velocity, body frame"),
            ("w", "m/s", "vehicle heave velocity, body frame"),
            ("p", "rad/s", "vehicle roll rate, body frame"), ("q", "rad/s", "vehicle pitch rate, body frame"),
            ("r", "rad/s", "vehicle yaw rate, body frame"))
# the water's rate at the vehicle (added after the judgement, so registered last)
_CURRENT_RATE = tuple((f"current_dot_{axis}", "m/s2",
                       f"rate of the water velocity at the vehicle, {text} (feeds the plant)")
                      for axis, text in (("x", "north"), ("y", "east"), ("z", "down")))
# judgement outputs: name -> (kind, unit, description, attribute of CaptureJudge)
_JUDGEMENT = {
    "captured": ("Boolean", None, "the vehicle is captured by the station (latched; ground truth)",
                 "captured"),
    "capture_time": ("Real", "s", "time of the capture (-1 until captured)", "capture_time"),
    "nose_miss": ("Real", "m", "nose off the docking axis at the docking plane, latest attempt "
                  "(-1 before any); paper-grade: <= 0.05", "nose_miss"),
    "hull_angle": ("Real", "rad", "hull x axis to docking axis at the docking plane, latest attempt "
                   "(-1 before any)", "hull_angle"),
    "closing_speed": ("Real", "m/s", "nose speed along the axis relative to the cage at the docking "
                      "plane, latest attempt (-1 before any)", "closing_speed"),
    "capture_status": ("Integer", None, "0 approaching, 1 captured, 2 outside the mouth, "
                       "3 hull angle too large, 4 too fast (latest attempt)", "status"),
    "capture_attempts": ("Integer", None, "nose crossings of the mouth plane within pass_radius",
                         "attempts"),
}
_OUTPUTS = (("launcher_X", "m", "docking point, north, NED"),
            ("launcher_Y", "m", "docking point, east, NED"),
            ("launcher_Z", "m", "docking point, depth, NED"),
            ("launcher_vx", "m/s", "docking-point velocity, north"),
            ("launcher_vy", "m/s", "docking-point velocity, east"),
            ("launcher_vz", "m/s", "docking-point velocity, down"),
            ("launcher_psi", "rad", "heading of the docking axis, NED"),
            ("current_x", "m/s", "water velocity at the vehicle, north (feeds the plant)"),
            ("current_y", "m/s", "water velocity at the vehicle, east (feeds the plant)"),
            ("current_z", "m/s", "water velocity at the vehicle, down (feeds the plant)"))
_STATION_OUTPUTS = tuple(n for n, _, _ in _OUTPUTS if n.startswith("launcher"))


@dataclass
class LauncherModelState:
    """What the launcher carries between steps: the time its outputs are for [s], the station's
    outputs then, and the capture judge (its motion and current are rebuilt from the parameters)."""

    t: float
    out: Annotated[dict[str, float], Keys(_STATION_OUTPUTS)]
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
        self._out = dict.fromkeys(_STATION_OUTPUTS, 0.0)
        self._motion, self._field = LauncherMotion(), CurrentField()
        for name, text in (("X", "north"), ("Y", "east"), ("Z", "depth")):
            setattr(self, name, 0.0)
            self.add_variable(name, causality=IN, unit="m",
                              description=f"vehicle position, {text}, NED (from the plant output {name})")
        self._t = 0.0
        for i, (name, unit, text) in enumerate(_OUTPUTS):
            if name.startswith("launcher"):
                deps, get = list(_MOTION), (lambda n=name: self._out[n])
            else:
                # direct feed-through of the vehicle position: evaluated when read,
                # so that the value at t0 follows the position set in initialisation
                deps, get = list(_CURRENT) + ["X", "Y", "Z"], (lambda k=i - 7: self._current()[k])
            self.add_variable(name, causality=OUT, unit=unit, description=text, depends_on=deps,
                              getter=get)
        defaults = {**{k: getattr(LauncherMotion(), f) for k, (f, *_) in _MOTION.items()},
                    **{k: getattr(CurrentField(), f) for k, (f, *_) in _CURRENT.items()},
                    **{k: getattr(StationGeometry(), f) for k, (f, *_) in _STATION.items()}}
        for table in (_MOTION, _CURRENT, _STATION):
            for name, (_, unit, (lo, hi), text) in table.items():
                setattr(self, name, float(defaults[name]))
                self.add_variable(name, causality=PAR, unit=unit, vmin=lo, vmax=hi, description=text)
        # appended after the first variables, so their value references stay as they were
        self._judge = CaptureJudge()
        for name, unit, text in _VEHICLE:
            setattr(self, name, 0.0)
            self.add_variable(name, causality=IN, unit=unit,
                              description=f"{text} (from the plant output {name})")
        for name, (kind, unit, text, attr) in _JUDGEMENT.items():
            self.add_variable(name, kind, causality=OUT, unit=unit, description=text,
                              depends_on=list(_STATION),
                              getter=lambda a=attr: getattr(self._judge, a))
        self.add_variable("launcher_Z_mean", causality=OUT, unit="m", depends_on=["launcher_Z0"],
                          description="mean depth of the docking point's heave, NED",
                          getter=lambda: self._motion.Z0)
        for k, (name, unit, text) in enumerate(_CURRENT_RATE):
            self.add_variable(name, causality=OUT, unit=unit, description=text,
                              depends_on=list(_CURRENT) + ["X", "Y", "Z"],
                              getter=lambda k=k: self._current_rate()[k])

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
        self._motion = LauncherMotion(**{f: getattr(self, k) for k, (f, *_) in _MOTION.items()},
                                      t0=start_time)
        self._field = CurrentField(**{f: getattr(self, k) for k, (f, *_) in _CURRENT.items()})
        geometry = StationGeometry(**{f: getattr(self, k) for k, (f, *_) in _STATION.items()})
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
