# current.py - the water velocity at the vehicle: uniform current plus wave orbital velocity
"""Ocean current seen by the AUV [m/s, NED].

A uniform current vector, plus optionally the orbital velocity of a regular
deep-water wave (linear/Airy theory), which decays as exp(-k Z) with depth:

    eta = a cos(k (X cos beta + Y sin beta) - omega t),  omega^2 = g k
    horizontal velocity (along beta)  a omega exp(-k Z) cos(.)
    vertical velocity, up             a omega exp(-k Z) sin(.)   (NED z is down)
"""
from dataclasses import dataclass
import math

import numpy as np

__all__ = ["CurrentField", "water_velocity"]

G = 9.81


@dataclass(frozen=True)
class CurrentField:
    """Uniform current [m/s, NED] and an optional regular wave (amplitude 0: none)."""

    current_x: float = 0.0
    current_y: float = 0.0
    current_z: float = 0.0
    wave_amplitude: float = 0.0    # a [m]
    wave_period: float = 7.0       # [s]
    wave_direction: float = 0.0    # beta, direction the wave travels toward [rad, NED]


def water_velocity(c, t, X, Y, Z):
    """Water velocity at (X, Y, Z) and time t [m/s, NED]."""
    v = np.array([c.current_x, c.current_y, c.current_z])
    if c.wave_amplitude > 0.0:
        omega = 2.0 * math.pi / c.wave_period
        k = omega * omega / G
        decay = c.wave_amplitude * omega * math.exp(-k * max(Z, 0.0))
        phase = k * (X * math.cos(c.wave_direction) + Y * math.sin(c.wave_direction)) - omega * t
        horizontal = decay * math.cos(phase)
        v += [horizontal * math.cos(c.wave_direction), horizontal * math.sin(c.wave_direction),
              -decay * math.sin(phase)]
    return v
