"""The vehicle file: versioned data read back exactly, and refused by field when malformed."""
import copy
from dataclasses import replace
import json
import math

import pytest

from auvdock_fmu_base.vehicle_file import (
    REGRESSORS,
    VERSION,
    VehicleFile,
    VehicleFileError,
    read_vehicle_file,
    vehicle_from_json,
    vehicle_to_json,
    write_vehicle_file,
)
from auvdock_smc.design_model import SHIPPED_VEHICLE, load_design_model

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def shipped():
    """The shipped vehicle file's JSON object, as committed."""
    return json.loads(SHIPPED_VEHICLE.read_text())


def test_the_shipped_vehicle_file_is_read_and_is_the_design_model(shipped):
    vehicle = read_vehicle_file(SHIPPED_VEHICLE)
    assert isinstance(vehicle, VehicleFile) and vehicle.version == VERSION
    model = load_design_model()
    for dof, names in REGRESSORS.items():
        assert model.theta[dof] == tuple(shipped["coefficients"][dof][k] for k in names)
    assert model.servo.fin_max == vehicle.fin_max and model.servo.n_max == vehicle.n_max


def test_a_round_trip_is_exact(shipped, tmp_path):
    """Read, write, read: the same object, and the file written again is byte for byte the
    same (floats are written as their shortest repr, which reads back to the same double)."""
    vehicle = vehicle_from_json(shipped)
    first = write_vehicle_file(tmp_path / "a.json", vehicle)
    again = read_vehicle_file(first)
    assert again == vehicle
    assert vehicle_to_json(again) == shipped
    second = write_vehicle_file(tmp_path / "b.json", again)
    assert first.read_bytes() == second.read_bytes()


def _broken(shipped, path, value=None, delete=False):
    data = copy.deepcopy(shipped)
    *head, last = path
    node = data
    for key in head:
        node = node[key]
    if delete:
        del node[last]
    else:
        node[last] = value
    return data


@pytest.mark.parametrize("path,value,delete,field", [
    (("version",), VERSION + 1, False, "version"),
    (("version",), None, True, "version"),
    (("format",), "something-else", False, "format"),
    (("limits", "delta_r", "upper"), "30 deg", False, "limits.delta_r.upper"),
    (("limits", "delta_r", "upper"), -0.1, False, "limits.delta_r"),
    (("limits", "n"), None, True, "limits.n"),
    (("servo", "T_fin"), -1.0, False, "servo.T_fin"),
    (("servo", "T_fin"), None, True, "servo.T_fin"),
    (("fit", "q", "r2_held_out"), 1.5, False, "fit.q.r2_held_out"),
    (("fit", "q", "actuated"), 1, False, "fit.q.actuated"),
    (("coefficients", "r", "u2 d_r"), None, True, "coefficients.r.u2 d_r"),
    (("coefficients", "r", "d_r^3"), 0.1, False, "coefficients.r.d_r^3"),
    (("coefficients", "r", "u r"), "fast", False, "coefficients.r.u r"),
    (("speed_table", "points"), [], False, "speed_table.points"),
    (("speed_table", "points", 0, "u"), 99.0, False, "speed_table.points[0].u"),
    (("turning", "radius"), None, True, "turning.radius"),
    (("roll_authority", "present"), "yes", False, "roll_authority.present"),
    (("identification", "captive_tests"), 2.5, False, "identification.captive_tests"),
    (("source", "sha256"), 42, False, "source.sha256"),
    (("colour",), "yellow", False, "colour"),
])
def test_a_malformed_or_other_version_file_is_refused_naming_the_field(shipped, tmp_path, path, value,
                                                                        delete, field):
    target = tmp_path / "vehicle.json"
    target.write_text(json.dumps(_broken(shipped, path, value, delete)))
    with pytest.raises(VehicleFileError) as info:
        read_vehicle_file(target)
    assert info.value.field == field
    assert str(info.value).startswith(field + ":")


def test_non_finite_numbers_and_non_json_are_refused(shipped, tmp_path):
    target = tmp_path / "vehicle.json"
    target.write_text(json.dumps(_broken(shipped, ("servo", "T_fin"), math.nan)))     # written as NaN
    with pytest.raises(VehicleFileError, match="servo.T_fin") as info:
        read_vehicle_file(target)
    assert info.value.field == "servo.T_fin"
    target.write_text("{ not json")
    with pytest.raises(VehicleFileError, match="not JSON"):
        read_vehicle_file(target)
    with pytest.raises(VehicleFileError, match="cannot read"):
        read_vehicle_file(tmp_path / "missing.json")


def test_a_failed_write_leaves_the_old_file(shipped, tmp_path):
    """The writer refuses a non-finite number before it touches the file."""
    target = tmp_path / "vehicle.json"
    vehicle = vehicle_from_json(shipped)
    write_vehicle_file(target, vehicle)
    before = target.read_bytes()
    bad = replace(vehicle, servo=replace(vehicle.servo, T_fin=math.nan))
    with pytest.raises(ValueError):
        write_vehicle_file(target, bad)
    assert target.read_bytes() == before
