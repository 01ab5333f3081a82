# guidance.py - homing and two-stage docking to a moving launcher (paper secs. 4 and 6)
"""The autopilot's guidance: which reference the SMC tracks, phase by phase.

Phases (the ``phase`` output of the controller FMU, ``auvdock_fmu_base.signals.Phase``)::

    0 setpoint  1 homing  2 docking stage 1  3 docking stage 2  4 docked  5 retry  6 run-in

Their transitions are one table, :meth:`DockingGuidance._transition`.

* Homing (4.1): one SQP cubic path to the docking axis ``run_in_offset``
  (30 m) in front of the launcher, then a run-in along the moving axis to the
  point ``homing_offset`` (10 m) in front, where docking starts: the run-in
  lets the path-tracking error of a long homing settle before stage 1.
* Stage 1 (4.2.1, Fig. 5): plan to the stage-2 entry point (``stage2_offset``,
  2 m in front; the paper's 5 m, see GuidanceParams), predict where the launcher will be after the tracking time
  T = L / u, re-plan to that, and repeat until the path's end moves less than
  ``replan_tol``.  Before planning, the failure judgement (sec. 6) is made; if
  docking is not possible a retry path is flown to ``retry_offset`` in front
  of the launcher (a go-around) and stage 1 starts again.
  Paths are planned at the heave's mean depth; the stage-1 path is flown with
  the heave it aims at added (:meth:`DockingGuidance._heave_aim`: the docking
  point's heave when the nose will meet it, the time to go ahead), as stage 2
  flies the axis, so the handover has no jump.
* Stage 2 (4.2.2): no path; the SMC tracks the docking axis through the
  docking point, its drift fed forward and its heave aimed at as in stage 1
  (the heave period is taken as known, as in the paper's simulation; its
  mean depth is estimated from the launcher's vertical velocity).
* Throughout docking the CB's reference is the axis moved back by the nose's
  offset across it, so that the nose, crabbed into the cross flow and pitched
  into a vertical current, flies the axis.  The offset follows the water's
  velocity at the vehicle as it changes (a wave), with its rate fed forward.
* Planning is anytime: a path (with its Fig. 5 prediction) is computed a
  bounded slice per control step (``slice_work`` SLSQP iterations times
  segments, :class:`PredictedPlan`), so that no step stalls a real-time host.  While it
  is computed the vehicle flies on along its present motion, or along the
  docking axis when it is on it; the path starts on that line, tangent to it
  (homing and go-around paths ``plan_lead`` seconds ahead, joined by the
  line), and takes over when it is ready.  A plan with no feasible cubic
  flies the Dubins path instead, counted and logged.
* Docked: the vehicle's belief, from its own measurements and the funnel it
  docks into (a passive cone, ``funnel_length`` long, in front of the docking
  point): the nose crossed the funnel's mouth plane within ``capture_radius``
  (the mouth radius) of the axis, and the hull meets the docking plane within
  ``align_tol`` (the cone's half-angle) of the axis, closing no faster than
  ``max_closing_speed``.  A nose that arrives
  outside these is a failed docking and starts a retry.  Ground truth is the
  station's judgement (the Launcher FMU), not this.
"""
from dataclasses import dataclass, field, replace
from functools import partial
import math

import numpy as np

from auvdock_fmu_base.signals import Phase
from auvdock_fmu_base.kinematics import rotation_zyx
from auvdock_fmu_base.vehicle import NOSE_OFFSET

from .docking_judgement import docking_possible
from .homing_path import (HomingPathPlanner, PlannerSettings, dubins_bound, path_with_tangent_lengths,
                          unit_vector)
from .reference import TrackReference

__all__ = ["Phase", "GuidanceParams", "LauncherState", "PathFollower", "PredictedPlan",
           "DockingGuidance"]


def unit(v):
    """v / |v|."""
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class GuidanceParams:
    """Constants of the homing and docking guidance (SI units, rad)."""

    rho: float = 6.0               # minimum radius of curvature [m] (paper)
    u_home: float = 2.0            # homing speed [m/s]
    u_dock: float = 2.0            # docking speed [m/s]
    homing_offset: float = 10.0    # homing ends this far in front of the launcher [m] (paper)
    # stage 2 (the docking axis tracked as a straight line) starts this far in
    # front [m].  The paper hands over at 5 m; here stage 1 already flies the
    # heave it aims at, and a handover 5 m out steps the reference's turn rate
    # from the path's end curvature to zero with 2 s left.  Over 100 runs of campaigns/paper.toml
    # the median nose miss was 8.5 cm at 5 m, 6.4 at 3.5 m, 2.7 at 2 m and 3.0
    # at 1 m (paper-grade 33, 38, 81, 92 %); the ``docking`` scenario at
    # 0.2 m/s misses by 12 cm at 1 m, 6.1 at 1.5 m and 4.3 at 2 m: 2 m it is
    stage2_offset: float = 2.0
    retry_offset: float = 30.0     # a go-around aims this far in front [m]
    # minimum radius of curvature of a go-around path [m]: the paper's 6 m
    # bound is for the homing; a go-around has no distance to save
    retry_rho: float = 6.0
    run_in_offset: float = 30.0    # homing ends here on the axis; a straight run-in follows to homing_offset
    # the homing path is re-planned from the new position at each LBL fix (paper 4.1: the path
    # is planned to reach the docking start "at one data receiving"), unless less than this
    # is left of it [m]: a path that short has no room for the lead line and two turns
    replan_min_remaining: float = 25.0
    replan_tol: float = 0.01       # stage-1 prediction converged [m]
    # SLSQP iterations of a stage-1 solve.  The start line is held until the
    # path is ready, and the chord-length cubic usually replaces the shortest
    # one (stage1_smooth), so a long solve buys nothing: over 100 runs of
    # campaigns/paper.toml, 200 iterations (8 steps of planning) gave 81 %
    # paper-grade, 20 iterations (1-2 steps) 84 %
    stage1_maxiter: int = 20
    # minimum radius of curvature of the stage-1 path [m].  A shortest path
    # turns at its tightest radius just before its end, and stage 2's axis is
    # straight: the handover then steps the reference's turn rate by U / rho
    # (21 deg/s at rho = 6 m), which the fins cannot follow in the metres left
    stage1_rho: float = 6.0
    # fly stage 1 on the chord-length cubic where it is feasible (smooth_cubic)
    stage1_smooth: bool = True
    max_replans: int = 20
    # SLSQP iterations x path segments per control step while a path is
    # planned: bounds the work of every step (anytime planning, PredictedPlan)
    slice_work: int = 12
    # homing and go-around paths start this far ahead [s] on the line flown
    # while they are planned (a plan takes about 1-2 s of steps)
    plan_lead: float = 2.0
    # known heave period [s] (paper 5.2); the amplitude is not needed: the
    # heave's mean and phase come from the launcher's vz (see _observe)
    heave_period: float = 7.0
    nose_offset: float = NOSE_OFFSET   # nose ahead of the CB [m] (Prestero, auvdock_fmu_base.vehicle)
    # the hull's angle of attack in straight level trim at the docking speed,
    # atan2(w, u) of the autopilot's design model [rad]: its x axis is pitched
    # this much from its velocity through the water (-0.9 deg at 2.2 m/s, the
    # slightly buoyant REMUS flies nose down: its nose 0.9 cm below the track)
    trim_alpha: float = 0.0
    # the nose's offset across the axis follows the water's velocity now and
    # its rate is fed forward (True), or stays as the stage-1 plan computed it
    # until stage 2 (False): in a swell the hull's angle to the axis swings
    # with the orbital flow, +-6 cm at the nose for 0.2 m/s (issue 10 C)
    nose_follows_flow: bool = True
    # the funnel the vehicle docks into, as its operator enters it (the
    # station's defaults, fmus/launcher/capture.py): docked when the nose
    # entered the mouth within capture_radius of the axis, funnel_length in
    # front of the docking point, and the hull meets the docking plane within
    # align_tol of the axis
    capture_radius: float = 0.5    # funnel mouth radius [m]
    funnel_length: float = 1.0     # mouth plane to docking plane [m]
    align_tol: float = math.atan((0.5 - 0.125) / 1.0)   # cone half-angle [rad]
    # the station's largest closing speed along the axis [m/s]: docked only
    # below it, and the docking speed through the water is lowered so that the
    # current and the cage's drift toward the vehicle keep the closing speed
    # under CLOSING_MARGIN of it
    max_closing_speed: float = 2.5
    # terminal pursuit over the approach [s] (0: off): in stages 1 and 2 the CB's reference
    # line turns from the phase's (the stage-1 path, the docking axis) toward the line of
    # sight to the point where the nose is to meet the axis, by w = 1 - t_go / pursuit_time;
    # the position error it must null shrinks by 1 - w (see _terminal_pursuit).  120 docking
    # starts of campaigns/envelope.toml (seed 10), median miss: off 7.7 cm; 4 s 4.5, 6 s 3.5,
    # 8 s 3.3, 10 s 3.4, 15 s 3.7 cm.  120 homing starts: off 2.6; 4 s 2.2, 6 s 2.1 cm
    pursuit_time: float = 8.0


# fly at most this share of the station's closing-speed limit (the surge loop's
# error and the heave's rate along a pitched hull take the rest)
CLOSING_MARGIN = 0.9
# the slowest docking speed through the water [m/s]: REMUS has no trim much below
U_DOCK_MIN = 1.2


@dataclass
class LauncherState:
    """The launcher inputs: docking point, its velocity [NED] and the docking-axis heading."""

    position: np.ndarray
    velocity: np.ndarray
    psi: float
    # the heave's mean depth [m, NED], where a navigation filter estimates it (or the
    # station reports it); None: reconstructed from the docking point's vz (see _observe)
    z_mean: float = None

    @property
    def axis(self):
        """Unit vector along the docking axis (the AUV enters moving along it)."""
        return unit_vector(self.psi)

    @property
    def drift(self):
        """The docking point's horizontal velocity [m/s, NED]: its drift, without the heave."""
        return np.array([self.velocity[0], self.velocity[1], 0.0])


class PathFollower:
    """Closest point, tangent and turn rates on a planned path (a cubic spline or a Dubins path).

    The path is discretised once, about ``step`` apart, with its first and
    second derivatives at every point; each control step finds the nearest
    sample and projects onto the chords beside it, so the reference point
    moves continuously along the path (the chords lie within
    kappa step^2 / 8 = 0.05 mm of a 6 m-radius curve at 5 cm).
    """

    def __init__(self, path, step=0.05, lead_in_from=None, lead_in_path=None):
        self.path = path
        self.points, self._d1, self._d2 = path.discretize(step)
        if lead_in_path is not None:
            # the part of the path flown while this one was planned, up to its start
            pts, d1, d2 = lead_in_path
            self.points = np.vstack([pts, self.points])
            self._d1, self._d2 = np.vstack([d1, self._d1]), np.vstack([d2, self._d2])
        elif lead_in_from is not None:
            # the straight line flown while the path was planned, up to its start
            a, b = np.asarray(lead_in_from, float), self.points[0]
            n = int(np.ceil(np.linalg.norm(b - a) / step))
            if n > 0:
                f = np.linspace(0.0, 1.0, n + 1)[:-1, None]
                tangent = self._d1[0] / np.linalg.norm(self._d1[0]) * np.linalg.norm(b - a)
                self.points = np.vstack([a + f * (b - a), self.points])
                self._d1 = np.vstack([np.repeat(tangent[None], n, axis=0), self._d1])
                self._d2 = np.vstack([np.zeros((n, 3)), self._d2])
        self.end = self.points[-1]
        # arc length from each sample to the path's end
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self._to_end = np.r_[np.cumsum(seg[::-1])[::-1], 0.0]

    def closest(self, p):
        """(index, fraction, point, distance): the closest point of the chords to p lies the
        fraction of the way from sample index to index + 1."""
        pts = self.points
        i = int(np.argmin(np.einsum("ij,ij->i", pts - p, pts - p)))
        best = None
        for j in (i - 1, i):
            if 0 <= j < len(pts) - 1:
                a, ab = pts[j], pts[j + 1] - pts[j]
                f = min(max(float((p - a) @ ab) / max(float(ab @ ab), 1e-18), 0.0), 1.0)
                q = a + f * ab
                d = float(np.linalg.norm(p - q))
                if best is None or d < best[3]:
                    best = (j, f, q, d)
        return best if best is not None else (0, 0.0, pts[0], float(np.linalg.norm(p - pts[0])))

    def reference(self, p, speed, u_ref):
        """TrackReference at the closest point, with the path's heading and climb rates."""
        j, f, point, dist = self.closest(p)
        k = min(j + 1, len(self.points) - 1)
        d1 = (1 - f) * self._d1[j] + f * self._d1[k]
        d2 = (1 - f) * self._d2[j] + f * self._d2[k]
        h2 = d1[0] ** 2 + d1[1] ** 2
        psi = math.atan2(d1[1], d1[0])
        gamma = math.atan2(-d1[2], math.sqrt(h2))
        tau_dot = speed / max(np.linalg.norm(d1), 1e-9)
        psi_rate = (d1[0] * d2[1] - d1[1] * d2[0]) / max(h2, 1e-12) * tau_dot
        n1 = float(d1 @ d1)
        gamma_rate = (-(d2[2] * h2 - d1[2] * (d1[0] * d2[0] + d1[1] * d2[1])) /
                      (max(n1, 1e-12) * math.sqrt(max(h2, 1e-12)))) * tau_dot
        ref = TrackReference(u_ref, tuple(point), psi, gamma, psi_rate, gamma_rate)
        at_end = j == len(self.points) - 2 and f >= 1.0
        return ref, dist, at_end

    def remaining(self, p):
        """Length of path left from the closest point to p to the end [m]."""
        j, f, _, _ = self.closest(p)
        return float(self._to_end[j] - f * (self._to_end[j] - self._to_end[min(j + 1, len(self.points) - 1)]))

    def ahead(self, p, distance):
        """The sample ``distance`` along the path ahead of the closest point to p:
        (point, unit tangent, the samples from the closest point up to it)."""
        j, _, _, _ = self.closest(p)
        k = int(np.searchsorted(-self._to_end, -(self._to_end[j] - distance)))
        k = min(max(k, j + 1), len(self.points) - 1)
        d1 = self._d1[k] / np.linalg.norm(self._d1[k])
        return self.points[k].copy(), d1, (self.points[j:k], self._d1[j:k], self._d2[j:k])

    def passed_end(self, p):
        """The closest point to p is the path's end: the path has been flown."""
        j, f, _, _ = self.closest(p)
        return j == len(self.points) - 2 and f >= 1.0


def smooth_cubic(plan, p0, t0, p1, t1, settings):
    """The cubic from (p0, t0) to (p1, t1) with both tangent magnitudes equal to the chord,
    if it keeps the radius, speed and climb bounds; else ``plan``.

    A shortest path turns at its tightest radius where it ends, so a
    straight line flown after it (docking stage 2) starts with a step in
    curvature of 1/rho, which the vehicle cannot follow.  The chord-length
    cubic spreads its turning over its length and, for ends nearly aligned
    with the chord, ends nearly straight: r''(1) = 6 (p0 - p1) + 2 D t0 + 4 D t1
    vanishes when t0 = t1 = (p1 - p0) / D.
    """
    D = float(np.linalg.norm(np.asarray(p1) - np.asarray(p0)))
    if D <= 0.0:
        return plan
    smooth = path_with_tangent_lengths(p0, t0, p1, t1, D, D, settings.rho, settings.fine)
    if (smooth.min_radius >= settings.rho and smooth.min_speed >= settings.min_speed
            and smooth.max_climb <= settings.max_climb):
        smooth.message = "chord-length cubic (smooth end)"
        return smooth
    return plan


class PredictedPlan:
    """The paper's Fig. 5 loop as a resumable task, a budget of work per :meth:`step`.

    Plan to where the target will be when the path has been flown: plan,
    take the tracking time T = T_lead + L / speed, move the target to
    ``end_point(T)``, re-plan (warm-started from the last plan), until the
    target moves less than ``tol``; the last plan is the path (it was made for
    a target within ``tol`` of the converged one).  The loop is first run on
    the Dubins length, which costs microseconds and is within a few per cent
    of the path's, so the SQP plans start from a nearly converged target.

    Parameters
    ----------
    start, direction : ndarray (3,)   where the path starts, and its unit tangent [NED]
    end_point, end_tangent : callable  T -> the target point and its unit tangent [NED]
    speed : float                      speed along the path [m/s]
    settings : PlannerSettings
    tol : float                        convergence of the target [m]
    max_iterations : int
    lead_time : float                  time until the vehicle reaches ``start`` [s]
    smooth : bool                      fly the cubic with both tangent magnitudes equal
                                       to the chord instead of the shortest one,
                                       where it keeps the radius bound (see
                                       :func:`smooth_cubic`)
    """

    def __init__(self, start, direction, end_point, end_tangent, speed, settings, tol, max_iterations,
                 lead_time=0.0, smooth=False):
        self.smooth = smooth
        self.start, self.direction = np.asarray(start, float), np.asarray(direction, float)
        self.end_point, self.end_tangent = end_point, end_tangent
        self.speed, self.settings, self.tol, self.max_iterations = speed, settings, tol, max_iterations
        self.lead_time = lead_time
        self.iterations = 0
        self.slices = 0            # steps it took
        self.fallbacks = 0
        self.path = None
        T = lead_time
        self.target = end_point(T)
        for _ in range(max_iterations):
            T = lead_time + dubins_bound(self.start, self.direction, self.target, end_tangent(T),
                                         settings.rho) / speed
            moved = np.linalg.norm(end_point(T) - self.target)
            self.target = end_point(T)
            if moved < tol:
                break
        self._planner = HomingPathPlanner(self.start, self.direction, self.target, end_tangent(T),
                                          settings)

    def step(self, work=None):
        """Plan on for about ``work`` units (see :meth:`HomingPathPlanner.step`; None: to the
        end); True when the path is ready (:attr:`path`)."""
        if self.path is None:
            self.slices += 1
            spent = 0
            while self.path is None and (work is None or spent < work):
                spent += self._planner.step(None if work is None else work - spent)
                if self._planner.done:
                    self._planned(self._planner.result)
        return self.path is not None

    def _planned(self, plan):
        """One iteration of Fig. 5 done: converged, or re-plan for the moved target."""
        if self.smooth:
            plan = smooth_cubic(plan, self._planner.p0, self._planner.t0, self._planner.p1,
                                self._planner.t1, self.settings)
        self.iterations += 1
        self.fallbacks += bool(getattr(plan, "fallback", False))
        T = self.lead_time + plan.length / self.speed
        new_target = self.end_point(T)
        if np.linalg.norm(new_target - self.target) < self.tol or self.iterations >= self.max_iterations:
            self.path = plan
            return
        self.target = new_target
        self._planner = HomingPathPlanner(self.start, self.direction, new_target, self.end_tangent(T),
                                          self.settings, warm=plan)

    def run(self):
        """All the work at once; returns the path."""
        self.step()
        return self.path


@dataclass
class GuidanceLog:
    """What the guidance reports besides the reference."""

    phase: Phase = Phase.HOMING
    docked: bool = False
    path_error: float = 0.0
    replans: list = field(default_factory=list)     # iterations of each stage-1 prediction
    attempts: int = 0
    judgement_failures: int = 0
    go_arounds: int = 0             # retry paths begun (a failed judgement or a missed cage)
    # the approach came down the docking axis from the run-in (after a homing or a
    # go-around), settled on it, not from a docking start: the autopilot may then fly
    # its approach gains (auvdock_smc: SmcGains.approach_dive)
    axis_approach: bool = False
    lateral_offset_at_mouth: float = math.nan      # nose off the axis at the funnel's mouth [m]
    hull_angle_at_docking: float = math.nan        # hull x axis to the docking axis [rad]
    plans: int = 0                  # paths planned (each a whole Fig. 5 prediction)
    plan_fallbacks: int = 0         # of their iterations, those with no feasible cubic (Dubins flown)
    planning: bool = False          # a plan is being computed, slice by slice
    plan_slices: list = field(default_factory=list)   # control steps each plan took
    events: list = field(default_factory=list)        # messages for the host's log, taken by the shell


class DockingGuidance:
    """Homing, two-stage docking and retries; one :meth:`reference` call per control step."""

    def __init__(self, params=GuidanceParams(), start_phase=Phase.HOMING):
        self.p = params
        self.log = GuidanceLog(phase=start_phase)
        self.follower = None
        self._task = None             # a PredictedPlan being computed, a slice per step
        self._hold = None             # what is flown meanwhile (see _hold_reference)
        self._lead_in = None          # where the line to the planned path's start begins
        self._current = np.zeros(3)
        self._entry_prev = None       # (ahead, lateral, hull angle) of the nose at the last docking step
        self._heave_known = False
        self._vz_prev = None
        self._z_mean = None
        self._t_go = 0.0
        self._u_dock = params.u_dock
        self._fixes = 0               # position fixes (LBL) the navigation has taken so far
        self._fixes_planned = 0       # ... when the homing path was last planned
        self._station_ref = None      # where the stage-1 plan has the station now (_station_shift)
        self._arrival_left = None     # the stage-1 plan's time to its end, counted down (_late_shift)
        self._station_v = np.zeros(3)
        self._plan_current = np.zeros(3)
        self._current_rate = np.zeros(3)

    # -- launcher prediction -------------------------------------------------
    def _observe(self, launcher, h):
        """Estimate the heave's mean depth from two samples of the docking point's vz.

        For harmonic heave of known period, vz(t) = vz(t-h) cos wh - zc(t-h) w sin wh
        gives the excursion zc about the mean exactly, without its amplitude.  Where
        the mean is an input (``launcher.z_mean``, a navigation filter's estimate of
        its heave state), it is taken instead, from the second sample on as the
        reconstruction would be.
        """
        w = 2 * math.pi / self.p.heave_period
        vz = launcher.velocity[2]
        if self._vz_prev is None:
            zc = 0.0
        else:
            c, s = math.cos(w * h), math.sin(w * h)
            zc_prev = (self._vz_prev * c - vz) / (w * s)
            zc = zc_prev * c + self._vz_prev / w * s
        first = self._vz_prev is not None and not self._heave_known
        self._heave_known = self._vz_prev is not None
        self._vz_prev = vz
        z_mean = launcher.position[2] - zc
        if launcher.z_mean is not None and self._heave_known:
            self._z_mean = float(launcher.z_mean)
        elif not self._heave_known or first:
            self._z_mean = z_mean
        else:
            # low-passed over a heave period: exact samples give a constant mean, and a
            # navigation estimate's noise on vz, which the two-sample formula amplifies
            # by 1 / (w h) (12 at 7 s and 10 Hz), is averaged out
            self._z_mean += min(h / self.p.heave_period, 1.0) * (z_mean - self._z_mean)

    def _heave(self, launcher, T):
        """Heave excursion about the mean and its rate, T seconds ahead."""
        w = 2 * math.pi / self.p.heave_period
        zc = launcher.position[2] - self._mean_depth(launcher)
        vz = launcher.velocity[2]
        c, s = math.cos(w * T), math.sin(w * T)
        return zc * c + vz / w * s, vz * c - zc * w * s

    def predict(self, launcher, T, heave=True):
        """Docking point after T seconds: drift extrapolated, the known-period heave
        propagated (or, with ``heave=False``, the mean depth)."""
        p = launcher.position + T * launcher.drift
        zc = self._heave(launcher, T)[0] if heave else 0.0
        p[2] = self._mean_depth(launcher) + zc
        return p

    def _mean_depth(self, launcher):
        # before the first observation the docking point's depth is the best guess
        return launcher.position[2] if self._z_mean is None else self._z_mean

    # -- planning ---------------------------------------------------------------
    def _ground_velocity(self, launcher, u):
        """Ground velocity that holds the vehicle on the drifting axis: u along the axis plus
        the cage's horizontal velocity across it."""
        axis = launcher.axis
        v = launcher.drift
        return u * axis + v - (v @ axis) * axis

    def _nose_shift(self, launcher, u, current):
        """Offset of the nose across the axis when the vehicle holds it [m, NED].

        The hull points along its velocity through the water (ground velocity
        minus current), so crabbing into a cross current or pitching into a
        vertical one puts the nose nose_offset * sin(angle) off the CB's track:
        11 cm at 10 deg.  The CB tracks the axis moved back by this offset, so
        the nose flies the axis.  It is computed from the references and the
        water's velocity, not the measured attitude: feeding the attitude back
        into the reference destabilises the steering.  The hull is pitched
        from that velocity by its trim angle of attack (``trim_alpha``).
        """
        axis = launcher.axis
        n = unit(self._ground_velocity(launcher, u) - np.asarray(current, float))
        if self.p.trim_alpha:
            # in the vertical plane of n: hull x = cos(a) n + sin(a) e, e the "up" normal to n
            up = np.array([0.0, 0.0, -1.0])
            e = unit(up - (up @ n) * n)
            n = math.cos(self.p.trim_alpha) * n + math.sin(self.p.trim_alpha) * e
        return self.p.nose_offset * (n - (n @ axis) * axis)

    def _nose_shift_rate(self, launcher, u):
        """The rate of :meth:`_nose_shift` [m/s, NED] as the water accelerates (a wave).

        The hull's direction n = unit(v_g - c) turns at n_dot = -(I - n n^T) c_dot / |v_g - c|
        (its trim pitch from n, a degree, is left out of the rate: a 2 % term).
        """
        if not self.p.nose_follows_flow:
            return np.zeros(3)
        axis, c_dot = launcher.axis, self._current_rate
        rel = self._ground_velocity(launcher, u) - self._current
        n = unit(rel)
        n_dot = -(c_dot - (n @ c_dot) * n) / max(float(np.linalg.norm(rel)), 0.5)
        return self.p.nose_offset * (n_dot - (n_dot @ axis) * axis)

    def _stage1_offset(self, launcher, pos=None):
        """Where the stage-1 path is flown from where it was planned [m, NED]: with the heave
        it aims at, moved with the station's estimate, with the nose's offset, and with the
        drift over the time the vehicle is late."""
        o = self._heave_aim(launcher) + self._station_shift(launcher) - self._nose_shift_since_plan(launcher)
        if pos is not None:
            o = o + self._late_shift(launcher, pos - o)
        return o

    def _late_shift(self, launcher, rel):
        """How far the station has drifted over the time the vehicle is late on the stage-1
        plan [m, NED].

        The plan put its end where the station will be when the vehicle, at the
        docking speed, gets there.  Flown slower or faster (a start off the
        docking speed, the propeller's lag), the vehicle reaches the end when the
        station has drifted on: at the handover stage 2's axis was off the path's
        end by the drift times the lateness (4 cm at 0.2 m/s, 0.2 s late).  The
        lateness is the one accrued so far, the path left at the docking speed
        against the plan's time left; extrapolating the present speed instead
        moved the path 7 cm at once when stage 1 began during a change of speed.
        """
        if self._arrival_left is None:
            return np.zeros(3)
        t_left = self.follower.remaining(rel) / self._u_dock
        if math.isnan(self._arrival_left):
            self._arrival_left = t_left
        return launcher.drift * (t_left - self._arrival_left)

    def _nose_shift_since_plan(self, launcher):
        """How far the nose's offset has moved since the stage-1 plan computed it [m, NED]
        (the water's velocity then against now)."""
        if not self.p.nose_follows_flow:
            return np.zeros(3)
        return (self._nose_shift(launcher, self._u_dock, self._current)
                - self._nose_shift(launcher, self._u_dock, self._plan_current))

    def _target_point(self, launcher, offset, current, T):
        """Where the CB must be T s ahead for the nose to be on the axis ``offset`` in front.

        At the heave's mean depth: stage 1 adds the heave it aims at to its path
        as it flies it (see :meth:`_heave_aim`).
        """
        return (self.predict(launcher, T, heave=False) - offset * launcher.axis
                - self._nose_shift(launcher, self._u_dock, current))

    def _target_tangent(self, launcher, T):
        """The path's end tangent: along the drifting axis."""
        return unit(self._ground_velocity(launcher, self._u_dock))

    def _start_plan(self, position, direction, launcher, offset, speed, hold, lead=0.0, smooth=False,
                    **settings):
        """Start planning a path to ``offset`` in front of where the launcher will be (Fig. 5).

        The plan is computed a budget of work per control step
        (:class:`PredictedPlan`); meanwhile the vehicle flies ``hold``, the
        straight line of its present motion or the docking axis.  The path
        starts ``lead`` seconds ahead on that line, tangent to it: a plan ready
        sooner is joined by the line (the lead-in), so the path takes over from
        the hold without a jump.
        """
        settings = PlannerSettings(**{"rho": self.p.rho, **settings})
        if hold[0] == "path":
            # a re-plan: the path flown meanwhile, and the new one starting on it lead seconds ahead
            start, direction, lead_in = hold[1].ahead(position, lead * speed)
        else:
            start, lead_in = position + lead * speed * direction, (position if lead > 0.0 else None)
        self._plan_current = self._current.copy()
        self._task = PredictedPlan(start, direction,
                                   partial(self._target_point, launcher, offset, self._plan_current),
                                   partial(self._target_tangent, launcher), speed, settings,
                                   self.p.replan_tol, self.p.max_replans, lead_time=lead, smooth=smooth)
        self._lead_in = lead_in
        self._hold, self.follower, self.log.planning = hold, None, True
        self._advance_plan()

    def finish_planning(self):
        """Compute the pending plan to the end at once (for offline use and tests)."""
        if self._task is not None:
            self._advance_plan(work=None)

    def _advance_plan(self, work=-1):
        """One step's share of the pending plan (``slice_work``); install it when it is ready."""
        if not self._task.step(self.p.slice_work if work == -1 else work):
            return
        task, self._task = self._task, None
        if isinstance(self._lead_in, tuple):
            self.follower = PathFollower(task.path, lead_in_path=self._lead_in)
        else:
            self.follower = PathFollower(task.path, lead_in_from=self._lead_in)
        log = self.log
        log.plans += 1
        log.planning = False
        log.plan_slices.append(task.slices)
        if log.phase == Phase.STAGE1:
            log.replans.append(task.iterations)
            self._arrival_left = math.nan   # set on the first step flown (_late_shift)
        if task.fallbacks:
            log.plan_fallbacks += task.fallbacks
            log.events.append(f"{log.phase.name.lower()} plan: no feasible cubic path in "
                              f"{task.fallbacks} of {task.iterations} iteration(s); flying "
                              f"{task.path.message}")

    def _station_shift(self, launcher):
        """How far the station's estimate has moved from where the stage-1 plan predicted it
        would be now [m, NED]: the path is held fixed to the station, not to the earth.

        With exact launcher inputs this is zero (the drift is what was predicted).  With a
        navigation filter, a position fix moves the vehicle's estimate and, through their
        correlation, the station's; a path fixed to the earth would then be off the station
        by the fix's correction (0.2-0.35 m in a 10 m docking, issue 11).
        """
        if self._station_ref is None:
            return np.zeros(3)
        return self.predict(launcher, 0.0, heave=False) - self._station_ref

    def _plan_stage1(self, position, velocity, launcher, hold):
        self._station_ref = self.predict(launcher, 0.0, heave=False)
        self._station_v = launcher.drift
        # planned about the mean depth, as it is flown with the heave it aims at added
        start, direction = position - self._heave_aim(launcher), unit(velocity)
        # the stage-1 path is nearly straight: one cubic (eq. 4.1) is taken if it
        # is feasible; its shortest form is replaced by the chord-length cubic
        # where that keeps the bounds (stage1_smooth), so the solve needs only
        # stage1_maxiter iterations, a step or two of work
        self._start_plan(start, direction, launcher, self.p.stage2_offset, self._u_dock,
                         hold or ("line", start, direction, self._u_dock, True),
                         segments=(1, "dubins"), good_enough=math.inf, ftol=1e-11,
                         maxiter=self.p.stage1_maxiter, rho=self.p.stage1_rho,
                         smooth=self.p.stage1_smooth)

    def _start_retry(self, position, direction, launcher):
        self.log.phase = Phase.RETRY
        self.log.go_arounds += 1
        self.log.axis_approach = False
        self._start_plan(position, direction, launcher, self.p.retry_offset, self.p.u_home,
                         ("line", position, direction, self.p.u_home, False), lead=self.p.plan_lead,
                         rho=self.p.retry_rho)

    def _enter_stage1(self, position, velocity, launcher, hold=None):
        self.log.attempts += 1
        self.log.lateral_offset_at_mouth = math.nan
        self._entry_prev = None
        entry = self.predict(launcher, 0.0) - self.p.stage2_offset * launcher.axis
        direction = unit(velocity)
        possible, _ = docking_possible(position, direction, entry, self.p.rho)
        if not possible:
            self.log.judgement_failures += 1
            self._start_retry(position, direction, launcher)
            return
        self.log.phase = Phase.STAGE1
        self._plan_stage1(position, velocity, launcher, hold)

    def _axis_offset(self, pos, launcher, u_ref):
        """Distance of the CB from the line it flies on the docking axis: the axis moved back
        by the nose's offset, at the heave it aims at [m]."""
        rel = pos - np.asarray(self._axis_reference(launcher, u_ref).point)
        axis = launcher.axis
        return float(np.linalg.norm(rel - (rel @ axis) * axis))

    def _hold_reference(self, pos, launcher):
        """What the vehicle flies while a plan is computed, and its distance from it.

        ``("line", point, direction, u, aimed)``: the straight line of its
        motion when planning began (for stage 1 with the heave it aims at
        added, as its path is flown); ``("axis", u)``: the docking axis;
        ``("path", follower, u)``: the homing path being re-planned.
        """
        if self._hold[0] == "axis":
            u_ref = self._hold[1]
            return self._axis_reference(launcher, u_ref), self._axis_offset(pos, launcher, u_ref)
        if self._hold[0] == "path":
            ref, dist, _ = self._hold[1].reference(pos, self._hold[2], self._hold[2])
            return ref, dist
        _, point, d, u_ref, aimed = self._hold
        psi, gamma = math.atan2(d[1], d[0]), math.atan2(-d[2], math.hypot(d[0], d[1]))
        o = self._heave_aim(launcher) if aimed else np.zeros(3)
        rel = pos - o - point
        return (TrackReference(u_ref, tuple(point + o), psi, gamma),
                float(np.linalg.norm(rel - (rel @ d) * d)))

    def _heave_aim(self, launcher):
        """The heave the vehicle aims at: the docking point's excursion from its mean depth when
        the nose will meet it, the time to go ahead [m, NED]; not its depth now.

        The aim point moves only as the time to go is revised, and becomes the
        real-time depth at the cage.  Tracking the heave in real time pitched
        the hull +-25 deg with the stern planes saturated (issue 10 C).
        """
        return np.array([0.0, 0.0, self._heave(launcher, self._t_go)[0]])

    def _axis_reference(self, launcher, u_ref):
        """The moving docking axis as a TrackReference for the CB (the nose on the axis)."""
        point = (self.predict(launcher, 0.0, heave=False) + self._heave_aim(launcher)
                 - self._nose_shift(launcher, u_ref, self._current))
        moving = launcher.drift - self._nose_shift_rate(launcher, u_ref)
        return TrackReference(u_ref, tuple(point), launcher.psi, 0.0, 0.0, 0.0, tuple(moving))

    # -- the step -----------------------------------------------------------------
    def reference(self, y, launcher, h, current=(0.0, 0.0, 0.0), fixes=0, current_rate=(0.0, 0.0, 0.0)):
        """The TrackReference for the SMC at this step.

        Parameters
        ----------
        y : array_like, shape (12,)
            Measured state (u v w p q r X Y Z phi theta psi).
        launcher : LauncherState
        h : float
            Control step [s].
        current : array_like, shape (3,)
            Water velocity at the vehicle [m/s, NED].
        fixes : int
            Position fixes (LBL) the navigation has taken so far; in homing,
            each new one re-plans the path from the corrected position.
        current_rate : array_like, shape (3,)
            The water's acceleration at the vehicle [m/s^2, NED] (a wave).
        """
        self._fixes = int(fixes)
        self._observe(launcher, h)
        R = rotation_zyx(y[9], y[10], y[11])
        pos, vel = np.asarray(y[6:9], float), R @ np.asarray(y[0:3], float)
        speed = float(np.linalg.norm(vel))
        self._current = np.asarray(current, float)
        self._current_rate = np.asarray(current_rate, float)
        axis = launcher.axis
        # the docking speed through the water, lowered where the current and the cage's
        # drift along the axis would close faster than the station takes
        carried = float((self._current - launcher.velocity) @ axis)
        self._u_dock = min(self.p.u_dock, max(CLOSING_MARGIN * self.p.max_closing_speed - carried,
                                              U_DOCK_MIN))
        # the time to go at that speed, carried by the current along the axis: the
        # measured closing speed would move the aim point with every change of speed
        # (a run-in at u_home, the propeller's lag)
        closing = max(self._u_dock + carried, 0.5)
        self._t_go = max(float((launcher.position - pos) @ axis) - self.p.nose_offset, 0.0) / closing
        if not self._heave_known:
            # the heave's mean needs two samples of the launcher; hold the
            # present motion for this one step rather than plan on a guess
            vh = math.hypot(vel[0], vel[1])
            return TrackReference(float(y[0]), tuple(pos), math.atan2(vel[1], vel[0]),
                                  math.atan2(-vel[2], vh))
        if self._station_ref is not None:
            self._station_ref = self._station_ref + h * self._station_v
        if self._arrival_left is not None:
            self._arrival_left -= h
        if self._task is not None:
            self._advance_plan()
        self._transition(pos, vel, pos + self.p.nose_offset * R[:, 0], R[:, 0], launcher)
        ref, self.log.path_error = self._fly(pos, speed, launcher)
        return ref

    # -- the state machine ---------------------------------------------------------
    def _transition(self, pos, vel, nose, hull_x, launcher):
        """Every change of phase, in one place; at most one per step.

        ======================  =======================================  =====================
        phase                   when                                     then
        ======================  =======================================  =====================
        HOMING                  no path yet                              plan the homing path
        HOMING                  a new LBL fix, replan_min_remaining      re-plan the homing path
                                or more of the path left                 from the fixed position
        HOMING, RETRY           the path flown to its end                RUN_IN
        RUN_IN                  homing_offset in front of the launcher   judge and plan: STAGE1
                                                                         (or RETRY)
        STAGE1                  no path yet (a docking start)            judge and plan
        STAGE1                  the path flown to its end                STAGE2
        STAGE1, STAGE2          the nose at the docking plane, a plan    DOCKED if it came
                                being made or not                        through the funnel,
                                                                         else RETRY
        any other               a plan still being made                  (wait for it)
        ======================  =======================================  =====================

        The funnel's planes are watched on every docking step, planning or
        not: a stage-1 plan can take longer than the approach (envelope.toml
        seed 12, run 173, came off its run-in 6 m beside the axis and planned
        for 16.6 s), and a vehicle that meets the docking plane while the
        hold flies it down the axis has made its entry.  Watched only once the
        plan was ready, that run began watching 23 m past the station and
        claimed the docking there.
        """
        phase, p, L, axis = self.log.phase, self.p, launcher.position, launcher.axis
        if phase in (Phase.DOCKED, Phase.SETPOINT):
            return
        if phase in (Phase.STAGE1, Phase.STAGE2):
            hull = self._watch_entry(nose, hull_x, launcher)
            if hull is not None:
                self._judge_entry(pos, vel, hull, launcher)
                return
        if self._task is not None:
            return
        if phase == Phase.HOMING and (self.follower is None or (
                self._fixes > self._fixes_planned
                and self.follower.remaining(pos) >= p.replan_min_remaining)):
            direction = vel / max(float(np.linalg.norm(vel)), 1e-6)
            self._fixes_planned = self._fixes
            # a re-plan flies the present path meanwhile and starts the new one on it
            hold = (("line", pos, direction, p.u_home, False) if self.follower is None
                    else ("path", self.follower, p.u_home))
            self._start_plan(pos, direction, launcher, p.run_in_offset, p.u_home, hold, lead=p.plan_lead)
        elif self.follower is None and phase == Phase.STAGE1:
            self._enter_stage1(pos, vel, launcher)
        elif phase == Phase.RUN_IN:
            if (L - pos) @ axis <= p.homing_offset:          # 10 m in front: dock
                # the axis is flown on while stage 1 is planned
                self._enter_stage1(pos, vel, launcher, hold=("axis", self._u_dock))
        elif phase == Phase.STAGE1:
            if self.follower.passed_end(pos - self._stage1_offset(launcher, pos)):
                self.log.phase = Phase.STAGE2
        elif phase in (Phase.HOMING, Phase.RETRY) and self.follower.passed_end(pos):
            self.log.phase, self.follower = Phase.RUN_IN, None
            self.log.axis_approach = True

    def _watch_entry(self, nose, hull_x, launcher):
        """Stages 1 and 2: the nose's offset at the funnel's mouth plane and the hull's angle at
        the docking plane, interpolated between the two steps that straddle each plane, as the
        station does (the step after a plane sees the nose up to 0.2 m further on).

        Returns the hull angle at the docking plane once the nose has reached it, else None.
        """
        L, axis = launcher.position, launcher.axis
        ahead = float((L - nose) @ axis)
        rn = nose - L
        lateral = float(np.linalg.norm(rn - (rn @ axis) * axis))
        hull = math.acos(min(1.0, max(-1.0, float(hull_x @ axis))))
        prev, self._entry_prev = self._entry_prev, (ahead, lateral, hull)

        def at_plane(distance, now, index):
            if prev is None or prev[0] <= distance or prev[0] == ahead:
                return now            # no step before the plane: the nearest sample
            f = (prev[0] - distance) / (prev[0] - ahead)
            return prev[index] + f * (now - prev[index])
        if ahead <= self.p.funnel_length and math.isnan(self.log.lateral_offset_at_mouth):
            self.log.lateral_offset_at_mouth = at_plane(self.p.funnel_length, lateral, 1)
        return at_plane(0.0, hull, 2) if ahead <= 0.0 else None

    def _judge_entry(self, pos, vel, hull, launcher):
        """Stage 1 or 2, the nose at the docking plane (a plan pending or not): the vehicle's own
        judgement of the funnel (see the module docstring)."""
        axis = launcher.axis
        self._entry_prev = None
        self.log.hull_angle_at_docking = hull
        closing = float((vel - launcher.velocity) @ axis)
        if (self.log.lateral_offset_at_mouth <= self.p.capture_radius and hull <= self.p.align_tol
                and closing <= self.p.max_closing_speed):
            self.log.phase, self.log.docked = Phase.DOCKED, True
            # a stage-1 plan still being made is moot: the docking axis is flown on
            self._task, self.log.planning = None, False
        else:
            # past the cage: on along its line while the go-around is planned
            self.log.lateral_offset_at_mouth = math.nan
            self._start_retry(pos, vel / max(float(np.linalg.norm(vel)), 1e-6), launcher)

    def _fly(self, pos, speed, launcher):
        """The reference of the present phase, and the distance from it (no transitions here)."""
        ref, dist = self._phase_reference(pos, speed, launcher)
        if self.log.phase in (Phase.STAGE1, Phase.STAGE2) and self.p.pursuit_time > 0.0:
            ref = self._terminal_pursuit(ref, pos, launcher)
        return ref, dist

    def _terminal_pursuit(self, ref, pos, launcher):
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
        """
        p = self.p
        w = min(max(1.0 - self._t_go / p.pursuit_time, 0.0), 1.0)
        if w <= 0.0:
            return ref
        axis_ref = self._axis_reference(launcher, ref.u_ref)
        los = np.asarray(axis_ref.point) - pos
        if float(los @ launcher.axis) <= 0.5 * p.nose_offset:
            return ref                 # at the aim point: the line of sight is undefined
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

    def _phase_reference(self, pos, speed, launcher):
        """The phase's own reference and the distance from it."""
        phase, p = self.log.phase, self.p
        if self._task is not None:
            return self._hold_reference(pos, launcher)
        if phase in (Phase.HOMING, Phase.RETRY):
            ref, dist, _ = self.follower.reference(pos, max(speed, 0.5), p.u_home)
            return ref, dist
        if phase == Phase.STAGE1:
            # the docking path, planned about the mean depth, with the heave it aims at
            # added (as stage 2 flies the axis, so the handover has no jump), moved with
            # the station's estimate
            o = self._stage1_offset(launcher, pos)
            ref, dist, _ = self.follower.reference(pos - o, max(speed, 0.5), self._u_dock)
            # the path moves with the station at the drift the plan did not predict, with
            # the nose's offset as the water accelerates, and with the lateness: fed forward
            drift = launcher.drift
            moving = drift - self._station_v - self._nose_shift_rate(launcher, self._u_dock)
            if self._arrival_left is not None:
                # the late shift grows as the path is flown slower than the docking speed
                moving = moving + drift * (1.0 - speed / self._u_dock)
            return replace(ref, point=tuple(np.asarray(ref.point) + o), velocity=tuple(moving)), dist
        # the run-in, stage 2 and docked: the docking axis through the moving docking point.
        # There is no cage contact model: once docked the vehicle keeps flying the axis
        # line at the docking speed (REMUS has no trim below ~1 m/s)
        u_ref = p.u_home if phase == Phase.RUN_IN else self._u_dock
        return self._axis_reference(launcher, u_ref), self._axis_offset(pos, launcher, u_ref)
