"""The ported REMUS 100 of Fossen's PythonVehicleSimulator flies as the original does.

The original's numbers (tests/vehicles/fossen_remus100_reference.json) were
produced by running PythonVehicleSimulator's own remus100.py in its own loop
(tests/vehicles/fossen_remus100_reference.py) at sample times of 1 and 2 ms;
the port is flown here through its FMU at AuvPlant's interface (rps, rudder
positive to port), 10 Hz communication, RK4 sub-steps of 0.02 s.
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from auvdock_fmu_base.signals import ACTUATOR_STATES, RIGID_BODY_STATES

from helpers import started

pytestmark = pytest.mark.fmu

REFERENCE = json.loads((Path(__file__).parent / "vehicles" / "fossen_remus100_reference.json").read_text())
FINE, COARSE = REFERENCE["runs"]          # the original at 1 ms and at 2 ms
STATES = RIGID_BODY_STATES + ACTUATOR_STATES
COMMANDS = ("n_cmd", "delta_r_cmd", "delta_sp_cmd", "delta_ss_cmd")
H = 0.1


def fly(fmu, command, duration, u0, n0):
    """Rows [t, states...] of the FMU flown from straight flight at u0 [m/s], n0 [rps]."""
    inst = started(fmu, "fossen", {"u_0": u0, "n_0": n0})
    get = inst.getter(list(STATES))
    rows = []
    try:
        steps = int(round(duration / H))
        for k in range(steps + 1):
            t = k * H
            rows.append([t, *get(t)])
            if k < steps:
                inst.set_values(dict(zip(COMMANDS, command(t))), t)
                inst.call("fmi2DoStep", t, inst.fmu.doStep, currentCommunicationPoint=t,
                          communicationStepSize=H)
    finally:
        inst.close()
    return np.array(rows)


def circle_radius(x, y):
    """Least-squares circle through (x, y), as the reference driver fits it."""
    A = np.c_[2 * x, 2 * y, np.ones_like(x)]
    c, *_ = np.linalg.lstsq(A, x ** 2 + y ** 2, rcond=None)
    return math.sqrt(c[2] + c[0] ** 2 + c[1] ** 2)


def within_originals_error(ours, fine, coarse, floor):
    """|ours - (2 fine - coarse)| < max(|fine - coarse|, floor), elementwise.

    The original is forward Euler, first order: its error at the 1 ms sample time is about its
    difference from the 2 ms run, and 2 x (1 ms) - (2 ms) (Richardson) removes it.  The port
    must lie within that error of the extrapolated original; ``floor`` covers the states the two
    runs happen to agree on to rounding.
    """
    ours, fine, coarse = (np.asarray(a, float) for a in (ours, fine, coarse))
    return np.abs(ours - (2.0 * fine - coarse)) < np.maximum(np.abs(fine - coarse), floor)


@pytest.mark.parametrize("rpm", ["1200", "600", "900", "1525"])
def test_steady_speed_at_each_rpm_is_the_originals(fossen_remus100, rpm):
    """From 1.5 m/s at a fixed rpm for as long as the original ran (60 s): the surge within
    the original's own integration error (the 1 and 2 ms runs differ by 1e-13 to 1e-9 m/s by
    then; floor 1e-7 m/s).  A 1 % slip in a drag or thrust coefficient of the port would move
    it by about 5e-3 m/s."""
    n = float(rpm) / 60.0
    res = fly(fossen_remus100, lambda t: (n, 0.0, 0.0, 0.0), FINE["speed_duration_s"], 1.5, n)
    assert within_originals_error(res[-1, 1], FINE["steady_speed_mps"][rpm], COARSE["steady_speed_mps"][rpm],
                                  1e-7)


@pytest.mark.parametrize("turn", [0, 1, 2])
def test_turning_radius_is_the_originals(fossen_remus100, turn):
    """A fixed rudder from 2 m/s, the circle fitted to the last 40 s of 90 s as the original's
    was: the radius, the surge and the yaw rate within the original's own integration error
    (floors 1 mm, 1e-7 m/s and 1e-7 rad/s; a 1 % slip in the rudder lift would change the
    radius by some 20 cm).  The original's positive rudder turns to starboard, ours to port."""
    ref, coarse = FINE["turns"][turn], COARSE["turns"][turn]
    n, rudder = ref["rpm"] / 60.0, -math.radians(ref["rudder_deg"])
    duration = FINE["turn_duration_s"]
    res = fly(fossen_remus100, lambda t: (n, rudder, 0.0, 0.0), duration, 2.0, n)
    tail = res[res[:, 0] > duration - FINE["turn_fit_s"]]
    assert within_originals_error(circle_radius(tail[:, 7], tail[:, 8]), ref["radius_m"], coarse["radius_m"],
                                  1e-3)
    assert within_originals_error(res[-1, 1], ref["u"], coarse["u"], 1e-7)
    assert within_originals_error(res[-1, 6], ref["r"], coarse["r"], 1e-7)


def test_a_manoeuvre_follows_the_original_state_by_state(fossen_remus100):
    """Rudder, stern-plane and propeller steps over 20 s: every state (eta, nu) at 2, 5, 10, 15
    and 20 s within the original's own integration error (up to 0.7 mm in position; floor
    1e-6).  The port, RK4, lands within 3e-7 of the extrapolated original."""
    d2r = math.pi / 180.0

    def command(t):
        stern = (-5.0 if t < 6.0 else 3.0) * d2r
        return (20.0 if t < 12.0 else 15.0, -(10.0 if t < 10.0 else -5.0) * d2r, stern, stern)
    res = fly(fossen_remus100, command, 20.0, 2.0, 20.0)
    for t, fine in FINE["manoeuvre_eta_nu"].items():
        row = res[int(round(float(t) / H))]
        ours = np.r_[row[7:13], row[1:7]]               # the original's order: eta, then nu
        ok = within_originals_error(ours, fine, COARSE["manoeuvre_eta_nu"][t], 1e-6)
        assert ok.all(), (t, ours)


def test_one_stern_plane_has_no_roll_authority(fossen_remus100):
    """A differential stern-plane command moves both halves to its mean (zero) and rolls
    nothing: the roll rate stays what the propeller's torque alone gives (within 1e-9 rad/s of
    the run without the differential), and both halves report one position."""
    def run(diff):
        return fly(fossen_remus100, lambda t: (20.0, 0.0, diff, -diff), 5.0, 2.0, 20.0)
    plain, split = run(0.0), run(math.radians(10.0))
    assert np.abs(split[:, 15] - split[:, 16]).max() == 0.0
    assert np.abs(split[:, 15]).max() < 1e-12
    assert np.abs(split[:, 4] - plain[:, 4]).max() < 1e-9
