# interface.py - the Launcher FMU's variable table (auvdock_fmu_base.variables)
"""Every variable of the Launcher FMU, in registration order: the inputs (the vehicle's true
state, from the plant), the outputs (the docking point, the water at the vehicle, the capture
judgement), then the parameters (the station's motion, the current and wave, the funnel)."""
import math

from auvdock_fmu_base.signals import CURRENT, CURRENT_RATE, LAUNCHER, RIGID_BODY_STATES
from auvdock_fmu_base.variables import Causality, Variable

from .capture import StationGeometry
from .current import CurrentField
from .motion import LauncherMotion

__all__ = ["VARIABLES", "MOTION", "CURRENT_FIELD", "STATION", "JUDGEMENT", "STATION_OUTPUTS"]

IN, OUT, PAR = Causality.INPUT, Causality.OUTPUT, Causality.PARAMETER

# parameter name -> (field of LauncherMotion/CurrentField, unit, range, description)
MOTION = {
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
CURRENT_FIELD = {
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
STATION = {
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
# the vehicle's state, from the plant outputs of the same names: unit and description
_VEHICLE = {"u": ("m/s", "vehicle surge velocity, body frame"),
            "v": ("m/s", "vehicle sway velocity, body frame"),
            "w": ("m/s", "vehicle heave velocity, body frame"),
            "p": ("rad/s", "vehicle roll rate, body frame"),
            "q": ("rad/s", "vehicle pitch rate, body frame"), "r": ("rad/s", "vehicle yaw rate, body frame"),
            "X": ("m", "vehicle position, north, NED"), "Y": ("m", "vehicle position, east, NED"),
            "Z": ("m", "vehicle position, depth, NED"), "phi": ("rad", "vehicle roll angle, zyx Euler"),
            "theta": ("rad", "vehicle pitch angle"), "psi": ("rad", "vehicle heading, NED")}
# the station's outputs (the docking point, its velocity, the axis, the heave's mean) and the
# water's velocity and rate at the vehicle: unit and description
_STATION_TEXT = ("docking point, north, NED", "docking point, east, NED", "docking point, depth, NED",
                 "docking-point velocity, north", "docking-point velocity, east",
                 "docking-point velocity, down", "heading of the docking axis, NED",
                 "mean depth of the docking point's heave, NED")
_WATER = dict(zip(CURRENT + CURRENT_RATE, (
    ("m/s", "water velocity at the vehicle, north (feeds the plant)"),
    ("m/s", "water velocity at the vehicle, east (feeds the plant)"),
    ("m/s", "water velocity at the vehicle, down (feeds the plant)"),
    ("m/s2", "rate of the water velocity at the vehicle, north (feeds the plant)"),
    ("m/s2", "rate of the water velocity at the vehicle, east (feeds the plant)"),
    ("m/s2", "rate of the water velocity at the vehicle, down (feeds the plant)"))))
# judgement outputs: name -> (kind, unit, description, attribute of CaptureJudge)
JUDGEMENT = {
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

STATION_OUTPUTS = LAUNCHER[:7]        # the docking point, its velocity and the axis, as computed at t
_UNITS = {"launcher_X": "m", "launcher_Y": "m", "launcher_Z": "m", "launcher_vx": "m/s", "launcher_vy": "m/s",
          "launcher_vz": "m/s", "launcher_psi": "rad", "launcher_Z_mean": "m"}
# the water at the vehicle follows the vehicle's position directly (evaluated when read)
_WATER_DEPENDS = tuple(CURRENT_FIELD) + ("X", "Y", "Z")
_DEFAULTS = {**{k: getattr(LauncherMotion(), f) for k, (f, *_) in MOTION.items()},
             **{k: getattr(CurrentField(), f) for k, (f, *_) in CURRENT_FIELD.items()},
             **{k: getattr(StationGeometry(), f) for k, (f, *_) in STATION.items()}}
_N_IN, _N_STATION = len(RIGID_BODY_STATES), len(LAUNCHER)
_N_OUT = _N_STATION + len(_WATER) + len(JUDGEMENT)

VARIABLES = (
    tuple(Variable(i, name, IN, f"{_VEHICLE[name][1]} (from the plant output {name})",
                   unit=_VEHICLE[name][0], start=0.0)
          for i, name in enumerate(RIGID_BODY_STATES))
    + tuple(Variable(_N_IN + i, name, OUT, text, unit=_UNITS[name],
                     depends_on=("launcher_Z0",) if name == "launcher_Z_mean" else tuple(MOTION))
            for i, (name, text) in enumerate(zip(LAUNCHER, _STATION_TEXT)))
    + tuple(Variable(_N_IN + _N_STATION + i, name, OUT, text, unit=unit, depends_on=_WATER_DEPENDS)
            for i, (name, (unit, text)) in enumerate(_WATER.items()))
    + tuple(Variable(_N_IN + _N_STATION + len(_WATER) + i, name, OUT, text, type=kind, unit=unit,
                     depends_on=tuple(STATION))
            for i, (name, (kind, unit, text, _)) in enumerate(JUDGEMENT.items()))
    + tuple(Variable(_N_IN + _N_OUT + i, name, PAR, text, unit=unit, min=lo, max=hi,
                     start=float(_DEFAULTS[name]))
            for i, (name, (_, unit, (lo, hi), text))
            in enumerate({**MOTION, **CURRENT_FIELD, **STATION}.items()))
)
