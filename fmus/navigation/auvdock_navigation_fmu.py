# auvdock_navigation_fmu.py - pythonfmu shell of the vehicle's navigation; no filter here
"""Navigation FMU: the sensors of sec. 4 sampled from the truth, fused into what the autopilot reads."""
from dataclasses import dataclass, fields
from typing import Optional

from pythonfmu import DefaultExperiment

from auvdock_fmu_base.checked_slave import CheckedSlave
from auvdock_fmu_base.signals import (
    CURRENT,
    CURRENT_RATE,
    LAUNCHER,
    NAVIGATED,
    RIGID_BODY_STATES,
    navigated,
)
from auvdock_navigation.estimator import Navigator, NavigatorState, Truth
from auvdock_navigation.interface import COUNTS, VARIABLES
from auvdock_navigation.parameters import NavigationParams


@dataclass
class NavigationModelState:
    """What the navigation FMU carries between steps: the communication point its filter is at
    [s], and the filter (None before the first step, and with perfect navigation)."""

    t: float
    nav: Optional[NavigatorState]


class Navigation(CheckedSlave):
    """REMUS-class navigation: DVL, AHRS, depth, LBL, USBL/SSBL and camera, fused by Kalman filters."""

    author = "auvdock"
    description = ("AUV navigation: sensors sampled from the true vehicle, water and station "
                   "signals (inputs, named as the plant's and the launcher's outputs), with noise, "
                   "bias, latency and dropouts, fused into the estimates the autopilot reads "
                   "(outputs <name>_nav); perfect = true passes the truth through. NED earth frame, "
                   "body frame, SI units, rad")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._nav = None           # the filter at the present communication point, before its measurements
        self._solved = None        # (estimate, filter after the measurements) for the present inputs
        self._t = 0.0
        getters = {**{navigated(n): (lambda n=n: self._solution()[0][n]) for n in NAVIGATED},
                   **{name: (lambda k=key: self._solution()[2].get(k, 0))
                      for name, (key, _) in COUNTS.items()},
                   "position_sigma": lambda: self._solution()[3][0],
                   "relative_sigma": lambda: self._solution()[3][1]}
        self.register_variables(VARIABLES, getters)

    # -- the present inputs --------------------------------------------------------
    def _truth(self):
        g = lambda names: [getattr(self, n) for n in names]  # noqa: E731
        return Truth(g(RIGID_BODY_STATES[0:6]), g(RIGID_BODY_STATES[6:12]), g(CURRENT), g(CURRENT_RATE),
                     g(LAUNCHER[0:3]), g(LAUNCHER[3:6]), self.launcher_psi,
                     self.launcher_Z_mean)   # (the mean depth is estimated; its input sets the prior)

    def _params(self):
        p = NavigationParams(**{f.name: (bool if isinstance(f.default, bool) else float)(
                                    getattr(self, f.name)) for f in fields(NavigationParams)})
        problems = p.problems()
        if problems:
            raise ValueError("; ".join(problems))
        return p

    def _solution(self):
        """(estimate, filter after measuring, counts, (position sigma, relative sigma)) at the
        present communication point from the present inputs; computed once per set of inputs."""
        if self._solved is None:
            truth = self._truth()
            if self.perfect:
                est = {n: float(getattr(self, n)) for n in NAVIGATED}
                self._solved = (est, None, {}, (0.0, 0.0))
            else:
                # before the first step the filter starts from the inputs as they are now
                # (the host may set them more than once in initialisation mode)
                nav = self._nav.copy() if self._nav is not None else \
                    Navigator(self._params(), self.seed, self._t, truth)
                nav.measure(self._t, truth)
                self._solved = (nav.estimate(), nav, dict(nav.counts),
                                (nav.position_sigma(), nav.relative_sigma()))
        return self._solved

    def set_real(self, vrs, values):
        self._solved = None
        super().set_real(vrs, values)

    def set_integer(self, vrs, values):
        self._solved = None
        super().set_integer(vrs, values)

    def set_boolean(self, vrs, values):
        self._solved = None
        super().set_boolean(vrs, values)

    def initialize(self, start_time):
        self._t = float(start_time)
        self._solved, self._nav = None, None
        self._params()          # refuse bad figures here, with their names

    def model_state_spec(self):
        return NavigationModelState

    def model_state(self):
        return NavigationModelState(self._t, None if self._nav is None else self._nav.state())

    def set_model_state(self, state):
        # what the outputs show follows from the filter and the inputs: computed when read
        self._nav = None if state.nav is None else Navigator.from_state(self._params(), state.nav)
        self._t, self._solved = state.t, None

    def advance(self, t, h):
        # measure at t on the inputs of t (the estimate the outputs showed), then predict to t + h
        _, nav, _, _ = self._solution()
        if nav is not None:
            nav.propagate(h)
            self._nav = nav
        self._t = t + h
        self._solved = None
