"""The station's capture judge in the Launcher FMU, against hand-made vehicle tracks (fmpy).

Each track is a straight run of the vehicle at constant body velocity, fed to
the FMU's vehicle-state inputs step by step.  On a straight track the nose's
crossing of a plane is found exactly by linear interpolation, so miss, angle,
speed and time are checked against the closed form to rounding error.
"""
import math

import numpy as np
import pytest

from auvdock.exceptions import CosimError
from auvdock_fmu_base.vehicle import NOSE_OFFSET

from helpers import started

pytestmark = pytest.mark.fmu

NOSE = NOSE_OFFSET
H = 0.1
OUT = ("captured", "capture_time", "nose_miss", "hull_angle", "closing_speed", "capture_status",
       "capture_attempts")
# the default station: the cone's half-angle is the largest hull angle taken
HALF_ANGLE = math.atan((0.5 - 0.125) / 1.0)


def fly(built, track, stop=8.0, **launcher):
    """Step the Launcher FMU with the vehicle state ``track(t)`` -> (pose, body velocity); outputs at the
    end."""
    params = {"launcher_X0": 10.0, "launcher_Z0": 10.0, "heave_amplitude": 0.0, **launcher}
    inst = started(built["Launcher"], "launcher", params)
    get = inst.getter(OUT)
    names = ("X", "Y", "Z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
    try:
        for k in range(int(round(stop / H))):
            t = k * H
            pose, vel = track(t)
            inst.set_values(dict(zip(names, (*pose, *vel))), t)
            inst.call("fmi2DoStep", t, inst.fmu.doStep, currentCommunicationPoint=t,
                      communicationStepSize=H)
        return dict(zip(OUT, get(stop)))
    finally:
        inst.close()


def straight(y0=0.0, z0=10.0, psi=0.0, speed=2.0, x0=0.0):
    """A straight run along the heading psi, the body origin at (x0, y0, z0) at t = 0."""
    def track(t):
        return ((x0 + speed * t * math.cos(psi), y0 + speed * t * math.sin(psi), z0, 0.0, 0.0, psi),
                (speed, 0.0, 0.0, 0.0, 0.0, 0.0))
    return track


def test_validates_with_the_judge(built):
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(built["Launcher"])) == []


def test_inside_the_mouth_is_captured_with_the_exact_miss(built):
    out = fly(built, straight(y0=0.03, z0=10.02))
    assert out["captured"] == 1 and out["capture_status"] == 1 and out["capture_attempts"] == 1
    assert out["nose_miss"] == pytest.approx(math.hypot(0.03, 0.02), abs=1e-9)
    assert out["hull_angle"] == pytest.approx(0.0, abs=1e-9)
    assert out["closing_speed"] == pytest.approx(2.0, abs=1e-9)
    # the nose (NOSE_OFFSET ahead of the origin) reaches the plane 10 m out at 2 m/s
    assert out["capture_time"] == pytest.approx((10.0 - NOSE) / 2.0, abs=1e-9)


def test_outside_the_mouth_is_refused(built):
    out = fly(built, straight(y0=0.55))
    assert out["captured"] == 0 and out["capture_status"] == 2 and out["capture_attempts"] == 1
    assert out["capture_time"] == -1.0 and out["nose_miss"] == -1.0


def test_a_pass_far_off_the_axis_is_not_an_attempt(built):
    out = fly(built, straight(y0=5.0))
    assert out["captured"] == 0 and out["capture_status"] == 0 and out["capture_attempts"] == 0


@pytest.mark.parametrize("deg, expect", [(HALF_ANGLE * 180 / math.pi - 1.0, 1),
                                         (HALF_ANGLE * 180 / math.pi + 1.0, 3)])
def test_hull_angle_at_entry(built, deg, expect):
    """Aimed to cross the docking plane on the axis, 1 deg either side of the cone's half-angle."""
    psi = math.radians(deg)
    # the nose passes through the docking point: start it 9 m back along the heading
    nose0 = np.array([10.0, 0.0]) - 9.0 * np.array([math.cos(psi), math.sin(psi)])
    x0, y0 = nose0 - NOSE * np.array([math.cos(psi), math.sin(psi)])
    out = fly(built, straight(x0=x0, y0=y0, psi=psi))
    assert out["capture_status"] == expect and out["captured"] == (expect == 1)
    assert out["hull_angle"] == pytest.approx(psi, abs=1e-9)
    assert out["nose_miss"] == pytest.approx(0.0, abs=1e-9)
    assert out["closing_speed"] == pytest.approx(2.0 * math.cos(psi), abs=1e-9)


@pytest.mark.parametrize("speed, expect", [(2.4, 1), (2.6, 4)])
def test_closing_speed_at_entry(built, speed, expect):
    out = fly(built, straight(speed=speed))
    assert out["capture_status"] == expect and out["closing_speed"] == pytest.approx(speed, abs=1e-9)


def test_miss_and_speed_are_relative_to_the_moving_heaving_cage(built):
    """The vehicle holds 4 cm beside a cage drifting 0.2 m/s east and heaving 0.25 m at 7 s."""
    A, w, vy = 0.25, 2 * math.pi / 7.0, 0.2

    def track(t):   # level, heading north, so body axes are NED axes
        return ((2.0 * t, vy * t + 0.04, 10.0 + A * math.sin(w * t), 0.0, 0.0, 0.0),
                (2.0, vy, A * w * math.cos(w * t), 0.0, 0.0, 0.0))
    out = fly(built, track, heave_amplitude=A, drift_vy=vy)
    assert out["captured"] == 1
    # linear interpolation between 0.1 s samples of a 7 s sinusoid: below 1e-3 m
    assert out["nose_miss"] == pytest.approx(0.04, abs=1e-3)
    assert out["closing_speed"] == pytest.approx(2.0, abs=1e-9)


def test_impossible_station_is_an_error_not_a_crash(built):
    with pytest.raises(CosimError) as err:
        fly(built, straight(), stop=0.2, throat_radius=0.6)
    assert err.value.status in ("DISCARD", "ERROR")
    assert any("throat_radius" in m for m in err.value.messages)
