# navigation_floor.py - the best position error a set of sensor figures allows
"""The floor of the navigation: what no filter on these sensors can beat.

On a straight run at speed U along north, the cross-track position error of
dead reckoning grows with two things the LBL fixes must correct:

* a white velocity error, the DVL's bottom-track noise and the compass's
  noise turned into a cross-track velocity by U: spectral density
  ``q = sigma_dvl^2 T_dvl + (U sigma_psi)^2 T_ahrs`` [m^2/s];
* a constant velocity bias, the compass's bias times U and the DVL's bias:
  ``sigma_b^2 = (U sigma_psi_b)^2 + sigma_dvl_b^2``.

The Kalman filter of that two-state model, [e, b] with e' = b + white noise
and b' = 0, fed the fixes (one at t = 0, then every ``lbl_period``, noise
``lbl_noise``), is the minimum-variance estimator: its covariance is the
floor.  It leaves out the fixes' latency, which only makes a real filter
worse.  A heading filtered on the gyros could lower the compass-noise share
of q alone: with no compass noise at all the floor from 40 to 80 s stays
42-49 cm on the shipped 1 m fixes every 5 s, and is 1.3-1.7 cm instead of
1.5-1.8 cm on 5 cm fixes each second.  The depth has no
such floor to reach: the pressure cell's bias is not observable from any
sensor the vehicle has, so its error stays ``depth_bias``.
"""
import math

import numpy as np

from auvdock_navigation.parameters import NavigationParams

__all__ = ["cross_track_floor", "depth_floor"]


def cross_track_floor(params: NavigationParams = NavigationParams(), speed: float = 2.0,
                      duration: float = 80.0, h: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """1-sigma cross-track position error of the best filter on a straight run, over time.

    Parameters
    ----------
    params : NavigationParams
        The sensor figures (``dvl_noise``, ``dvl_period``, ``dvl_bias``,
        ``ahrs_heading_noise``, ``ahrs_period``, ``ahrs_heading_bias``,
        ``lbl_noise``, ``lbl_period`` are used).
    speed : float
        Speed over ground [m/s].
    duration : float
        Length of the run [s].
    h : float
        Time step of the covariance propagation [s].

    Returns
    -------
    t : ndarray
        Times [s], from h to duration.
    sigma : ndarray
        The floor at each time [m], after the fix of that time if one falls there.
    """
    p = params
    q = p.dead_reckoning_noise(speed)
    r = max(p.lbl_noise, 1e-6) ** 2
    F = np.array([[1.0, h], [0.0, 1.0]])
    Q = np.diag([q * h, 0.0])
    H = np.array([[1.0, 0.0]])
    # the start: one fix, and the bias as the figures give it
    P = np.diag([r, (speed * p.ahrs_heading_bias) ** 2 + p.dvl_bias ** 2])
    steps = int(round(duration / h))
    every = max(int(round(p.lbl_period / h)), 1)
    sigma = np.empty(steps)
    for k in range(1, steps + 1):
        P = F @ P @ F.T + Q
        if k % every == 0:
            K = P @ H.T / (H @ P @ H.T + r)
            P = (np.eye(2) - K @ H) @ P
        sigma[k - 1] = math.sqrt(P[0, 0])
    return h * np.arange(1, steps + 1), sigma


def depth_floor(params: NavigationParams = NavigationParams()) -> float:
    """1-sigma depth error no filter can beat [m]: the pressure cell's turn-on bias.

    Parameters
    ----------
    params : NavigationParams
        The sensor figures (``depth_bias``).

    Returns
    -------
    float
        The floor [m].
    """
    return float(params.depth_bias)
