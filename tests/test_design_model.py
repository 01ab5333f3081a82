"""The controller's own design model: identified from the plant FMU, shipped without plant code."""
import zipfile

import numpy as np
import pytest

from auvdock.analysis import linearize_design, linearize_plant, sliding_mode_report
from auvdock.identification import (
    TrialSettings,
    fit_design_model,
    prediction_r2,
    run_captive_tests,
    run_trials,
)
from auvdock_smc.design_model import DOFS, load_design_model


@pytest.fixture(scope="module")
def trials(built):
    """The shipped programme (seed 1) with its captive tests, and a held-out programme (seed 2),
    flown by the plant FMU."""
    plant = built["AuvPlant"]
    return (run_trials(plant), run_trials(plant, TrialSettings(seed=2)),
            run_captive_tests(plant, seed=1))


@pytest.mark.fmu
def test_controller_fmu_carries_no_plant_code(built):
    names = zipfile.ZipFile(built["SmcController"]).namelist()
    ours = [n for n in names if n.startswith("resources/auvdock")]
    assert ours, "the controller's own packages are bundled"
    assert not [n for n in names if "auvdock_plant" in n]
    # and its modules import nothing of the plant
    for n in ours:
        if n.endswith(".py"):
            assert b"auvdock_plant" not in zipfile.ZipFile(built["SmcController"]).read(n), n


@pytest.mark.fmu
def test_identification_is_repeatable(trials):
    """Re-running the documented identification gives the shipped coefficients (the plant is
    deterministic, so to rounding)."""
    model, report = fit_design_model(trials[0], trials[2])
    shipped = load_design_model()
    for dof in DOFS:
        np.testing.assert_allclose(model.theta[dof], shipped.theta[dof], rtol=1e-9, atol=1e-12)
    assert model.servo == shipped.servo


@pytest.mark.fmu
def test_design_model_predicts_a_programme_it_was_not_fitted_on(trials):
    """R^2 of the body accelerations on the held-out programme: >= 0.93 in every DOF (roll and
    pitch are the weakest, the fins' stall being outside the model; measured 0.95)."""
    r2 = prediction_r2(load_design_model(), trials[1])
    assert min(r2.values()) > 0.93, r2
    assert r2["u"] > 0.99 and r2["v"] > 0.97


@pytest.mark.fmu
def test_trials_alone_leave_the_yaw_damping_undetermined(trials):
    """Why the captive tests: fitted on the free-running trials alone, the yaw damping
    dr_dot/dr at trim is off the plant's by more than 50 %; with them, within 15 %."""
    plant_Nr = np.asarray(linearize_plant()[0].A)[5, 5]
    alone, _ = fit_design_model(trials[0])
    both = load_design_model()
    Nr = {k: np.asarray(linearize_design(m)[0].A)[5, 5] for k, m in (("alone", alone), ("both", both))}
    assert abs(Nr["alone"] / plant_Nr - 1) > 0.5
    assert abs(Nr["both"] / plant_Nr - 1) < 0.15


@pytest.mark.fmu
def test_servo_lags_are_identified(trials):
    """The fin and propeller lags from the logged actuator responses: within 2 % of the
    plant's servo (0.1 s and 1 s, the FMU's documented actuator model), the fin slew within 2 %
    of 60 deg/s."""
    _, report = fit_design_model(trials[0], trials[2])
    assert report["servo"]["T_fin"] == pytest.approx(0.1, rel=0.02)
    assert report["servo"]["T_prop"] == pytest.approx(1.0, rel=0.02)
    assert report["servo"]["fin_rate_max"] == pytest.approx(np.radians(60), rel=0.02)


@pytest.mark.scenario
def test_the_mismatch_is_real_and_declared():
    """The design model is not the plant: its linearisation differs, and the analysis declares
    by how much and sizes the switching gains for it (eq. 3.12 r >= r_min per mode)."""
    design, plant = linearize_design()[0], linearize_plant()[0]
    A_d, B_d, A_p, B_p = (np.asarray(m) for m in (design.A, design.B, plant.A, plant.B))
    assert np.abs(A_p - A_d).max() > 0.1          # not a copy of the plant
    # the control effectiveness of the rudder and stern planes agrees within 25 %
    for row, col in ((5, 2), (4, 1)):
        assert B_d[row, col] == pytest.approx(B_p[row, col], rel=0.25)
    rep = sliding_mode_report()
    for name in ("dive", "steer"):
        m = rep["modes"][name]
        assert m["design_mismatch_A"] > 0.0 and m["design_mismatch_B"] > 0.0
        assert m["switching_gain_r"] >= m["switching_gain_min"]


@pytest.mark.scenario
def test_the_analysis_declares_the_mismatch_to_another_remus():
    """Checked against Hall and Anstee's REMUS (``coefficient_set`` = 2: 1.8 times the axial
    drag, a 7 % longer fin arm), the declared mismatch grows where those figures act, the
    surge (drag) and the fin modes (the arm), and eq. 3.12's sufficient bound then asks for more
    switching gain than the controller has, although it flies that REMUS (tests/test_docking.py).
    Prestero's unadjusted set differs in quadratic resistance, which vanishes from the
    linearisation at trim: only the roll mode sees it, through its added mass (K_pdot five times
    lower, the roll inertia 23 % lower), and the pitch and yaw that fail in flight look as they
    do on set 0."""
    from auvdock_plant.parameters import COEFFICIENT_SETS
    reps = {k: sliding_mode_report(plant=COEFFICIENT_SETS[k]) for k in (0, 1, 2)}
    m = {k: reps[k]["modes"] for k in reps}
    assert reps[0]["passed"]
    assert m[2]["surge"]["design_mismatch_A"] > 5 * m[0]["surge"]["design_mismatch_A"]
    for name in ("dive", "steer"):
        assert m[2][name]["design_mismatch_A"] > 2 * m[0][name]["design_mismatch_A"]
        assert m[2][name]["switching_gain_min"] > m[0][name]["switching_gain_min"]
    assert not reps[2]["passed"] and m[2]["surge"]["switching_gain_min"] > m[2]["surge"]["switching_gain_r"]
    for name in ("dive", "steer"):
        assert m[1][name]["design_mismatch_A"] == pytest.approx(m[0][name]["design_mismatch_A"], abs=0.005)
    assert m[1]["roll"]["design_mismatch_A"] > 5 * m[0]["roll"]["design_mismatch_A"]
