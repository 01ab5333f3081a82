"""The original's own numbers, for checking the port: run Fossen's remus100.py itself.

Not part of the test suite (the original is not a dependency).  To regenerate
``fossen_remus100_reference.json``, with a copy of PythonVehicleSimulator
(https://github.com/cybergalactic/PythonVehicleSimulator, commit c717e073):

    PYTHONPATH=<copy>/src python tests/vehicles/fossen_remus100_reference.py > \
        tests/vehicles/fossen_remus100_reference.json

It drives the original's ``remus100.dynamics`` and ``attitudeEuler`` in the
original's own loop (``lib/mainLoop.simulate``: nu by forward Euler, then eta
from the new nu), with the command histories below, at two sample times: the
difference between them bounds the original's own integration error.  The
original's units and signs are kept here (rpm; rudder positive nose to
starboard); the test maps them to AuvPlant's.
"""
from collections.abc import Callable
import json
import math

import numpy as np
from python_vehicle_simulator.lib.gnc import attitudeEuler
from python_vehicle_simulator.vehicles.remus100 import remus100

D2R = math.pi / 180.0
SAMPLE_TIMES = (0.001, 0.002)
SPEED_RPM = (600.0, 900.0, 1200.0, 1525.0)
TURNS = ((15.0, 1200.0), (15.0, 1525.0), (5.0, 1200.0))     # rudder [deg], propeller [rpm]
SPEED_DURATION = 60.0                                        # [s], from 1.5 m/s
TURN_DURATION, TURN_FIT = 90.0, 40.0                         # [s]: the circle is fitted to the last 40 s
MANOEUVRE_TIMES = (2.0, 5.0, 10.0, 15.0, 20.0)


def manoeuvre(t: float) -> tuple[float, float, float]:
    """Rudder 10 deg then -5 deg at 10 s; stern plane -5 deg then 3 deg at 6 s; 1200 rpm then 900 at 12 s."""
    rudder = (10.0 if t < 10.0 else -5.0) * D2R
    stern = (-5.0 if t < 6.0 else 3.0) * D2R
    return rudder, stern, 1200.0 if t < 12.0 else 900.0


def run(command: Callable[[float], tuple], duration: float, h: float, u0: float, rpm0: float) -> np.ndarray:
    """Rows [t, eta (6), nu (6), u_actual (3)] of the original's loop from straight flight at u0."""
    vehicle = remus100()
    eta, nu, actual = np.zeros(6), np.array([u0, 0, 0, 0, 0, 0], float), np.array([0.0, 0.0, rpm0])
    rows = []
    for i in range(int(round(duration / h)) + 1):
        t = i * h
        rows.append(np.r_[t, eta, nu, actual])
        nu, actual = vehicle.dynamics(eta, nu, actual, np.array(command(t), float), h)
        eta = attitudeEuler(eta, nu, h)
    return np.array(rows)


def circle_radius(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares circle through the points (x, y): (x - a)^2 + (y - b)^2 = R^2."""
    A = np.c_[2 * x, 2 * y, np.ones_like(x)]
    c, *_ = np.linalg.lstsq(A, x ** 2 + y ** 2, rcond=None)
    return math.sqrt(c[2] + c[0] ** 2 + c[1] ** 2)


def numbers(h: float) -> dict:
    """The steady speeds, turns and the manoeuvre's states of the original at sample time h."""
    speed = {f"{rpm:g}": float(run(lambda t, rpm=rpm: (0.0, 0.0, rpm), SPEED_DURATION, h, 1.5, rpm)[-1, 7])
             for rpm in SPEED_RPM}
    turns = []
    for deg, rpm in TURNS:
        d = run(lambda t, deg=deg, rpm=rpm: (deg * D2R, 0.0, rpm), TURN_DURATION, h, 2.0, rpm)
        tail = d[d[:, 0] > TURN_DURATION - TURN_FIT]
        turns.append({"rudder_deg": deg, "rpm": rpm, "radius_m": circle_radius(tail[:, 1], tail[:, 2]),
                      "u": float(d[-1, 7]), "r": float(d[-1, 12])})
    d = run(manoeuvre, 20.0, h, 2.0, 1200.0)
    states = {f"{t:g}": d[int(round(t / h)), 1:13].tolist() for t in MANOEUVRE_TIMES}
    return {"h": h, "speed_duration_s": SPEED_DURATION, "turn_duration_s": TURN_DURATION,
            "turn_fit_s": TURN_FIT, "steady_speed_mps": speed, "turns": turns, "manoeuvre_eta_nu": states}


if __name__ == "__main__":
    print(json.dumps({"source": "PythonVehicleSimulator c717e073, vehicles/remus100.py, run by "
                                "tests/vehicles/fossen_remus100_reference.py",
                      "runs": [numbers(h) for h in SAMPLE_TIMES]}, indent=1))
