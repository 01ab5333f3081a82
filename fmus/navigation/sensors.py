# sensors.py - the vehicle's sensors: sampled truth plus noise, bias, latency and dropouts
"""Sensor models of a REMUS-class AUV (paper sec. 4: LBL in homing, SSBL and a CCD
camera in docking, gyro, compass and speedometer throughout).

Every sensor samples the truth on its own period, adds a turn-on bias (drawn
once per run) and white noise, and delivers the sample ``latency`` seconds
later.  The noise is counter-based: the draws of sample k of sensor s come
from ``SeedSequence([seed, s, k])``, so a run is reproducible from its seed
alone, whatever the host steps, re-reads or restores.

Default figures and where they come from (all are FMU parameters):

* **DVL** (a 1200 kHz four-beam unit, as the Teledyne RDI Workhorse Navigator
  that REMUS 100 carries): bottom track over ground and water track through
  the water, body axes, 5 Hz.  RDI gives a long-term accuracy of +-0.2 % +-
  0.1 cm/s; single pings are noisier: 0.5 cm/s bottom track, 2 cm/s water
  track (a single-ping water-track cell is far noisier than a bottom echo).
  Turn-on bias 0.2 cm/s (0.1 % of 2 m/s).  Latency 0.1 s (ping and beam
  processing).
* **AHRS** (a fluxgate compass with rate gyros, as the PNI TCM class on small
  AUVs): heading noise 0.3 deg, bias 0.5 deg (residual magnetic deviation);
  roll and pitch noise 0.1 deg, bias 0.1 deg; rates noise 0.05 deg/s, bias
  0.02 deg/s; 10 Hz, no latency.
* **IMU** (the AHRS's accelerometers, a MEMS unit of the Xsens MTi class):
  delta-velocity over each step, compensated for gravity and the transport
  rate, with noise density 1e-3 m/s^2/sqrt(Hz) (100 ug/sqrt(Hz)) and a
  turn-on bias of 0.01 m/s^2 (1 mg, which also covers the gravity leaking
  through a 0.05 deg attitude error).
* **Depth** (a 0.05 % FS strain-gauge pressure cell on a 100 m range, as the
  Keller class): noise 1 cm, bias 5 cm, 10 Hz.
* **LBL** (REMUS 100 navigates on two or more 20-30 kHz transponders): a fix
  every 5 s, 1 m (1 sigma) per horizontal axis, delivered 1 s late (the
  two-way travel over about 700 m plus the fix computation).
* **USBL/SSBL** (the docking station's transponder seen by a vehicle-mounted
  array, as in REMUS docking, Stokey et al. 2001 and Miranda 2014): range
  and two bearing angles once a second; range noise 0.1 m, bearing noise
  1 deg, so the fix's spread across the line of sight grows with range;
  latency 0.2 s plus the one-way travel time at 1500 m/s; a ping is lost with
  probability 5 % near the station, growing with the fourth power of range
  to 50 % at its 1000 m reach.
* **Camera** (the paper's CCD camera on the station's guide light, as in
  optical terminal guidance, e.g. Park et al. 2009): bearing noise 0.2 deg,
  range from the light pattern's size with 3 % noise, 5 Hz, 0.1 s latency;
  only within 12 m and 30 deg of the hull's axis, and 10 % of frames lost
  (turbidity, glare).

The station's transponder, light and docking point are taken as one point,
and the array, camera and DVL as sitting at the vehicle's origin (the CB).
"""
from collections.abc import Sequence
from dataclasses import dataclass
import math
from typing import Annotated, Optional

import numpy as np
from numpy.typing import ArrayLike

from auvdock_fmu_base.kinematics import rotation_zyx
from auvdock_fmu_base.state_codec import Count, MaybeNan, NonNegative

__all__ = ["SensorSpec", "RangingSpec", "SENSOR_IDS", "SampleClock", "draws", "bias_draws",
           "dvl_sample", "ahrs_sample", "depth_sample", "lbl_sample", "ranging_sample",
           "ranging_covariance", "ranging_debiased", "attitude_turn_covariance", "SOUND_SPEED"]

SOUND_SPEED = 1500.0        # [m/s], for the acoustic travel time

# the key of each sensor's noise stream (part of the reproducibility contract: do not renumber)
SENSOR_IDS = {"dvl": 1, "ahrs": 2, "depth": 3, "lbl": 4, "usbl": 5, "camera": 6, "prior": 7, "imu": 8,
              "water_prior": 9}
_BIAS_SAMPLE = 2 ** 32 - 1  # the sample index reserved for a sensor's turn-on bias


@dataclass(frozen=True)
class SensorSpec:
    """A sampled sensor: period [s], 1-sigma white noise, 1-sigma turn-on bias, latency [s].

    ``noise`` and ``bias`` are in the measured quantity's unit (m, m/s, rad, rad/s).
    """

    period: float
    noise: float
    bias: float = 0.0
    latency: float = 0.0


@dataclass(frozen=True)
class RangingSpec:
    """A range-and-bearing sensor of the docking station (USBL/SSBL or camera).

    noise_range = noise_range0 + range_fraction * range [m]; bearing noise in rad;
    a sample is lost with probability dropout + drop_far * (range / max_range)^4,
    and never seen beyond max_range or outside fov (the half-angle of the cone
    about the hull's x axis) [rad].
    """

    period: float
    noise_range0: float
    range_fraction: float
    noise_bearing: float
    latency: float
    max_range: float
    dropout: float
    drop_far: float = 0.0
    fov: float = math.pi
    acoustic: bool = False        # add the one-way travel time to the latency


def draws(seed: int, sensor: str, k: int, n: int) -> tuple[np.ndarray, float]:
    """n standard-normal draws of sample k of a sensor (then one uniform draw, for dropouts)."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), SENSOR_IDS[sensor], int(k)]))
    return rng.standard_normal(n), float(rng.random())


def bias_draws(seed: int, sensor: str, n: int) -> np.ndarray:
    """The sensor's n turn-on bias draws (standard normal), fixed for the run."""
    return draws(seed, sensor, _BIAS_SAMPLE, n)[0]


@dataclass(init=False)
class SampleClock:
    """When a sensor samples: at t0, t0 + period, ...; at most once per call of :meth:`due`.

    A period shorter than the host's step samples once per step.  Its state is its period [s],
    the time of its next sample [s] (inf for a period of 0: never) and the samples taken: with
    the seed, the sample's index is all the randomness a sensor has (see :func:`draws`).
    """

    period: NonNegative
    next: MaybeNan
    k: Annotated[int, Count(0)]

    def __init__(self, t0, period):
        self.period, self.next, self.k = float(period), float(t0), 0

    def due(self, t):
        """The index of the sample taken at t, or None."""
        if t + 1e-9 < self.next:
            return None
        k = self.k
        self.k += 1
        # the next sample on the sensor's own grid, past t
        self.next = max(self.next + self.period, t + 1e-9) if self.period > 0 else math.inf
        return k


def dvl_sample(nu: ArrayLike, eta: ArrayLike, current: ArrayLike, spec: SensorSpec, water_noise: float,
               bias: np.ndarray, noise: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """DVL bottom track (over ground) and water track (through the water), body axes [m/s].

    ``bias`` (3,) is added to both; ``noise`` (6,) are standard-normal draws.
    """
    v_ground = np.asarray(nu[0:3], float)
    R = rotation_zyx(*eta[3:6])
    v_water = v_ground - R.T @ np.asarray(current, float)
    return (v_ground + bias + spec.noise * noise[0:3],
            v_water + bias + water_noise * noise[3:6])


def ahrs_sample(nu: ArrayLike, eta: ArrayLike, angle_noise: float, heading_noise: float, rate_noise: float,
                bias: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """AHRS roll, pitch, heading [rad] and body rates p, q, r [rad/s]; bias (6,) already scaled."""
    scale = np.array([angle_noise, angle_noise, heading_noise, rate_noise, rate_noise, rate_noise])
    true = np.r_[np.asarray(eta[3:6], float), np.asarray(nu[3:6], float)]
    out = true + bias + scale * noise
    out[2] = math.remainder(out[2], 2 * math.pi)
    return out


def depth_sample(Z: float, spec: SensorSpec, bias: float, noise: float) -> float:
    """Depth [m, NED z]."""
    return float(Z) + bias + spec.noise * noise


def lbl_sample(X: float, Y: float, spec: SensorSpec, noise: ArrayLike) -> np.ndarray:
    """An LBL fix of the horizontal position [m, NED]."""
    return np.array([X, Y], float) + spec.noise * np.asarray(noise[0:2])


def ranging_sample(rel_body: ArrayLike, spec: "RangingSpec", noise: ArrayLike,
                   u: float) -> Optional[np.ndarray]:
    """A range-and-bearing fix of the station, or None if lost or out of view.

    Parameters
    ----------
    rel_body : (3,)   the station relative to the vehicle, body axes [m] (truth)
    noise : (3,)      standard-normal draws (range, azimuth, elevation)
    u : float         a uniform draw for the dropout

    Returns
    -------
    (3,) ndarray or None
        The measured relative position, body axes [m].
    """
    x, y, z = (float(c) for c in rel_body)
    r = math.sqrt(x * x + y * y + z * z)
    if r > spec.max_range or r < 1e-6:
        return None
    if math.acos(max(-1.0, min(1.0, x / r))) > spec.fov:
        return None
    p_drop = spec.dropout + spec.drop_far * (r / spec.max_range) ** 4
    if u < p_drop:
        return None
    az, el = math.atan2(y, x), math.asin(max(-1.0, min(1.0, -z / r)))
    rm = r + (spec.noise_range0 + spec.range_fraction * r) * noise[0]
    az += spec.noise_bearing * noise[1]
    el += spec.noise_bearing * noise[2]
    return rm * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), -math.sin(el)])


def ranging_debiased(fix: ArrayLike, spec: "RangingSpec") -> np.ndarray:
    """A ranging fix [m, body] with the mean its bearing noise takes off it put back.

    With azimuth and elevation each off by a zero-mean error of spread s, the mean of
    cos(el) cos(az) is shrunk by exp(-s^2) and that of sin(el) by exp(-s^2 / 2): the fix
    falls short along the line of sight by r s^2, 9 cm at 300 m for a 1 deg USBL.
    """
    s2 = spec.noise_bearing ** 2
    return np.asarray(fix, float) * np.array([math.exp(s2), math.exp(s2), math.exp(0.5 * s2)])


def attitude_turn_covariance(rel_body: ArrayLike, attitude: Sequence[float], angle_noise: float,
                             heading_noise: float) -> np.ndarray:
    """Covariance [m^2, NED] that the attitude's noise adds to a body fix turned to NED.

    The fix is turned by R(phi, theta, psi) of the measured attitude, so each angle's
    error moves it by that angle's column of d(R v)/d(phi, theta, psi) (Fossen eq.
    2.18, R = Rz Ry Rx).  Roll and pitch (``angle_noise``) turn it about the body's
    x and y axes, the heading about the vertical: the heading's noise moves a fix
    ahead only sideways, not up or down.
    """
    phi, theta, psi = (float(a) for a in attitude)
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]])
    Ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    Rz = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
    Dx = np.array([[0.0, 0.0, 0.0], [0.0, -sf, -cf], [0.0, cf, -sf]])
    Dy = np.array([[-st, 0.0, ct], [0.0, 0.0, 0.0], [-ct, 0.0, -st]])
    Dz = np.array([[-sp, -cp, 0.0], [cp, -sp, 0.0], [0.0, 0.0, 0.0]])
    v = np.asarray(rel_body, float)
    J = np.column_stack([Rz @ Ry @ Dx @ v, Rz @ Dy @ Rx @ v, Dz @ Ry @ Rx @ v])
    return J @ np.diag([angle_noise ** 2, angle_noise ** 2, heading_noise ** 2]) @ J.T


def ranging_covariance(rel_body: ArrayLike, spec: "RangingSpec") -> np.ndarray:
    """Covariance of a ranging fix in body axes [m^2], linearised about the point given (the
    filter gives the predicted one: see Navigator._deliver)."""
    x, y, z = (float(c) for c in rel_body)
    r = max(math.sqrt(x * x + y * y + z * z), 1e-3)
    los = np.array([x, y, z]) / r
    # two unit vectors across the line of sight
    a = np.cross(los, [0.0, 0.0, 1.0])
    a = a / np.linalg.norm(a) if np.linalg.norm(a) > 1e-6 else np.array([0.0, 1.0, 0.0])
    b = np.cross(los, a)
    s_r = spec.noise_range0 + spec.range_fraction * r
    s_t = r * spec.noise_bearing
    return s_r ** 2 * np.outer(los, los) + s_t ** 2 * (np.outer(a, a) + np.outer(b, b))
