# current.py - the water velocity at the vehicle: uniform current plus wave orbital velocity
"""Ocean current seen by the AUV [m/s, NED].

A uniform current vector, plus optionally the orbital velocity of a regular
deep-water wave (linear/Airy theory), which decays as exp(-k Z) with depth:

    eta = a cos(k (X cos beta + Y sin beta) - omega t),  omega^2 = g k
    horizontal velocity (along beta)  a omega exp(-k Z) cos(.)
    vertical velocity, up             a omega exp(-k Z) sin(.)   (NED z is down)

and its local acceleration d/dt at a fixed point (``water_acceleration``),
which the plant needs for the added-mass and Froude-Krylov forces of the
unsteady flow (the convective part, of the order of the wave steepness, is
left out, as in linear wave theory).
"""
from dataclasses import dataclass
import math

import numpy as np

__all__ = ["CurrentField", "water_velocity", "water_acceleration"]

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


def _orbital(c, t, X, Y, Z):
    """(omega, a omega exp(-k Z), phase) of the wave at (X, Y, Z, t)."""
    omega = 2.0 * math.pi / c.wave_period
    k = omega * omega / G
    decay = c.wave_amplitude * omega * math.exp(-k * max(Z, 0.0))
    return omega, decay, k * (X * math.cos(c.wave_direction) + Y * math.sin(c.wave_direction)) - omega * t


def water_velocity(c: CurrentField, t: float, X: float, Y: float, Z: float) -> np.ndarray:
    """Water velocity at (X, Y, Z) and time t [m/s, NED]."""
    v = np.array([c.current_x, c.current_y, c.current_z])
    if c.wave_amplitude > 0.0:
        _, decay, phase = _orbital(c, t, X, Y, Z)
        horizontal = decay * math.cos(phase)
        v += [horizontal * math.cos(c.wave_direction), horizontal * math.sin(c.wave_direction),
              -decay * math.sin(phase)]
    return v


def water_acceleration(c: CurrentField, t: float, X: float, Y: float, Z: float) -> np.ndarray:
    """Local rate of the water velocity at (X, Y, Z) and time t, d/dt of ``water_velocity``
    at a fixed point [m/s^2, NED]; zero without a wave."""
    a = np.zeros(3)
    if c.wave_amplitude > 0.0:
        omega, decay, phase = _orbital(c, t, X, Y, Z)
        horizontal = decay * omega * math.sin(phase)      # d/dt cos(phase) = omega sin(phase)
        a += [horizontal * math.cos(c.wave_direction), horizontal * math.sin(c.wave_direction),
              decay * omega * math.cos(phase)]
    return a
