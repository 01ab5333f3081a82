# estimator.py - the vehicle's navigation filter: what the autopilot knows, from its sensors
"""Sensor fusion of the AUV's navigation (no FMI here; the FMU is a thin shell).

Three Kalman filters, each small enough for a millisecond step:

* **Position and station** (the EKF proper), state
  ``[X, Y, Z, Xd, Yd, Zd_mean, vXd, vYd, hc, hs, b]`` [m, m/s, NED, rad]: the
  vehicle's position, the docking point's horizontal position, mean depth
  and drift, its heave as a harmonic oscillator of the known period (hc
  the excursion from the mean depth, hc' = -w hs, hs' = w hc), and the
  compass's bias b.  The vehicle's position is dead-reckoned with the
  velocity turned by the AHRS attitude, its heading less b; LBL fixes and
  the depth sensor correct it.  b is estimated only where the parameter
  ``compass_bias_prior`` gives it a prior (0, the default: b stays 0 and
  the filter is the ten-state one): with 1 m LBL fixes every 5 s the
  estimate fits their noise, and the lane change's largest cross-track error
  from 40 s rose from 0.53 to 0.70 m (median of 6 seeds); inside the docking
  range, where only relative fixes are taken, nothing pins it, and a 1.3 deg
  bias was estimated at -0.5 deg.  With fixes of a few centimetres a bias of
  0.5 degrees, 1.7 cm/s across the track at 2 m/s, is the error that is
  left.  Not estimated, a compass bias turns the station's relative fixes
  with the vehicle's own track, so the docking, flown in that turned frame,
  keeps its geometry; the station's estimate is then off its belief by the
  bias times the range (4.6-5.6 sigma at 100-300 m for biases of 0.9-1.3
  deg).  USBL and camera fixes measure the station *relative* to the
  vehicle, so an LBL fix moves the
  station's estimate with the vehicle's through their correlation and the
  relative geometry the docking flies on is kept.  The measurement model of a
  relative fix is nonlinear in the attitude (the body-axis fix is turned to
  NED with the measured attitude); its covariance is linearised about the
  predicted point, and the fix is debiased for its bearing noise.
* **Velocity over ground**, body axes, ``[v, b]`` per axis: integrated from the
  IMU's delta-velocity (b its accelerometer bias, a random walk) and
  corrected by the DVL bottom track, as an INS-aided DVL navigator does; the
  DVL alone would hand its ping noise straight to the fins.
* **Current**, NED, ``[c, c']`` per axis, on the DVL's bottom track minus its
  water track turned to NED: the water velocity is measured, not fed in,
  and its rate (a wave's orbital acceleration) is the filter's.

Delayed measurements (LBL, USBL, camera, DVL) are compared with the estimate
*at their sample time*, kept in a short history, and the correction is
applied to the present estimate (and to the history, so that a later delayed
measurement does not count it twice).  Innovations beyond a 5-sigma gate are
rejected and counted.
"""
import copy
from dataclasses import dataclass
import math
from typing import Annotated, Optional

import numpy as np

from auvdock_fmu_base.kinematics import rotation_zyx
from auvdock_fmu_base.state_codec import Count, Items, Keys, Shape, Text, Vec3

from .parameters import MAX_DELAY, NavigationParams
from .sensors import (
    SOUND_SPEED,
    SampleClock,
    ahrs_sample,
    attitude_turn_covariance,
    bias_draws,
    depth_sample,
    draws,
    dvl_sample,
    lbl_sample,
    ranging_covariance,
    ranging_debiased,
    ranging_sample,
)

__all__ = ["Truth", "Navigator", "NavigatorState", "HISTORY", "N", "COMPASS_BIAS"]

HISTORY = MAX_DELAY         # [s] of past estimates kept for delayed measurements
_GATE = 25.0                # innovation gate, squared Mahalanobis distance (5 sigma)
# process noise of the filters (the tuning, not sensor figures)
_Q_ACCEL_BIAS = 1e-6        # accelerometer bias random walk [(m/s^2)^2/s]
_Q_CURRENT = 1e-5           # current filter, white rate of the water acceleration [(m/s^3)^2 s]:
# a bandwidth of about 0.6 rad/s. At 0.05 (5 rad/s) the water track's noise reached the fins
# (lane change: 46 rad of rudder travel in 80 s; 12 at 1e-5); a wave's orbital velocity is
# followed with a lag
# The water velocity is steady in a current but swings at the wave's period in a swell: the
# current filter's process noise adapts to its innovations.  Their mean NIS over _NIS_TAU is
# about 1 when the model fits; above it the water moves faster than the filter follows, and
# q is raised by its square, up to _Q_CURRENT_MAX (a bandwidth of about 4 rad/s).  With
# q fixed at _Q_CURRENT the filter lags a 0.2 m/s orbital velocity and gates its own
# measurements out: the estimate runs away.
_NIS_TAU = 3.0
_Q_CURRENT_MAX = 0.05
# The swell, where a sea-state report gives its period (wave_period > 0): per axis the
# water velocity is a mean plus the swell's orbital velocity, an oscillator [p, s] at the
# frequency the vehicle meets it, omega_e = omega - k d.V (k = omega^2 / g in deep water,
# d the direction the swell travels, V the vehicle's ground velocity: +-18 % at 2 m/s in a
# 7 s swell).  Along the path p' = omega_e s; the water's local rate, which the autopilot's
# model takes, is omega s.  A random-walk mean and a slowly wandering oscillator: the
# filter follows the orbital velocity without the lag of the constant-velocity model.
_Q_MEAN = 1e-5              # the mean's random walk [(m/s)^2/s]
_Q_ORBITAL = 1e-4           # the oscillator's random walk [(m/s)^2/s] (depth, the report's error)
_ORBITAL_PRIOR = 0.3        # 1 sigma of each oscillator state at t0 [m/s]
_MAX_HEAVE = 5.0            # [m] larger excursions of the mean input are taken as unwired
_G = 9.81                   # [m/s^2], deep-water dispersion omega^2 = g k
# dead-reckoning random walk [m^2/s]: with the compass bias not a state, its drift (1.7 cm/s
# per 0.5 deg at 2 m/s) and the DVL's scale are in it.  Where the bias is a state
# (compass_bias_prior > 0) the horizontal axes take the white part alone, from the sensor
# figures (NavigationParams.dead_reckoning_noise, 1.6e-5 on the shipped ones): counting the
# bias twice would keep the gain high, and on 5 cm fixes each second leave the cross-track
# error 1.25 times the floor
_Q_POSITION = 1e-4
N = 11                      # the EKF's states
COMPASS_BIAS = 10           # the compass bias's state (estimated where compass_bias_prior > 0)
_Q_COMPASS = 1e-9           # its random walk [rad^2/s]: a deviation that changes with heading
_Q_DRIFT = 2.5e-5           # the station's drift velocity random walk [(m/s)^2/s]
_Q_STATION = 1e-6           # the station's position, mean depth and heave random walks [m^2/s]
_SENSORS = ("ahrs", "dvl", "depth", "lbl", "usbl", "camera")
_COUNTS = ("lbl", "usbl", "camera", "rejected")
# the values of a sample in flight, by sensor: the AHRS's attitude and rates, the DVL's bottom
# and water tracks, a depth, an LBL fix (X, Y), a ranging fix (body axes)
_PAYLOAD = {"ahrs": 6, "dvl": 6, "depth": 1, "lbl": 2, "usbl": 3, "camera": 3}


def _array(shape, finite=True):
    return Annotated[np.ndarray, Shape(shape, finite=finite)]


@dataclass
class PendingSample:
    """A sample taken and not yet delivered: when it arrives and was taken [s], its order among
    the sensors, its sensor, its values, and the heading the station sent with a USBL or camera
    fix [rad] (None for the others)."""

    t_deliver: float
    t_sample: float
    order: Annotated[int, Count(0, len(_SENSORS) - 1)]
    kind: Annotated[str, Text(choices=_SENSORS)]
    values: _array(("k",))
    heading: Optional[float]

    def state_problem(self):
        if len(self.values) != _PAYLOAD[self.kind]:
            return f"{len(self.values)} values for a {self.kind} sample, not {_PAYLOAD[self.kind]}"
        if (self.heading is None) != (self.kind not in ("usbl", "camera")):
            return "heading: sent with a USBL or camera fix, and only with one"
        return None


@dataclass
class HistoryEntry:
    """The estimate kept at a past time [s]: the EKF state, the attitude and the velocity."""

    t: float
    x: _array((11,))
    att: _array((6,))
    vel: Vec3


@dataclass
class NavigatorState:
    """What the navigation carries between steps (its figures are the parameters'): the seed and
    the time, the sensors' turn-on biases, clocks and samples in flight, the estimates kept for
    delayed fixes, the counts, and the three filters with their covariances."""

    seed: Annotated[int, Count(0, 2 ** 31 - 1)]
    t: float
    bias_dvl: Vec3
    bias_ahrs: _array((6,))
    bias_depth: float
    bias_imu: Vec3
    clocks: Annotated[dict[str, SampleClock], Keys(_SENSORS)]
    pending: Annotated[list[PendingSample], Items(10_000)]
    history: Annotated[list[HistoryEntry], Items(10_000)]
    counts: Annotated[dict[str, Annotated[int, Count(0)]], Keys(_COUNTS)]
    att: _array((6,))
    x: _array((11,))
    P: _array((11, 11))
    dock_psi: float
    dock_psi_var: float
    vel: _array((3, 2))
    Pv: _array((3, 2, 2))
    imu_prev: tuple[float, Vec3]
    cur_nis: Vec3
    cur: _array((3, "c"))
    Pc: _array((3, "c", "c"))
    omega_e: Optional[float]


class Truth:
    """The true signals at one instant, as the FMU's inputs carry them.

    nu (6,) body velocities over ground [m/s, rad/s]; eta (6,) [X Y Z phi theta
    psi]; current, current_dot (3,) the water at the vehicle [NED]; dock,
    dock_velocity (3,) [NED]; dock_psi the docking axis heading [rad]; dock_z_mean the
    heave's mean depth [m] (None: not known), for the prior only.
    """

    def __init__(self, nu, eta, current, current_dot, dock, dock_velocity, dock_psi, dock_z_mean=None):
        self.nu, self.eta = np.asarray(nu, float), np.asarray(eta, float)
        self.current, self.current_dot = np.asarray(current, float), np.asarray(current_dot, float)
        self.dock, self.dock_velocity = np.asarray(dock, float), np.asarray(dock_velocity, float)
        self.dock_z_mean = dock_z_mean
        self.dock_psi = float(dock_psi)


def _kf_update(x, P, innovation, H, R, gate=_GATE):
    """Joseph-form Kalman update; returns (x, P, correction, NIS) or None if gated out.

    NIS is the innovation's squared Mahalanobis distance (1 per dimension on average when
    the filter's model fits)."""
    S = H @ P @ H.T + R
    Si = np.linalg.inv(S)
    nis = float(innovation @ Si @ innovation)
    if gate is not None and nis > gate * len(innovation):
        return None
    K = P @ H.T @ Si
    dx = K @ innovation
    IKH = np.eye(len(x)) - K @ H
    return x + dx, IKH @ P @ IKH.T + K @ R @ K.T, dx, nis


def _cv_predict(x, P, h, q):
    """[value, rate] per row, white-noise rate of the rate (spectral density q)."""
    F = np.array([[1.0, h], [0.0, 1.0]])
    Q = q * np.array([[h ** 3 / 3, h ** 2 / 2], [h ** 2 / 2, h]])
    return x @ F.T, F @ P @ F.T + Q


def _swell_predict(x, P, h, omega_e, scale):
    """[mean, p, s] per row: the mean a random walk, (p, s) an oscillator at omega_e
    (p' = omega_e s, s' = -omega_e p), their process noise times ``scale``."""
    c, sn = math.cos(omega_e * h), math.sin(omega_e * h)
    F = np.array([[1.0, 0.0, 0.0], [0.0, c, sn], [0.0, -sn, c]])
    Q = scale * h * np.diag([_Q_MEAN, _Q_ORBITAL, _Q_ORBITAL])
    return x @ F.T, F @ P @ F.T + Q


def _water_update(x, P, z, sigma, H):
    """Per axis: a measurement z = H x of the water's velocity some time ago (``H``, one row), not
    gated (a gated-out direct measurement would leave the rate integrating unchecked); the NIS
    per axis."""
    H = np.atleast_2d(H)
    R = np.array([[sigma ** 2]])
    nis = np.zeros(len(x))
    for i in range(len(x)):
        x[i], P[i], _, nis[i] = _kf_update(x[i], P[i], np.array([z[i] - H[0] @ x[i]]), H, R, gate=None)
    return nis


class Navigator:
    """The vehicle's navigation: sensors sampled from the truth, and the filters.

    Call :meth:`measure` at each communication point (it samples the sensors
    due, delivers what has arrived, and updates), read :meth:`estimate`, then
    :meth:`propagate` to the next point.  :meth:`copy` gives an independent
    copy (the FMU measures on a copy until the step is taken).
    """

    def __init__(self, params=NavigationParams(), seed=0, t0=0.0, truth=None):
        p = self.p = params
        self.seed = int(seed)
        self.t = float(t0)
        self.w = 2 * math.pi / p.heave_period
        s = self.seed
        self.bias = {"dvl": p.dvl_bias * bias_draws(s, "dvl", 3),
                     "ahrs": bias_draws(s, "ahrs", 6) * np.array(
                         [p.ahrs_angle_bias, p.ahrs_angle_bias, p.ahrs_heading_bias,
                          p.ahrs_rate_bias, p.ahrs_rate_bias, p.ahrs_rate_bias]),
                     "depth": p.depth_bias * float(bias_draws(s, "depth", 1)[0])}
        self.clocks = {name: SampleClock(t0, getattr(p, f"{name}_period"))
                       for name in ("ahrs", "dvl", "depth", "lbl", "usbl", "camera")}
        self.pending = []           # (t_deliver, t_sample, order, kind, payload)
        self.history = []           # (t, x, attitude) after each measure
        self.counts = {"lbl": 0, "usbl": 0, "camera": 0, "rejected": 0}
        z = draws(s, "prior", 0, 23)[0]
        tr = truth
        # the start: a fix of the vehicle (LBL-grade) and the station's reported position
        self.att = ahrs_sample(tr.nu, tr.eta, p.ahrs_angle_noise, p.ahrs_heading_noise,
                               p.ahrs_rate_noise, self.bias["ahrs"], z[0:6])
        self.x = np.zeros(N)
        self.x[0:2] = tr.eta[0:2] + p.lbl_noise * z[6:8]
        self.x[2] = tr.eta[2] + self.bias["depth"]
        # the station as the vehicle knows it relative to itself (acoustic telemetry, or what
        # a homing left): the vehicle's own error is common to both
        self.x[3:6] = self.x[0:3] + (tr.dock - tr.eta[0:3]) + p.launcher_prior * z[8:11]
        self.x[6:8] = tr.dock_velocity[0:2] + p.drift_prior * z[13:15]
        # the heave: its rate and its excursion from the mean as they are now, each within
        # the prior's spread (as the station's position); the mean depth then follows from
        # the present depth.  Taken as 0 whatever it is, a docking start in a 0.5 m heave
        # would begin up to 0.5 m off with a prior of 0.1 m, and the filter, sure of it,
        # would take 2.5 s of the 4.5 s approach to find the heave
        self.x[8] = self._true_excursion(tr) + p.heave_prior * z[15]
        self.x[9] = -tr.dock_velocity[2] / self.w + p.heave_prior * z[16]
        self.x[5] = self.x[5] - self.x[8]
        sig = [p.lbl_noise, p.lbl_noise, max(p.depth_noise, 0.05)] + [p.launcher_prior] * 3 \
            + [p.drift_prior] * 2 + [p.heave_prior] * 2
        self.P = np.zeros((N, N))
        self.P[0:10, 0:10] = np.diag(np.square(np.maximum(sig, 1e-3)))
        # no prior, no estimate: the bias's row and column stay 0, and the filter is exact
        # as without the state
        self.P[COMPASS_BIAS, COMPASS_BIAS] = p.compass_bias_prior ** 2
        self.P[3:6, 3:6] += self.P[0:3, 0:3]
        self.P[0:3, 3:6] = self.P[3:6, 0:3] = self.P[0:3, 0:3]
        # the mean depth is the present depth less the excursion: it carries the excursion's error
        self.P[5, 5] += self.P[8, 8]
        self.P[5, 8] = self.P[8, 5] = -self.P[8, 8]
        self.dock_psi = tr.dock_psi + p.dock_heading_noise * z[11]
        self.dock_psi_var = max(p.dock_heading_noise, 1e-4) ** 2
        v_bt, v_wt = dvl_sample(tr.nu, tr.eta, tr.current, p.dvl(), p.dvl_water_noise,
                                self.bias["dvl"], z[17:23])
        self.vel = np.column_stack([v_bt, np.zeros(3)])
        self.Pv = np.array([np.diag([max(p.dvl_noise, 1e-3) ** 2, max(p.imu_accel_bias, 1e-4) ** 2])
                            for _ in range(3)])
        self.bias["imu"] = p.imu_accel_bias * bias_draws(s, "imu", 3)
        self._imu_prev = (self.t, tr.nu[0:3].copy())   # the IMU integrates from here
        c0 = rotation_zyx(*self.att[0:3]) @ (v_bt - v_wt)
        self.cur_nis = np.ones(3)    # the current filter's mean NIS per axis (its adaptation)
        # the first current is the bottom track less the water track: both tracks' noise
        var0 = max(p.dvl_water_noise, 1e-3) ** 2 + p.dvl_noise ** 2
        if p.wave_period > 0.0 and p.water_prior > 0.0:
            # a docking start with what a homing's filter leaves: the mean it had settled on and
            # the swell's phase, each within the prior's spread (as the heave's).  From one
            # water-track sample the filter cannot tell the mean from the orbital velocity, and
            # it took most of a swell period, longer than the 4.5 s approach, to find the phase
            zw = draws(s, "water_prior", 0, 6)[0]
            mean = np.array([p.water_mean_x, p.water_mean_y, p.water_mean_z]) + p.water_prior * zw[0:3]
            rate = np.asarray(tr.current_dot, float) / (2 * math.pi / p.wave_period)
            self.cur = np.column_stack([mean, c0 - mean, rate + p.water_prior * zw[3:6]])
            # the orbital state is the sample less the mean, so it carries the mean's error with
            # the opposite sign: their sum, the water at the vehicle, is known to the water
            # track's noise (a diagonal prior believed it 2 sigma^2 less well)
            s2 = p.water_prior ** 2
            self.Pc = np.array([[[s2, -s2, 0.0], [-s2, var0 + s2, 0.0], [0.0, 0.0, s2]]
                                for _ in range(3)])
        elif p.wave_period > 0.0:    # [mean, p, s] per axis, see _Q_MEAN
            self.cur = np.column_stack([c0, np.zeros(3), np.zeros(3)])
            self.Pc = np.array([np.diag([var0 + _ORBITAL_PRIOR ** 2] + [_ORBITAL_PRIOR ** 2] * 2)
                                for _ in range(3)])
        else:                        # [value, rate] per axis
            self.cur = np.column_stack([c0, np.zeros(3)])
            self.Pc = np.array([np.diag([var0, 0.01]) for _ in range(3)])
        self._omega_e = self._encounter_frequency(rotation_zyx(*self.att[0:3]) @ v_bt)
        self.history.append((self.t, self.x.copy(), self.att.copy(), self.vel[:, 0].copy()))

    @staticmethod
    def _true_excursion(tr):
        """The docking point's excursion from the heave's mean depth now [m], for the prior; 0
        where the mean is not known (or not wired: an input left at 0 puts it metres off)."""
        if tr.dock_z_mean is None or not math.isfinite(tr.dock_z_mean):
            return 0.0
        excursion = float(tr.dock[2] - tr.dock_z_mean)
        return excursion if abs(excursion) <= _MAX_HEAVE else 0.0

    def copy(self):
        """An independent copy (the FMU measures on one until the step is taken).

        Only what :meth:`measure` and :meth:`propagate` change in place is copied: the
        filter arrays, the clocks and the lists.  History and queue entries are replaced,
        never changed in place, so they are shared.  (A deepcopy took 0.5 ms a step.)
        """
        new = object.__new__(Navigator)
        new.__dict__.update(self.__dict__)
        for name in ("x", "P", "att", "vel", "Pv", "cur", "Pc", "cur_nis"):
            setattr(new, name, getattr(self, name).copy())
        new.clocks = {k: copy.copy(c) for k, c in self.clocks.items()}
        new.pending, new.history, new.counts = list(self.pending), list(self.history), dict(self.counts)
        return new

    # -- its state as data --------------------------------------------------------
    def state(self) -> NavigatorState:
        """What it carries between steps (see :class:`NavigatorState`)."""
        def payload(kind, value):
            if kind == "dvl":
                return np.r_[value[0], value[1]], None
            if kind in ("usbl", "camera"):
                return np.asarray(value[0], float), float(value[1])
            return np.atleast_1d(np.asarray(value, float)).copy(), None
        pending = [PendingSample(t_d, t_s, order, kind, *payload(kind, value))
                   for t_d, t_s, order, kind, value in self.pending]
        b = self.bias
        return NavigatorState(self.seed, self.t, b["dvl"], b["ahrs"], b["depth"], b["imu"], dict(self.clocks),
                              pending, [HistoryEntry(*e) for e in self.history], dict(self.counts), self.att,
                              self.x, self.P, self.dock_psi, self.dock_psi_var, self.vel, self.Pv,
                              self._imu_prev, self.cur_nis, self.cur, self.Pc, self._omega_e)

    @classmethod
    def from_state(cls, params: NavigationParams, s: NavigatorState) -> "Navigator":
        """The navigation with the figures ``params`` in the state ``s``; ValueError where the
        state does not fit them."""
        columns = 3 if params.wave_period > 0.0 else 2
        if s.cur.shape[1] != columns:
            raise ValueError(f"cur: {s.cur.shape[1]} states per axis, the wave_period takes {columns}")
        if (s.omega_e is None) != (params.wave_period <= 0.0):
            raise ValueError("omega_e: the swell's encounter frequency is kept where wave_period > 0")
        new = object.__new__(cls)
        new.p, new.seed, new.t = params, s.seed, s.t
        new.w = 2 * math.pi / params.heave_period
        new.bias = {"dvl": s.bias_dvl, "ahrs": s.bias_ahrs, "depth": s.bias_depth, "imu": s.bias_imu}
        new.clocks = dict(s.clocks)

        def payload(e):
            if e.kind == "dvl":
                return e.values[:3].copy(), e.values[3:].copy()
            if e.kind in ("usbl", "camera"):
                return e.values, e.heading, params.usbl() if e.kind == "usbl" else params.camera()
            return e.values[0] if e.kind == "depth" else e.values
        new.pending = [(e.t_deliver, e.t_sample, e.order, e.kind, payload(e)) for e in s.pending]
        new.history = [(e.t, e.x, e.att, e.vel) for e in s.history]
        new.counts = dict(s.counts)
        new.att, new.x, new.P, new.dock_psi, new.dock_psi_var = s.att, s.x, s.P, s.dock_psi, s.dock_psi_var
        new.vel, new.Pv, new._imu_prev, new.cur_nis = s.vel, s.Pv, s.imu_prev, s.cur_nis
        new.cur, new.Pc, new._omega_e = s.cur, s.Pc, s.omega_e
        return new

    # -- sensors -----------------------------------------------------------------
    def _sample(self, t, tr):
        """Take the samples due at t from the truth; queue them for delivery."""
        p, s = self.p, self.seed
        R = rotation_zyx(*tr.eta[3:6])
        rel_body = R.T @ (tr.dock - tr.eta[0:3])
        for order, name in enumerate(("ahrs", "dvl", "depth", "lbl", "usbl", "camera")):
            k = self.clocks[name].due(t)
            if k is None or (name in ("usbl", "camera") and not p.station):
                continue
            z, u = draws(s, name, k, 6)
            latency = getattr(p, f"{name}_latency")
            if name == "ahrs":
                payload = ahrs_sample(tr.nu, tr.eta, p.ahrs_angle_noise, p.ahrs_heading_noise,
                                      p.ahrs_rate_noise, self.bias["ahrs"], z)
            elif name == "dvl":
                payload = dvl_sample(tr.nu, tr.eta, tr.current, p.dvl(), p.dvl_water_noise,
                                     self.bias["dvl"], z)
            elif name == "depth":
                payload = depth_sample(tr.eta[2], p.depth(), self.bias["depth"], z[0])
            elif name == "lbl":
                payload = lbl_sample(tr.eta[0], tr.eta[1], p.lbl(), z)
            else:
                spec = p.usbl() if name == "usbl" else p.camera()
                fix = ranging_sample(rel_body, spec, z[0:3], u)
                if fix is None:
                    continue
                if spec.acoustic:
                    latency += float(np.linalg.norm(rel_body)) / SOUND_SPEED
                heading = tr.dock_psi + p.dock_heading_noise * z[3]
                payload = (fix, heading, spec)
            self.pending.append((t + latency, t, order, name, payload))

    def _at(self, t_s):
        """(x, attitude, velocity) of the estimate at the sample time t_s (the nearest kept)."""
        if abs(t_s - self.t) < 1e-9:
            return self.x, self.att, self.vel[:, 0]
        return min(self.history, key=lambda e: abs(e[0] - t_s))[1:]

    def _station_transition(self, dt):
        """Phi of the station's states [3:10] over dt (negative: back in time)."""
        F = np.eye(7)
        F[0, 3] = F[1, 4] = dt
        c, s = math.cos(self.w * dt), math.sin(self.w * dt)
        F[5:7, 5:7] = [[c, -s], [s, c]]
        return F

    def _joint_update(self, z, H, R, t_s):
        """A (possibly delayed) measurement z = H x(t_s) + noise of the position-and-station state."""
        x_s = self._at(t_s)[0]
        delay = self.t - t_s
        He = H.copy()
        He[:, 3:10] = H[:, 3:10] @ self._station_transition(-delay)
        out = _kf_update(self.x, self.P, z - H @ x_s, He, R)
        if out is None:
            self.counts["rejected"] += 1
            return False
        self.x, self.P, dx, _ = out
        for i, (ti, xi, ai, vi) in enumerate(self.history):
            xi = xi.copy()
            xi[0:3] += dx[0:3]
            xi[3:10] += self._station_transition(ti - self.t) @ dx[3:10]
            xi[COMPASS_BIAS] += dx[COMPASS_BIAS]
            self.history[i] = (ti, xi, ai, vi)
        return True

    def _imu(self, t, tr):
        """Integrate the IMU's delta-velocity since the last call into the velocity filter."""
        t_prev, nu_prev = self._imu_prev
        dt = t - t_prev
        self._imu_prev = (t, tr.nu[0:3].copy())
        if dt <= 0.0:
            return
        z = draws(self.seed, "imu", int(round(t * 1e6)), 3)[0]
        dv = tr.nu[0:3] - nu_prev + dt * self.bias["imu"] + self.p.imu_accel_noise * math.sqrt(dt) * z
        F = np.array([[1.0, -dt], [0.0, 1.0]])
        Q = np.diag([(self.p.imu_accel_noise ** 2) * dt + 1e-10, _Q_ACCEL_BIAS * dt])
        for i in range(3):
            self.vel[i] = F @ self.vel[i] + np.array([dv[i], 0.0])
            self.Pv[i] = F @ self.Pv[i] @ F.T + Q

    def _dvl_velocity(self, v_bt, t_s):
        """A (delayed) bottom-track fix of the velocity: compared with the estimate at t_s."""
        delay = self.t - t_s
        v_s = self._at(t_s)[2]
        H = np.array([[1.0, delay]])      # v(t_s) = v(t) - (increments) + b * delay
        R = np.array([[max(self.p.dvl_noise, 1e-4) ** 2]])
        dv = np.zeros(3)
        for i in range(3):
            out = _kf_update(self.vel[i], self.Pv[i], np.array([v_bt[i] - v_s[i]]), H, R)
            if out is not None:
                self.vel[i], self.Pv[i] = out[0], out[1]
                dv[i] = out[2][0]
        self.history = [(ti, xi, ai, vi + dv) for ti, xi, ai, vi in self.history]

    def _deliver(self, kind, t_s, payload):
        p = self.p
        delay = self.t - t_s
        if kind == "ahrs":
            self.att = payload
        elif kind == "dvl":
            v_bt, v_wt = payload
            self._dvl_velocity(v_bt, t_s)
            c = self._rotation(t_s) @ (v_bt - v_wt)
            nis = _water_update(self.cur, self.Pc, c, max(math.hypot(p.dvl_noise, p.dvl_water_noise), 1e-4),
                             self._water_row(delay))
            self.cur_nis += min(p.dvl_period / _NIS_TAU, 1.0) * (nis - self.cur_nis)
        elif kind == "depth":
            H = np.zeros((1, N))
            H[0, 2] = 1.0
            self._joint_update(np.array([payload]), H, np.array([[max(p.depth_noise, 1e-4) ** 2]]), t_s)
        elif kind == "lbl":
            if float(np.linalg.norm(self.x[3:6] - self.x[0:3])) < p.docking_range:
                return      # docking: relative navigation only (paper sec. 4)
            H = np.zeros((2, N))
            H[0, 0] = H[1, 1] = 1.0
            if self._joint_update(payload, H, np.eye(2) * max(p.lbl_noise, 1e-3) ** 2, t_s):
                self.counts["lbl"] += 1
        else:
            fix, heading, spec = payload
            Rb = self._rotation(t_s)
            x_s, att = self._at(t_s)[0:2]
            # the fix's covariance linearised about the predicted point, as an EKF's R is: about
            # the measured one, the tight range axis would lean with each fix's bearing error, and
            # the update draw the station out along the line of sight by about r s^2 / 2 per angle
            # (15-20 cm at 300 m for a 1 deg USBL, at 3-5 times the filter's belief)
            predicted = Rb.T @ (x_s[3:6] - x_s[0:3] + np.array([0.0, 0.0, x_s[8]]))
            cov = ranging_covariance(predicted, spec)
            fix = ranging_debiased(fix, spec)
            # the attitude's error turns the fix too, each angle about its own axis: the
            # heading's only sideways.  (Taken as the largest noise about every axis, it would count
            # a fix's depth 1.6 times noisier than it is, 6.3 against 3.9 cm at 10 m, and the
            # heave's mean, which the fixes' depth carries, would come late.)  Roll and pitch have
            # no bias state: their bias is counted in each fix's spread.  The compass's is not
            # (where it is not estimated): it turns the whole picture about the vehicle, which
            # the docking flies in, and counted per fix it slows the lateral fixes' take-up
            # (docs/design/navigation-filter.md).  Linearised about the predicted point too, as
            # the range term is
            angle = math.hypot(p.ahrs_angle_noise, p.ahrs_angle_bias)
            attitude = (att[0], att[1], att[2] - x_s[COMPASS_BIAS])     # the compass debiased
            cov = Rb @ cov @ Rb.T + attitude_turn_covariance(predicted, attitude,
                                                             angle, p.ahrs_heading_noise)
            y = Rb @ fix
            H = np.zeros((3, N))
            H[:, 0:3] = -np.eye(3)
            H[:, 3:6] = np.eye(3)
            H[2, 8] = 1.0
            # the fix turned to NED by psi_m - b_hat: off the true line of sight by b - b_hat,
            # y = d + (b - b_hat) J.  The update's model is linear, z = H x with the column J
            # for b, so it is handed z = y + b_hat J (the fix turned by psi_m alone, to first
            # order): handing it y would count b_hat twice, 5 cm at 10 m for a 0.5 deg bias
            H[0, COMPASS_BIAS], H[1, COMPASS_BIAS] = -y[1], y[0]
            z = y + H[:, COMPASS_BIAS] * self._at(t_s)[0][COMPASS_BIAS]
            if self._joint_update(z, H, cov + np.eye(3) * 1e-6, t_s):
                self.counts[kind] += 1
            if kind == "usbl":         # the station's heading, sent in the reply
                var = max(p.dock_heading_noise, 1e-4) ** 2
                k = self.dock_psi_var / (self.dock_psi_var + var)
                self.dock_psi += k * math.remainder(heading - self.dock_psi, 2 * math.pi)
                self.dock_psi_var *= 1.0 - k

    def measure(self, t, truth):
        """Sample the sensors due at t, deliver what has arrived by t, and update."""
        self.t = float(t)
        self._imu(self.t, truth)
        self._sample(t, truth)
        due = sorted((e for e in self.pending if e[0] <= t + 1e-9), key=lambda e: (e[1], e[2]))
        self.pending = [e for e in self.pending if e[0] > t + 1e-9]
        for _, t_s, _, kind, payload in due:
            self._deliver(kind, t_s, payload)
        self.history = [e for e in self.history if self.t - e[0] <= HISTORY and e[0] < self.t - 1e-9]
        self.history.append((self.t, self.x.copy(), self.att.copy(), self.vel[:, 0].copy()))

    def _rotation(self, t_s):
        """Body to NED at t_s, from the AHRS attitude then, its heading less the compass bias."""
        x_s, att = self._at(t_s)[0:2]
        return rotation_zyx(att[0], att[1], att[2] - x_s[COMPASS_BIAS])

    def propagate(self, h):
        """Dead-reckon and predict every filter to t + h."""
        R = self._rotation(self.t)
        F = np.eye(N)
        F[3:10, 3:10] = self._station_transition(h)
        v_ned = R @ self.vel[:, 0]
        # the position turned by a compass bias b: d(R v)/d(psi) = (-v_E, v_N), psi = psi_m - b
        F[0, COMPASS_BIAS], F[1, COMPASS_BIAS] = h * v_ned[1], -h * v_ned[0]
        x = self.x.copy()
        x[3:10] = F[3:10, 3:10] @ self.x[3:10]
        x[0:3] += h * v_ned
        q_across = (self.p.dead_reckoning_noise(math.hypot(v_ned[0], v_ned[1]))
                    if self.p.compass_bias_prior > 0 else _Q_POSITION)
        Q = np.diag([q_across * h] * 2 + [_Q_POSITION * h] + [_Q_STATION * h] * 3 + [_Q_DRIFT * h] * 2
                    + [_Q_STATION * h] * 2 + [_Q_COMPASS * h if self.p.compass_bias_prior > 0 else 0.0])
        Q[0:3, 0:3] += R @ np.diag(self.Pv[:, 0, 0]) @ R.T * h * h
        self.x, self.P = x, F @ self.P @ F.T + Q
        self._omega_e = self._encounter_frequency(v_ned)
        for i in range(3):
            scale = max(self.cur_nis[i], 1.0) ** 2
            if self._omega_e is None:
                q = min(_Q_CURRENT * scale, _Q_CURRENT_MAX)
                self.cur[i], self.Pc[i] = _cv_predict(self.cur[i], self.Pc[i], h, q)
            else:
                self.cur[i], self.Pc[i] = _swell_predict(self.cur[i], self.Pc[i], h, self._omega_e,
                                                         min(scale, _Q_CURRENT_MAX / _Q_CURRENT))
        self.t += h

    def _encounter_frequency(self, v_ned):
        """The frequency at which the vehicle, at ground velocity v_ned, meets the swell
        [rad/s]; None without a swell (see _Q_MEAN)."""
        if self.p.wave_period <= 0.0:
            return None
        omega = 2 * math.pi / self.p.wave_period
        d = (math.cos(self.p.wave_direction), math.sin(self.p.wave_direction))
        return max(omega - omega * omega / _G * (d[0] * v_ned[0] + d[1] * v_ned[1]), 0.2 * omega)

    def _water_row(self, delay):
        """H of a water-velocity measurement ``delay`` seconds old."""
        if self._omega_e is None:
            return np.array([1.0, -delay])
        a = self._omega_e * delay
        return np.array([1.0, math.cos(a), -math.sin(a)])

    # -- what the autopilot reads --------------------------------------------------
    def estimate(self):
        """The navigation solution: name -> value (the FMU's outputs, without the suffix)."""
        x, a = self.x, self.att
        out = dict(zip(("u", "v", "w"), self.vel[:, 0]))
        out.update(zip(("p", "q", "r"), a[3:6]))
        out.update(zip(("X", "Y", "Z"), x[0:3]))
        out.update(phi=a[0], theta=a[1], psi=a[2] - x[COMPASS_BIAS])
        if self._omega_e is None:
            water, rate = self.cur[:, 0], self.cur[:, 1]
        else:       # the mean plus the orbital velocity; the local rate omega s (see _Q_MEAN)
            water, rate = self.cur[:, 0] + self.cur[:, 1], 2 * math.pi / self.p.wave_period * self.cur[:, 2]
        out.update(zip(("current_x", "current_y", "current_z"), water))
        out.update(zip(("current_dot_x", "current_dot_y", "current_dot_z"), rate))
        out.update(launcher_X=x[3], launcher_Y=x[4], launcher_Z=x[5] + x[8], launcher_vx=x[6],
                   launcher_vy=x[7], launcher_vz=-self.w * x[9], launcher_psi=self.dock_psi,
                   launcher_Z_mean=x[5])
        return {k: float(v) for k, v in out.items()}

    def position_sigma(self):
        """1-sigma horizontal position error the filter believes [m]."""
        return math.sqrt(self.P[0, 0] + self.P[1, 1])

    def relative_sigma(self):
        """1-sigma error of the station relative to the vehicle the filter believes [m]."""
        D = np.zeros((3, N))
        D[:, 0:3], D[:, 3:6] = -np.eye(3), np.eye(3)
        D[2, 8] = 1.0
        return math.sqrt(float(np.trace(D @ self.P @ D.T)))
