"""The plant FMU, run through fmpy by the project's master: validation, speed, turns, trim, convergence.

Reference figures: Prestero (2001) REMUS, steady turn of 6.0 m radius at 13.6 deg
rudder (field notes, 3-DOF Prestero model); the paper's 2 m/s under 20 rps.
"""
import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from auvdock.master import SimulationSettings, simulate
from auvdock.metrics import steady_turn
from auvdock.ssp import read_ssp
from auvdock_plant.trim import trim_straight_level

STATES = ("u", "v", "w", "p", "q", "r", "X", "Y", "Z", "phi", "theta", "psi")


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


@pytest.mark.parametrize("n", [10.0, 12.0, 16.0, 20.0])
def test_straight_level_speed_against_rps(built, n, record_property):
    """The FMU holds its trim for 60 s; u(20 rps) >= 2.0 m/s, and speed rises with rps."""
    params, tp = trim_params(n)
    res = run_plant(built, 60.0, **params)
    u = res["plant.u"]
    record_property("steady_speed_mps", float(u[-1]))
    assert abs(u[-1] - tp.u) < 1e-3          # steady: the FMU holds the model's trim speed
    assert np.ptp(u[-100:]) < 1e-4           # and it is not drifting
    assert tp.u == pytest.approx(0.133 * n, rel=0.05)   # nearly linear in n (J almost constant)
    if n == 20.0:
        assert u[-1] >= 2.0 * 1.25           # 2.0 m/s with a 25 % margin


def test_straight_run_at_trim_stays_straight_and_level(built):
    """60 s (160 m) open loop at trim: depth within 5 cm, heading/roll/pitch within 0.1 deg."""
    params, tp = trim_params(20.0)
    res = run_plant(built, 60.0, Z_0=20.0, **params)
    assert np.abs(res["plant.Z"] - 20.0).max() < 0.05
    # sideslip v at trim makes a straight crab, not a curve: |psi| stays put
    assert np.degrees(np.abs(res["plant.psi"])).max() < 0.1
    assert np.degrees(np.abs(res["plant.phi"] - tp.phi)).max() < 0.1
    assert np.degrees(np.abs(res["plant.theta"] - tp.theta)).max() < 0.1
    # the whole track lies on the straight line of the initial NED velocity R(Theta) nu
    from auvdock_plant.kinematics import rotation_zyx
    vel = rotation_zyx(tp.phi, tp.theta, 0.0) @ [tp.u, tp.v, tp.w]
    track = np.c_[res["plant.X"], res["plant.Y"], res["plant.Z"] - 20.0]
    assert np.abs(track - np.outer(res.time, vel)).max() < 0.05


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
    """Stall caps the fin force: 30 deg turns tighter than 13.6 deg, but not as tight as linear lift's 4.5 m."""
    assert turns[30.0]["radius_m"] <= turns[13.6]["radius_m"]
    assert turns[30.0]["radius_m"] > 4.5


def test_substep_convergence(built):
    """Halving the RK4 sub-step shrinks the difference to a fine reference; default 0.01 s is < 1 mm off."""
    params, _ = trim_params(20.0, rudder=math.radians(13.6))
    pos = lambda r: np.c_[r["plant.X"], r["plant.Y"], r["plant.Z"]][-1]  # noqa: E731
    ref = pos(run_plant(built, 20.0, sub_step=0.00125, **params))
    errors = [np.abs(pos(run_plant(built, 20.0, sub_step=h, **params)) - ref).max()
              for h in (0.02, 0.01, 0.005)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[1] < 1e-3
