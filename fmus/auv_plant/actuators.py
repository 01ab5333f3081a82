# actuators.py - command saturation, first-order lag and rate limit
"""Propeller and fin servos: x_dot = clip((sat(x_cmd) - x) / T, -rate, rate)."""
import numpy as np

__all__ = ["saturate_commands", "actuator_rates"]


def saturate_commands(p, cmd):
    """Clip [n, delta_r, delta_sp, delta_ss] commands to +-n_max [rps] and +-fin_max [rad]."""
    lim = np.array([p.n_max, p.fin_max, p.fin_max, p.fin_max])
    return np.clip(cmd, -lim, lim)


def actuator_rates(p, cmd, actual):
    """Rates of the actual actuator positions for a (saturated) command."""
    tau = np.array([p.T_prop, p.T_fin, p.T_fin, p.T_fin])
    rate = np.array([p.prop_rate_max, p.fin_rate_max, p.fin_rate_max, p.fin_rate_max])
    return np.clip((saturate_commands(p, cmd) - actual) / tau, -rate, rate)
