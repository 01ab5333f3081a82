"""The plant FMU, run through fmpy by the project's master: validation, speed, turns, trim, convergence.

Reference figures: Prestero (2001) REMUS, steady turn of 6.0 m radius at 13.6 deg
rudder (field notes, 3-DOF Prestero model); the paper's 2 m/s under 20 rps.
"""
import math

from fmpy.validation import validate_fmu
import numpy as np
import pytest

from auvdock.master import SimulationSettings, simulate
from auvdock.metrics import steady_turn
from auvdock.ssp import read_ssp
from auvdock_fmu_base.signals import RIGID_BODY_STATES
from auvdock_plant.trim import trim_straight_level

pytestmark = pytest.mark.fmu

STATES = RIGID_BODY_STATES


def run_plant(built, stop_time, sub_step=None, **params):
    """Run the turning-circle system with its bindings overridden by ``params``."""
    over = {f"plant.{k}": v for k, v in params.items()}
    if sub_step is not None:
        over["plant.sub_step"] = sub_step
    return simulate(read_ssp(built["turning-circle"]),
                    SimulationSettings(stop_time=stop_time, parameters=over))


def trim_params(n, rudder=None):
    """Initial state and commands of straight, level trim at n rps (rudder override optional)."""
    tp = trim_straight_level(n)
    return dict(u_0=tp.u, v_0=tp.v, w_0=tp.w, phi_0=tp.phi, theta_0=tp.theta, n_0=n, n_cmd=n,
                delta_r_0=tp.delta_r, delta_sp_0=tp.delta_s, delta_ss_0=tp.delta_s,
                delta_r_cmd=tp.delta_r if rudder is None else rudder,
                delta_sp_cmd=tp.delta_s, delta_ss_cmd=tp.delta_s), tp


def test_fmu_validates(built):
    assert validate_fmu(str(built["AuvPlant"])) == []


def test_model_structure_declares_no_direct_feedthrough(built):
    from fmpy import read_model_description
    md = read_model_description(str(built["AuvPlant"]))
    outputs = md.outputs
    assert {o.variable.name for o in outputs} == set(STATES) | {"n", "delta_r", "delta_sp", "delta_ss"}
    assert all(o.dependencies == [] for o in outputs)
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["n_cmd"] == "1/s" and units["psi"] == "rad" and units["X"] == "m"


def test_time_grid_is_exact(built):
    res = run_plant(built, 3.0)
    np.testing.assert_array_equal(res.time, np.arange(31) * 0.1)


# Open loop the REMUS model is directionally unstable at speed (a yaw divergence
# of 1.6 /s at 20 rps, see test_open_loop_yaw_divergence): rounding alone leaves
# a trim after about 20 s, so the trim is held for 10 s here.
HOLD = 10.0


@pytest.mark.parametrize("n", [10.0, 12.0, 16.0, 20.0])
def test_straight_level_speed_against_rps(built, n, record_property):
    """The FMU holds its trim; u(20 rps) >= 2.0 m/s, and speed rises with rps."""
    params, tp = trim_params(n)
    res = run_plant(built, HOLD, **params)
    u = res["plant.u"]
    record_property("steady_speed_mps", float(u[-1]))
    assert abs(u[-1] - tp.u) < 1e-6          # steady: the FMU holds the model's trim speed
    assert np.ptp(u) < 1e-6                  # and it is not drifting
    assert tp.u == pytest.approx(0.133 * n, rel=0.05)   # nearly linear in n (J almost constant)
    if n == 20.0:
        assert u[-1] >= 2.0 * 1.25           # 2.0 m/s with a 25 % margin


def test_straight_run_at_trim_stays_straight_and_level(built):
    """10 s (27 m) open loop at trim: depth within 1 mm, heading/roll/pitch within 0.001 deg."""
    params, tp = trim_params(20.0)
    res = run_plant(built, HOLD, Z_0=20.0, **params)
    assert np.abs(res["plant.Z"] - 20.0).max() < 1e-3
    # sideslip v at trim makes a straight crab, not a curve: |psi| stays put
    assert np.degrees(np.abs(res["plant.psi"])).max() < 1e-3
    assert np.degrees(np.abs(res["plant.phi"] - tp.phi)).max() < 1e-3
    assert np.degrees(np.abs(res["plant.theta"] - tp.theta)).max() < 1e-3
    # the whole track lies on the straight line of the initial NED velocity R(Theta) nu
    from auvdock_fmu_base.kinematics import rotation_zyx
    vel = rotation_zyx(tp.phi, tp.theta, 0.0) @ [tp.u, tp.v, tp.w]
    track = np.c_[res["plant.X"], res["plant.Y"], res["plant.Z"] - 20.0]
    assert np.abs(track - np.outer(res.time, vel)).max() < 1e-3


def test_open_loop_yaw_divergence(built):
    """A yaw-rate nudge of 1e-6 rad/s at trim grows at the linearised model's divergence rate.

    The model's largest eigenvalue at 20 rps trim is real and positive (the
    hull's Munk moment outweighs the fins' restoring moment): open loop the
    vehicle is directionally unstable, and the autopilot must hold the heading.
    """
    from auvdock_plant.dynamics import PlantModel, state_derivative
    params, tp = trim_params(20.0)
    x0 = tp.state(Z=20.0)
    u = np.array([20.0, tp.delta_r, tp.delta_s, tp.delta_s, 0.0, 0.0, 0.0])
    model, eps = PlantModel.from_parameters(), 1e-6
    A = np.column_stack([(state_derivative(0, x0 + e, u, model) - state_derivative(0, x0 - e, u, model))
                         / (2 * eps) for e in np.eye(16) * eps])
    lam = max(np.linalg.eigvals(A), key=lambda z: z.real)
    assert abs(lam.imag) < 1e-9 and lam.real > 1.0
    res = run_plant(built, 6.0, r_0=1e-6, **params)
    r = np.abs(res["plant.r"])
    rate = math.log(r[50] / r[20]) / 3.0           # from 2 to 5 s, past the transient
    assert rate == pytest.approx(lam.real, rel=0.05)
    assert r[50] < 1e-2                              # still small: the linear regime


@pytest.fixture(scope="module")
def turns(built):
    out = {}
    for deg in (13.6, 30.0):
        params, _ = trim_params(20.0, rudder=math.radians(deg))
        res = run_plant(built, 120.0, **params)
        out[deg] = steady_turn(res["time"], res["plant.X"], res["plant.Y"], res["plant.u"],
                               res["plant.r"])
    return out


def test_turning_radius_at_13_6_deg_matches_prestero(turns):
    t = turns[13.6]
    assert t["radius_rms_m"] < 0.05           # a real steady circle
    assert t["radius_m"] == pytest.approx(6.0, rel=0.15)


def test_turning_radius_at_30_deg_not_larger(turns):
    """Stall caps the fin force: 30 deg turns tighter than 13.6 deg, but not as tight as linear lift's
    4.5 m."""
    assert turns[30.0]["radius_m"] <= turns[13.6]["radius_m"]
    assert turns[30.0]["radius_m"] > 4.5


def test_unadjusted_coefficient_set(built, turns):
    """``coefficient_set`` = 1 is Prestero's Tables 4.2/4.3: the adjusted set divided by the
    Table 8.2 factors.  Its yaw and sway resistance are ten times lower, so the 13.6 deg
    turn is far tighter and slower: the reason Prestero adjusted them to the field trials."""
    from auvdock_plant.parameters import REMUS100
    from auvdock_plant.parameters import REMUS100_UNADJUSTED as U
    assert (U.Y_vv * 10, U.Z_ww * 10, U.K_pp * 100, U.K_pdot * 5, U.N_rr * 10) == pytest.approx(
        (REMUS100.Y_vv, REMUS100.Z_ww, REMUS100.K_pp, REMUS100.K_pdot, REMUS100.N_rr), rel=0.01)
    assert U.M_qq == pytest.approx(-9.40)
    params, _ = trim_params(20.0, rudder=math.radians(13.6))
    res = run_plant(built, 120.0, coefficient_set=1, **params)
    t = steady_turn(res["time"], res["plant.X"], res["plant.Y"], res["plant.u"], res["plant.r"])
    assert t["radius_m"] < 0.5 * turns[13.6]["radius_m"]
    assert t["u_mps"] < 0.6 * turns[13.6]["u_mps"]


def _rudder_reversal(built, coefficient_set, deg=30.0, hold=15.0, h=0.1, **plant):
    """Yaw rate [rad/s] after ``hold`` s at +deg rudder, and after ``hold`` s more at -deg (and u)."""
    from helpers import started, stepped
    params, _ = trim_params(20.0)
    params = {k: v for k, v in params.items() if not k.endswith("_cmd")}
    inst = started(built["AuvPlant"], "plant", {**params, "Z_0": 20.0, "coefficient_set": coefficient_set,
                                                  **plant})
    try:
        steps = int(round(hold / h))
        cmd = lambda d: {"n_cmd": 20.0, "delta_r_cmd": math.radians(d)}  # noqa: E731
        out = stepped(inst, 0.0, h, [cmd(deg)] * steps + [cmd(-deg)] * steps, ["r", "u"])
    finally:
        inst.close()
    return out[steps - 1][0], out[-1][0], out[-1][1]


def test_unadjusted_set_spins_where_no_rudder_recovers(built):
    """Why no autopilot on these fins flies ``coefficient_set`` = 1 once it turns hard.

    With a tenth of the yaw and sway resistance, a hard turn winds up into a spin of
    about 1 rad/s at under 1 m/s.  There the flow meets the rudder some 50 deg off the
    hull axis, beyond what +-30 deg of deflection can undo: the fins stay stalled the
    same way whichever way they point, and 15 s of full opposite rudder leave the spin
    as it was.  The adjusted set, by contrast, turns the other way within those 15 s.
    """
    r1, r2, u2 = _rudder_reversal(built, 1)
    assert abs(r1) > 0.8 and abs(r2) > 0.8 and r1 * r2 > 0     # the same spin, both ways of the rudder
    assert u2 < 1.2
    r1, r2, _ = _rudder_reversal(built, 0)
    assert abs(r1) < 0.6 and r1 * r2 < 0                       # the adjusted hull answers its rudder
    # ``unadjusted_fraction`` = 1 undoes the Table 8.2 factors on set 0: set 1 exactly
    assert _rudder_reversal(built, 0, unadjusted_fraction=1.0) == pytest.approx(
        _rudder_reversal(built, 1), rel=1e-9)


def test_dsto_set_runs_slower_on_its_higher_drag(built):
    """``coefficient_set`` = 2 is Hall and Anstee's file: axial drag from c_d = 0.2, 1.81 times
    Prestero's.  Its straight and level trim at 20 rps is where the propeller map's net thrust
    meets that drag, T(u) = -X_u|u| u^2 (the trimmed fins' drag is under 1 %), and the FMU
    holds that trim: so the plant flies the set it was asked for."""
    from scipy.optimize import brentq

    from auvdock_plant.dynamics import PlantModel
    from auvdock_plant.hydrodynamics import propeller_forces
    from auvdock_plant.parameters import REMUS100
    from auvdock_plant.parameters import REMUS100_DSTO as P
    assert P.X_uu / REMUS100.X_uu == pytest.approx(0.2 / 0.11, rel=0.01)
    tp = trim_straight_level(20.0, PlantModel.from_parameters(P))
    u_balance = brentq(lambda v: propeller_forces(P, 20.0, v)[0] + P.X_uu * v * v, 0.5, 4.0)
    assert tp.u == pytest.approx(u_balance, rel=0.01)
    assert tp.u < 0.95 * trim_straight_level(20.0).u              # 2.40 against 2.66 m/s
    params = dict(u_0=tp.u, v_0=tp.v, w_0=tp.w, phi_0=tp.phi, theta_0=tp.theta, n_0=20.0, n_cmd=20.0,
                  delta_r_0=tp.delta_r, delta_sp_0=tp.delta_s, delta_ss_0=tp.delta_s,
                  delta_r_cmd=tp.delta_r, delta_sp_cmd=tp.delta_s, delta_ss_cmd=tp.delta_s)
    res = run_plant(built, HOLD, coefficient_set=2, Z_0=20.0, **params)
    assert np.abs(res["plant.u"] - tp.u).max() < 1e-6
    assert np.abs(res["plant.Z"] - 20.0).max() < 1e-3


def test_default_substep_within_a_millimetre(built):
    """The default RK4 sub-step keeps the position after a 20 s turn at 30 deg rudder within
    1 mm of a 0.001 s reference (the issue-9 criterion for choosing it), in both turn directions."""
    pos = lambda r: np.c_[r["plant.X"], r["plant.Y"], r["plant.Z"]][-1]  # noqa: E731
    for rudder in (30.0, -30.0):
        params, _ = trim_params(20.0, rudder=math.radians(rudder))
        ref = pos(run_plant(built, 20.0, sub_step=0.001, **params))
        default = pos(run_plant(built, 20.0, **params))
        assert np.linalg.norm(default - ref) < 1e-3
        # and the vehicle did turn hard (so the criterion was tested on a real manoeuvre)
        assert np.linalg.norm(ref[:2]) < 20.0


def test_a_neutral_hull_moves_with_the_water_of_a_wave(built):
    """In an oscillating flow the Froude-Krylov and added-mass forces carry the hull along.

    Surge of a stopped REMUS in u_c = A sin(wt): (m + m_a) u_r_dot = (B/g - m) u_c_dot + drag,
    so the velocity through the water is (B/g - m) / (m + m_a) = 2 % of the water's.  Given
    only the water velocity (its rate left at 0: Fossen's constant-current form) the hull
    would barely move and the water would flow past it at nearly its full speed.
    """
    from helpers import started, stepped
    A, T, h = 0.2, 7.0, 0.1
    w = 2 * math.pi / T
    times = np.arange(0.0, 2 * T, h)
    rel = {}
    for with_rate in (True, False):
        inst = started(built["AuvPlant"], "plant", {"Z_0": 10.0})
        try:
            inputs = [{"current_x": A * math.sin(w * t),
                       "current_dot_x": A * w * math.cos(w * t) if with_rate else 0.0} for t in times]
            out = stepped(inst, 0.0, h, inputs, ["u"])
        finally:
            inst.close()
        u = np.array([o[0] for o in out])
        u_c = A * np.sin(w * (times + h))
        rel[with_rate] = np.abs(u - u_c)[times >= T].max()
    assert rel[True] < 0.05 * A
    assert rel[False] > 0.5 * A
