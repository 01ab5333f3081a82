# actuators.py - command saturation, first-order lag and rate limit
"""Propeller and fin servos: x_dot = clip((sat(x_cmd) - x) / T, -rate, rate).

With one stern plane (``split_stern_plane`` False) both halves take x_cmd = (delta_sp_cmd +
delta_ss_cmd) / 2, so they move as one and the plane has no roll authority.
"""
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from .parameters import RemusParameters

__all__ = ["saturate_commands", "actuator_rates"]


def saturate_commands(p: RemusParameters, cmd: ArrayLike) -> np.ndarray:
    """Clip [n, delta_r, delta_sp, delta_ss] commands to +-n_max [rps] and +-fin_max [rad]."""
    lim = np.array([p.n_max, p.fin_max, p.fin_max, p.fin_max])
    return np.clip(cmd, -lim, lim)


def actuator_rates(p: RemusParameters, cmd: Sequence[float], actual: Sequence[float]) -> tuple:
    """Rates of the actual actuator positions [n, delta_r, delta_sp, delta_ss] for a (saturated) command.

    A tuple of 4 floats, written in scalars: it runs at every RK4 stage of the plant.
    """
    def rate(c, a, limit, T, rate_max):
        return min(max((min(max(c, -limit), limit) - a) / T, -rate_max), rate_max)
    fin = (p.fin_max, p.T_fin, p.fin_rate_max)
    c_sp, c_ss = cmd[2], cmd[3]
    if not p.split_stern_plane:        # one stern plane: both halves follow the mean command
        c_sp = c_ss = 0.5 * (c_sp + c_ss)
    return (rate(cmd[0], actual[0], p.n_max, p.T_prop, p.prop_rate_max),
            rate(cmd[1], actual[1], *fin), rate(c_sp, actual[2], *fin),
            rate(c_ss, actual[3], *fin))
