# trim.py - steady straight-and-level flight of the plant
"""Trim: the actuator positions and attitude that hold straight, level flight."""
from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy.optimize import least_squares

from .dynamics import KinematicSingularity, PlantModel, state_derivative

__all__ = ["TrimPoint", "trim_straight_level", "trim_at_speed"]


@dataclass(frozen=True)
class TrimPoint:
    """A steady, straight, level flight condition (SI units, rad, rps)."""

    n: float            # propeller speed [rps]
    u: float            # surge [m/s]
    v: float            # sway [m/s]
    w: float            # heave [m/s]
    phi: float          # roll [rad]
    theta: float        # pitch [rad]
    delta_r: float      # rudder [rad]
    delta_s: float      # each stern-plane half [rad] (the paper's delta_s is twice this)
    residual: float     # norm of x_dot at the solution

    def state(self, X=0.0, Y=0.0, Z=0.0, psi=0.0):
        """The 16-element plant state at this trim, placed at (X, Y, Z, psi)."""
        return np.array([self.u, self.v, self.w, 0.0, 0.0, 0.0, X, Y, Z, self.phi,
                         self.theta, psi, self.n, self.delta_r, self.delta_s,
                         self.delta_s])


def trim_straight_level(n: float, model: Optional[PlantModel] = None, *, u_guess: float = 2.0) -> TrimPoint:
    """Solve x_dot = 0 with p = q = r = 0 and no climb, for propeller speed n [rps].

    Unknowns [u, v, w, phi, theta, delta_s, delta_r]; equations nu_dot = 0
    (6) and Z_dot = 0 (1).  The roll moment of the propeller torque is held by
    the metacentric righting moment, as on REMUS (Prestero's -5.3 deg offset);
    the stern-plane halves are kept equal (no differential).
    """
    model = PlantModel.from_parameters() if model is None else model
    u_in = np.zeros(7)
    u_in[0] = n

    def residual(z):
        u, v, w, phi, theta, ds, dr = z
        x = np.array([u, v, w, 0, 0, 0, 0, 0, 0, phi, theta, 0, n, dr, ds, ds])
        u_in[1:4] = (dr, ds, ds)
        try:
            xd = state_derivative(0.0, x, u_in, model)
        except KinematicSingularity:
            # a trial step to a vertical hull: no trim there; a large residual
            # sends the solver back (found from a start at u = 2.067 m/s)
            return np.full(7, 1e3)
        return np.r_[xd[0:6], xd[8]]

    # The fins stall and the hull's Munk moment is destabilising, so a poor
    # first guess can end in a local minimum; try a few speeds, keep the best.
    best = None
    for guess in (u_guess, 0.13 * n, 2.0, 1.0):
        sol = least_squares(residual, [guess, 0, 0, 0, 0, 0, 0], xtol=1e-14, ftol=1e-14,
                            gtol=1e-14)
        if best is None or sol.cost < best.cost:
            best = sol
        if best.cost < 1e-24:
            break
    u, v, w, phi, theta, ds, dr = best.x
    sol = best
    return TrimPoint(n, u, v, w, phi, theta, dr, ds, float(np.linalg.norm(sol.fun)))


def trim_at_speed(u: float, model: Optional[PlantModel] = None) -> TrimPoint:
    """Straight, level trim at surge speed u [m/s]: solves for the propeller speed too."""
    from scipy.optimize import brentq
    model = PlantModel.from_parameters() if model is None else model
    n = brentq(lambda n: trim_straight_level(n, model, u_guess=u).u - u, 1.0, 2.0 * model.p.n_max,
               xtol=1e-10)
    return trim_straight_level(n, model, u_guess=u)
