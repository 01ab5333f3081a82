# toy_follower_fmu.py - test FMU: holds the input it saw at each doStep (x limited to x_max)
from pythonfmu import Fmi2Causality

from auvdock_fmu_base.checked_slave import CheckedSlave


class ToyFollower(CheckedSlave):
    """y = the value of input x at the last doStep; x is declared in [-1e3, 1.55]."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x = 0.0
        self._y = 0.0
        self.add_variable("x", causality=Fmi2Causality.input, unit="s", vmin=-1e3, vmax=1.55,
                          description="sampled input")
        self.add_variable("y", causality=Fmi2Causality.output, unit="s",
                          description="input held at the last step", getter=lambda: self._y)

    def initialize(self, start_time):
        self._y = self.x

    def advance(self, t, h):
        self._y = self.x
