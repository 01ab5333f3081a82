# metrics.py - numbers measured from recorded tracks
"""Track measurements: circle fits and steady-turn figures."""
import math

import numpy as np

__all__ = ["fit_circle", "steady_turn"]


def fit_circle(x, y):
    """Least-squares circle through points (Kasa fit): returns (xc, yc, radius, rms residual).

    Solves x^2 + y^2 = 2 a x + 2 b y + c in the least-squares sense; the radius
    is sqrt(c + a^2 + b^2).
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    A = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    a, b, c = np.linalg.lstsq(A, x * x + y * y, rcond=None)[0]
    radius = math.sqrt(c + a * a + b * b)
    rms = float(np.sqrt(np.mean((np.hypot(x - a, y - b) - radius) ** 2)))
    return float(a), float(b), radius, rms


def steady_turn(t, X, Y, u, r, settle=60.0):
    """Radius and speed of a turn, from the samples after ``settle`` seconds.

    Returns
    -------
    dict
        ``radius_m`` (circle fit of the horizontal track), ``radius_rms_m``
        (scatter about it), ``radius_kinematic_m`` (U / |r|), ``u_mps``,
        ``yaw_rate_radps``, ``samples``.
    """
    t = np.asarray(t)
    sel = t >= t[0] + settle
    if sel.sum() < 10:
        raise ValueError(f"fewer than 10 samples after {settle} s")
    _, _, radius, rms = fit_circle(np.asarray(X)[sel], np.asarray(Y)[sel])
    speed = np.hypot(np.gradient(np.asarray(X)[sel], t[sel]), np.gradient(np.asarray(Y)[sel], t[sel]))
    rr = float(np.mean(np.abs(np.asarray(r)[sel])))
    return {"radius_m": radius, "radius_rms_m": rms,
            "radius_kinematic_m": float(np.mean(speed)) / rr if rr > 0 else math.inf,
            "u_mps": float(np.mean(np.asarray(u)[sel])), "yaw_rate_radps": rr,
            "samples": int(sel.sum())}
