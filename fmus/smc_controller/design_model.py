# design_model.py - the autopilot's own model of its vehicle: identified accelerations, no plant code
"""The SMC's design model: body accelerations linear in identified coefficients.

A vehicle's autopilot does not carry the simulator's hydrodynamics; it carries
a model fitted to trials.  This one is the classical manoeuvring-model form
(Abkowitz 1964; Fossen 2021, sec. 6.4): per degree of freedom,

    nu_r_dot[i] = sum_k theta[i, k] * phi[i, k](nu_r, Theta, actuators)

with nu_r = nu - [R^T v_c; 0] the velocity through the water and phi the
regressors of :data:`REGRESSORS`: the lift terms u v, u w, u q, u r (hull and
fins together), the fin terms u^2 delta, the quadratic drag, the Coriolis
products, the restoring terms, the linear damping, and the propeller's n|n|
and n u (the model form is :mod:`auvdock_fmu_base.vehicle_file`'s).  The
inertia (rigid body plus added mass) is folded into theta, which is why the
model is written for the accelerations and not the forces.  The coefficients,
the servos and the actuator limits come from a vehicle file, written by
``auvdock identify`` from trials of the plant FMU (``auvdock.identification``);
the controller ships ``vehicle.json`` beside this module, AuvPlant's.

What this model leaves out, by its structure, and so the SMC's switching
term and its model-error estimator must take up:

* fin stall (the lift is linear in the deflection);
* linear damping that fades with speed (the plant's, negligible above 1 m/s);
* the exact rotation of the added-mass Coriolis terms in a current;
* the water's acceleration: a hull of about neutral buoyancy in a long wave
  is carried with the water (the added mass and the Froude-Krylov force
  cancel to first order), so the model takes nu_dot = nu_r_dot + d/dt(R^T v_c).

The servos are first-order lags with rate limits, with the time constants
identified in the same run.
"""
from collections.abc import Sequence
from dataclasses import dataclass, field
import math
import os
from pathlib import Path
from typing import Optional, Union

import numpy as np
from scipy.optimize import brentq, least_squares

from auvdock_fmu_base.integration import integrate_fixed
from auvdock_fmu_base.kinematics import rotation_zyx_rows
from auvdock_fmu_base.vehicle_file import (
    DOFS,
    FEATURES,
    REGRESSORS,
    VehicleFile,
    VehicleFileError,
    read_vehicle_file,
)

__all__ = ["FEATURES", "REGRESSORS", "REGRESSOR_COLUMNS", "DOFS", "ServoModel", "DesignModel", "DesignTrim",
           "features", "SHIPPED_VEHICLE", "design_model_from_vehicle", "load_design_model"]

# the vehicle file the controller ships: AuvPlant's, identified through its FMU
SHIPPED_VEHICLE = Path(__file__).with_name("vehicle.json")

_F = {name: k for k, name in enumerate(FEATURES)}
REGRESSOR_COLUMNS = {dof: np.array([_F[k] for k in names]) for dof, names in REGRESSORS.items()}


def features(nu_r: Sequence[float], phi: float, theta: float, act: Sequence[float]) -> np.ndarray:
    """All regressors of :data:`FEATURES` at one state, as an array.

    Parameters
    ----------
    nu_r : sequence of 6 floats   velocity through the water [m/s, rad/s, body]
    phi, theta : float            roll and pitch [rad]
    act : sequence of 4 floats    actuators [n rps, delta_r, delta_sp, delta_ss rad]
    """
    u, v, w, p, q, r = nu_r
    n, d_r, d_sp, d_ss = act
    u2 = u * u
    sth, cth, sphi, cphi = math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)
    return np.array((u * abs(u), n * abs(n), max(n, 0.0) * u, v * r, w * q, u2 * d_r * d_r,
                     u2 * (d_sp * d_sp + d_ss * d_ss), sth,
                     u * v, u * r, u2 * d_r, v * abs(v), r * abs(r), u * p, cth * sphi,
                     u * w, u * q, u2 * (d_sp + d_ss), w * abs(w), q * abs(q), cth * cphi,
                     p, p * abs(p), u2 * (d_sp - d_ss), p * r, p * q, v * p, w * p, q * r,
                     u, v, w, q, r, abs(v) * r, abs(w) * q))


@dataclass(frozen=True)
class ServoModel:
    """First-order lag with a rate limit per actuator: x_dot = clip((sat(x_cmd) - x)/T, +-rate)."""

    T_prop: float            # propeller lag [s]
    T_fin: float             # fin lag [s]
    prop_rate_max: float     # [rps/s]
    fin_rate_max: float      # [rad/s]
    n_max: float = 20.0      # paper sec. 5 [rps]
    fin_max: float = math.radians(30.0)

    def rates(self, cmd, act):
        """Rates of [n, delta_r, delta_sp, delta_ss] under the command ``cmd``."""
        def rate(c, a, limit, T, rate_max):
            return min(max((min(max(c, -limit), limit) - a) / T, -rate_max), rate_max)
        fin = (self.fin_max, self.T_fin, self.fin_rate_max)
        return np.array((rate(cmd[0], act[0], self.n_max, self.T_prop, self.prop_rate_max),
                         rate(cmd[1], act[1], *fin), rate(cmd[2], act[2], *fin),
                         rate(cmd[3], act[3], *fin)))

    def advance(self, cmd, act, h, sub_step=0.05):
        """The actuators h seconds on, holding ``cmd`` (RK4 sub-steps)."""
        return integrate_fixed(lambda t, a: self.rates(cmd, a), 0.0, np.asarray(act, float), h,
                               sub_step)


@dataclass(frozen=True)
class DesignTrim:
    """Straight, level flight of the design model (SI, rad, rps)."""

    n: float
    u: float
    v: float
    w: float
    phi: float
    theta: float
    delta_r: float
    delta_s: float          # each stern-plane half [rad]

    def state(self, X=0.0, Y=0.0, Z=0.0, psi=0.0):
        """[nu, eta, actuators] (16) at this trim, placed at (X, Y, Z, psi)."""
        return np.array([self.u, self.v, self.w, 0.0, 0.0, 0.0, X, Y, Z, self.phi, self.theta,
                         psi, self.n, self.delta_r, self.delta_s, self.delta_s])


@dataclass(frozen=True)
class DesignModel:
    """The identified accelerations and servos.

    Parameters
    ----------
    theta : dict
        dof -> coefficients, in the order of ``REGRESSORS[dof]``.
    servo : ServoModel
    source : str
        Where the coefficients came from (the identification run).
    """

    theta: dict
    servo: ServoModel
    source: str = ""
    _rows: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        for dof in DOFS:
            if len(self.theta[dof]) != len(REGRESSORS[dof]):
                raise ValueError(f"design model: {len(self.theta[dof])} coefficients for "
                                 f"{dof}, {len(REGRESSORS[dof])} regressors")
        object.__setattr__(self, "_rows", tuple(np.asarray(self.theta[d], float) for d in DOFS))

    def relative_accelerations(self, nu_r, phi, theta, act):
        """nu_r_dot [m/s^2, rad/s^2, body] of the manoeuvring model."""
        f = features(nu_r, phi, theta, act)
        return np.array([row @ f[REGRESSOR_COLUMNS[d]] for row, d in zip(self._rows, DOFS)])

    def accelerations(self, nu, eta, act, current=(0.0, 0.0, 0.0), current_rate=(0.0, 0.0, 0.0)):
        """nu_dot [m/s^2, rad/s^2, body] at the measured state, in a current.

        The hull is carried with the water: nu_dot = nu_r_dot + d/dt(R^T v_c),
        d/dt(R^T v_c) = R^T v_c_dot - omega x R^T v_c.
        """
        R = rotation_zyx_rows(eta[3], eta[4], eta[5])
        Rt = np.array(R).T
        v_c = Rt @ np.asarray(current, float)
        a_c = Rt @ np.asarray(current_rate, float)
        nu = np.asarray(nu, float)
        nu_r = np.r_[nu[0:3] - v_c, nu[3:6]]
        carried = a_c - np.cross(nu[3:6], v_c)
        return self.relative_accelerations(nu_r, eta[3], eta[4], act) + np.r_[carried, 0.0, 0.0, 0.0]

    def rigid_body_rates(self, x, act):
        """[nu_dot, eta_dot] (12) in still water, the actuators held at ``act`` (for linearising)."""
        nu, eta = x[0:6], x[6:12]
        R = np.array(rotation_zyx_rows(eta[3], eta[4], eta[5]))
        phi, theta = eta[3], eta[4]
        p, q, r = nu[3:6]
        sphi, cphi, tth, cth = math.sin(phi), math.cos(phi), math.tan(theta), math.cos(theta)
        return np.r_[self.relative_accelerations(nu, phi, theta, act), R @ nu[0:3],
                     p + (sphi * q + cphi * r) * tth, cphi * q - sphi * r, (sphi * q + cphi * r) / cth]

    # the propeller's part of the surge acceleration: a n|n| + b n u (forward)
    def thrust_acceleration(self, n, u_r):
        """The surge acceleration the propeller gives at n [rps], through-water surge u_r [m/s]."""
        a, b = self._prop
        return a * n * abs(n) + b * max(n, 0.0) * u_r

    def propeller_speed_for_acceleration(self, acc, u_r):
        """Inverse of :meth:`thrust_acceleration`: the n [rps] that gives ``acc``."""
        a, b = self._prop
        bu = b * u_r
        disc = bu * bu + 4.0 * a * acc
        if disc >= 0.0 and (acc > 0.0 or bu < 0.0):
            return (-bu + math.sqrt(disc)) / (2.0 * a)
        return -math.sqrt(max(-acc, 0.0) / a)

    @property
    def _prop(self):
        names = REGRESSORS["u"]
        th = self.theta["u"]
        return th[names.index("n|n|")], th[names.index("n+ u")]

    def trim_straight_level(self, n, u_guess=2.0):
        """Straight level flight at propeller speed n: nu_r_dot = 0 and no climb.

        Unknowns u, v, w, phi, theta, delta_s (each half), delta_r.
        """
        def residual(z):
            u, v, w, phi, theta, ds, dr = z
            x = np.array([u, v, w, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, phi, theta, 0.0])
            xd = self.rigid_body_rates(x, (n, dr, ds, ds))
            return np.r_[xd[0:6], xd[8]]
        sol = least_squares(residual, [u_guess, 0, 0, 0, 0, 0, 0], xtol=1e-14, ftol=1e-14,
                            gtol=1e-14)
        u, v, w, phi, theta, ds, dr = sol.x
        return DesignTrim(n, u, v, w, phi, theta, dr, ds)

    def trim_at_speed(self, u):
        """Straight level trim at surge speed u [m/s] (the propeller speed solved for too)."""
        n = brentq(lambda n: self.trim_straight_level(n, u).u - u, 1.0, 2.0 * self.servo.n_max,
                   xtol=1e-10)
        return self.trim_straight_level(n, u)


def design_model_from_vehicle(vehicle: VehicleFile) -> "DesignModel":
    """The design model of a :class:`~auvdock_fmu_base.vehicle_file.VehicleFile`: its
    coefficients, its servos, and its fin and propeller limits."""
    s = vehicle.servo
    servo = ServoModel(T_prop=s.T_prop, T_fin=s.T_fin, prop_rate_max=s.prop_rate_max,
                       fin_rate_max=s.fin_rate_max, n_max=vehicle.n_max, fin_max=vehicle.fin_max)
    src = vehicle.source
    return DesignModel({d: vehicle.theta(d) for d in DOFS}, servo,
                       f"{src.file} ({src.model_name}, sha256 {src.sha256[:12]})")


def _read_shipped():
    try:
        return read_vehicle_file(SHIPPED_VEHICLE), None
    except VehicleFileError as exc:
        return None, exc


# Read once, when this module is imported: a process imports it once, from the resources
# folder of the first FMU instance, and that folder may be gone (a campaign worker's
# extracted FMU) when a later instance sets up its controller.
_SHIPPED, _SHIPPED_ERROR = _read_shipped()


def load_design_model(path: Optional[Union[str, os.PathLike]] = None) -> DesignModel:
    """The design model of the vehicle file at ``path`` (default :data:`SHIPPED_VEHICLE`, as read
    when this module was imported).

    Raises
    ------
    auvdock_fmu_base.vehicle_file.VehicleFileError
        For a malformed file, naming the field.
    """
    if path is not None:
        return design_model_from_vehicle(read_vehicle_file(path))
    if _SHIPPED_ERROR is not None:
        raise _SHIPPED_ERROR
    return design_model_from_vehicle(_SHIPPED)
