# parameters.py - the Navigation FMU's sensor figures (sources in sensors.py)
"""Default sensor and filter figures of the navigation (SI units, rad); every one is an
FMU parameter of the same name.  Where each sensor figure comes from: :mod:`.sensors`."""
from dataclasses import dataclass, fields
import math

from .sensors import SOUND_SPEED, RangingSpec, SensorSpec

__all__ = ["NavigationParams", "PARAMETER_DOCS", "MAX_DELAY", "SIGNED", "MAX_WATER"]

# the figures that may be negative (velocities, NED), and their bound [m/s]
SIGNED = ("water_mean_x", "water_mean_y", "water_mean_z")
MAX_WATER = 5.0

# the longest a measurement may arrive after it was sampled [s]: the filter keeps this much
# history to compare a delayed measurement with the estimate of its sample time
MAX_DELAY = 3.0

_deg = math.radians


@dataclass(frozen=True)
class NavigationParams:
    """Sensor rates [s], noises and biases (1 sigma), latencies [s], and ranges [m]."""

    dvl_period: float = 0.2
    dvl_noise: float = 0.005            # bottom track, per axis [m/s]
    dvl_water_noise: float = 0.02       # water track, per axis [m/s]
    dvl_bias: float = 0.002             # per axis [m/s]
    dvl_latency: float = 0.1
    ahrs_period: float = 0.1
    ahrs_angle_noise: float = _deg(0.1)     # roll, pitch [rad]
    ahrs_angle_bias: float = _deg(0.1)
    ahrs_heading_noise: float = _deg(0.3)
    ahrs_heading_bias: float = _deg(0.5)
    ahrs_rate_noise: float = _deg(0.05)     # [rad/s]
    ahrs_rate_bias: float = _deg(0.02)
    ahrs_latency: float = 0.0
    imu_accel_noise: float = 1e-3       # delta-velocity noise density [m/s^2/sqrt(Hz)]
    imu_accel_bias: float = 0.01        # per axis [m/s^2]
    depth_period: float = 0.1
    depth_noise: float = 0.01
    depth_bias: float = 0.05
    depth_latency: float = 0.0
    lbl_period: float = 5.0
    lbl_noise: float = 1.0              # per horizontal axis [m]
    lbl_latency: float = 1.0
    # within this range of the station the LBL fixes are left out: the docking stage navigates
    # on the station's SSBL and camera fixes alone (paper sec. 4), so that a fix stepping the
    # vehicle's position cannot step its geometry to the cage
    docking_range: float = 30.0
    # a docking station is in the water: its USBL/SSBL transponder and its camera target give
    # the relative fixes.  False (a lane change, no station): none are taken; the launcher
    # inputs, unwired, would otherwise put a transponder at their defaults (the origin), whose
    # fixes anchored the dead reckoning as no LBL-only vehicle is anchored
    station: bool = True
    usbl_period: float = 1.0
    usbl_range_noise: float = 0.1
    usbl_bearing_noise: float = _deg(1.0)
    usbl_latency: float = 0.2           # plus the one-way travel time
    usbl_max_range: float = 1000.0
    usbl_dropout: float = 0.05          # near the station
    usbl_drop_far: float = 0.45         # added at max range, growing as range^4
    dock_heading_noise: float = _deg(0.5)   # the station's compass, sent in each USBL reply
    camera_period: float = 0.2
    camera_range_fraction: float = 0.03
    camera_bearing_noise: float = _deg(0.2)
    camera_latency: float = 0.1
    camera_max_range: float = 12.0
    camera_fov: float = _deg(30.0)      # half-angle about the hull's x axis
    camera_dropout: float = 0.1
    # what the vehicle knows of the station at t0, relative to itself, 1 sigma per axis: its
    # position [m], drift [m/s] and heave excursion [m] (acoustic telemetry before a homing)
    launcher_prior: float = 2.0
    drift_prior: float = 0.3
    heave_prior: float = 0.5
    heave_period: float = 7.0           # the station's heave period, known (paper 5.2) [s]
    # the swell as a sea-state report gives it (the support ship's wave buoy): its period [s],
    # 0 if none is known, and the direction it travels toward [rad, NED, from north]
    wave_period: float = 0.0
    wave_direction: float = 0.0
    # the swell's state at t0, as a homing's filter leaves it at a docking start, with the mean
    # water velocity [m/s, NED] it had settled on: 1 sigma per axis of the mean and of the
    # orbital part [m/s]; 0 (the default): not known, the filter starts from one water-track
    # sample, as a vehicle just launched
    water_prior: float = 0.0
    water_mean_x: float = 0.0
    water_mean_y: float = 0.0
    water_mean_z: float = 0.0
    # the filter's prior on the compass's bias [rad, 1 sigma]: the bias is estimated where it
    # is > 0, from fixes that constrain it (centimetre-grade LBL); 0: not estimated
    compass_bias_prior: float = 0.0

    def dvl(self):
        return SensorSpec(self.dvl_period, self.dvl_noise, self.dvl_bias, self.dvl_latency)

    def depth(self):
        return SensorSpec(self.depth_period, self.depth_noise, self.depth_bias, self.depth_latency)

    def lbl(self):
        return SensorSpec(self.lbl_period, self.lbl_noise, 0.0, self.lbl_latency)

    def usbl(self):
        return RangingSpec(self.usbl_period, self.usbl_range_noise, 0.0, self.usbl_bearing_noise,
                           self.usbl_latency, self.usbl_max_range, self.usbl_dropout,
                           self.usbl_drop_far, math.pi, acoustic=True)

    def camera(self):
        return RangingSpec(self.camera_period, 0.0, self.camera_range_fraction,
                           self.camera_bearing_noise, self.camera_latency, self.camera_max_range,
                           self.camera_dropout, 0.0, self.camera_fov)

    def dead_reckoning_noise(self, speed):
        """Spectral density of the white part of the dead reckoning's horizontal velocity error
        at ``speed`` over ground [m^2/s]: the DVL's bottom-track noise, and the compass's noise
        turned into a velocity across the track, q = sigma_dvl^2 T_dvl + (U sigma_psi)^2 T_ahrs.
        The biases (compass, DVL) are the constant part and not in it."""
        return (self.dvl_noise ** 2 * self.dvl_period
                + (speed * self.ahrs_heading_noise) ** 2 * self.ahrs_period)

    def problems(self):
        """What is wrong with these figures, in words (empty if nothing)."""
        out = [f"{f.name} must be finite and >= 0" for f in fields(self) if f.name not in SIGNED
               and not (math.isfinite(getattr(self, f.name)) and getattr(self, f.name) >= 0.0)]
        out += [f"{n} must be finite and within +-{MAX_WATER} m/s" for n in SIGNED
                if not (math.isfinite(getattr(self, n)) and abs(getattr(self, n)) <= MAX_WATER)]
        out += [f"{n} must be > 0" for n in ("dvl_period", "ahrs_period", "depth_period",
                                             "lbl_period", "usbl_period", "camera_period",
                                             "heave_period", "usbl_max_range", "camera_max_range")
                if getattr(self, n) <= 0.0]
        delays = {n: getattr(self, f"{n}_latency") for n in ("dvl", "ahrs", "depth", "lbl", "camera")}
        delays["usbl"] = self.usbl_latency + self.usbl_max_range / SOUND_SPEED
        out += [f"{n}_latency (with the travel time for usbl) must stay <= {MAX_DELAY} s"
                for n, d in delays.items() if d > MAX_DELAY]
        if self.usbl_dropout + self.usbl_drop_far > 1.0 or self.camera_dropout > 1.0:
            out.append("dropout probabilities must stay <= 1")
        return out


# name -> (unit, description) for the FMU's parameter table
PARAMETER_DOCS = {
    "dvl_period": ("s", "DVL ping period"),
    "dvl_noise": ("m/s", "DVL bottom-track noise per body axis, 1 sigma"),
    "dvl_water_noise": ("m/s", "DVL water-track noise per body axis, 1 sigma"),
    "dvl_bias": ("m/s", "DVL turn-on bias per body axis, 1 sigma (drawn from seed)"),
    "dvl_latency": ("s", "DVL latency"),
    "ahrs_period": ("s", "AHRS sample period"),
    "ahrs_angle_noise": ("rad", "AHRS roll and pitch noise, 1 sigma"),
    "ahrs_angle_bias": ("rad", "AHRS roll and pitch turn-on bias, 1 sigma (drawn from seed)"),
    "ahrs_heading_noise": ("rad", "AHRS heading noise, 1 sigma"),
    "ahrs_heading_bias": ("rad", "AHRS heading bias (magnetic deviation), 1 sigma (drawn from seed)"),
    "ahrs_rate_noise": ("rad/s", "gyro noise per body axis, 1 sigma"),
    "ahrs_rate_bias": ("rad/s", "gyro turn-on bias per body axis, 1 sigma (drawn from seed)"),
    "ahrs_latency": ("s", "AHRS latency"),
    "imu_accel_noise": ("1", "IMU accelerometer noise density per body axis [m/s2/sqrt(Hz)]"),
    "imu_accel_bias": ("m/s2", "IMU accelerometer turn-on bias per body axis, 1 sigma (drawn from seed)"),
    "depth_period": ("s", "depth sensor sample period"),
    "depth_noise": ("m", "depth noise, 1 sigma"),
    "depth_bias": ("m", "depth turn-on bias, 1 sigma (drawn from seed)"),
    "depth_latency": ("s", "depth latency"),
    "lbl_period": ("s", "LBL fix period"),
    "lbl_noise": ("m", "LBL fix noise per horizontal axis, 1 sigma"),
    "lbl_latency": ("s", "LBL fix latency (travel and fix computation)"),
    "docking_range": ("m", "within this range of the station LBL fixes are not used (docking: "
                           "relative navigation on SSBL and camera, paper sec. 4)"),
    "station": ("1", "a docking station is in the water: its USBL/SSBL transponder and camera "
                     "target give relative fixes; false: none (a lane change, no launcher)"),
    "usbl_period": ("s", "USBL/SSBL ping period (the station's transponder)"),
    "usbl_range_noise": ("m", "USBL range noise, 1 sigma"),
    "usbl_bearing_noise": ("rad", "USBL azimuth and elevation noise, 1 sigma"),
    "usbl_latency": ("s", "USBL processing latency (the one-way travel time is added)"),
    "usbl_max_range": ("m", "USBL reach"),
    "usbl_dropout": ("1", "probability of a lost USBL ping near the station"),
    "usbl_drop_far": ("1", "added loss probability at usbl_max_range, growing as range^4"),
    "dock_heading_noise": ("rad", "the station's heading in each USBL reply, noise 1 sigma"),
    "camera_period": ("s", "camera frame period (the station's guide light)"),
    "camera_range_fraction": ("1", "camera range noise as a fraction of range, 1 sigma"),
    "camera_bearing_noise": ("rad", "camera bearing noise, 1 sigma"),
    "camera_latency": ("s", "camera latency (image processing)"),
    "camera_max_range": ("m", "range within which the light is seen"),
    "camera_fov": ("rad", "camera half-angle about the hull's x axis"),
    "camera_dropout": ("1", "probability of a lost frame"),
    "launcher_prior": ("m", "the station's position relative to the vehicle known at t0, error per "
                            "axis, 1 sigma"),
    "drift_prior": ("m/s", "the station's drift known at t0, error per axis, 1 sigma"),
    "heave_prior": ("m", "the station's heave excursion known at t0, error, 1 sigma"),
    "heave_period": ("s", "the station's heave period, known (as the controller's)"),
    "wave_period": ("s", "the swell's period from a sea-state report (0: none known): the water "
                         "velocity is then estimated as a mean plus the swell's orbital velocity "
                         "at the frequency the vehicle meets it"),
    "wave_direction": ("rad", "the direction the swell travels toward, NED, from north (with "
                              "wave_period)"),
    "water_prior": ("m/s", "the swell's state known at t0 (a docking start: what a homing's filter "
                           "leaves), error of the mean and of the orbital velocity per axis, 1 sigma; "
                           "0: not known (with wave_period)"),
    "water_mean_x": ("m/s", "the mean water velocity toward north known at t0, NED (with water_prior)"),
    "water_mean_y": ("m/s", "the mean water velocity toward east known at t0, NED (with water_prior)"),
    "water_mean_z": ("m/s", "the mean water velocity downward known at t0, NED (with water_prior)"),
    "compass_bias_prior": ("rad", "the filter's prior on the compass bias, 1 sigma: the bias is then "
                                  "estimated from the fixes (for centimetre-grade LBL); 0: not estimated"),
}
