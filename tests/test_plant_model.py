"""Structure of the plant equations, checked on the numpy model itself (no FMI)."""
import math

import numpy as np
import pytest

from auvdock_fmu_base.kinematics import attitude_rate_transform, rotation_zyx
from auvdock_plant.dynamics import PlantModel, generalized_forces, state_derivative
from auvdock_plant.hydrodynamics import (
    body_lift,
    fin_forces,
    linear_damping_matrix,
    propeller_forces,
    quadratic_drag,
)
from auvdock_plant.parameters import REMUS100
from auvdock_plant.rigid_body import coriolis_forces, coriolis_matrix, restoring_forces
from auvdock_plant.trim import trim_straight_level

pytestmark = pytest.mark.unit

RNG = np.random.default_rng(20261213)
MODEL = PlantModel.from_parameters()


def random_nu(n=200, scale=(2, 0.5, 0.5, 1, 1, 1)):
    return RNG.normal(size=(n, 6)) * np.asarray(scale)


@pytest.mark.parametrize("name", ["M_RB", "M_A", "M"])
def test_inertia_symmetric_positive_definite(name):
    M = getattr(MODEL, name)
    np.testing.assert_allclose(M, M.T, atol=1e-12)
    assert np.linalg.eigvalsh(M).min() > 0.0


@pytest.mark.parametrize("name", ["M_RB", "M_A"])
def test_coriolis_does_no_work(name):
    """nu^T C(nu) nu = 0 (C skew-symmetric), to rounding."""
    for nu in random_nu():
        C = coriolis_matrix(getattr(MODEL, name), nu)
        np.testing.assert_allclose(C, -C.T, atol=1e-12)
        assert abs(nu @ C @ nu) < 1e-10


@pytest.mark.parametrize("name", ["M_RB", "M_A"])
def test_coriolis_momentum_form_equals_the_matrix(name):
    """The plant's C(nu) nu in momentum form (no matrix) is C(nu) @ nu of Fossen eq. 6.43."""
    M = getattr(MODEL, name)
    for nu in random_nu():
        np.testing.assert_allclose(coriolis_forces(M, nu), coriolis_matrix(M, nu) @ nu,
                                   rtol=1e-12, atol=1e-12)


def test_damping_dissipative():
    """Drag never feeds energy in: nu_r . tau_drag <= 0 and D_L is positive semi-definite."""
    for nu in random_nu(2000):
        assert nu @ quadratic_drag(REMUS100, nu) <= 1e-12
    for U in (0.0, 0.5, 2.0):
        assert np.linalg.eigvalsh(linear_damping_matrix(REMUS100, MODEL.M, U)).min() >= 0.0


def test_linear_damping_fades_at_cruise():
    """At 2 m/s the low-speed damping is under 0.3 % of its value at rest (Prestero unchanged)."""
    d0 = np.diag(linear_damping_matrix(REMUS100, MODEL.M, 0.0))
    d2 = np.diag(linear_damping_matrix(REMUS100, MODEL.M, 2.0))
    assert np.all(d2 <= 3e-3 * d0)


def test_rotation_orthonormal_and_rates():
    for phi, theta, psi in RNG.uniform(-1.2, 1.2, size=(50, 3)):
        R = rotation_zyx(phi, theta, psi)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
    # a pure yaw rate turns only psi
    np.testing.assert_allclose(attitude_rate_transform(0.0, 0.0) @ [0, 0, 0.3], [0, 0, 0.3])


def test_restoring_when_level_is_net_buoyancy_only_and_roll_is_righted():
    g = np.asarray(restoring_forces(REMUS100, 0.0, 0.0))
    assert g[2] == pytest.approx(-(REMUS100.W - REMUS100.B))   # net buoyancy up
    assert np.allclose(g[[0, 1, 3, 4, 5]], 0.0)
    # righting moment opposes roll: BG_z W sin(phi)
    assert restoring_forces(REMUS100, 0.1, 0.0)[3] == pytest.approx(
        REMUS100.z_g * REMUS100.W * math.sin(0.1))


def _jac(f, x0, i, eps=1e-6):
    x1, x2 = np.array(x0, float), np.array(x0, float)
    x1[i] += eps
    x2[i] -= eps
    return (f(x1) - f(x2)) / (2 * eps)


def test_fins_reproduce_prestero_linear_coefficients():
    """Small-angle slopes of the per-fin lift equal Prestero's tabulated fin terms (Tab C.4-C.10)."""
    p, u = REMUS100, 1.5
    fins = lambda nu: np.asarray(fin_forces(p, nu, 0.0, 0.0, 0.0)[0])  # noqa: E731
    base = np.array([u, 0, 0, 0, 0, 0.0])
    d_dv, d_dr = _jac(fins, base, 1), _jac(fins, base, 5)
    d_dw, d_dq = _jac(fins, base, 2), _jac(fins, base, 4)
    assert d_dv[1] / u == pytest.approx(-9.64, rel=1e-4)      # Y_uvf
    assert d_dr[1] / u == pytest.approx(6.15, rel=2e-3)       # Y_urf
    assert d_dv[5] / u == pytest.approx(6.15, rel=2e-3)       # N_uvf
    assert d_dr[5] / u == pytest.approx(-3.93, rel=2e-3)      # N_urf
    assert d_dw[2] / u == pytest.approx(-9.64, rel=1e-4)      # Z_uwf
    assert d_dq[2] / u == pytest.approx(-6.15, rel=2e-3)      # Z_uqf
    assert d_dw[4] / u == pytest.approx(-6.15, rel=2e-3)      # M_uwf
    assert d_dq[4] / u == pytest.approx(-3.93, rel=2e-3)      # M_uqf
    # control derivatives: Y_uu_delta_r, N_uu_delta_r, Z_uu_delta_s, M_uu_delta_s
    d = 1e-4
    tau_r = np.asarray(fin_forces(p, base, d, 0, 0)[0]) / (u * u * d)
    tau_s = np.asarray(fin_forces(p, base, 0, d, d)[0]) / (u * u * d)
    assert tau_r[1] == pytest.approx(9.64, rel=1e-4)
    assert tau_r[5] == pytest.approx(-6.15, rel=2e-3)
    assert tau_s[2] == pytest.approx(-9.64, rel=1e-4)
    assert tau_s[4] == pytest.approx(-6.15, rel=2e-3)


def test_split_stern_plane_rolls_and_damps_roll():
    """delta_sp - delta_ss gives K = arm * lift (positive: starboard down); p is damped by the fins."""
    p, u = REMUS100, 2.0
    base = np.array([u, 0, 0, 0, 0, 0.0])
    d = math.radians(2.0)
    tau = fin_forces(p, base, 0.0, d, -d)[0]
    assert tau[3] == pytest.approx(p.fin_arm * 0.5 * p.fin_lift_per_pair * u * u * 2 * d, rel=1e-9)
    assert abs(tau[2]) < 1e-12 and abs(tau[4]) < 1e-12       # no net heave or pitch
    roll = fin_forces(p, np.array([u, 0, 0, 0.5, 0, 0]), 0.0, 0.0, 0.0)[0]
    assert roll[3] < 0.0


def test_fin_lift_saturates_at_stall_without_drop():
    p, base = REMUS100, np.array([2.0, 0, 0, 0, 0, 0.0])
    lift = [fin_forces(p, base, math.radians(a), 0, 0)[0][1] for a in np.arange(0, 31, 1.0)]
    assert np.all(np.diff(lift) >= -1e-12)                       # never drops
    stall_deg = math.degrees(p.fin_stall)
    i_stall = int(math.ceil(stall_deg))
    assert lift[-1] == pytest.approx(lift[i_stall], rel=1e-12)   # flat past stall
    assert lift[5] == pytest.approx(9.64 * 4 * math.radians(5), rel=1e-9)


def test_propeller_thrust_at_zero_speed_and_sign_of_torque():
    X, _, _, K, _, _ = propeller_forces(REMUS100, 20.0, 0.0)
    assert X > 0 and K < 0          # bollard thrust; roll reaction to port (Prestero K_prop < 0)
    assert propeller_forces(REMUS100, 20.0, 2.0)[0] < X   # thrust falls with advance ratio


def test_body_lift_signs():
    tau = body_lift(REMUS100, np.array([2.0, 0.1, 0.1, 0, 0, 0]))
    assert tau[1] < 0 and tau[2] < 0      # lift opposes sideslip and heave


def test_current_is_relative_and_uniform_drift():
    """A vehicle drifting with the current (nu = R^T v_c) feels no hydrodynamic force."""
    eta = np.array([0, 0, 10, 0.0, 0.0, 0.7])
    v_c = np.array([0.2, -0.1, 0.05])
    nu = np.r_[rotation_zyx(*eta[3:]).T @ v_c, 0, 0, 0]
    rhs, nu_r = generalized_forces(MODEL, nu, eta, np.zeros(4), v_c)
    np.testing.assert_allclose(nu_r, 0, atol=1e-15)
    # only gravity-buoyancy and the rigid-body Coriolis of the drift remain
    np.testing.assert_allclose(rhs, -np.asarray(restoring_forces(REMUS100, 0, 0))
                               - coriolis_matrix(MODEL.M_RB, nu) @ nu, atol=1e-12)


def test_trim_is_an_equilibrium():
    tp = trim_straight_level(20.0)
    x = tp.state()
    u = np.array([20.0, tp.delta_r, tp.delta_s, tp.delta_s, 0, 0, 0])
    xd = state_derivative(0.0, x, u, MODEL)
    assert np.abs(xd[:6]).max() < 1e-12 and abs(xd[8]) < 1e-12
    assert tp.u >= 2.0


def test_uncertainty_scales_the_right_groups():
    m = PlantModel.from_parameters(added_mass=1.2, lift=0.8, thrust=1.1, damping=0.9)
    assert m.M_A[1, 1] == pytest.approx(1.2 * MODEL.M_A[1, 1])
    np.testing.assert_allclose(m.M_RB, MODEL.M_RB)
    assert m.p.fin_lift_per_pair == pytest.approx(0.8 * 9.64)
    assert m.p.X_uu == pytest.approx(0.9 * -1.62)
    assert propeller_forces(m.p, 20, 1.0)[0] == pytest.approx(1.1 * propeller_forces(REMUS100, 20, 1.0)[0])


def test_trim_at_speed_solves_over_the_whole_docking_speed_range():
    """Every speed a campaign may start at trims (at u = 2.067 m/s a solver started badly finds
    a vertical hull and raises): the residual is at round-off and the trim is level flight."""
    from auvdock_plant.trim import trim_at_speed
    for u in np.linspace(1.5, 2.5, 41).tolist() + [2.067012141890645]:
        t = trim_at_speed(u)
        assert t.residual < 1e-10 and t.u == pytest.approx(u, abs=1e-9)
        assert abs(t.theta) < math.radians(5) and 0.0 < t.n <= 20.0
