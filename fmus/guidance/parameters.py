# parameters.py - the constants of the homing and docking guidance
"""GuidanceParams: every constant the guidance flies by (SI units, rad), with the reason for it."""
from dataclasses import dataclass

from auvdock_fmu_base.funnel import FUNNEL
from auvdock_fmu_base.vehicle import NOSE_OFFSET

__all__ = ["GuidanceParams", "CLOSING_MARGIN", "U_DOCK_MIN"]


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
    # from the path's end curvature to zero with 2 s left.  On the paper's
    # campaign the nose missed least with the handover at 2 m (closer, at 1 m,
    # the docking scenario's slow drift is not taken up in time)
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
    # one (stage1_smooth), so a long solve buys nothing: a solve of a step or
    # two of planning docks as well as one of eight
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
    # heave's mean and phase come from the launcher's vz (see observe_heave)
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
    # with the orbital flow, +-6 cm at the nose for 0.2 m/s
    nose_follows_flow: bool = True
    # the funnel the vehicle docks into, as its operator enters it (the
    # station's figures, auvdock_fmu_base.funnel): docked when the nose
    # entered the mouth within capture_radius of the axis, funnel_length in
    # front of the docking point, and the hull meets the docking plane within
    # align_tol of the axis
    capture_radius: float = FUNNEL.mouth_radius      # funnel mouth radius [m]
    funnel_length: float = FUNNEL.funnel_length      # mouth plane to docking plane [m]
    align_tol: float = FUNNEL.cone_half_angle        # cone half-angle [rad]
    # the station's largest closing speed along the axis [m/s]: docked only
    # below it, and the docking speed through the water is lowered so that the
    # current and the cage's drift toward the vehicle keep the closing speed
    # under CLOSING_MARGIN of it
    max_closing_speed: float = FUNNEL.max_closing_speed
    # terminal pursuit over the approach [s] (0: off): in stages 1 and 2 the CB's reference
    # line turns from the phase's (the stage-1 path, the docking axis) toward the line of
    # sight to the point where the nose is to meet the axis, by w = 1 - t_go / pursuit_time;
    # the position error it must null shrinks by 1 - w (see terminal_pursuit).  A docking
    # start misses least for 6-10 s; a homing start gains less, its approach is already on
    # the axis (docs/design/tuning-rationale.md, terminal pursuit)
    pursuit_time: float = 8.0


# fly at most this share of the station's closing-speed limit (the surge loop's
# error and the heave's rate along a pitched hull take the rest)
CLOSING_MARGIN = 0.9
# the slowest docking speed through the water [m/s]: REMUS has no trim much below
U_DOCK_MIN = 1.2
