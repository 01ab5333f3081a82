# geometry.py - the docking geometry as pure functions: heave, nose offset, axis, pursuit, entry
"""The geometry of the approach, each piece a function of what it is given (NED, SI, rad).

The guidance's state machine (:mod:`.guidance`) calls these with the step's
:class:`Situation`; tests call them directly on hand-made situations.

* The heave of known period omega = 2 pi / T_h, from two samples of the
  docking point's vz (:func:`observe_heave`) and propagated ahead
  (:func:`heave`, :func:`predict`).
* The nose's offset across the axis when the hull flies along its velocity
  through the water (:func:`nose_shift`), and its rate (:func:`nose_shift_rate`).
* The docking axis as the CB's reference (:func:`axis_reference`), the heave it
  aims at (:func:`heave_aim`), and the terminal pursuit toward the line of
  sight (:func:`terminal_pursuit`).
* Where the nose crosses the funnel's planes (:func:`watch_entry`).
"""
from collections.abc import Callable
from dataclasses import dataclass, field, replace
import math
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from auvdock_fmu_base.state_codec import Vec3

from .homing_path import unit_vector
from .parameters import GuidanceParams
from .reference import TrackReference

__all__ = ["unit", "LauncherState", "Situation", "HeaveEstimate", "observe_heave", "mean_depth",
           "heave", "predict", "heave_aim", "ground_velocity", "nose_shift", "nose_shift_rate",
           "axis_reference", "axis_offset", "terminal_pursuit", "station_shift", "nose_shift_since_plan",
           "stage1_offset", "target_point", "target_tangent",
           "EntrySample", "EntryWatch", "watch_entry"]


def unit(v: ArrayLike) -> np.ndarray:
    """v / |v|."""
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


@dataclass
class LauncherState:
    """The launcher inputs: docking point, its velocity [NED] and the docking-axis heading."""

    position: Vec3
    velocity: Vec3
    psi: float
    # the heave's mean depth [m, NED], where a navigation filter estimates it (or the
    # station reports it); None: reconstructed from the docking point's vz (observe_heave)
    z_mean: Optional[float] = None

    @property
    def axis(self):
        """Unit vector along the docking axis (the AUV enters moving along it)."""
        return unit_vector(self.psi)

    @property
    def drift(self):
        """The docking point's horizontal velocity [m/s, NED]: its drift, without the heave."""
        return np.array([self.velocity[0], self.velocity[1], 0.0])


@dataclass(frozen=True)
class Situation:
    """What the guidance knows at one control step, as the geometry takes it.

    Attributes
    ----------
    launcher : LauncherState
    z_mean : float or None   the heave's mean depth [m, NED]; None before any estimate (the
                             docking point's depth is taken)
    t_go : float             time until the nose meets the docking plane [s]
    u_dock : float           the docking speed through the water this step [m/s]
    current, current_rate : ndarray (3,)   water velocity [m/s] and its rate [m/s^2] at the vehicle
    """

    launcher: LauncherState
    z_mean: Optional[float] = None
    t_go: float = 0.0
    u_dock: float = 2.0
    current: np.ndarray = field(default_factory=lambda: np.zeros(3))
    current_rate: np.ndarray = field(default_factory=lambda: np.zeros(3))


# -- the heave -----------------------------------------------------------------------
@dataclass
class HeaveEstimate:
    """The heave's mean depth as estimated so far (see :func:`observe_heave`)."""

    vz_prev: Optional[float] = None    # the docking point's vz at the last step [m/s]; None before it
    z_mean: Optional[float] = None     # the heave's mean depth [m, NED]; None before the first sample
    known: bool = False                # two samples taken: the mean is known


def observe_heave(est: HeaveEstimate, launcher: LauncherState, h: float, period: float) -> HeaveEstimate:
    """The estimate after one more sample of the docking point (a step h [s] after the last).

    For harmonic heave of known period, vz(t) = vz(t-h) cos wh - zc(t-h) w sin wh
    gives the excursion zc about the mean exactly, without its amplitude.  Where
    the mean is an input (``launcher.z_mean``, a navigation filter's estimate of
    its heave state), it is taken instead, from the second sample on as the
    reconstruction would be.  A reconstructed mean is low-passed over a heave
    period: exact samples give a constant mean, and a navigation estimate's
    noise on vz, which the two-sample formula amplifies by 1 / (w h) (12 at 7 s
    and 10 Hz), is averaged out.
    """
    w = 2 * math.pi / period
    vz = launcher.velocity[2]
    if est.vz_prev is None:
        zc = 0.0
    else:
        c, s = math.cos(w * h), math.sin(w * h)
        zc_prev = (est.vz_prev * c - vz) / (w * s)
        zc = zc_prev * c + est.vz_prev / w * s
    first = est.vz_prev is not None and not est.known
    known = est.vz_prev is not None
    z_mean = launcher.position[2] - zc
    if launcher.z_mean is not None and known:
        z_mean = float(launcher.z_mean)
    elif not (not known or first):
        z_mean = est.z_mean + min(h / period, 1.0) * (z_mean - est.z_mean)
    return HeaveEstimate(vz, z_mean, known)


def mean_depth(s: Situation) -> float:
    """The heave's mean depth [m, NED]; before any estimate, the docking point's depth."""
    return s.launcher.position[2] if s.z_mean is None else s.z_mean


def heave(s: Situation, period: float, T: float) -> tuple[float, float]:
    """Heave excursion about the mean [m] and its rate [m/s], T seconds ahead."""
    w = 2 * math.pi / period
    zc = s.launcher.position[2] - mean_depth(s)
    vz = s.launcher.velocity[2]
    c, sn = math.cos(w * T), math.sin(w * T)
    return zc * c + vz / w * sn, vz * c - zc * w * sn


def predict(s: Situation, period: float, T: float, with_heave: bool = True) -> np.ndarray:
    """Docking point after T seconds [m, NED]: the drift extrapolated, the known-period heave
    propagated (or, ``with_heave=False``, at the mean depth)."""
    p = s.launcher.position + T * s.launcher.drift
    zc = heave(s, period, T)[0] if with_heave else 0.0
    p[2] = mean_depth(s) + zc
    return p


def heave_aim(s: Situation, period: float) -> np.ndarray:
    """The heave the vehicle aims at: the docking point's excursion from its mean depth when
    the nose will meet it, the time to go ahead [m, NED]; not its depth now.

    The aim point moves only as the time to go is revised, and becomes the
    real-time depth at the cage.  Tracking the heave in real time pitched
    the hull +-25 deg with the stern planes saturated.
    """
    return np.array([0.0, 0.0, heave(s, period, s.t_go)[0]])


# -- the nose ------------------------------------------------------------------------
def ground_velocity(launcher: LauncherState, u: float) -> np.ndarray:
    """Ground velocity that holds the vehicle on the drifting axis: u along the axis plus
    the cage's horizontal velocity across it [m/s, NED]."""
    axis = launcher.axis
    v = launcher.drift
    return u * axis + v - (v @ axis) * axis


def nose_shift(p: GuidanceParams, launcher: LauncherState, u: float, current: ArrayLike) -> np.ndarray:
    """Offset of the nose across the axis when the vehicle holds it [m, NED].

    The hull points along its velocity through the water (ground velocity
    minus current), so crabbing into a cross current or pitching into a
    vertical one puts the nose nose_offset * sin(angle) off the CB's track:
    11 cm at 10 deg.  The CB tracks the axis moved back by this offset, so
    the nose flies the axis.  It is computed from the references and the
    water's velocity, not the measured attitude: feeding the attitude back
    into the reference destabilises the steering.  The hull is pitched
    from that velocity by its trim angle of attack (``p.trim_alpha``).
    """
    axis = launcher.axis
    n = unit(ground_velocity(launcher, u) - np.asarray(current, float))
    if p.trim_alpha:
        # in the vertical plane of n: hull x = cos(a) n + sin(a) e, e the "up" normal to n
        up = np.array([0.0, 0.0, -1.0])
        e = unit(up - (up @ n) * n)
        n = math.cos(p.trim_alpha) * n + math.sin(p.trim_alpha) * e
    return p.nose_offset * (n - (n @ axis) * axis)


def nose_shift_rate(p: GuidanceParams, s: Situation, u: float) -> np.ndarray:
    """The rate of :func:`nose_shift` [m/s, NED] as the water accelerates (a wave).

    The hull's direction n = unit(v_g - c) turns at n_dot = -(I - n n^T) c_dot / |v_g - c|
    (its trim pitch from n, a degree, is left out of the rate: a 2 % term).  Zero where the
    offset is not to follow the flow (``p.nose_follows_flow``).
    """
    if not p.nose_follows_flow:
        return np.zeros(3)
    axis, c_dot = s.launcher.axis, s.current_rate
    rel = ground_velocity(s.launcher, u) - s.current
    n = unit(rel)
    n_dot = -(c_dot - (n @ c_dot) * n) / max(float(np.linalg.norm(rel)), 0.5)
    return p.nose_offset * (n_dot - (n_dot @ axis) * axis)


# -- the docking axis ------------------------------------------------------------------
def axis_reference(p: GuidanceParams, s: Situation, u_ref: float) -> TrackReference:
    """The moving docking axis as a TrackReference for the CB (the nose on the axis): through
    the docking point at its mean depth plus the heave aimed at, moved back across the axis
    by the nose's offset, moving with the drift less the offset's rate."""
    point = (predict(s, p.heave_period, 0.0, with_heave=False) + heave_aim(s, p.heave_period)
             - nose_shift(p, s.launcher, u_ref, s.current))
    moving = s.launcher.drift - nose_shift_rate(p, s, u_ref)
    return TrackReference(u_ref, tuple(point), s.launcher.psi, 0.0, 0.0, 0.0, tuple(moving))


def axis_offset(pos: np.ndarray, point: ArrayLike, axis: np.ndarray) -> float:
    """Distance of the CB at ``pos`` from the line through ``point`` along ``axis`` [m]."""
    rel = pos - np.asarray(point)
    return float(np.linalg.norm(rel - (rel @ axis) * axis))


def terminal_pursuit(p: GuidanceParams, s: Situation, ref: TrackReference, pos: np.ndarray) -> TrackReference:
    """The reference turned toward the line of sight to the docking aim point.

    The aim point P is where the CB would be on the axis reference with the
    nose at the docking plane (the axis moved across by the nose's offset,
    at the heave aimed at).  With w = 1 - t_go / pursuit_time, the reference
    line passes through Q = B + w (x - B), B the closest point of the
    phase's line (direction t_B) to the CB x, with the direction
    unit((1 - w) t_B + w (P - x)/|P - x|): the position error left is
    (1 - w) of the phase's, and the rest becomes a course toward P.
    An error that the sliding dynamics (poles -0.35 to -0.45 1/s) would
    null in seconds is then flown out as a heading, which the hull
    follows faster; a hull aimed along the line of sight meets the plane
    with its nose at P's offset: the nose leads the CB along the line.
    ``ref`` is handed back unchanged where w <= 0 (pursuit_time 0: off), and at
    the aim point, where the line of sight is undefined.
    """
    if p.pursuit_time <= 0.0:
        return ref
    w = min(max(1.0 - s.t_go / p.pursuit_time, 0.0), 1.0)
    if w <= 0.0:
        return ref
    axis_ref = axis_reference(p, s, ref.u_ref)
    los = np.asarray(axis_ref.point) - pos
    if float(los @ s.launcher.axis) <= 0.5 * p.nose_offset:
        return ref
    cg = math.cos(ref.gamma)
    t_b = np.array([cg * math.cos(ref.psi), cg * math.sin(ref.psi), -math.sin(ref.gamma)])
    d = unit((1.0 - w) * t_b + w * unit(los))
    # B: the closest point of the phase's line to the CB (the axis reference's point is
    # the docking point ahead, the path's already the closest)
    b = np.asarray(ref.point) + float((pos - np.asarray(ref.point)) @ t_b) * t_b
    point = b + w * (pos - b)
    velocity = (1.0 - w) * np.asarray(ref.velocity) + w * np.asarray(axis_ref.velocity)
    return replace(ref, point=tuple(point), psi=math.atan2(d[1], d[0]),
                   gamma=math.atan2(-d[2], math.hypot(d[0], d[1])),
                   psi_rate=(1.0 - w) * ref.psi_rate, gamma_rate=(1.0 - w) * ref.gamma_rate,
                   velocity=tuple(velocity))


# -- stage 1: the path held to the station ---------------------------------------------
def station_shift(p: GuidanceParams, s: Situation, station_ref: np.ndarray) -> np.ndarray:
    """How far the station's estimate has moved from where the stage-1 plan predicted it
    would be now (``station_ref``) [m, NED]: the path is held fixed to the station, not to
    the earth.

    With exact launcher inputs this is zero (the drift is what was predicted).  With a
    navigation filter, a position fix moves the vehicle's estimate and, through their
    correlation, the station's; a path fixed to the earth would then be off the station
    by the fix's correction (decimetres in a 10 m docking).
    """
    return predict(s, p.heave_period, 0.0, with_heave=False) - station_ref


def nose_shift_since_plan(p: GuidanceParams, s: Situation, plan_current: np.ndarray) -> np.ndarray:
    """How far the nose's offset has moved since the stage-1 plan computed it [m, NED]: the
    water's velocity ``plan_current`` then against now."""
    if not p.nose_follows_flow:
        return np.zeros(3)
    return (nose_shift(p, s.launcher, s.u_dock, s.current)
            - nose_shift(p, s.launcher, s.u_dock, plan_current))


def stage1_offset(p: GuidanceParams, s: Situation, station_ref: np.ndarray, plan_current: np.ndarray,
                  arrival_left: Optional[float], remaining: Callable[[np.ndarray], float],
                  pos: np.ndarray) -> tuple[np.ndarray, float]:
    """Where the stage-1 path is flown from where it was planned [m, NED], and the plan's time
    left at the docking speed [s].

    o = heave aimed at + station shift - nose shift since the plan + drift x lateness.
    The plan put its end where the station will be when the vehicle, at the
    docking speed, gets there.  Flown slower or faster (a start off the
    docking speed, the propeller's lag), the vehicle reaches the end when the
    station has drifted on: at the handover stage 2's axis was off the path's
    end by the drift times the lateness (4 cm at 0.2 m/s, 0.2 s late).  The
    lateness is the one accrued so far, the path left at the docking speed
    (``remaining``: the path's length left from a point) against the plan's
    time left (``arrival_left``, counted down; None: not measured yet, so it is
    now); extrapolating the present speed instead moved the path 7 cm at once
    when stage 1 began during a change of speed.
    """
    o = (heave_aim(s, p.heave_period) + station_shift(p, s, station_ref)
         - nose_shift_since_plan(p, s, plan_current))
    t_left = remaining(pos - o) / s.u_dock
    if arrival_left is None:
        arrival_left = t_left
    return o + s.launcher.drift * (t_left - arrival_left), arrival_left


# -- where a path is planned to ---------------------------------------------------------------
def target_point(p: GuidanceParams, s: Situation, offset: float, T: float) -> np.ndarray:
    """Where the CB must be T s ahead for the nose to be on the axis ``offset`` in front
    [m, NED]: at the heave's mean depth (stage 1 adds the heave it aims at to its path as it
    flies it), moved back by the nose's offset at the docking speed in ``s.current``."""
    return (predict(s, p.heave_period, T, with_heave=False) - offset * s.launcher.axis
            - nose_shift(p, s.launcher, s.u_dock, s.current))


def target_tangent(s: Situation) -> np.ndarray:
    """The path's end tangent: along the drifting axis, at the docking speed."""
    return unit(ground_velocity(s.launcher, s.u_dock))


# -- the funnel --------------------------------------------------------------------------
@dataclass
class EntrySample:
    """The nose at one docking step: in front of the docking plane [m], off the axis [m], and
    the hull's angle to the axis [rad]."""

    ahead: float
    lateral: float
    hull: float


@dataclass
class EntryWatch:
    """What the funnel's watch has seen of the present attempt."""

    prev: Optional[EntrySample] = None     # the last docking step's sample; None: none yet
    mouth_offset: Optional[float] = None   # nose off the axis at the mouth plane [m]; None: not there yet


def watch_entry(watch: EntryWatch, nose: np.ndarray, hull_x: np.ndarray, launcher: LauncherState,
                funnel_length: float) -> tuple[EntryWatch, Optional[float]]:
    """The watch after this step's sample of the nose, and the hull's angle at the docking
    plane [rad] once the nose has reached it (else None).

    The nose's offset at the funnel's mouth plane and the hull's angle at the
    docking plane are interpolated between the two steps that straddle each
    plane, as the station does (the step after a plane sees the nose up to
    0.2 m further on).
    """
    L, axis = launcher.position, launcher.axis
    ahead = float((L - nose) @ axis)
    rn = nose - L
    lateral = float(np.linalg.norm(rn - (rn @ axis) * axis))
    hull = math.acos(min(1.0, max(-1.0, float(hull_x @ axis))))
    prev = watch.prev

    def at_plane(distance, now, name):
        if prev is None or prev.ahead <= distance or prev.ahead == ahead:
            return now            # no step before the plane: the nearest sample
        f = (prev.ahead - distance) / (prev.ahead - ahead)
        return getattr(prev, name) + f * (now - getattr(prev, name))
    mouth = watch.mouth_offset
    if ahead <= funnel_length and mouth is None:
        mouth = at_plane(funnel_length, lateral, "lateral")
    at_docking_plane = at_plane(0.0, hull, "hull") if ahead <= 0.0 else None
    return EntryWatch(EntrySample(ahead, lateral, hull), mouth), at_docking_plane
