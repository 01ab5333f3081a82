"""The docking guidance's deterministic parts, through its public step and its pure geometry."""
import math

import numpy as np
import pytest

from auvdock_guidance.geometry import Situation, nose_shift, predict
from auvdock_guidance.guidance import DockingGuidance, GuidanceParams, LauncherState, PathFollower, Phase
from auvdock_guidance.homing_path import plan_homing_path
from auvdock_launcher.motion import LauncherMotion, docking_point, docking_velocity

pytestmark = pytest.mark.unit


def flying(position, psi=0.0, speed=2.0):
    """The measured state (u v w p q r X Y Z phi theta psi) of a level vehicle at ``position``
    [m, NED] moving at ``speed`` [m/s] on heading ``psi`` [rad]."""
    return np.r_[speed, np.zeros(5), np.asarray(position, float), 0.0, 0.0, psi]


def launcher_at(lm, t):
    return LauncherState(docking_point(lm, t), docking_velocity(lm, t), lm.psi)


def test_path_follower_on_a_circle_like_path():
    """Closest point, heading and turn rate on a quarter-circle-like cubic: psi_rate = U kappa."""
    path = plan_homing_path([0, 0, 10], [1, 0, 0], [30, 30, 10], [0, 1, 0], 6.0)
    f = PathFollower(path)
    i = len(f.points) // 8
    p = f.points[i] + np.array([0.0, 0.0, 0.3])          # 0.3 m below the path
    ref, dist, at_end = f.reference(p, 2.0, 2.0)
    assert dist == pytest.approx(0.3, abs=1e-3) and not at_end
    d = f.points[i + 1] - f.points[i - 1]
    assert ref.psi == pytest.approx(math.atan2(d[1], d[0]), abs=2e-3)
    # curvature from three neighbouring samples (Menger), times the speed
    a, b, c = f.points[i - 5], f.points[i], f.points[i + 5]
    kappa = 2 * np.linalg.norm(np.cross(b - a, c - b)) / (
        np.linalg.norm(b - a) * np.linalg.norm(c - b) * np.linalg.norm(c - a))
    assert abs(ref.psi_rate) == pytest.approx(2.0 * kappa, rel=0.02)
    # and it turns the way the path does (+psi: from north toward east)
    assert np.sign(ref.psi_rate) == np.sign(np.cross(b - a, c - b)[2])


def test_stage1_prediction_converges():
    """Re-planning on the predicted launcher position converges in a few iterations (paper Fig. 5)."""
    g = DockingGuidance(GuidanceParams(), Phase.STAGE1)
    lm = LauncherMotion(X0=10.0, Z0=10.0, vy=0.2)
    y = flying([0.0, 0.0, 10.0])
    g.step(y, launcher_at(lm, 0.0), 0.1)       # the heave's mean takes two samples
    L = launcher_at(lm, 0.1)
    g.step(y, L, 0.1)                          # judged possible: stage 1 is planned
    g.finish_planning()
    assert g.state.phase == Phase.STAGE1
    assert 1 <= g.log.replans[-1] <= 5
    end = g.state.follower.end
    T = g.state.follower.path.length / g.p.u_dock
    # the stage-2 entry point where the launcher will be after T, at the heave's mean depth,
    # moved back across the axis by the nose's offset
    s = Situation(L, g.situation.z_mean)
    expected = (predict(s, g.p.heave_period, T, with_heave=False) - g.p.stage2_offset * L.axis
                - nose_shift(g.p, L, g.p.u_dock, np.zeros(3)))
    # the loop stops once the target moves less than replan_tol; the path ends on the target
    # before the last move
    assert np.linalg.norm(end - expected) < 2 * g.p.replan_tol
    assert expected[2] == pytest.approx(10.0, abs=1e-9)     # the heave's mean is Z0


@pytest.mark.parametrize("alpha_deg", [-0.9, 2.0])
def test_nose_shift_pitches_the_hull_by_its_trim_angle_of_attack(alpha_deg):
    """In still water on a still axis the hull's x axis is pitched from the axis by its trim
    angle of attack: the nose is nose_offset * sin(alpha) above the CB's track (below for a
    nose-down trim), and the CB flies that far the other way; across the axis it is 0."""
    a = math.radians(alpha_deg)
    lm = LauncherMotion(X0=10.0, Z0=10.0)
    L = LauncherState(docking_point(lm, 0.0), docking_velocity(lm, 0.0), 0.3)
    shift = nose_shift(GuidanceParams(trim_alpha=a), L, 2.0, np.zeros(3))
    x_n = GuidanceParams().nose_offset
    assert shift[2] == pytest.approx(-x_n * math.sin(a), abs=1e-12)      # NED: up is -z
    assert shift @ L.axis == pytest.approx(0.0, abs=1e-12)
    assert np.hypot(shift[0], shift[1]) == pytest.approx(0.0, abs=1e-12)
    # and in a cross current the crab is kept: the pitch only tilts the hull
    c = -0.3 * np.array([-math.sin(0.3), math.cos(0.3), 0.0])       # 0.3 m/s across the axis
    level = nose_shift(GuidanceParams(), L, 2.0, c)
    tilted = nose_shift(GuidanceParams(trim_alpha=a), L, 2.0, c)
    assert np.hypot(*tilted[:2]) == pytest.approx(np.hypot(*level[:2]) * math.cos(a), rel=1e-9)


def test_the_autopilots_give_their_guidance_the_trim_angle_of_attack():
    """The SMC shell hands its guidance its own design model's trim angle of attack at the
    docking speed; the PID, which has no such model, hands it 0."""
    from auvdock_pid.auvdock_pid_fmu import PidController
    from auvdock_smc.auvdock_smc_fmu import SmcController
    from auvdock_smc.design_model import load_design_model
    alphas = {}
    for cls in (SmcController, PidController):
        slave = cls(instance_name="t", resources="/tmp", visible=False)
        slave.mode, slave.u_dock = 1, 2.2
        slave.initialize(0.0)
        alphas[cls.__name__] = slave.guidance_params().trim_alpha
    trim = load_design_model().trim_at_speed(2.2)
    assert alphas["SmcController"] == pytest.approx(math.atan2(trim.w, trim.u), abs=1e-12)
    # REMUS is slightly buoyant: it holds depth nose down, about a degree at 2.2 m/s
    assert -1.5 < math.degrees(alphas["SmcController"]) < -0.5
    assert alphas["PidController"] == 0.0


@pytest.mark.parametrize("rho, offset", [(6.0, 30.0), (12.0, 45.0)])
def test_judgement_sends_a_bad_start_on_a_go_around(rho, offset):
    g = DockingGuidance(GuidanceParams(retry_rho=rho, retry_offset=offset), Phase.STAGE1)
    lm = LauncherMotion(X0=8.0, Z0=10.0)
    # 3 m in front of the entry point but heading 80 deg off: inside a turning circle
    y = flying([0.0, 0.0, 10.0], psi=1.4)
    for t in (0.0, 0.1):                  # the heave's mean takes two samples; then judged
        g.step(y, launcher_at(lm, t), 0.1)
    g.finish_planning()
    assert g.state.phase == Phase.RETRY and g.log.judgement_failures == 1
    path = g.state.follower.path
    assert path.success                                   # the go-around path keeps its radius
    assert path.min_radius >= rho * (1 - 1e-3)
    # a launcher that does not drift: the go-around ends 30 m in front, at the heave's mean
    retry_point = np.array([8.0 - g.p.retry_offset, 0.0, 10.0])
    assert np.linalg.norm(g.state.follower.end - retry_point) < 1e-6


def test_homing_plan_is_made_over_steps_while_the_vehicle_holds_its_course():
    """Anytime planning: the homing plan takes several control steps of bounded work; meanwhile
    the reference is the line of the vehicle's motion, and the path, when ready, begins on that
    line where planning began (the lead-in) and leaves it tangentially."""
    g = DockingGuidance(GuidanceParams(slice_work=6), Phase.HOMING)
    lm = LauncherMotion(X0=10.0, Z0=10.0, vy=0.2)
    psi = math.radians(200.0)
    y = np.array([2.0, 0, 0, 0, 0, 0, -90.0, -50.0, 10.0, 0, 0, psi])
    steps = 0
    for k in range(100):
        L = LauncherState(docking_point(lm, 0.1 * k), docking_velocity(lm, 0.1 * k), 0.0)
        ref = g.step(y, L, 0.1).reference
        if g.state.follower is not None:
            break
        if k > 0:                       # the first step only observes the launcher
            steps += 1
            assert g.planning and g.state.phase == Phase.HOMING
            assert ref.point == (-90.0, -50.0, 10.0)
            assert ref.psi == pytest.approx(math.remainder(psi, 2 * math.pi))
    assert 3 <= steps < 100 and not g.planning and g.log.plans == 1
    f = g.state.follower
    np.testing.assert_allclose(f.points[0], [-90.0, -50.0, 10.0])
    lead = f.path.discretize(0.05)[0][0]             # the planned path starts ahead on the line
    ahead = lead - f.points[0]
    assert np.linalg.norm(ahead) == pytest.approx(g.p.plan_lead * g.p.u_home, rel=1e-6)
    assert math.atan2(ahead[1], ahead[0]) == pytest.approx(math.remainder(psi, 2 * math.pi))


@pytest.mark.parametrize("phase_deg", [0.0, 90.0, 200.0])
def test_stage2_aims_at_the_heave_where_the_nose_will_meet_it(phase_deg):
    """Stage 2 follows the heave at the time to go (heave_aim), not the heave now.

    The vehicle flies the axis at 2 m/s through still water, 6 m behind a heaving,
    non-drifting docking point: the depth it is given is the docking point's depth when the
    nose gets there, (6 - nose_offset) / 2 s on, from the known period's prediction.
    """
    # the axis reference itself: the terminal pursuit (on by default) turns it toward the
    # aim point, whose depth is this one (tests/test_pursuit.py)
    p = GuidanceParams(heave_period=7.0, pursuit_time=0.0)
    g = DockingGuidance(p, Phase.STAGE2)
    lm = LauncherMotion(X0=6.0, Z0=10.0, heave_amplitude=0.4, heave_period=7.0,
                        heave_phase=math.radians(phase_deg))
    y = np.r_[2.0, np.zeros(5), 0.0, 0.0, 10.0, np.zeros(3)]
    for t in (0.0, 0.1):                 # the heave's mean takes two samples
        L = LauncherState(docking_point(lm, t), docking_velocity(lm, t), 0.0)
        ref = g.step(y, L, 0.1).reference
    t_go = (6.0 - p.nose_offset) / 2.0
    assert ref.point[2] == pytest.approx(docking_point(lm, 0.1 + t_go)[2], abs=1e-9)
    assert ref.point[1] == pytest.approx(0.0, abs=1e-12)
    # the depth to aim at is a point, not a moving target: no heave rate is fed forward
    assert ref.velocity[2] == 0.0 and ref.acceleration[2] == 0.0


def test_an_approach_down_the_axis_is_told_apart_from_a_docking_start():
    """The context's ``axis_approach`` (the SMC's approach dive gains): set where a homing's
    path ends on the axis and the run-in begins, kept through the stages, cleared by a
    go-around; never set on a docking start."""
    lm = LauncherMotion(X0=10.0, Z0=10.0)
    L = launcher_at(lm, 0.0)
    start = DockingGuidance(GuidanceParams(), Phase.STAGE1)
    start.step(flying([0.0, 0.0, 10.0]), L, 0.1)
    context = start.step(flying([0.2, 0.0, 10.0]), L, 0.1).context
    assert context.phase == Phase.STAGE1 and not context.axis_approach

    g = DockingGuidance(GuidanceParams(), Phase.HOMING)
    y = np.array([2.0, 0, 0, 0, 0, 0, -90.0, -50.0, 10.0, 0, 0, 0.5])
    for _ in range(100):
        context = g.step(y, L, 0.1).context
        if g.state.follower is not None:
            break
    assert context.phase == Phase.HOMING and not context.axis_approach
    end = g.state.follower.end                # the homing path's end, 30 m out on the axis
    context = g.step(flying(end + np.array([0.05, 0.0, 0.0])), L, 0.1).context
    assert context.phase == Phase.RUN_IN and context.axis_approach
    context = g.step(flying([0.1, 0.0, 10.0]), L, 0.1).context    # 9.9 m in front
    assert context.phase == Phase.STAGE1 and context.axis_approach and context.attempts == 1
    g.finish_planning()
    # a missed cage: the nose comes through the mouth 0.9 m off the axis (it admits 0.5 m) and
    # meets the docking plane; the go-around's approach is not yet settled on the axis
    for x in (7.0, 8.5, 9.0, 9.5):
        context = g.step(flying([x, 0.9, 10.0]), L, 0.1).context
    assert context.phase == Phase.RETRY and not context.axis_approach and context.go_arounds == 1


@pytest.mark.parametrize("lateral, docks", [(0.9, False), (0.2, True)])
def test_an_entry_made_while_stage_1_is_still_planned_is_judged_at_the_plane(lateral, docks):
    """The funnel is watched while a plan is computed: a vehicle that meets the docking plane
    on the hold (the axis flown while stage 1 is planned) has made its entry there.

    A stage-1 plan can take longer than the approach (one that comes off its run-in metres
    beside the axis); a watch begun once the plan is ready would begin past the station and
    claim a docking there.  Here a Fig. 5 loop that never converges (replan_tol 0,
    one unit of work per step) keeps the plan pending while the nose flies a straight line
    ``lateral`` beside the axis, 10 m in and through the docking plane; the mouth admits
    0.5 m.
    """
    lm = LauncherMotion(X0=12.0, Z0=10.0)
    g = DockingGuidance(GuidanceParams(replan_tol=0.0, slice_work=1), Phase.STAGE1)
    x = docking_point(lm, 0.0)[0] - 9.9
    for k in range(100):
        L = LauncherState(docking_point(lm, 0.1 * k), docking_velocity(lm, 0.1 * k), 0.0)
        g.step(flying([x, lateral, 10.0]), L, 0.1)
        ahead = L.position[0] - (x + g.p.nose_offset)      # the nose in front of the plane [m]
        if g.state.phase != Phase.STAGE1:
            break
        # the precondition: still planning before the plane (the first step only observes)
        assert (g.planning or k == 0) and ahead > 0.0
        x += 0.2
    assert -0.2 < ahead <= 0.0                  # judged at the step that crossed the plane
    assert g.docked == docks
    assert g.state.phase == (Phase.DOCKED if docks else Phase.RETRY)
    assert g.state.go_arounds == (0 if docks else 1)
    if docks:                                   # the stage-1 plan is dropped, not flown
        assert not g.planning and g.log.plans == 0
        assert g.log.hull_angle_at_docking == pytest.approx(0.0, abs=1e-9)
