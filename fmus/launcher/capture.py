# capture.py - the docking station's judgement of a capture, from the vehicle's true pose
"""Whether the AUV is captured: ground truth, judged by the station, not by the vehicle.

Geometry (launcher frame: the docking axis a, horizontal along the launcher's
docking heading; the docking point L is the entrance of the cage)::

        mouth plane                 docking plane (cage entrance, L)
            |<------ funnel_length ------>|
            |  \\                          |
    mouth   |     \\  cone                 |==== cage (tube) ====
    radius  |        \\                    |  throat_radius
    --------+-----------------------------+-------------------> a
            |        /                    |
            |     /                       |
            |  /                          |

An *attempt* is the vehicle's nose crossing the mouth plane inward within
``pass_radius`` of the axis (a crossing farther out is a pass of the station,
not an attempt).  The attempt is judged in two places:

* at the mouth plane: a nose more than ``mouth_radius`` off the axis hits the
  outside of the funnel (status OUTSIDE_MOUTH);
* at the docking plane: the nose's miss from the axis is recorded (the paper's
  accuracy, ``nose_miss``); a hull more than ``max_hull_angle`` off the axis
  (status HULL_ANGLE) or closing faster than ``max_closing_speed`` (status
  TOO_FAST) is not taken; otherwise the vehicle is captured, and that is latched.

The cone guides a nose that entered the mouth onto the throat, so the miss at
the docking plane is reported, not judged: "paper-grade" is a nose miss of at
most 5 cm (paper sec. 5.2, Fig. 12).

Sources of the default figures (``StationGeometry``): the funnel's are design
values, derived in :mod:`auvdock_fmu_base.funnel` (the guidance takes the same
ones), and every one is a parameter of the Launcher FMU so that a user enters
the station they have.  The nose offset, 0.611 m ahead of the body origin (the
CB), is Prestero 2001, Tab. 2.4/A.3 (``auvdock_fmu_base.vehicle.NOSE_OFFSET``,
the controller's value too); ``pass_radius`` (3 m) is this judge's own.
"""
from collections.abc import Sequence
from dataclasses import dataclass
import math
from typing import Annotated, Optional

import numpy as np

from auvdock_fmu_base.funnel import FUNNEL
from auvdock_fmu_base.state_codec import Count
from auvdock_fmu_base.vehicle import NOSE_OFFSET

__all__ = ["StationGeometry", "CaptureJudge", "JudgeState", "Status", "vehicle_nose", "PAPER_GRADE_MISS"]

PAPER_GRADE_MISS = 0.05     # [m] the paper's docking accuracy (sec. 5.2)


class Status:
    """Codes of the ``capture_status`` output."""

    APPROACHING = 0
    CAPTURED = 1
    OUTSIDE_MOUTH = 2
    HULL_ANGLE = 3
    TOO_FAST = 4


@dataclass(frozen=True)
class StationGeometry:
    """The funnel in front of the cage and the limits of a capture (see the module docstring).

    Attributes
    ----------
    mouth_radius : float        funnel mouth radius [m]
    funnel_length : float       mouth plane to docking plane, along the axis [m]
    throat_radius : float       cage (tube) inner radius [m]
    max_hull_angle : float      largest hull-x-to-axis angle taken at entry [rad]
    max_closing_speed : float   largest nose speed along the axis, relative to the cage [m/s]
    nose_offset : float         vehicle nose ahead of its body origin, on body x [m]
    pass_radius : float         a mouth-plane crossing farther off the axis is not an attempt [m]
    """

    mouth_radius: float = FUNNEL.mouth_radius
    funnel_length: float = FUNNEL.funnel_length
    throat_radius: float = FUNNEL.throat_radius
    max_hull_angle: float = FUNNEL.cone_half_angle
    max_closing_speed: float = FUNNEL.max_closing_speed
    nose_offset: float = NOSE_OFFSET
    pass_radius: float = 3.0

    def problems(self):
        """What makes this geometry impossible (empty if none)."""
        out = []
        if not self.throat_radius < self.mouth_radius:
            out.append(f"throat_radius {self.throat_radius} must be below mouth_radius {self.mouth_radius}")
        if not self.mouth_radius < self.pass_radius:
            out.append(f"pass_radius {self.pass_radius} must exceed mouth_radius {self.mouth_radius}")
        return out


def vehicle_nose(pose: Sequence[float], velocity: Sequence[float],
                 nose_offset: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The nose's position [m, NED] and velocity [m/s, NED], and the hull's x axis in NED.

    Parameters
    ----------
    pose : (X, Y, Z, phi, theta, psi)     body origin [m, NED] and Euler angles (zyx) [rad]
    velocity : (u, v, w, p, q, r)         body-frame linear [m/s] and angular [rad/s] velocity
    """
    X, Y, Z, phi, th, psi = pose
    u, v, w, p, q, r = velocity
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th)
    cp, sp = math.cos(psi), math.sin(psi)
    # columns of the body-to-NED rotation R(phi, theta, psi) (Fossen 2011, eq. 2.18)
    c1 = (cp * ct, sp * ct, -st)
    c2 = (cp * st * sf - sp * cf, sp * st * sf + cp * cf, ct * sf)
    c3 = (cp * st * cf + sp * sf, sp * st * cf - cp * sf, ct * cf)
    # nose velocity in body axes: v + omega x (x_n, 0, 0)
    b = (u, v + r * nose_offset, w - q * nose_offset)
    nose = tuple(o + nose_offset * c for o, c in zip((X, Y, Z), c1))
    vel = tuple(c1[i] * b[0] + c2[i] * b[1] + c3[i] * b[2] for i in range(3))
    return nose, vel, c1


@dataclass
class _Sample:
    t: float
    s: float            # nose along the axis, from the docking plane (negative in front) [m]
    lat: tuple[float, float]   # nose across the axis: (horizontal, down) [m]
    hull: float         # hull-x-to-axis angle [rad]
    closing: float      # nose speed along the axis relative to the cage [m/s]


@dataclass
class JudgeState:
    """What a CaptureJudge carries between steps (the attributes of the same names)."""

    captured: bool
    capture_time: float
    status: Annotated[int, Count(Status.APPROACHING, Status.TOO_FAST)]
    nose_miss: float
    hull_angle: float
    closing_speed: float
    attempts: Annotated[int, Count(0, 2 ** 31 - 1)]
    _in_funnel: bool
    _prev: Optional[_Sample]     # the last step's sample; None before the first


class CaptureJudge:
    """Judges attempts from samples of the vehicle's nose relative to the moving station.

    Feed :meth:`update` once per communication step; its attributes are the outputs.
    """

    def __init__(self, geometry=None):
        self.g = geometry or StationGeometry()
        self.captured = False
        self.capture_time = -1.0     # [s]; -1 until captured
        self.status = Status.APPROACHING
        self.nose_miss = -1.0        # [m] at the docking plane, latest attempt; -1 before any
        self.hull_angle = -1.0       # [rad] at the docking plane, latest attempt
        self.closing_speed = -1.0    # [m/s] at the docking plane, latest attempt
        self.attempts = 0
        self._in_funnel = False      # the latest attempt entered the mouth and is not judged yet
        self._prev = None

    def _sample(self, t, nose, nose_vel, hull_x, L, vL, psi):
        ax, ay = math.cos(psi), math.sin(psi)
        dx, dy, dz = nose[0] - L[0], nose[1] - L[1], nose[2] - L[2]
        s = dx * ax + dy * ay
        lat = (-dx * ay + dy * ax, dz)
        rel = [nv - lv for nv, lv in zip(nose_vel, vL)]
        cos_h = max(-1.0, min(1.0, hull_x[0] * ax + hull_x[1] * ay))
        return _Sample(t, s, lat, math.acos(cos_h), rel[0] * ax + rel[1] * ay)

    def update(self, t, pose, velocity, launcher_position, launcher_velocity, launcher_psi):
        """Take the vehicle's state and the station's at time t [s]; judge a crossing since the last."""
        nose, nose_vel, hull_x = vehicle_nose(pose, velocity, self.g.nose_offset)
        cur = self._sample(t, nose, nose_vel, hull_x, launcher_position, launcher_velocity, launcher_psi)
        prev, self._prev = self._prev, cur
        if prev is None or self.captured:
            return
        mouth = -self.g.funnel_length
        if prev.s < mouth <= cur.s:
            self._mouth(_between(prev, cur, mouth))
        if prev.s < 0.0 <= cur.s and self._in_funnel:
            self._docking_plane(_between(prev, cur, 0.0))
        if cur.s < mouth:                # backed out, or a new approach begins
            self._in_funnel = False

    def _mouth(self, at):
        radial = math.hypot(*at.lat)
        if radial > self.g.pass_radius:
            return
        self.attempts += 1
        self.status = Status.APPROACHING
        if radial > self.g.mouth_radius:
            self.status, self._in_funnel = Status.OUTSIDE_MOUTH, False
        else:
            self._in_funnel = True

    def _docking_plane(self, at):
        self._in_funnel = False
        self.nose_miss, self.hull_angle, self.closing_speed = math.hypot(*at.lat), at.hull, at.closing
        if at.hull > self.g.max_hull_angle:
            self.status = Status.HULL_ANGLE
        elif at.closing > self.g.max_closing_speed:
            self.status = Status.TOO_FAST
        else:
            self.status, self.captured, self.capture_time = Status.CAPTURED, True, at.t


def _between(a, b, s):
    """The sample linearly interpolated where the nose crosses the plane at ``s``."""
    f = (s - a.s) / (b.s - a.s)
    mix = lambda x, y: x + f * (y - x)   # noqa: E731
    return _Sample(mix(a.t, b.t), s, (mix(a.lat[0], b.lat[0]), mix(a.lat[1], b.lat[1])),
                   mix(a.hull, b.hull), mix(a.closing, b.closing))
