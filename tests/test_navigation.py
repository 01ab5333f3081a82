"""The Navigation FMU: its sensors' statistics, its filters' convergence and consistency, the
``perfect`` switch, reproducible noise, and navigated runs through the four FMUs.

Sensor statistics are checked on the sensor functions over many samples (N = 4000: the
sample mean's standard error is 1.6 % of sigma, the sample spread's 1.1 %), and the AHRS
through the FMU itself.  The filters are checked through the FMU, fed a synthetic truth:
converged errors against the sensor figures, and every error within 3 sigma of the
covariance the filter reports (consistency).
"""
from dataclasses import replace
import math

import numpy as np
import pytest

from auvdock_fmu_base.signals import LAUNCHER, NAVIGATED, RIGID_BODY_STATES, navigated
from auvdock_navigation.parameters import NavigationParams
from auvdock_navigation.sensors import (
    ahrs_sample,
    attitude_turn_covariance,
    bias_draws,
    draws,
    dvl_sample,
    ranging_covariance,
    ranging_debiased,
    ranging_sample,
)

from helpers import started

H = 0.1
N = 4000
P = NavigationParams()


# -- sensors --------------------------------------------------------------------------
@pytest.mark.unit
def test_dvl_bottom_and_water_track_statistics():
    nu = np.array([2.0, 0.1, -0.05, 0.0, 0.0, 0.0])
    eta = np.array([0.0, 0.0, 10.0, 0.05, -0.1, 0.7])
    current = np.array([0.1, -0.2, 0.05])
    bias = np.array([0.002, -0.001, 0.0015])
    bt, wt = zip(*(dvl_sample(nu, eta, current, P.dvl(), P.dvl_water_noise, bias,
                              draws(3, "dvl", k, 6)[0]) for k in range(N)))
    bt, wt = np.array(bt), np.array(wt)
    from auvdock_fmu_base.kinematics import rotation_zyx
    through_water = nu[0:3] - rotation_zyx(*eta[3:6]).T @ current
    np.testing.assert_allclose(bt.mean(0), nu[0:3] + bias, atol=4 * P.dvl_noise / math.sqrt(N))
    np.testing.assert_allclose(wt.mean(0), through_water + bias, atol=4 * P.dvl_water_noise / math.sqrt(N))
    np.testing.assert_allclose(bt.std(0), P.dvl_noise, rtol=0.05)
    np.testing.assert_allclose(wt.std(0), P.dvl_water_noise, rtol=0.05)


@pytest.mark.unit
def test_ahrs_statistics():
    nu = np.array([2.0, 0.0, 0.0, 0.01, -0.02, 0.03])
    eta = np.array([0.0, 0.0, 10.0, 0.05, -0.1, 3.1])      # heading near +-pi: wrapped
    out = np.array([ahrs_sample(nu, eta, P.ahrs_angle_noise, P.ahrs_heading_noise, P.ahrs_rate_noise,
                                np.zeros(6), draws(5, "ahrs", k, 6)[0]) for k in range(N)])
    err = out - np.r_[eta[3:6], nu[3:6]]
    err[:, 2] = np.remainder(err[:, 2] + math.pi, 2 * math.pi) - math.pi
    sigma = np.array([P.ahrs_angle_noise] * 2 + [P.ahrs_heading_noise] + [P.ahrs_rate_noise] * 3)
    np.testing.assert_allclose(err.mean(0), 0.0, atol=4 * sigma.max() / math.sqrt(N))
    np.testing.assert_allclose(err.std(0), sigma, rtol=0.05)
    assert np.all(np.abs(out[:, 2]) <= math.pi)


@pytest.mark.unit
@pytest.mark.parametrize("sensor", ["usbl", "camera"])
def test_ranging_noise_grows_with_range(sensor):
    spec = P.usbl() if sensor == "usbl" else P.camera()
    spreads = {}
    for r in (2.0, 10.0):
        rel = np.array([r, 0.0, 0.0])
        fixes = [ranging_sample(rel, spec, draws(1, sensor, k, 6)[0], 1.0) for k in range(N)]
        fixes = np.array([f for f in fixes if f is not None])
        spreads[r] = fixes.std(0)
        cov = ranging_covariance(rel, spec)
        # along the line of sight the range noise, across it range x bearing noise
        np.testing.assert_allclose(fixes.std(0), np.sqrt(np.diag(cov)), rtol=0.06)
        np.testing.assert_allclose(fixes.mean(0), rel, atol=4 * np.sqrt(np.diag(cov)).max() / math.sqrt(N))
    # the spread across the line of sight grows in proportion to range
    np.testing.assert_allclose(spreads[10.0][1:] / spreads[2.0][1:], 5.0, rtol=0.08)


@pytest.mark.unit
def test_a_debiased_far_fix_is_not_short():
    """A USBL fix 300 m ahead falls short on average by r s^2 (9 cm for 1 deg of bearing
    noise), which its 0.1 m range noise does not hide over many fixes; debiased, its mean is
    the truth.  (N = 4000: the mean's standard error along the line of sight is 1.6 mm.)"""
    spec, rel = P.usbl(), np.array([300.0, 0.0, 0.0])
    fixes = [ranging_sample(rel, spec, draws(3, "usbl", k, 6)[0], 1.0) for k in range(N)]
    fixes = np.array([f for f in fixes if f is not None])
    se = fixes[:, 0].std() / math.sqrt(len(fixes))
    short = rel[0] * spec.noise_bearing ** 2
    assert abs((rel[0] - fixes[:, 0].mean()) - short) < 4 * se
    debiased = np.array([ranging_debiased(f, spec) for f in fixes])
    assert abs(debiased[:, 0].mean() - rel[0]) < 4 * se
    # across the line of sight the correction is second order: the mean stays on the axis
    across = 4 * rel[0] * spec.noise_bearing / math.sqrt(len(fixes))
    np.testing.assert_allclose(debiased[:, 1:].mean(0), 0.0, atol=across)


@pytest.mark.unit
@pytest.mark.parametrize("rel_body, attitude", [
    ([10.0, 0.0, 0.0], [0.0, 0.0, 0.0]),                 # the dock dead ahead, level
    ([6.0, -2.0, 1.5], [0.08, -0.15, 2.3]),              # off to one side, rolled and pitched
])
def test_the_attitude_noise_turns_a_fix_about_each_angle_s_own_axis(rel_body, attitude):
    """A body fix turned to NED by a noisy AHRS attitude: its spread is what the filter takes
    for it.  The heading's 0.3 deg moves a fix dead ahead only sideways; its depth moves by the
    pitch's 0.1 deg (the largest noise taken about every axis would be 3 times too wide)."""
    from auvdock_fmu_base.kinematics import rotation_zyx
    rel_body, attitude = np.array(rel_body), np.array(attitude)
    eta = np.r_[0.0, 0.0, 10.0, attitude]
    def measured_attitude(k):
        return ahrs_sample(np.zeros(6), eta, P.ahrs_angle_noise, P.ahrs_heading_noise, P.ahrs_rate_noise,
                           np.zeros(6), draws(7, "ahrs", k, 6)[0])[0:3]

    turned = np.array([rotation_zyx(*measured_attitude(k)) @ rel_body for k in range(N)])
    cov = attitude_turn_covariance(rel_body, attitude, P.ahrs_angle_noise, P.ahrs_heading_noise)
    # the sample spread's standard error is 1.1 %; the turn is linearised, and its second
    # order, r sigma^2 / 2, is 0.1 mm at 10 m for 0.3 deg
    sd = np.sqrt(np.diag(cov))
    np.testing.assert_allclose(turned.std(0), sd, rtol=0.05, atol=5e-4)
    # the cross terms (the sample correlation's standard error is 1.6 %)
    np.testing.assert_allclose(np.cov(turned.T), cov, atol=0.05 * np.outer(sd, sd).max() + 1e-7)
    if not attitude.any():
        r = float(np.linalg.norm(rel_body))
        np.testing.assert_allclose(math.sqrt(cov[1, 1]), r * P.ahrs_heading_noise, rtol=1e-9)
        np.testing.assert_allclose(math.sqrt(cov[2, 2]), r * P.ahrs_angle_noise, rtol=1e-9)


@pytest.mark.unit
def test_ranging_dropouts_and_field_of_view():
    cam, usbl = P.camera(), P.usbl()
    seen = [ranging_sample([5.0, 0.0, 0.0], cam, draws(2, "camera", k, 6)[0], draws(2, "camera", k, 6)[1])
            is not None for k in range(N)]
    p = 1.0 - cam.dropout
    assert abs(np.mean(seen) - p) < 4 * math.sqrt(p * (1 - p) / N)
    # USBL: losses grow with range, to dropout + drop_far at the reach
    far = [ranging_sample([0.99 * usbl.max_range, 0.0, 0.0], usbl, draws(2, "usbl", k, 6)[0],
                          draws(2, "usbl", k, 6)[1]) is not None for k in range(N)]
    p_far = 1.0 - (usbl.dropout + usbl.drop_far * 0.99 ** 4)
    assert abs(np.mean(far) - p_far) < 4 * math.sqrt(p_far * (1 - p_far) / N)
    # never beyond reach, never outside the camera's cone
    assert ranging_sample([cam.max_range + 0.1, 0, 0], cam, np.zeros(3), 1.0) is None
    angle = cam.fov + 0.05
    assert ranging_sample([5 * math.cos(angle), 5 * math.sin(angle), 0], cam, np.zeros(3), 1.0) is None
    assert ranging_sample([5.0, 0.0, 0.0], cam, np.zeros(3), 1.0) is not None


@pytest.mark.unit
def test_noise_is_reproducible_from_the_seed():
    np.testing.assert_array_equal(draws(7, "lbl", 12, 3)[0], draws(7, "lbl", 12, 3)[0])
    assert not np.allclose(draws(7, "lbl", 12, 3)[0], draws(8, "lbl", 12, 3)[0])
    assert not np.allclose(draws(7, "lbl", 12, 3)[0], draws(7, "lbl", 13, 3)[0])
    assert not np.allclose(bias_draws(7, "dvl", 3), bias_draws(7, "ahrs", 3))


# -- the FMU, fed a synthetic truth ------------------------------------------------------
def straight_run(t, dock_ahead=300.0, dock_speed=0.0):
    """Truth at t: the vehicle north at 2 m/s over ground at 10 m in a (0.1, -0.2) current;
    the docking point ``dock_ahead`` m ahead at t = 0, moving north at ``dock_speed`` and
    east at 0.1 m/s, heaving 0.25 m at 7 s about 10 m."""
    w = 2 * math.pi / 7.0
    values = dict.fromkeys(NAVIGATED, 0.0)
    values.update(u=2.0, X=2.0 * t, Z=10.0, current_x=0.1, current_y=-0.2,
                  launcher_X=dock_ahead + dock_speed * t, launcher_Y=0.1 * t,
                  launcher_Z=10.0 + 0.25 * math.sin(w * t), launcher_vx=dock_speed, launcher_vy=0.1,
                  launcher_vz=0.25 * w * math.cos(w * t), launcher_Z_mean=10.0)
    return values


def fly(inst, truth, steps, outputs):
    """Set the truth at t_k, read the navigation's outputs at t_k, step; rows per k."""
    get = inst.getter(outputs)
    rows = []
    for k in range(steps):
        t = k * H
        inst.set_values(truth(t), t)
        rows.append(get(t))
        inst.call("fmi2DoStep", t, inst.fmu.doStep, currentCommunicationPoint=t, communicationStepSize=H)
    return np.array(rows)


OUT = [navigated(n) for n in NAVIGATED] + ["position_sigma", "relative_sigma", "lbl_fixes",
                                           "camera_fixes", "usbl_fixes"]


@pytest.fixture
def navigation(built):
    instances = []

    def make(**parameters):
        inst = started(built["Navigation"], f"nav{len(instances)}", {"seed": 4, **parameters})
        instances.append(inst)
        return inst
    yield make
    for inst in instances:
        inst.close()


def column(rows, name):
    return rows[:, OUT.index(name)]


@pytest.mark.fmu
def test_ahrs_through_the_fmu(navigation):
    """The attitude the FMU hands on is the AHRS's: its heading error has the drawn bias as
    its mean and the heading noise as its spread."""
    rows = fly(navigation(), straight_run, 2000, OUT)
    err = column(rows, "psi_nav") - 0.0
    bias = P.ahrs_heading_bias * bias_draws(4, "ahrs", 6)[2]
    assert abs(err.mean() - bias) < 4 * P.ahrs_heading_noise / math.sqrt(len(err))
    assert abs(err.std() / P.ahrs_heading_noise - 1.0) < 0.07


@pytest.mark.fmu
def test_filter_converges_on_a_straight_run(navigation):
    """120 s on a straight line, the station 300 m ahead: velocity, current and position
    converge, and the errors stay within 3 sigma of what the filter believes."""
    rows = fly(navigation(), straight_run, 1200, OUT)
    t = np.arange(1200) * H
    late = t >= 60.0
    truth = np.array([[straight_run(tk)[n] for n in NAVIGATED] for tk in t])
    err = {n: column(rows, navigated(n)) - truth[:, NAVIGATED.index(n)] for n in NAVIGATED}
    assert np.abs(err["u"][late]).max() < 0.01              # DVL 5 mm/s, smoothed by the IMU
    assert np.abs(err["v"][late]).max() < 0.01
    # the current from bottom minus water track (2 cm/s pings at 5 Hz), through a filter of
    # about 0.6 rad/s bandwidth: about 1 cm/s rms
    current = np.hypot(err["current_x"], err["current_y"])[late]
    assert np.sqrt(np.mean(current ** 2)) < 0.015 and current.max() < 0.04
    # position: LBL fixes (1 m) fused with dead reckoning beat a single fix, consistently
    sigma = column(rows, "position_sigma")
    pos = np.hypot(err["X"], err["Y"])
    assert sigma[late].max() < 0.6 * P.lbl_noise * math.sqrt(2)
    assert np.all(pos[t >= 10.0] <= 3.0 * sigma[t >= 10.0])
    # every fix sampled at 0, 5, ... s and delivered 1 s later by the last step is taken (none gated)
    assert column(rows, "lbl_fixes")[-1] == (t[-1] - P.lbl_latency) // P.lbl_period + 1
    # the station relative to the vehicle, within 3 sigma of the filter's belief
    rel = np.sqrt(sum((err[f"launcher_{a}"] - err[a]) ** 2 for a in "XYZ"))
    assert np.all(rel[t >= 10.0] <= 3.0 * column(rows, "relative_sigma")[t >= 10.0])
    assert column(rows, "usbl_fixes")[-1] > 0.8 * (1 - P.usbl_dropout - P.usbl_drop_far * 0.3 ** 4) * 120


@pytest.mark.fmu
def test_filter_tracks_the_station_at_close_range(navigation):
    """The station 10 m ahead, pulling away at the vehicle's speed: the camera sees it, and the
    heave, its mean and the drift are estimated from the relative fixes, not read."""
    truth = lambda t: straight_run(t, dock_ahead=10.0, dock_speed=2.0)  # noqa: E731
    rows = fly(navigation(), truth, 400, OUT)
    t = np.arange(400) * H
    late = t >= 20.0
    true = np.array([[truth(tk)[n] for n in NAVIGATED] for tk in t])
    e = lambda n: column(rows, navigated(n)) - true[:, NAVIGATED.index(n)]  # noqa: E731
    rel = np.sqrt(sum((e(f"launcher_{a}") - e(a)) ** 2 for a in "XYZ"))
    # camera: 0.2 deg and 3 % of range at 10 m -> about 4 cm across, 30 cm along a fix
    assert np.sqrt(np.mean(rel[late] ** 2)) < 0.10
    assert np.sqrt(np.mean(e("launcher_vz")[late] ** 2)) < 0.05       # heave 0.22 m/s peak
    assert np.abs(e("launcher_Z_mean")[late] - e("Z")[late]).max() < 0.05
    assert np.abs(e("launcher_vy")[late]).max() < 0.02
    assert column(rows, "camera_fixes")[-1] > 0.8 * (1 - P.camera_dropout) * 40 / P.camera_period


@pytest.mark.fmu
def test_told_the_swell_the_water_filter_follows_its_orbital_velocity(navigation):
    """A 0.5 m, 8 s swell travelling toward 060 deg (0.26 m/s of orbital velocity at 10 m) over
    the straight run's current: told the swell's period and direction (a sea-state report), the
    water filter estimates the velocity and its local rate as a mean plus an oscillator at the
    frequency the vehicle meets the swell; untold, its constant-velocity model lags them."""
    from auvdock_launcher.current import CurrentField, water_acceleration, water_velocity
    field = CurrentField(0.1, -0.2, 0.0, 0.5, 8.0, math.radians(60.0))

    def truth(t):
        v = straight_run(t)
        at = (field, t, v["X"], v["Y"], v["Z"])
        c, a = water_velocity(*at), water_acceleration(*at)
        v.update(zip(("current_x", "current_y", "current_z"), c))
        v.update(zip(("current_dot_x", "current_dot_y", "current_dot_z"), a))
        return v
    t = np.arange(600) * H
    late = t >= 30.0
    true = np.array([[truth(tk)[n] for n in NAVIGATED] for tk in t])
    errors = {}
    for told in (True, False):
        params = {"wave_period": 8.0, "wave_direction": math.radians(60.0)} if told else {}
        rows = fly(navigation(**params), truth, 600, OUT)
        e = lambda n, rows=rows: column(rows, navigated(n)) - true[:, NAVIGATED.index(n)]  # noqa: E731
        rms = lambda names, e=e: float(np.sqrt(np.mean(sum(e(n)[late] ** 2 for n in names))))  # noqa: E731
        errors[told] = (rms(("current_x", "current_y", "current_z")),
                        rms(("current_dot_x", "current_dot_y", "current_dot_z")))
    # told: the water track's 2 cm/s pings at 5 Hz, filtered (measured 1.6 cm/s over the three
    # axes, and 0.009 m/s^2), against an orbital velocity of 0.26 m/s and a rate of 0.2 m/s^2;
    # untold: 7.8 cm/s and 0.14 m/s^2
    assert errors[True][0] < 0.025 and errors[True][1] < 0.03, errors
    assert errors[False][0] > 2 * errors[True][0] and errors[False][1] > 2 * errors[True][1], errors


@pytest.mark.fmu
def test_a_docking_start_has_the_swell_a_homing_leaves(navigation):
    """A docking start in the swell of the test above, told the mean water velocity and the
    swell's phase within 2 cm/s (what a homing's filter leaves): over the first 2 s the water's
    rate, which the SMC feeds forward, is known to about the prior's spread from the start.
    Without the prior the filter begins from one water-track sample, the orbital velocity taken
    for the mean and its rate for 0, and it is still finding the phase 2 s later (the swell's
    period is 8 s, a docking start's approach 4.5 s)."""
    from auvdock_launcher.current import CurrentField, water_acceleration, water_velocity
    field = CurrentField(0.1, -0.2, 0.0, 0.5, 8.0, math.radians(60.0))

    def truth(t):
        v = straight_run(t + 3.0)          # a quarter period on: the orbital velocity near its peak
        at = (field, t + 3.0, v["X"], v["Y"], v["Z"])
        v.update(zip(("current_x", "current_y", "current_z"), water_velocity(*at)))
        v.update(zip(("current_dot_x", "current_dot_y", "current_dot_z"), water_acceleration(*at)))
        return v
    steps = 20
    true = np.array([[truth(k * H)[n] for n in NAVIGATED] for k in range(steps)])
    rate_names = ("current_dot_x", "current_dot_y", "current_dot_z")
    err = {}
    for prior in (0.02, 0.0):
        params = dict(wave_period=8.0, wave_direction=math.radians(60.0), water_prior=prior,
                      water_mean_x=0.1, water_mean_y=-0.2, water_mean_z=0.0)
        rows = fly(navigation(**params), truth, steps, OUT)
        e = sum((column(rows, navigated(n)) - true[:, NAVIGATED.index(n)]) ** 2 for n in rate_names)
        err[prior] = float(np.sqrt(np.mean(e)))
    rate = float(np.sqrt(np.mean(sum(true[:, NAVIGATED.index(n)] ** 2 for n in rate_names))))
    # the prior's 2 cm/s on the orbital state is 2 cm/s x 2 pi / 8 s = 0.016 m/s^2 per axis
    assert err[0.02] < 0.05, err
    assert err[0.0] > 2 * err[0.02] and err[0.0] > 0.3 * rate, (err, rate)


@pytest.mark.unit
def test_the_swell_prior_believes_the_water_at_the_vehicle_as_well_as_it_knows_it():
    """The docking start's water prior: the mean within 2 cm/s and the orbital state the
    water-track sample less that mean, so the two errors cancel in their sum, the water's
    velocity at the vehicle, which is then known to the water track's noise.  Over 300 seeds
    the spread of that sum's error matches the spread its covariance gives (the sample
    spread's standard error over 900 samples is 2.4 %; 15 % allowed).  A diagonal prior
    believed it 1.7 times worse than it is (its variance 2 sigma^2 too large: 0.62 here).
    Checked on the estimator itself: its covariance is not an FMU output."""
    from auvdock_navigation.estimator import Navigator, Truth
    params = NavigationParams(wave_period=8.0, wave_direction=math.radians(60.0), water_prior=0.02,
                              water_mean_x=0.1, water_mean_y=-0.2, water_mean_z=0.0)
    orbital = np.array([0.15, 0.26, -0.2])
    truth = Truth([2.0, 0, 0, 0, 0, 0], [0, 0, 10.0, 0, 0, 0], np.array([0.1, -0.2, 0.0]) + orbital,
                  [0.1, 0.05, 0.0], [300.0, 0, 10.0], [0, 0.1, 0], 0.0, 10.0)
    err, believed = [], []
    for seed in range(300):
        nav = Navigator(params, seed=seed, truth=truth)
        err.append(nav.cur[:, 0] + nav.cur[:, 1] - truth.current)
        believed.append([np.sqrt(np.array([1.0, 1.0, 0.0]) @ P @ np.array([1.0, 1.0, 0.0])) for P in nav.Pc])
    err, believed = np.ravel(err), np.ravel(believed)
    ratio = float(np.std(err) / np.sqrt(np.mean(believed ** 2)))
    assert abs(ratio - 1.0) < 0.15, ratio
    assert abs(float(np.mean(err))) < 4 * float(np.std(err)) / math.sqrt(err.size)


@pytest.mark.fmu
@pytest.mark.parametrize("z_mean, expected_error", [(10.0, 0.0), (0.0, 0.45)])
def test_the_heave_prior_holds_the_excursion_within_its_spread(navigation, z_mean, expected_error):
    """A docking start at the crest of a 0.45 m heave, with what a homing leaves (the heave known
    within 0.1 m): the mean depth's first estimate is within 3 sigma of the truth, as the
    station's position is (the excursion taken as 0 would be 0.45 m off, with a prior of
    0.1 m).  A mean input left unwired (0: 10 m off) falls back to that 0."""
    w = 2 * math.pi / 7.0

    def truth(t):
        v = straight_run(t, dock_ahead=10.0, dock_speed=2.0)
        v.update(launcher_Z=10.0 + 0.45 * math.cos(w * t), launcher_vz=-0.45 * w * math.sin(w * t),
                 launcher_Z_mean=z_mean)
        return v
    rows = fly(navigation(launcher_prior=0.1, drift_prior=0.03, heave_prior=0.1), truth, 1, OUT)
    # the mean depth relative to the vehicle, against the truth's (10 m, the vehicle at 10 m)
    err = column(rows, "launcher_Z_mean_nav")[0] - column(rows, "Z_nav")[0] - (10.0 - 10.0)
    assert abs(err - expected_error) < 3 * 0.1, err


@pytest.mark.fmu
def test_perfect_passes_the_truth(navigation):
    inst = navigation(perfect=True)
    rows = fly(inst, straight_run, 50, [navigated(n) for n in NAVIGATED])
    truth = np.array([[straight_run(k * H)[n] for n in NAVIGATED] for k in range(50)])
    np.testing.assert_array_equal(rows, truth)


@pytest.mark.fmu
def test_same_seed_same_noise_other_seed_other_noise(navigation):
    names = [navigated(n) for n in RIGID_BODY_STATES + LAUNCHER]
    a = fly(navigation(seed=11), straight_run, 100, names)
    b = fly(navigation(seed=11), straight_run, 100, names)
    c = fly(navigation(seed=12), straight_run, 100, names)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-3


@pytest.mark.fmu
def test_restored_state_repeats_the_estimates(navigation):
    """Save mid-run (with samples in flight: LBL fixes are 1 s late), step on, restore, step
    again: the same estimates, bit for bit, also through the serialised form."""
    inst = navigation()
    names = [navigated(n) for n in NAVIGATED]
    fly(inst, straight_run, 57, names)
    blob = inst.fmu.serializeFMUstate(inst.fmu.getFMUstate())

    def on():
        rows = []
        get = inst.getter(names)
        for k in range(57, 120):
            inst.set_values(straight_run(k * H), k * H)
            rows.append(get(k * H))
            inst.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        return np.array(rows)
    first = on()
    inst.fmu.setFMUstate(inst.fmu.deSerializeFMUstate(blob))
    np.testing.assert_array_equal(on(), first)


@pytest.mark.fmu
@pytest.mark.parametrize("figure,value,named", [("lbl_period", 0.0, "lbl_period"),
                                                ("lbl_latency", 5.0, "lbl_latency"),
                                                ("usbl_max_range", 5000.0, "usbl_latency")])
def test_bad_sensor_figures_are_refused(built, figure, value, named):
    """Figures within their declared ranges that cannot work: a zero sample period, a delay
    longer than the filter's history (also through the USBL's travel time over its reach).
    The FMU names the figure and refuses to step (Discard or Error, never Fatal)."""
    from auvdock.fmu_instance import FMICallException
    inst = started(built["Navigation"], "nav", {figure: value})
    try:
        with pytest.raises(FMICallException) as err:
            inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
        assert err.value.status in (2, 3)
        assert named in " ".join(inst.new_messages())
    finally:
        inst.close()


# -- navigated runs through the four FMUs ---------------------------------------------------
def run(built, name, **parameters):
    from auvdock.master import SimulationSettings, simulate
    from auvdock.ssp import read_ssp
    return simulate(read_ssp(built[name]), SimulationSettings(parameters=parameters))


@pytest.mark.scenario
def test_perfect_navigation_is_the_truth_feed(built):
    """With perfect = true the navigated docking is the docking without a Navigation FMU, step
    for step: the master resolves the navigation's direct feed-through."""
    direct = run(built, "docking")
    perfect = run(built, "docking-nav", **{"navigation.perfect": True})
    for name in ("plant.X", "plant.Y", "plant.Z", "plant.psi", "controller.delta_r_cmd",
                 "launcher.nose_miss"):
        np.testing.assert_array_equal(perfect[name], direct[name])


@pytest.mark.scenario
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_navigated_docking_is_captured(built, seed):
    """Docking on the sensors: the station captures the vehicle (its judgement, from the
    plant's pose) within three attempts, and the navigation's error at the capture is within
    3 sigma of its belief."""
    res = run(built, "docking-nav", **{"navigation.seed": seed})
    captured = np.flatnonzero(res["launcher.captured"])
    assert captured.size, f"seed {seed}: not captured"
    assert res["controller.docked"][-1] and 1 <= res["launcher.capture_attempts"][-1] <= 3
    i = captured[0]
    rel_err = np.sqrt(sum((res[f"navigation.launcher_{a}_nav"][i] - res[f"navigation.{a}_nav"][i]
                           - res[f"launcher.launcher_{a}"][i] + res[f"plant.{a}"][i]) ** 2 for a in "XYZ"))
    assert rel_err <= 3.0 * res["navigation.relative_sigma"][i]


@pytest.mark.scenario
def test_navigated_homing_replans_at_lbl_fixes_and_docks(built):
    res = run(built, "homing-docking-nav")
    homing = res["controller.phase"] == 1
    fixes = np.diff(res["navigation.lbl_fixes"][homing]).sum()
    plans = np.diff(res["controller.plans"][homing]).sum()
    assert fixes >= 5
    # one re-plan per fix, but for the fixes with less than replan_min_remaining of path left
    assert fixes - 3 <= plans <= fixes + 1
    assert res["launcher.captured"][-1]


@pytest.mark.scenario
def test_navigated_lane_change(built):
    """The lane change on the sensors: the controller holds its own estimate on the line
    within 15 cm from 40 s (each 1 m LBL fix steps the estimate), and the true error stays
    within 3 sigma of the navigation's belief; depth, from the pressure cell, within 20 cm."""
    res = run(built, "lane-change-nav")
    late = res["time"] >= 40.0
    # no launcher, no station: LBL only (its unwired inputs would put a transponder at the origin)
    assert res["navigation.usbl_fixes"][-1] == 0 and res["navigation.camera_fixes"][-1] == 0
    assert res["navigation.lbl_fixes"][-1] >= 15
    assert np.abs(res["navigation.Y_nav"][late] - 2.0).max() < 0.15
    assert np.abs(res["navigation.Z_nav"][late] - 12.0).max() < 0.15
    truth = np.hypot(res["plant.X"] - res["navigation.X_nav"], res["plant.Y"] - res["navigation.Y_nav"])
    assert np.all(truth[late] <= 3.0 * res["navigation.position_sigma"][late])
    assert np.abs(res["plant.Z"][late] - 12.0).max() < 0.2


# -- the floor: what no filter on these figures can beat ---------------------------------------
@pytest.mark.unit
def test_the_floor_of_fixes_alone_is_their_mean():
    """Without velocity errors the floor is the mean of the fixes so far: 1 m fixes at 0, 5,
    ..., 80 s, 17 of them, leave 1/sqrt(17) m."""
    from auvdock.navigation_floor import cross_track_floor
    quiet = NavigationParams(dvl_noise=0.0, dvl_bias=0.0, ahrs_heading_noise=0.0, ahrs_heading_bias=0.0)
    t, sigma = cross_track_floor(quiet, duration=80.0)
    assert sigma[-1] == pytest.approx(1.0 / math.sqrt(17.0), rel=1e-9)
    # and with them, the floor of the shipped figures is the LBL's, about half a metre
    t, sigma = cross_track_floor(P, duration=80.0)
    assert 0.35 < sigma[t >= 40.0].min() <= sigma[t >= 40.0].max() < 0.55


PRECISE = {"lbl_noise": 0.05, "lbl_period": 1.0}     # a centimetre-grade LBL


@pytest.mark.fmu
@pytest.mark.parametrize("bias_prior, finds_bias", [(P.ahrs_heading_bias, True), (0.0, False)])
def test_with_precise_fixes_the_filter_finds_the_compass_bias_and_reaches_the_floor(
        navigation, bias_prior, finds_bias):
    """80 s on a straight line with 5 cm LBL fixes each second.  Told a prior on the compass
    bias, the filter estimates it: the heading it hands on is within 0.1 degree of the truth
    (the drawn biases are 0.05-0.65 degrees; 40 s of 5 cm fixes pin the bias to about 0.03
    degree) and its cross-track error over 40-80 s is the floor's (measured 1.04 times it; the
    floor leaves out the fixes' latency).  The rms of 6 seeds over 40 s (about 80 independent
    stretches of the filter's 3 s memory) has a spread of about 8 %, so 0.85-1.2 is 2 sigma
    about it; the filter that still counted the bias's drift in its random walk, 1.25 times
    the floor, fails it.  Not told, it
    keeps the bias to within the heading noise's mean (0.015 degree over 400 samples), and the
    bias's cross-track drift (1.7 cm/s per 0.5 degree at 2 m/s) leaves it at several times
    the floor."""
    from auvdock.navigation_floor import cross_track_floor
    t_floor, floor = cross_track_floor(NavigationParams(**PRECISE), duration=80.0)
    floor = float(np.sqrt(np.mean(floor[t_floor >= 40.0] ** 2)))
    t = np.arange(800) * H
    late = t >= 40.0
    heading, cross = [], []
    for seed in range(1, 7):
        rows = fly(navigation(seed=seed, compass_bias_prior=bias_prior, **PRECISE), straight_run, 800, OUT)
        bias = P.ahrs_heading_bias * bias_draws(seed, "ahrs", 6)[2]
        heading.append((column(rows, "psi_nav")[late].mean(), bias))
        cross.append(column(rows, "Y_nav")[late] - 0.0)
    rms = float(np.sqrt(np.mean(np.square(cross))))
    for seed, (mean, bias) in enumerate(heading, 1):
        if finds_bias:
            assert abs(mean) < math.radians(0.1), (seed, mean, bias)
        else:
            assert abs(mean - bias) < math.radians(0.05), (seed, mean, bias)
    if finds_bias:
        assert 0.85 * floor < rms < 1.2 * floor, (rms, floor)
    else:
        assert rms > 3.0 * floor, (rms, floor)


@pytest.mark.unit
@pytest.mark.parametrize("bias_known", [True, False])
def test_relative_fixes_are_turned_by_the_estimated_compass_bias(bias_known):
    """The relative fixes' compass-bias column, on noise-free sensors: the vehicle holds still
    10 m from the station, 3 m to the side, both positions known to a millimetre, the compass
    0.5 degree off (AHRS bias).  A fix turned to NED by the biased heading is off the true
    line of sight by b - b_hat, 5 cm across at that range.  Told the bias exactly, the filter
    must see no innovation: the station relative to the vehicle within 3 mm, and the bias
    estimate within 0.03 degree (an update that counts b_hat twice is 3.6 cm off).  Starting
    from b_hat = 0 (prior 0.5 degree), the fixes alone must find b (a wrong sign in the
    column drives b_hat to -b).  Checked on the estimator itself: the
    bias estimate is not an FMU output."""
    from auvdock_navigation.estimator import COMPASS_BIAS, Navigator, Truth
    quiet = dict(dvl_noise=0.0, dvl_water_noise=0.0, dvl_bias=0.0, ahrs_angle_noise=0.0,
                 ahrs_angle_bias=0.0, ahrs_heading_noise=0.0, ahrs_rate_noise=0.0, ahrs_rate_bias=0.0,
                 imu_accel_noise=0.0, imu_accel_bias=0.0, depth_noise=0.0, depth_bias=0.0,
                 lbl_noise=1e-3, usbl_range_noise=0.0, usbl_bearing_noise=0.0, usbl_dropout=0.0,
                 usbl_drop_far=0.0, camera_range_fraction=0.0, camera_bearing_noise=0.0,
                 camera_dropout=0.0, launcher_prior=1e-3, drift_prior=1e-3, heave_prior=1e-3,
                 dock_heading_noise=0.0, compass_bias_prior=P.ahrs_heading_bias)
    dock, eta = np.array([10.0, 3.0, 10.0]), np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    truth = Truth(np.zeros(6), eta, np.zeros(3), np.zeros(3), dock, np.zeros(3), math.pi, 10.0)
    for seed in range(1, 4):
        nav = Navigator(NavigationParams(**quiet), seed=seed, truth=truth)
        bias = float(nav.bias["ahrs"][2])
        assert abs(bias) > math.radians(0.05), bias     # a bias worth finding
        nav.x[COMPASS_BIAS] = bias if bias_known else 0.0
        for k in range(30):
            nav.measure(k * H, truth)
            nav.propagate(H)
        assert nav.counts["usbl"] + nav.counts["camera"] >= 15    # 3 s of 1 s and 0.2 s fixes
        # the noise-free fixes (believed to 1 mm, the update's floor) hold the station relative
        # to the vehicle within 3 mm; each position keeps its own prior's error (1 mm: 5 mm)
        assert np.abs((nav.x[3:6] - nav.x[0:3]) - (dock - eta[0:3])).max() < 3e-3, (seed, nav.x[0:6])
        assert np.abs(nav.x[0:3] - eta[0:3]).max() < 5e-3, (seed, nav.x[0:3])
        # the priors' millimetres at 10 m are 0.008 degree of bearing (1 sigma), which the bias
        # may take; a wrong sign would leave it 2 |b| > 0.1 degree off
        assert abs(nav.x[COMPASS_BIAS] - bias) < math.radians(0.03), (seed, nav.x[COMPASS_BIAS], bias)


@pytest.mark.unit
@pytest.mark.parametrize("station", [True, False])
def test_relative_fixes_only_where_a_station_is(station):
    """10 m from a station for 3 s: with ``station`` the transponder (1 s) and the camera
    (0.2 s, 10 % dropouts) give fixes; without one (a lane change) none, whatever the
    launcher inputs say."""
    from auvdock_navigation.estimator import Navigator, Truth
    eta = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    truth = Truth(np.zeros(6), eta, np.zeros(3), np.zeros(3), [10.0, 0.0, 10.0], np.zeros(3), math.pi, 10.0)
    nav = Navigator(replace(P, station=station), seed=1, truth=truth)
    for k in range(30):
        nav.measure(k * H, truth)
        nav.propagate(H)
    if station:
        assert nav.counts["usbl"] >= 2 and nav.counts["camera"] >= 10, nav.counts
    else:
        assert nav.counts["usbl"] == 0 and nav.counts["camera"] == 0, nav.counts


@pytest.mark.scenario
def test_navigated_lane_change_on_centimetre_sensors(built):
    """The lane change on a centimetre-grade LBL (5 cm each second), a quartz depth cell (1 cm
    bias) and the compass bias estimated: the estimate's cross-track error from 40 s stays
    within 4 sigma of the floor's (1.5-1.8 cm), and the true errors within 10 cm across and
    5 cm in depth (seeds 1-6: 3.5-6.2 and 2.5-4.5 cm; on the shipped 1 m LBL, whose floor is
    0.42-0.49 m, 0.17-1.08 m across)."""
    from auvdock.navigation_floor import cross_track_floor
    figures = dict(PRECISE, depth_bias=0.01, compass_bias_prior=P.ahrs_heading_bias)
    res = run(built, "lane-change-nav", **{f"navigation.{k}": v for k, v in figures.items()})
    late = res["time"] >= 40.0
    t, floor = cross_track_floor(replace(P, **figures), duration=float(res["time"][-1]))
    assert np.abs(res["navigation.Y_nav"] - res["plant.Y"])[late].max() < 4.0 * floor[t >= 40.0].max()
    assert np.abs(res["plant.Y"][late] - 2.0).max() < 0.10
    assert np.abs(res["plant.Z"][late] - 12.0).max() < 0.05
