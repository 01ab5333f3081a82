# toy_clock_fmu.py - test FMU: outputs the time at the end of each step (NaN from nan_from on)
import math

from pythonfmu import Fmi2Causality

from auvdock_fmu_base.checked_slave import CheckedSlave


class ToyClock(CheckedSlave):
    """Output t_out = the time reached; NaN once t passes nan_from (to test the master)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._t = 0.0
        self.nan_from = 1e9
        self.add_variable("t_out", causality=Fmi2Causality.output, unit="s",
                          description="time at the end of the last step", getter=lambda: self._t)
        self.add_variable("nan_from", causality=Fmi2Causality.parameter, unit="s",
                          description="from this time on t_out is NaN")

    def initialize(self, start_time):
        self._t = start_time

    def advance(self, t, h):
        self._t = t + h if t + h < self.nan_from else math.nan
