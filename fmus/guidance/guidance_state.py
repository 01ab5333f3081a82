# guidance_state.py - everything the docking guidance remembers between steps, as plain data
"""The guidance's state (:class:`GuidanceState`), its telemetry (:class:`GuidanceLog`), and what it
hands the control law with each reference (:class:`ApproachContext`).

While a path is planned the vehicle flies a *hold* (:class:`LineHold`,
:class:`AxisHold` or :class:`PathHold`); the planned path begins where the
hold's *lead-in* (:class:`LineLeadIn` or :class:`PathLeadIn`) ends.  Every
optional field has one meaning for None, said where it is declared.
"""
from dataclasses import dataclass, field
from enum import Enum
from typing import Annotated, Optional, Union

import numpy as np

from auvdock_fmu_base.signals import Phase
from auvdock_fmu_base.state_codec import Count, Items, MaybeNan, Num, Shape, Text, Vec3

from .geometry import EntryWatch, HeaveEstimate, LauncherState
from .path_follower import PathFollower
from .predicted_plan import PredictedPlan
from .reference import TrackReference

__all__ = ["GuidanceMemory", "LineHold", "AxisHold", "PathHold", "Hold", "LineLeadIn", "PathLeadIn", "LeadIn",
           "PlanKind", "PlanTarget", "PendingPlan", "Stage1Tracking", "GuidanceState", "GuidanceLog",
           "ApproachContext", "GuidanceStep"]


_Speed = Annotated[float, Num(0.0, 100.0)]             # [m/s]
_Samples = Annotated[np.ndarray, Shape(("n", 3))]
_Tally = Annotated[int, Count(0, 2 ** 31 - 1)]
_Tallies = Annotated[list[_Tally], Items(100_000)]


@dataclass
class LineHold:
    """The straight line of the vehicle's motion when planning began, flown at ``u`` [m/s];
    ``aimed``: with the heave it aims at added (stage 1, as its path is flown)."""

    point: Vec3                # [m, NED]
    direction: Vec3            # unit vector [NED]
    u: _Speed
    aimed: bool


@dataclass
class AxisHold:
    """The docking axis, flown at ``u`` [m/s] (a run-in ends and stage 1 is planned)."""

    u: _Speed


@dataclass
class PathHold:
    """The homing path being re-planned, flown on at ``u`` [m/s]."""

    follower: PathFollower
    u: _Speed


Hold = Union[LineHold, AxisHold, PathHold]


@dataclass
class LineLeadIn:
    """The planned path is joined by the straight line from ``start`` [m, NED] to its first point."""

    start: Vec3


@dataclass
class PathLeadIn:
    """The planned path is joined by these samples of the path flown while it was planned
    (points [m, NED] and the derivatives r', r'' at them)."""

    points: _Samples
    d1: _Samples
    d2: _Samples


LeadIn = Union[LineLeadIn, PathLeadIn]


class PlanKind(Enum):
    """What a path is planned for: its target, speed and planner settings follow from it."""

    HOMING = "homing"          # to run_in_offset in front, at u_home
    DOCKING = "docking"        # stage 1: to stage2_offset in front, at the docking speed
    GO_AROUND = "go-around"    # to retry_offset in front, at u_home


@dataclass
class PlanTarget:
    """Where a plan aims: ``offset`` [m] in front of the launcher as it was when planning began,
    with the water's velocity then [m/s, NED] (the nose's offset is computed in it)."""

    launcher: LauncherState
    offset: float
    current: Vec3


@dataclass
class PendingPlan:
    """A path being planned, a slice per step, and what is flown meanwhile."""

    kind: PlanKind
    task: PredictedPlan
    target: PlanTarget
    hold: Hold
    lead_in: Optional[LeadIn]      # None: the path starts where the vehicle is


@dataclass
class Stage1Tracking:
    """How the stage-1 path is held to the station while it is flown.

    Attributes
    ----------
    station_ref : ndarray (3,)   where the plan has the station now [m, NED] (moved on at ``station_v``)
    station_v : ndarray (3,)     the station's drift the plan predicted [m/s, NED]
    plan_current : ndarray (3,)  the water's velocity when the plan began [m/s, NED]
    arrival_left : float or None the plan's time to its end, counted down [s]; None until the
                                 first step flown on the path measures it
    """

    station_ref: Vec3
    station_v: Vec3
    plan_current: Vec3
    arrival_left: Optional[float] = None


@dataclass
class GuidanceState:
    """What the guidance remembers between steps.

    Attributes
    ----------
    phase : Phase
    plan : PendingPlan or None        the path being planned; None: no plan pending
    follower : PathFollower or None   the path flown (homing, go-around, stage 1); None: no path
    stage1 : Stage1Tracking or None   None until a stage-1 plan is begun
    heave : HeaveEstimate
    entry : EntryWatch                the funnel's watch over the present attempt
    attempts : int                    docking approaches begun (stage 1 entered or judged)
    go_arounds : int                  retry paths begun (a failed judgement or a missed cage)
    axis_approach : bool              the approach came down the docking axis from the run-in
                                      (after a homing or a go-around), not from a docking start
    fixes_planned : int               position fixes taken when the homing path was last planned
    """

    phase: Phase
    plan: Optional[PendingPlan] = None
    follower: Optional[PathFollower] = None
    stage1: Optional[Stage1Tracking] = None
    heave: HeaveEstimate = field(default_factory=HeaveEstimate)
    entry: EntryWatch = field(default_factory=EntryWatch)
    attempts: _Tally = 0
    go_arounds: _Tally = 0
    axis_approach: bool = False
    fixes_planned: _Tally = 0

    def state_problem(self):
        """What the step could not fly from (a state restored from elsewhere), or None."""
        if self.plan is None and self.follower is None and self.phase == Phase.RETRY:
            return "follower: a go-around with neither a path nor a plan"
        if self.plan is None and self.follower is not None and self.phase == Phase.STAGE1 \
                and self.stage1 is None:
            return "stage1: a stage-1 path flown without its tracking"
        return None


@dataclass
class GuidanceLog:
    """What the guidance reports besides the reference (telemetry: nothing is steered by it)."""

    path_error: float = 0.0
    replans: _Tallies = field(default_factory=list)       # iterations of each stage-1 prediction
    judgement_failures: _Tally = 0
    hull_angle_at_docking: MaybeNan = float("nan")   # hull x axis to the docking axis [rad]; nan: none yet
    plans: _Tally = 0               # paths planned (each a whole Fig. 5 prediction)
    plan_fallbacks: _Tally = 0      # of their iterations, those with no feasible cubic (Dubins flown)
    plan_slices: _Tallies = field(default_factory=list)   # control steps each plan took
    # messages for the host's log, taken by the shell
    events: Annotated[list[Annotated[str, Text(max_len=8192)]], Items(1000)] = field(default_factory=list)


@dataclass
class GuidanceMemory:
    """The guidance as the FMU state saves it: its state and its telemetry."""

    state: GuidanceState
    log: GuidanceLog


@dataclass(frozen=True)
class ApproachContext:
    """What the control law may know of the approach, handed on with each reference.

    Attributes
    ----------
    phase : Phase
    attempts : int        docking approaches begun (0 before the first); each gathers its own
                          integral states
    go_arounds : int      retry paths begun: after one the steering is gentler
    axis_approach : bool  the approach came down the docking axis, settled on it: the dive
                          mode may fly its approach gains
    """

    phase: Phase = Phase.SETPOINT
    attempts: int = 0
    go_arounds: int = 0
    axis_approach: bool = False


@dataclass(frozen=True)
class GuidanceStep:
    """One step's output: the reference to track and the approach's context."""

    reference: TrackReference
    context: ApproachContext
