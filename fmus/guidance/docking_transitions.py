# docking_transitions.py - the docking guidance's phase changes: one table the guidance runs
"""The rows of the guidance's state machine, (phases, guard, action), tried in order each step.

A guard or an action takes the guidance (:class:`~auvdock_guidance.guidance.DockingGuidance`)
and the step's :class:`Frame`; the actions are the guidance's methods of the same name.
"""
from dataclasses import dataclass
from typing import Optional

import numpy as np

from auvdock_fmu_base.signals import Phase

from .geometry import Situation
from .guidance_state import AxisHold
from .transitions import Transition, transition_diagram_mermaid, transition_table_markdown

__all__ = ["Frame", "TRANSITIONS", "START_PHASES", "state_machine_markdown"]


@dataclass
class Frame:
    """One step as the transitions see it: the situation, the CB's position [m, NED], its
    velocity [m/s, NED] and speed, the position fixes taken so far, and the hull's angle at
    the docking plane [rad] if the nose reached it this step (else None)."""

    s: Situation
    pos: np.ndarray
    vel: np.ndarray
    speed: float
    fixes: int
    at_docking_plane: Optional[float] = None


# -- guards: (guidance, frame) -> bool
def _at_docking_plane(g, f):
    return f.at_docking_plane is not None


def _plan_pending(g, f):
    return g.state.plan is not None


def _no_path(g, f):
    return g.state.follower is None


def _new_fix(g, f):
    return (f.fixes > g.state.fixes_planned
            and g.state.follower.remaining(f.pos) >= g.p.replan_min_remaining)


def _at_docking_start(g, f):
    return (f.s.launcher.position - f.pos) @ f.s.launcher.axis <= g.p.homing_offset


def _stage1_flown(g, f):
    return g.state.follower.passed_end(f.pos - g.stage1_offset(f))


def _path_flown(g, f):
    return g.state.follower.passed_end(f.pos)


# -- actions: (guidance, frame) -> None
def _judge_entry(g, f):
    g.judge_entry(f)


def _plan_homing(g, f):
    g.plan_homing(f)


def _enter_stage1(g, f):
    g.enter_stage1(f)


def _enter_stage1_on_axis(g, f):
    g.enter_stage1(f, AxisHold(f.s.u_dock))


def _to_stage2(g, f):
    g.state.phase = Phase.STAGE2


def _to_run_in(g, f):
    st = g.state
    st.phase, st.follower, st.axis_approach = Phase.RUN_IN, None, True


_ACTIVE = (Phase.HOMING, Phase.STAGE1, Phase.STAGE2, Phase.RETRY, Phase.RUN_IN)
_S, _D, _R = (Phase.STAGE1, Phase.STAGE2), Phase.DOCKED, Phase.RETRY

TRANSITIONS = (
    Transition(_S, "the nose at the docking plane, a plan being made or not",
               "DOCKED if it came through the funnel, else RETRY (a go-around is planned)",
               _at_docking_plane, _judge_entry, (_D, _R)),
    Transition(_ACTIVE, "a plan still being made", "fly the hold (wait for it)", _plan_pending),
    Transition((Phase.HOMING,), "no path yet", "plan the homing path (the line of motion held)",
               _no_path, _plan_homing),
    Transition((Phase.HOMING,), "a new LBL fix, replan_min_remaining or more of the path left",
               "re-plan the homing path from the fixed position (the path held)",
               _new_fix, _plan_homing),
    Transition((Phase.STAGE1,), "no path yet (a docking start)",
               "judge and plan stage 1 (the line of motion held), or RETRY", _no_path,
               _enter_stage1, (_R,)),
    Transition((Phase.RUN_IN,), "homing_offset in front of the launcher",
               "judge and plan: STAGE1 (the axis held), or RETRY", _at_docking_start,
               _enter_stage1_on_axis, (Phase.STAGE1, _R)),
    Transition((Phase.STAGE1,), "the path flown to its end", "STAGE2", _stage1_flown, _to_stage2,
               (Phase.STAGE2,)),
    Transition((Phase.HOMING, _R), "the path flown to its end", "RUN_IN (an approach down the axis)",
               _path_flown, _to_run_in, (Phase.RUN_IN,)),
)
"""The guidance's transitions (:class:`~auvdock_guidance.transitions.Transition` rows), tried in
order each step; DOCKED has none.  ``docs/design/guidance-state-machine.md`` is made from them."""

START_PHASES = (Phase.HOMING, Phase.STAGE1)
"""The phases a run can begin in (the controller's ``start_phase``)."""


def state_machine_markdown() -> str:
    """The table and its diagram in Markdown, as ``docs/design/guidance-state-machine.md`` holds
    them (a test keeps the two the same)."""
    return (transition_table_markdown(TRANSITIONS) + "\n```mermaid\n"
            + transition_diagram_mermaid(TRANSITIONS, START_PHASES) + "```\n")
