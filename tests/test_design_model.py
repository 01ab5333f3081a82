"""The controller's own design model: identified from the plant FMU, shipped without plant code."""
import zipfile

import numpy as np
import pytest

from auvdock.analysis import linearize_design, linearize_plant, sliding_mode_report
from auvdock.identification import fit_design_model, prediction_r2, run_identification, servo_model
from auvdock_fmu_base.vehicle_file import read_vehicle_file
from auvdock_smc.design_model import DOFS, SHIPPED_VEHICLE, load_design_model


@pytest.fixture(scope="module")
def run(built):
    """The documented identification of the shipped plant (seed 1, held out seed 2), flown."""
    return run_identification(built["AuvPlant"])


@pytest.mark.fmu
def test_controller_fmu_carries_no_plant_code(built):
    names = zipfile.ZipFile(built["SmcController"]).namelist()
    ours = [n for n in names if n.startswith("resources/auvdock")]
    assert ours, "the controller's own packages are bundled"
    assert "resources/auvdock_smc/vehicle.json" in names      # its design model, as data
    assert not [n for n in names if "auvdock_plant" in n]
    # and its modules import nothing of the plant
    for n in ours:
        if n.endswith(".py"):
            assert b"auvdock_plant" not in zipfile.ZipFile(built["SmcController"]).read(n), n


@pytest.mark.fmu
def test_identification_is_repeatable(run):
    """Re-running the documented identification on a fresh build of AuvPlant gives the shipped
    vehicle file: its coefficients to rounding (the plant is deterministic), the same servos,
    limits and speed table."""
    shipped = read_vehicle_file(SHIPPED_VEHICLE)
    model = load_design_model()
    for dof in DOFS:
        np.testing.assert_allclose(run.model.theta[dof], model.theta[dof], rtol=1e-9, atol=1e-12)
    assert run.model.servo == model.servo
    assert run.vehicle.limits == shipped.limits and run.vehicle.speed_table == shipped.speed_table


@pytest.mark.fmu
def test_design_model_predicts_a_programme_it_was_not_fitted_on(run):
    """R^2 of the body accelerations on the held-out programme: >= 0.95 in every DOF (pitch is
    the weakest, the fins' stall being outside the model; measured 0.979)."""
    r2 = prediction_r2(load_design_model(), run.held_out)
    assert min(r2.values()) > 0.95, r2
    assert r2["u"] > 0.99 and r2["v"] > 0.99


@pytest.mark.fmu
def test_trials_alone_leave_the_pitch_damping_undetermined(run):
    """Why the captive tests: fitted on the free-running programme alone, the pitch damping
    dq_dot/dq at trim is off the plant's by more than 50 % (the depth loop ties the stern
    planes to q); with them, the pitch and yaw damping are within 25 %."""
    plant_A = np.asarray(linearize_plant()[0].A)
    alone, _ = fit_design_model(run.programme, servo_model(run.envelope))
    A = {k: np.asarray(linearize_design(m)[0].A) for k, m in (("alone", alone), ("both", run.model))}
    assert abs(A["alone"][4, 4] / plant_A[4, 4] - 1) > 0.5
    for i in (4, 5):
        assert abs(A["both"][i, i] / plant_A[i, i] - 1) < 0.25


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
    surge (drag) and the fin modes (the arm, in A or in B), and eq. 3.12's sufficient bound then asks for more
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
    def declared(k, name):           # the arm acts on the fin terms of A (N_r) and of B (N_delta)
        return max(m[k][name]["design_mismatch_A"], m[k][name]["design_mismatch_B"])
    for name in ("dive", "steer"):
        # a 7 % longer arm moves the fin terms by 7-15 %, on a mismatch of 4-7 % to set 0: the
        # declared mismatch grows (by 1.4 to 2.1 times), and with it the gain eq. 3.12 asks for
        assert declared(2, name) > 1.2 * declared(0, name)
        assert m[2][name]["switching_gain_min"] > m[0][name]["switching_gain_min"]
    assert not reps[2]["passed"] and m[2]["surge"]["switching_gain_min"] > m[2]["surge"]["switching_gain_r"]
    for name in ("dive", "steer"):
        assert m[1][name]["design_mismatch_A"] == pytest.approx(m[0][name]["design_mismatch_A"], abs=0.005)
    assert m[1]["roll"]["design_mismatch_A"] > 5 * m[0]["roll"]["design_mismatch_A"]
