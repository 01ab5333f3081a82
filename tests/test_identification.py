"""Identification through a plant FMU's interface: its envelope, its refusals, its vehicle file.

The fast vehicle is AuvPlant itself, as shipped and as the variant with fins at +-15 deg, one
stern plane and a 25 rps propeller (start values ``fin_max``, ``split_stern_plane``,
``n_max``): the envelope trials take about 5 s of wall time on either.
"""
import math

import pytest
from vehicles import VEHICLES

from auvdock.identification import (
    PlantInterfaceError,
    TrialDiverged,
    TrialSettings,
    check_plant,
    identify_envelope,
)
from auvdock_fmu_base.vehicle_file import ACTUATORS

pytestmark = pytest.mark.fmu


@pytest.fixture(scope="module")
def envelopes(built):
    """The envelope of the shipped plant and of the limited variant."""
    return {name: identify_envelope(check_plant(built["AuvPlant"], VEHICLES[name].parameters))
            for name in ("auvplant", "limited")}


@pytest.mark.parametrize("name", ["auvplant", "limited"])
def test_identified_limits_are_within_half_a_degree_of_the_truth(envelopes, name):
    """Each fin's limit, both ways, within 0.5 deg, and the propeller's within 0.01 rps (the
    positions settle on the limit exactly; the extrapolation of the approach lands within
    1e-12 of it here), from the logged positions against commands far past them."""
    env, truth = envelopes[name], VEHICLES[name].truth
    for fin in ACTUATORS[1:]:
        lim = env.limits[fin]
        assert lim.found == "identified"
        assert math.degrees(lim.upper) == pytest.approx(math.degrees(truth.fin_max), abs=0.5)
        assert math.degrees(lim.lower) == pytest.approx(-math.degrees(truth.fin_max), abs=0.5)
    assert env.limits["n"].upper == pytest.approx(truth.n_max, abs=0.01)
    assert env.limits["n"].lower == pytest.approx(-truth.n_max, abs=0.01)


@pytest.mark.parametrize("name", ["auvplant", "limited"])
def test_servo_lags_and_rates_are_identified(envelopes, name):
    """The lags within 1 % of the plant's (0.1 s and 1 s), its rate limits (60 deg/s, 20 rps/s)
    within 1 %: the exact first-order update fitted where the servos are the lag alone."""
    s, truth = envelopes[name].servo, VEHICLES[name].truth
    assert s.T_fin == pytest.approx(truth.T_fin, rel=0.01)
    assert s.T_prop == pytest.approx(truth.T_prop, rel=0.01)
    assert s.fin_rate_max == pytest.approx(math.radians(60.0), rel=0.01)
    assert s.prop_rate_max == pytest.approx(20.0, rel=0.01)


def test_roll_authority_is_detected_where_the_stern_planes_split(envelopes):
    """The split planes roll the vehicle: the differential effectiveness is significant (|t|
    in the hundreds, the threshold 5); on one plane the halves never split, and nothing is
    claimed."""
    present, absent = envelopes["auvplant"].roll_authority, envelopes["limited"].roll_authority
    assert present.present and present.t_statistic > 10 * present.threshold
    assert present.effectiveness > 0.0            # d_sp > d_ss rolls to starboard
    assert present.differential > 10 * present.min_differential
    assert not absent.present and absent.differential < 1e-9 and absent.effectiveness == 0.0


def test_the_speed_table_and_the_turn_are_measured(envelopes):
    """Steady speeds rise with rps over the propeller's range (AuvPlant: 2.66 m/s at 20 rps,
    its trim, to 0.5 %); the turn at the fin limit is the tightest, the 15 deg fins' wider."""
    full, limited = envelopes["auvplant"], envelopes["limited"]
    us = [p.u for p in full.speed_table.points]
    assert us == sorted(us) and full.speed_table.points[-1].n == pytest.approx(20.0, abs=1e-3)
    assert us[-1] == pytest.approx(2.663, rel=0.005)
    assert full.turning.radius < limited.turning.radius
    assert 4.0 < full.turning.radius < 7.0


def test_a_plant_without_a_needed_variable_is_refused_naming_it(toy_fmus):
    with pytest.raises(PlantInterfaceError, match="n_cmd") as info:
        check_plant(toy_fmus["ToyClock"])
    assert info.value.variable == "n_cmd"


def test_a_start_value_the_plant_does_not_have_is_refused(built):
    with pytest.raises(PlantInterfaceError, match="'rudder_size'"):
        check_plant(built["AuvPlant"], {"rudder_size": 2.0})


def test_a_trial_that_leaves_its_box_is_refused_naming_trial_and_time(built):
    """Prestero's unadjusted hull cannot be held level at 8 rps (its stern planes stall at the
    trim it needs): a speed table of that level alone runs away in pitch, and the
    identification stops there, naming the trial and the time."""
    plant = check_plant(built["AuvPlant"], {"coefficient_set": 1})
    with pytest.raises(TrialDiverged) as info:
        identify_envelope(plant, TrialSettings(speed_fractions=(0.4,)))
    exc = info.value
    assert exc.trial == "speed-table" and 0.0 < exc.time < 60.0
    assert "pitch" in exc.what and f"t = {exc.time:.2f} s" in str(exc)


def test_the_command_line_writes_the_vehicle_file_or_nothing(built, toy_fmus, tmp_path):
    """A plant FMU without the commands: exit 2, one line naming the variable, no file."""
    from auvdock.cli import main
    out = tmp_path / "vehicle.json"
    assert main(["identify", "--plant", str(toy_fmus["ToyClock"]), "--out", str(out)]) == 2
    assert not out.exists()
    with pytest.raises(SystemExit) as info:                        # not plant.VAR: argparse refuses
        main(["identify", "--plant", str(built["AuvPlant"]), "--out", str(out), "--set", "coefficient_set=1"])
    assert info.value.code == 2 and not out.exists()
    assert main(["identify", "--plant", str(built["AuvPlant"]), "--out", str(out),
                 "--set", "launcher.depth=1"]) == 2 and not out.exists()
