"""The SMC design maths (regular form, surfaces) and the python-control analysis."""
from dataclasses import replace
import subprocess
import sys

import numpy as np
import pytest

from auvdock.analysis import linearize_design, lyapunov_bound, sliding_mode_report
from auvdock_guidance.reference import LineReference
from auvdock_smc.design import MODES, mode_model, regular_form, sliding_surface, with_integral
from auvdock_smc.parameters import DEFAULT_GAINS
from auvdock_smc.sliding_mode import SlidingModeController

RNG = np.random.default_rng(3)


@pytest.fixture(scope="module")
def ctrl():
    return SlidingModeController()


@pytest.fixture(scope="module")
def report():
    return sliding_mode_report()


@pytest.mark.unit
def test_regular_form_of_random_systems():
    """T_r orthogonal, T_r B = [0; B2], and the blocks reassemble T_r A T_r^T (eqs. 3.5-3.7)."""
    for n, m in ((3, 1), (4, 1), (5, 2)):
        A, B = RNG.normal(size=(n, n)), RNG.normal(size=(n, m))
        Tr, A11, A12, A21, A22, B2 = regular_form(A, B)
        np.testing.assert_allclose(Tr @ Tr.T, np.eye(n), atol=1e-12)
        np.testing.assert_allclose((Tr @ B)[:n - m], 0, atol=1e-12)
        np.testing.assert_allclose(np.block([[A11, A12], [A21, A22]]), Tr @ A @ Tr.T, atol=1e-12)
        assert abs(np.linalg.det(B2)) > 1e-9


@pytest.mark.unit
def test_surface_places_the_sliding_poles():
    A, B = RNG.normal(size=(4, 4)), RNG.normal(size=(4, 1))
    d = sliding_surface(A, B, (-0.5, -1.0, -2.0), rate_index=0)
    assert sorted(np.linalg.eigvals(d.A11_bar).real) == pytest.approx([-2.0, -1.0, -0.5])
    assert d.S[0, 0] == pytest.approx(1.0)
    # on s = 0 the full closed loop with the equivalent control has those poles plus -k
    k = 3.0
    K = np.linalg.solve(d.S @ B, d.S @ A + k * d.S)
    assert sorted(np.linalg.eigvals(A - B @ K).real) == pytest.approx([-3.0, -2.0, -1.0, -0.5])


def _step(y, **flags):
    """One update of a fresh controller with its switches (after_go_around, axis_approach) set."""
    c = SlidingModeController()
    for k, v in flags.items():
        setattr(c, k, v)
    return c.update(y, LineReference(2.0, 0.0, 10.0), 0.1)


@pytest.mark.unit
def test_after_a_go_around_the_steer_mode_slides_on_the_retry_poles(ctrl):
    """The surface a missed approach switches to places SmcGains.retry_steer_poles; the
    first approach's surface stays on the steer poles, and the other modes do not change."""
    first = np.linalg.eigvals(ctrl.surfaces["steer"].A11_bar).real
    retry = np.linalg.eigvals(ctrl.retry_steer_surface.A11_bar).real
    assert sorted(first) == pytest.approx(sorted(DEFAULT_GAINS.steer.poles))
    assert sorted(retry) == pytest.approx(sorted(DEFAULT_GAINS.retry_steer_poles))
    assert max(retry) > max(first)          # slower: the retry comes in gentler
    y = np.r_[2.0, np.zeros(5), 0.0, 0.5, 10.0, 0.0, 0.0, 0.2]      # 0.5 m off, 11 deg off
    _, s1 = _step(y)
    _, s2 = _step(y, after_go_around=True)
    assert s1["steer"] != pytest.approx(s2["steer"], abs=1e-3)
    assert all(s1[m] == pytest.approx(s2[m]) for m in ("surge", "dive", "roll"))


@pytest.mark.unit
def test_on_an_axis_approach_the_dive_mode_slides_on_the_approach_gains(ctrl):
    """The approach surface places SmcGains.approach_dive's poles (faster: the swell), with its
    own switching gain; only the dive mode changes, only while axis_approach is set, and not
    after a go-around."""
    first = np.linalg.eigvals(ctrl.surfaces["dive"].A11_bar).real
    approach = np.linalg.eigvals(ctrl.approach_dive_surface.A11_bar).real
    assert sorted(first) == pytest.approx(sorted(DEFAULT_GAINS.dive.poles))
    assert sorted(approach) == pytest.approx(sorted(DEFAULT_GAINS.approach_dive.poles))
    assert min(approach) < min(first)
    y = np.r_[2.0, np.zeros(5), 0.0, 0.3, 10.4, 0.0, 0.05, 0.1]     # 0.4 m deep, 0.3 m off
    cmd1, s1 = _step(y)
    cmd2, s2 = _step(y, axis_approach=True)
    assert s1["dive"] != pytest.approx(s2["dive"], abs=1e-3)
    assert all(s1[m] == pytest.approx(s2[m]) for m in ("surge", "steer", "roll"))
    assert cmd1[2] != pytest.approx(cmd2[2], abs=1e-4)       # the stern planes act on it
    _, s3 = _step(y, axis_approach=True, after_go_around=True)
    assert s3["dive"] == pytest.approx(s1["dive"])


@pytest.mark.unit
def test_each_approach_gathers_its_own_integral_states():
    """The integral states hold the steady error of the flight they were gathered on.  Near
    its line (inside e_int) a controller 5 cm off in Y and Z integrates; when the host starts
    another approach they restart from zero, and gather again: carried from a homing into
    its approach in a swell, they would hold the homing's wound-up error."""
    c = SlidingModeController()
    ref = LineReference(2.0, 0.0, 10.0)
    y = np.r_[2.0, np.zeros(5), 0.0, 0.05, 10.05, 0.0, 0.0, 0.0]
    for _ in range(20):
        c.update(y, ref, 0.1)
    # 2 s at 5 cm: 0.1 m s in each (the state is held; the commands are not flown)
    assert c.integrals["steer"] == pytest.approx(0.1, rel=1e-9)
    assert c.integrals["dive"] == pytest.approx(0.1, rel=1e-9)
    c.update(y, ref, 0.1)
    c.approach = 1
    c.update(y, ref, 0.1)
    assert c.integrals["steer"] == pytest.approx(0.005) and c.integrals["dive"] == pytest.approx(0.005)
    c.update(y, ref, 0.1)
    assert c.integrals["steer"] == pytest.approx(0.01)


@pytest.mark.unit
def test_python_control_linearisation_matches_the_controllers(ctrl):
    sys_full, _ = linearize_design(ctrl.model, DEFAULT_GAINS.u_design)
    # two finite-difference schemes with different steps: they agree to O(step)
    np.testing.assert_allclose(np.asarray(sys_full.A), ctrl.A, atol=1e-4)
    np.testing.assert_allclose(np.asarray(sys_full.B), ctrl.B, atol=1e-4)


@pytest.mark.unit
def test_control_law_equals_eq_3_11_in_regular_form(ctrl):
    """(S B)^-1 (S x_dot_known) in original coordinates equals eq. 3.11's pieces in T_r coordinates."""
    for mode in MODES[1:3]:
        A, B = with_integral(*mode_model(ctrl.A, ctrl.B, mode), mode)
        d = ctrl.surfaces[mode.name]
        Tr, A11, A12, A21, A22, B2 = regular_form(A, B)
        S1, S2 = d.S1, d.S2
        x = RNG.normal(size=A.shape[0])
        z = Tr @ x
        n1 = A11.shape[0]
        x1, x2 = z[:n1], z[n1:]
        s = S1 @ x1 + S2 @ x2
        Kx = np.linalg.solve(S2, S1)
        As1 = S1 @ A11 + S2 @ A21 - S1 @ A12 @ Kx - S2 @ A22 @ Kx
        Ass = S1 @ A12 @ np.linalg.inv(S2) + S2 @ A22 @ np.linalg.inv(S2)
        k = 2.0
        u_eq_paper = -np.linalg.solve(S2 @ B2, As1 @ x1 + Ass @ s + k * s)
        u_eq_here = -np.linalg.solve(d.S @ B, d.S @ A @ x + k * d.S @ x)
        np.testing.assert_allclose(u_eq_paper, u_eq_here, rtol=1e-9, atol=1e-12)


@pytest.mark.scenario
def test_report_passes_for_shipped_gains(report):
    assert report["passed"]
    assert set(report["modes"]) == {"surge", "dive", "steer", "roll", "steer_after_go_around",
                                    "dive_on_axis_approach"}
    for name, m in report["modes"].items():
        assert all(m["checks"].values()), name
        poles = {"steer_after_go_around": DEFAULT_GAINS.retry_steer_poles,
                 "dive_on_axis_approach": DEFAULT_GAINS.approach_dive.poles}.get(name) \
            or DEFAULT_GAINS.mode(name).poles
        assert sorted(m["sliding_eigenvalues"]) == pytest.approx(sorted(poles))
        assert m["discrete_spectral_radius"] < 0.99
    assert report["implemented_loop_spectral_radius"] < 0.99


@pytest.mark.unit
def test_lyapunov_bound_is_a_solution():
    A = np.array([[-0.4, 0.1], [0.0, -0.3]])
    eta, P = lyapunov_bound(A)
    np.testing.assert_allclose(P @ A + A.T @ P, -np.eye(2), atol=1e-12)
    assert 0 < eta < 0.4


@pytest.mark.scenario
def test_report_fails_for_an_unstable_surface():
    bad = replace(DEFAULT_GAINS, dive=replace(DEFAULT_GAINS.dive, poles=(0.2, -0.4, -0.45)))
    rep = sliding_mode_report(bad)
    assert not rep["passed"]
    assert not rep["modes"]["dive"]["checks"]["sliding_stable"]
    assert rep["modes"]["steer"]["checks"]["sliding_stable"]


@pytest.mark.scenario
def test_analyse_cli_exit_codes(tmp_path):
    ok = subprocess.run([sys.executable, "-m", "auvdock", "analyse", "--out", str(tmp_path / "r.json")],
                        capture_output=True, text=True)
    assert ok.returncode == 0 and "PASSED" in ok.stdout and (tmp_path / "r.json").exists()
    bad = subprocess.run([sys.executable, "-m", "auvdock", "analyse", "--set", "steer.poles=0.3,-0.4,-0.45"],
                         capture_output=True, text=True)
    assert bad.returncode == 1 and "FAILED" in bad.stdout


@pytest.mark.unit
def test_model_error_estimate_converges_on_a_constant_error():
    """nu evolves with the model's rate plus a constant error d0; the estimate reaches d0
    within 1 % after ten time constants (a first-order low-pass of the exact difference)."""
    from auvdock_smc.sliding_mode import ModelErrorEstimator
    h, tau = 0.1, 0.5
    d0 = np.array([0.05, -0.1, 0.02, 0.3, -0.2, 0.4])
    est = ModelErrorEstimator(tau)
    nu = np.zeros(6)
    for k in range(int(10 * tau / h) + 1):
        model_rate = np.sin(0.3 * k * h + np.arange(6))        # any model prediction
        d = est.update(nu, model_rate, h)
        # the next velocity: the trapezoid of the model's rate at both ends, plus d0
        next_rate = np.sin(0.3 * (k + 1) * h + np.arange(6))
        nu = nu + h * (0.5 * (model_rate + next_rate) + d0)
    np.testing.assert_allclose(d, d0, rtol=0.01)
    # a wild measurement is clipped at the bound, not taken whole
    est.update(nu + 100.0, next_rate, h)
    assert np.all(np.abs(est.d) <= est.bound + 1e-12)


@pytest.mark.unit
def test_fin_commands_stay_within_the_stall_of_the_local_flow(ctrl):
    """The rudder bounds are the rudder's local flow angle +- (stall + margin), clipped at
    +-30 deg; the stern planes' likewise from theirs (flow angles at the fin post)."""
    import math as m

    from auvdock_fmu_base.vehicle import FIN_POST_X
    g = ctrl.gains
    y = np.r_[2.0, 0.3, -0.1, 0.0, 0.05, -0.3, np.zeros(6)]
    (lo_r, hi_r), (lo_s, hi_s) = ctrl.fin_limits(y, (0.0, 0.0, 0.0))
    reach = g.fin_stall + g.stall_margin
    a_r = m.atan2(0.3 - 0.3 * FIN_POST_X, 2.0)
    a_s = -m.atan2(-0.1 - 0.05 * FIN_POST_X, 2.0)
    assert (lo_r, hi_r) == pytest.approx((max(-g.fin_max, a_r - reach), min(g.fin_max, a_r + reach)))
    assert (lo_s, hi_s) == pytest.approx((max(-g.fin_max, a_s - reach), min(g.fin_max, a_s + reach)))
    # the flow is through the water: a cross current moves the rudder's window
    (lo_c, hi_c), _ = ctrl.fin_limits(y, (0.0, 0.3, 0.0))     # psi = 0: body y is east
    centre = m.atan2(-0.3 * FIN_POST_X, 2.0)                     # v through the water is 0
    assert centre + reach < g.fin_max                         # the window is not clipped here
    assert (lo_c, hi_c) == pytest.approx((centre - reach, centre + reach), abs=1e-12)
