# funnel.py - the docking station's funnel, as the vehicle and the station both take it
"""The funnel in front of the docking cage: one set of figures for the station and the vehicle.

The Launcher FMU judges a capture with it (``auvdock_launcher.capture.StationGeometry``) and the
autopilot's guidance decides it has docked with it (``auvdock_guidance.parameters``): both
take their defaults from :data:`FUNNEL`, and both expose the figures as parameters, so that a
user enters the station they have (into both, as a vehicle's operator would).

Sources: no dimensioned drawing of a REMUS docking station is at hand (searched: Stokey et
al. 1997, Allen et al. 2006, Hobson et al. 2007, McEwen et al. 2008, Martin et al.
2016/2017), and the paper gives none for its launcher, so these are design values:

* throat radius 0.125 m: the REMUS 100 hull (0.0955 m radius, 0.191 m diameter; Prestero
  2001, Tab. 2.1) plus 3 cm of radial clearance in the cage;
* mouth radius 0.5 m (a 1 m funnel, about five hull diameters) and funnel length 1.0 m: a
  cone of half-angle atan((0.5 - 0.125) / 1.0) = 20.6 deg;
* the largest hull angle at entry is the cone's half-angle: a hull entering steeper than the
  cone wall meets the wall head-on instead of sliding along it, the rule of thumb for
  passive funnels;
* max closing speed 2.5 m/s: the paper docks at 2 m/s through the water; a quarter more
  covers the launcher's relative motion.  Above it the impact is taken as a bounce.

The nose's offset ahead of the body origin is the vehicle's, not the funnel's
(:data:`auvdock_fmu_base.vehicle.NOSE_OFFSET`).
"""
from dataclasses import dataclass
import math

__all__ = ["FunnelGeometry", "FUNNEL"]


@dataclass(frozen=True)
class FunnelGeometry:
    """The funnel and the cage behind it (SI units, rad).

    Attributes
    ----------
    mouth_radius : float        funnel mouth radius [m]
    funnel_length : float       mouth plane to docking plane (the cage's entrance), along the axis [m]
    throat_radius : float       cage (tube) inner radius at the docking plane [m]
    max_closing_speed : float   largest nose speed along the axis, relative to the cage, taken [m/s]
    """

    mouth_radius: float = 0.5
    funnel_length: float = 1.0
    throat_radius: float = 0.125
    max_closing_speed: float = 2.5

    @property
    def cone_half_angle(self) -> float:
        """atan((mouth_radius - throat_radius) / funnel_length) [rad]: the largest hull angle
        to the axis that slides along the cone's wall."""
        return math.atan((self.mouth_radius - self.throat_radius) / self.funnel_length)


FUNNEL = FunnelGeometry()
