# integration.py - fixed-step Runge-Kutta sub-stepping inside a communication step
"""Classical RK4 on a fixed grid t0 + k h, the grid counted, not accumulated (shared by every FMU)."""
from collections.abc import Callable
import math
from typing import Any

import numpy as np

__all__ = ["rk4_step", "integrate_fixed"]


def rk4_step(f: Callable[..., np.ndarray], t: float, x: np.ndarray, h: float, *args: Any) -> np.ndarray:
    """One classical fourth-order Runge-Kutta step of x_dot = f(t, x, *args)."""
    k1 = f(t, x, *args)
    k2 = f(t + 0.5 * h, x + 0.5 * h * k1, *args)
    k3 = f(t + 0.5 * h, x + 0.5 * h * k2, *args)
    k4 = f(t + h, x + h * k3, *args)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def integrate_fixed(f: Callable[..., np.ndarray], t0: float, x0: np.ndarray, duration: float, h_max: float,
                    *args: Any) -> np.ndarray:
    """Advance x over [t0, t0 + duration] in equal RK4 sub-steps no longer than h_max.

    The number of sub-steps is ceil(duration / h_max) (with a relative
    tolerance of 1e-9, so 0.1 / 0.01 gives exactly 10), so the sub-steps
    tile the interval exactly.
    """
    n = max(1, math.ceil(duration / h_max - 1e-9))
    h = duration / n
    x = x0
    for k in range(n):
        x = rk4_step(f, t0 + k * h, x, h, *args)
    return x
