# motion.py - kinematics of the launcher's docking point (paper sec. 4.2, 5.2)
"""The docking cage hangs from the mother ship: it drifts at a constant
horizontal velocity and heaves as a sinusoid (paper sec. 4.2).

Physical basis (paper 4.2.2, after JAMSTEC): a 6500 m launcher under a ship
heaving 2.2 m at 7 s oscillated with the same period and 0.15 m amplitude; the
paper's docking simulation uses 7 s and 0.25 m, our defaults.

NED earth frame: X north, Y east, Z down [m]; velocities in m/s.
"""
from dataclasses import dataclass
import math

import numpy as np

__all__ = ["LauncherMotion", "docking_point", "docking_velocity"]


@dataclass(frozen=True)
class LauncherMotion:
    """Docking-point motion: p(t) = p0 + v_drift (t - t0) + [0, 0, A sin(2 pi (t - t0) / T + phase)].

    Attributes
    ----------
    X0, Y0, Z0 : float       docking point at t0 [m, NED]
    vx, vy : float           horizontal drift velocity [m/s, NED]
    heave_amplitude : float  A [m] (paper: 0.25)
    heave_period : float     T [s] (paper: 7)
    heave_phase : float      [rad]
    psi : float              heading of the docking axis [rad, NED]: the AUV enters
                             the cage moving along this heading
    t0 : float               [s]
    """

    X0: float = 0.0
    Y0: float = 0.0
    Z0: float = 10.0
    vx: float = 0.0
    vy: float = 0.0
    heave_amplitude: float = 0.25
    heave_period: float = 7.0
    heave_phase: float = 0.0
    psi: float = 0.0
    t0: float = 0.0

    @property
    def omega(self):
        """Heave angular frequency [rad/s]."""
        return 2.0 * math.pi / self.heave_period


def docking_point(m: LauncherMotion, t: float) -> np.ndarray:
    """Position of the docking point at time t [m, NED]."""
    tau = t - m.t0
    return np.array([m.X0 + m.vx * tau, m.Y0 + m.vy * tau,
                     m.Z0 + m.heave_amplitude * math.sin(m.omega * tau + m.heave_phase)])


def docking_velocity(m: LauncherMotion, t: float) -> np.ndarray:
    """Velocity of the docking point at time t [m/s, NED]."""
    tau = t - m.t0
    return np.array([m.vx, m.vy,
                     m.heave_amplitude * m.omega * math.cos(m.omega * tau + m.heave_phase)])
