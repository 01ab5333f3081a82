"""The guidance's state machine: one table, run in order, documented from itself; and its state,
saved as plain data, resumes a homing plan bit for bit (in-process: no FMU is built)."""
import math
from pathlib import Path

import numpy as np
import pytest

from auvdock_fmu_base.signals import Phase
from auvdock_fmu_base.state_codec import decode_state, encode_state
from auvdock_guidance.docking_transitions import START_PHASES, TRANSITIONS, state_machine_markdown
from auvdock_guidance.guidance import DockingGuidance, GuidanceParams, LauncherState
from auvdock_guidance.guidance_state import GuidanceMemory, PathHold
from auvdock_guidance.transitions import Transition, run_transitions
from auvdock_launcher.motion import LauncherMotion, docking_point, docking_velocity

pytestmark = pytest.mark.unit

DOC = Path(__file__).resolve().parents[1] / "docs" / "design" / "guidance-state-machine.md"


def test_the_design_doc_holds_the_table_the_guidance_runs():
    assert state_machine_markdown() in DOC.read_text(), \
        "docs/design/guidance-state-machine.md is stale: write the generated block again (see the doc)"


def test_every_phase_a_run_can_reach_has_rows_and_docked_has_none():
    reached = set(START_PHASES) | {p for row in TRANSITIONS for p in row.to}
    with_rows = {p for row in TRANSITIONS for p in row.phases}
    assert reached - {Phase.DOCKED} <= with_rows
    assert Phase.DOCKED in reached and Phase.DOCKED not in with_rows and Phase.SETPOINT not in reached


def test_the_first_matching_row_alone_runs():
    ran = []
    table = (Transition((Phase.HOMING,), "never", "-", lambda m, f: False, lambda m, f: ran.append(0)),
             Transition((Phase.STAGE1,), "other phase", "-", lambda m, f: True, lambda m, f: ran.append(1)),
             Transition((Phase.HOMING,), "first", "-", lambda m, f: True, lambda m, f: ran.append(2)),
             Transition((Phase.HOMING,), "second", "-", lambda m, f: True, lambda m, f: ran.append(3)))
    assert run_transitions(table, Phase.HOMING, None, None) is table[2] and ran == [2]
    assert run_transitions(table, Phase.DOCKED, None, None) is None and ran == [2]


def _homing():
    """A homing guidance 112 m from a drifting station, re-planned at each LBL fix, a small work
    budget per step so that each plan spans steps; with its inputs at step k."""
    g = DockingGuidance(GuidanceParams(slice_work=3), Phase.HOMING)
    lm = LauncherMotion(X0=10.0, Z0=10.0, vy=0.2)
    psi = math.radians(200.0)

    def inputs(k):
        t = 0.1 * k
        y = np.array([2.0, 0, 0, 0, 0, 0, -90.0 + 2.0 * math.cos(psi) * t, -50.0 + 2.0 * math.sin(psi) * t,
                      10.0, 0, 0, psi])
        launcher = LauncherState(docking_point(lm, t), docking_velocity(lm, t), 0.0)
        return y, launcher, 0.1, (0.0, -0.2, 0.0), k // 30
    return g, inputs


def test_a_saved_guidance_state_resumes_a_replan_on_the_path_bit_for_bit():
    """Saved (encoded and decoded as the FMU state is) while a re-plan is pending with the homing
    path held, restored into a new guidance: every later reference is the same, bit for bit."""
    g, inputs = _homing()
    k = 0
    while not (g.planning and isinstance(g.state.plan.hold, PathHold)):
        g.step(*inputs(k))
        k += 1
        assert k < 400, "no re-plan on the path"
    blob = encode_state(GuidanceMemory, g.memory(), "Guidance")
    other = DockingGuidance(g.p)
    other.restore(decode_state(blob, GuidanceMemory, "Guidance"))
    assert other.planning and isinstance(other.state.plan.hold, PathHold)
    for j in range(k, k + 80):
        a, b = g.step(*inputs(j)), other.step(*inputs(j))
        assert a == b, j
    assert g.log.plans >= 2
    # and what both remember is the same, to the last bit
    assert encode_state(GuidanceMemory, g.memory(), "Guidance") == \
        encode_state(GuidanceMemory, other.memory(), "Guidance")
