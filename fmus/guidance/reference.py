# reference.py - what the guidance hands the control law each step, for any autopilot
"""The reference an autopilot's control law tracks (the guidance's output)."""
from dataclasses import dataclass

__all__ = ["TrackReference", "LineReference"]


@dataclass(frozen=True)
class TrackReference:
    """What the control law tracks: a reference point moving along a path, and a speed.

    Attributes
    ----------
    u_ref : float          surge speed [m/s]
    point : tuple          reference point (X, Y, Z) [m, NED], the closest point of the path
    psi, gamma : float     path heading and climb angle there [rad] (gamma > 0 climbs)
    psi_rate, gamma_rate : float   their rates as the point moves along a curved path [rad/s]
    velocity, acceleration, jerk : tuple
        motion of the path itself [m/s, m/s^2, m/s^3, NED], e.g. a drifting,
        heaving launcher; zero for a fixed path
    """

    u_ref: float
    point: tuple
    psi: float = 0.0
    gamma: float = 0.0
    psi_rate: float = 0.0
    gamma_rate: float = 0.0
    velocity: tuple = (0.0, 0.0, 0.0)
    acceleration: tuple = (0.0, 0.0, 0.0)
    jerk: tuple = (0.0, 0.0, 0.0)


def LineReference(u_ref: float, Y_ref: float, Z_ref: float) -> TrackReference:
    """Setpoint tracking (mode 0): speed u_ref and the line along +X (north) at Y_ref, Z_ref [m, NED]."""
    return TrackReference(u_ref, (0.0, Y_ref, Z_ref))
