# guidance.py - homing and two-stage docking to a moving launcher (paper secs. 4 and 6)
"""The autopilot's guidance: which reference the SMC tracks, phase by phase.

Phases (the ``phase`` output of the controller FMU, ``auvdock_fmu_base.signals.Phase``)::

    0 setpoint  1 homing  2 docking stage 1  3 docking stage 2  4 docked  5 retry  6 run-in

Their transitions are one table, :data:`TRANSITIONS`, run once per step by
:func:`~auvdock_guidance.transitions.run_transitions`; what the guidance
remembers is one :class:`~auvdock_guidance.guidance_state.GuidanceState`, and
the geometry is the pure functions of :mod:`auvdock_guidance.geometry`.

* Homing (4.1): one SQP cubic path to the docking axis ``run_in_offset``
  (30 m) in front of the launcher, then a run-in along the moving axis to the
  point ``homing_offset`` (10 m) in front, where docking starts: the run-in
  lets the path-tracking error of a long homing settle before stage 1.
* Stage 1 (4.2.1, Fig. 5): plan to the stage-2 entry point (``stage2_offset``,
  2 m in front; the paper's 5 m, see GuidanceParams), predict where the launcher will be
  after the tracking time T = L / u, re-plan to that, and repeat until the path's end moves less than
  ``replan_tol``.  Before planning, the failure judgement (sec. 6) is made; if
  docking is not possible a retry path is flown to ``retry_offset`` in front
  of the launcher (a go-around) and stage 1 starts again.
  Paths are planned at the heave's mean depth; the stage-1 path is flown with
  the heave it aims at added (:func:`~auvdock_guidance.geometry.heave_aim`: the docking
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
  docking axis when it is on it (the *hold*); the path starts on that line, tangent to it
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
from dataclasses import replace
from functools import partial
import math
from typing import Optional

import numpy as np

from auvdock_fmu_base.kinematics import rotation_zyx
from auvdock_fmu_base.signals import Phase

from .docking_judgement import docking_possible
from .docking_transitions import TRANSITIONS, Frame
from .geometry import (
    EntryWatch,
    LauncherState,
    Situation,
    axis_offset,
    axis_reference,
    heave_aim,
    nose_shift_rate,
    observe_heave,
    predict,
    stage1_offset,
    target_point,
    target_tangent,
    terminal_pursuit,
    unit,
    watch_entry,
)
from .guidance_state import (
    ApproachContext,
    AxisHold,
    GuidanceLog,
    GuidanceMemory,
    GuidanceState,
    GuidanceStep,
    LineHold,
    LineLeadIn,
    PathHold,
    PathLeadIn,
    PendingPlan,
    PlanKind,
    PlanTarget,
    Stage1Tracking,
)
from .homing_path import PlannerSettings
from .parameters import CLOSING_MARGIN, U_DOCK_MIN, GuidanceParams
from .path_follower import PathFollower
from .predicted_plan import PredictedPlan, smooth_cubic
from .reference import TrackReference
from .transitions import run_transitions

__all__ = ["Phase", "GuidanceParams", "LauncherState", "PathFollower", "PredictedPlan", "smooth_cubic",
           "DockingGuidance", "TRANSITIONS", "plan_settings"]


def plan_settings(p: GuidanceParams, kind: PlanKind) -> PlannerSettings:
    """The planner's settings for a plan of this kind (:class:`PlanKind`).

    The stage-1 path is nearly straight: one cubic (eq. 4.1) is taken if it
    is feasible; its shortest form is replaced by the chord-length cubic
    where that keeps the bounds (``stage1_smooth``), so the solve needs only
    ``stage1_maxiter`` iterations, a step or two of work.
    """
    if kind == PlanKind.DOCKING:
        return PlannerSettings(rho=p.stage1_rho, segments=(1, "dubins"), good_enough=math.inf,
                               ftol=1e-11, maxiter=p.stage1_maxiter)
    return PlannerSettings(rho=p.retry_rho if kind == PlanKind.GO_AROUND else p.rho)


class DockingGuidance:
    """Homing, two-stage docking and retries; one :meth:`step` call per control step.

    Attributes
    ----------
    p : GuidanceParams
    state : GuidanceState      what the guidance remembers (the FMU state saves it)
    log : GuidanceLog          telemetry
    situation : Situation      the last step's (None before the first); each step makes its own
    """

    def __init__(self, params=GuidanceParams(), start_phase=Phase.HOMING):
        self.p = params
        self.state = GuidanceState(phase=Phase(start_phase))
        self.log = GuidanceLog()
        self.situation = None

    @property
    def planning(self) -> bool:
        """A path is being planned, a slice per step."""
        return self.state.plan is not None

    @property
    def docked(self) -> bool:
        """The vehicle believes it has docked."""
        return self.state.phase == Phase.DOCKED

    def context(self) -> ApproachContext:
        """What the control law may know of the approach (see :class:`ApproachContext`)."""
        st = self.state
        return ApproachContext(st.phase, st.attempts, st.go_arounds, st.axis_approach)

    def memory(self) -> GuidanceMemory:
        """The guidance as the FMU state saves it (its state and log, not copied)."""
        return GuidanceMemory(self.state, self.log)

    def restore(self, memory: GuidanceMemory) -> None:
        """Take a saved state and log; the plan pending, if any, takes its planner's settings
        from this guidance's parameters.  Raises ValueError where the plan does not fit them."""
        plan = memory.state.plan
        if plan is not None:
            plan.task.reattach(plan_settings(self.p, plan.kind))
        self.state, self.log, self.situation = memory.state, memory.log, None

    # -- the step -----------------------------------------------------------------
    def step(self, y, launcher: LauncherState, h: float, current=(0.0, 0.0, 0.0), fixes: int = 0,
             current_rate=(0.0, 0.0, 0.0)) -> GuidanceStep:
        """The reference for the control law at this step, with the approach's context.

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

        Returns
        -------
        GuidanceStep
        """
        st, p = self.state, self.p
        st.heave = observe_heave(st.heave, launcher, h, p.heave_period)
        R = rotation_zyx(y[9], y[10], y[11])
        pos, vel = np.asarray(y[6:9], float), R @ np.asarray(y[0:3], float)
        speed = float(np.linalg.norm(vel))
        current, current_rate = np.asarray(current, float), np.asarray(current_rate, float)
        axis = launcher.axis
        # the docking speed through the water, lowered where the current and the cage's
        # drift along the axis would close faster than the station takes
        carried = float((current - launcher.velocity) @ axis)
        u_dock = min(p.u_dock, max(CLOSING_MARGIN * p.max_closing_speed - carried, U_DOCK_MIN))
        # the time to go at that speed, carried by the current along the axis: the
        # measured closing speed would move the aim point with every change of speed
        # (a run-in at u_home, the propeller's lag)
        closing = max(u_dock + carried, 0.5)
        t_go = max(float((launcher.position - pos) @ axis) - p.nose_offset, 0.0) / closing
        s = self.situation = Situation(launcher, st.heave.z_mean, t_go, u_dock, current, current_rate)
        if not st.heave.known:
            # the heave's mean needs two samples of the launcher; hold the
            # present motion for this one step rather than plan on a guess
            vh = math.hypot(vel[0], vel[1])
            return GuidanceStep(TrackReference(float(y[0]), tuple(pos), math.atan2(vel[1], vel[0]),
                                               math.atan2(-vel[2], vh)), self.context())
        if st.stage1 is not None:
            st.stage1.station_ref = st.stage1.station_ref + h * st.stage1.station_v
            if st.stage1.arrival_left is not None:
                st.stage1.arrival_left -= h
        if st.plan is not None:
            self._advance_plan(s)
        f = Frame(s, pos, vel, speed, int(fixes))
        if st.phase in (Phase.STAGE1, Phase.STAGE2):
            # the funnel's planes are watched on every docking step, planning or not: a
            # stage-1 plan can take longer than the approach, and a vehicle that meets the
            # docking plane while the hold flies it down the axis has made its entry there
            st.entry, f.at_docking_plane = watch_entry(st.entry, pos + p.nose_offset * R[:, 0], R[:, 0],
                                                       launcher, p.funnel_length)
        run_transitions(TRANSITIONS, st.phase, self, f)
        ref, self.log.path_error = self._fly(f)
        return GuidanceStep(ref, self.context())

    def finish_planning(self) -> None:
        """Compute the pending plan to the end at once (for offline use and tests)."""
        if self.state.plan is not None:
            self._advance_plan(self.situation, work=None)

    # -- planning ---------------------------------------------------------------
    def _start_plan(self, kind, position, direction, s, hold):
        """Start planning a path of ``kind`` to its offset in front of where the launcher will be
        (Fig. 5).

        The plan is computed a budget of work per control step
        (:class:`PredictedPlan`); meanwhile the vehicle flies ``hold``, the
        straight line of its present motion, the docking axis or the path being
        re-planned.  Homing and go-around paths start ``plan_lead`` seconds
        ahead on that line, tangent to it: a plan ready sooner is joined by the
        line (the lead-in), so the path takes over from the hold without a jump.
        """
        p = self.p
        if kind == PlanKind.DOCKING:
            offset, speed, lead, smooth = p.stage2_offset, s.u_dock, 0.0, p.stage1_smooth
        else:
            offset = p.retry_offset if kind == PlanKind.GO_AROUND else p.run_in_offset
            speed, lead, smooth = p.u_home, p.plan_lead, False
        if isinstance(hold, PathHold):
            # a re-plan: the path flown meanwhile, and the new one starting on it lead seconds ahead
            start, direction, lead_path = hold.follower.ahead(position, lead * speed)
            lead_in = PathLeadIn(*lead_path)
        else:
            start = position + lead * speed * direction
            lead_in = LineLeadIn(position) if lead > 0.0 else None
        target = PlanTarget(s.launcher, offset, s.current.copy())
        end_point, end_tangent = self._target(target, s)
        task = PredictedPlan(start, direction, end_point, end_tangent, speed, plan_settings(p, kind),
                             p.replan_tol, p.max_replans, lead_time=lead, smooth=smooth)
        self.state.plan = PendingPlan(kind, task, target, hold, lead_in)
        self.state.follower = None
        self._advance_plan(s)

    def _target(self, target, s):
        """T -> the plan's end point and end tangent, as known at this step (the heave's mean and
        the docking speed now, the launcher and the water as they were when planning began)."""
        known = Situation(target.launcher, s.z_mean, u_dock=s.u_dock, current=target.current)
        return partial(target_point, self.p, known, target.offset), lambda T: target_tangent(known)

    def _advance_plan(self, s, work=-1):
        """One step's share of the pending plan (``slice_work``); install it when it is ready."""
        st, log = self.state, self.log
        plan = st.plan
        if not plan.task.step(self.p.slice_work if work == -1 else work, *self._target(plan.target, s)):
            return
        task, st.plan = plan.task, None
        if isinstance(plan.lead_in, PathLeadIn):
            lead = plan.lead_in
            st.follower = PathFollower(task.path, lead_in_path=(lead.points, lead.d1, lead.d2))
        else:
            st.follower = PathFollower(task.path, lead_in_from=None if plan.lead_in is None
                                       else plan.lead_in.start)
        log.plans += 1
        log.plan_slices.append(task.slices)
        if st.phase == Phase.STAGE1:
            log.replans.append(task.iterations)
        if task.fallbacks:
            log.plan_fallbacks += task.fallbacks
            log.events.append(f"{st.phase.name.lower()} plan: no feasible cubic path in "
                              f"{task.fallbacks} of {task.iterations} iteration(s); flying "
                              f"{task.path.message}")

    def plan_homing(self, f: Frame) -> None:
        """Plan the homing path from here; a re-plan flies the present path meanwhile and starts
        the new one on it."""
        st, p = self.state, self.p
        direction = f.vel / max(float(np.linalg.norm(f.vel)), 1e-6)
        st.fixes_planned = f.fixes
        hold = (LineHold(f.pos, direction, p.u_home, False) if st.follower is None
                else PathHold(st.follower, p.u_home))
        self._start_plan(PlanKind.HOMING, f.pos, direction, f.s, hold)

    def _start_retry(self, position, direction, s):
        st = self.state
        st.phase = Phase.RETRY
        st.go_arounds += 1
        st.axis_approach = False
        self._start_plan(PlanKind.GO_AROUND, position, direction, s,
                         LineHold(position, direction, self.p.u_home, False))

    def enter_stage1(self, f: Frame, hold: Optional[AxisHold] = None) -> None:
        """Judge whether docking is possible from here (sec. 6) and plan stage 1, or go around."""
        st, p, s = self.state, self.p, f.s
        st.attempts += 1
        st.entry = EntryWatch()
        entry = predict(s, p.heave_period, 0.0) - p.stage2_offset * s.launcher.axis
        direction = unit(f.vel)
        possible, _ = docking_possible(f.pos, direction, entry, p.rho)
        if not possible:
            self.log.judgement_failures += 1
            self._start_retry(f.pos, direction, s)
            return
        st.phase = Phase.STAGE1
        st.stage1 = Stage1Tracking(predict(s, p.heave_period, 0.0, with_heave=False), s.launcher.drift,
                                   s.current.copy())
        # planned about the mean depth, as it is flown with the heave it aims at added
        start, direction = f.pos - heave_aim(s, p.heave_period), unit(f.vel)
        self._start_plan(PlanKind.DOCKING, start, direction, s,
                         hold if hold is not None else LineHold(start, direction, s.u_dock, True))

    def judge_entry(self, f: Frame) -> None:
        """Stage 1 or 2, the nose at the docking plane (a plan pending or not): the vehicle's own
        judgement of the funnel (see the module docstring)."""
        st, p, L = self.state, self.p, f.s.launcher
        hull = f.at_docking_plane
        mouth = st.entry.mouth_offset
        st.entry = EntryWatch(None, mouth)
        self.log.hull_angle_at_docking = hull
        closing = float((f.vel - L.velocity) @ L.axis)
        if (mouth is not None and mouth <= p.capture_radius and hull <= p.align_tol
                and closing <= p.max_closing_speed):
            st.phase = Phase.DOCKED
            # a stage-1 plan still being made is moot: the docking axis is flown on
            st.plan = None
        else:
            # past the cage: on along its line while the go-around is planned
            st.entry = EntryWatch()
            self._start_retry(f.pos, f.vel / max(float(np.linalg.norm(f.vel)), 1e-6), f.s)

    def stage1_offset(self, f: Frame) -> np.ndarray:
        """The stage-1 path's offset now (:func:`~auvdock_guidance.geometry.stage1_offset`); the
        first step flown on the path measures the plan's time left."""
        st = self.state
        tr = st.stage1
        o, tr.arrival_left = stage1_offset(self.p, f.s, tr.station_ref, tr.plan_current, tr.arrival_left,
                                           st.follower.remaining, f.pos)
        return o

    # -- the references ---------------------------------------------------------------
    def _fly(self, f):
        """The reference of the present phase, and the distance from it (no transitions here)."""
        ref, dist = self._phase_reference(f)
        if self.state.phase in (Phase.STAGE1, Phase.STAGE2):
            ref = terminal_pursuit(self.p, f.s, ref, f.pos)
        return ref, dist

    def _phase_reference(self, f):
        """The phase's own reference and the distance from it."""
        st, p, s = self.state, self.p, f.s
        if st.plan is not None:
            return self._hold_reference(f)
        if st.phase in (Phase.HOMING, Phase.RETRY):
            ref, dist, _ = st.follower.reference(f.pos, max(f.speed, 0.5), p.u_home)
            return ref, dist
        if st.phase == Phase.STAGE1:
            # the docking path, planned about the mean depth, with the heave it aims at
            # added (as stage 2 flies the axis, so the handover has no jump), moved with
            # the station's estimate
            o = self.stage1_offset(f)
            ref, dist, _ = st.follower.reference(f.pos - o, max(f.speed, 0.5), s.u_dock)
            # the path moves with the station at the drift the plan did not predict, with
            # the nose's offset as the water accelerates, and with the lateness (which grows
            # as the path is flown slower than the docking speed): fed forward
            drift = s.launcher.drift
            moving = drift - st.stage1.station_v - nose_shift_rate(p, s, s.u_dock)
            moving = moving + drift * (1.0 - f.speed / s.u_dock)
            return replace(ref, point=tuple(np.asarray(ref.point) + o), velocity=tuple(moving)), dist
        # the run-in, stage 2 and docked: the docking axis through the moving docking point.
        # There is no cage contact model: once docked the vehicle keeps flying the axis
        # line at the docking speed (REMUS has no trim below ~1 m/s)
        return self._axis_track(f, p.u_home if st.phase == Phase.RUN_IN else s.u_dock)

    def _axis_track(self, f, u_ref):
        """The docking axis as the CB's reference, and the CB's distance from it [m]."""
        ref = axis_reference(self.p, f.s, u_ref)
        return ref, axis_offset(f.pos, ref.point, f.s.launcher.axis)

    def _hold_reference(self, f):
        """What the vehicle flies while a plan is computed (the hold), and its distance from it."""
        hold = self.state.plan.hold
        if isinstance(hold, AxisHold):
            return self._axis_track(f, hold.u)
        if isinstance(hold, PathHold):
            ref, dist, _ = hold.follower.reference(f.pos, hold.u, hold.u)
            return ref, dist
        point, d = hold.point, hold.direction
        psi, gamma = math.atan2(d[1], d[0]), math.atan2(-d[2], math.hypot(d[0], d[1]))
        o = heave_aim(f.s, self.p.heave_period) if hold.aimed else np.zeros(3)
        rel = f.pos - o - point
        return (TrackReference(hold.u, tuple(point + o), psi, gamma),
                float(np.linalg.norm(rel - (rel @ d) * d)))
