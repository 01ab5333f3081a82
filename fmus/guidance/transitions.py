# transitions.py - a state machine as one table of (phases, guard, action), run in one place
"""The guidance's phase changes as data: each row names the phases it applies in, a guard and an
action; :func:`run_transitions` takes the first row whose phase and guard match, once per step.

The same rows render the documentation (:func:`transition_table_markdown`,
:func:`transition_diagram_mermaid`), so the table in the docs is the table the code runs.
"""
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Optional

__all__ = ["Transition", "run_transitions", "transition_table_markdown", "transition_diagram_mermaid"]


@dataclass(frozen=True)
class Transition:
    """One row of a state machine.

    Attributes
    ----------
    phases : tuple          the phases the row applies in
    when, then : str        the guard and the action in words (for the docs)
    guard : callable        (machine, frame) -> bool
    action : callable       (machine, frame) -> None; None: nothing is done (a wait)
    to : tuple              the phases the action can lead to (for the diagram; empty: stays)
    """

    phases: tuple
    when: str
    then: str
    guard: Callable
    action: Optional[Callable] = None
    to: tuple = ()


def run_transitions(table: Sequence[Transition], phase: Any, machine: Any,
                    frame: Any) -> Optional[Transition]:
    """Run the action of the first row of ``table`` that applies in ``phase`` and whose guard
    holds; at most one per call.  Returns the row taken, or None."""
    for row in table:
        if phase in row.phases and row.guard(machine, frame):
            if row.action is not None:
                row.action(machine, frame)
            return row
    return None


def _names(phases):
    return ", ".join(p.name for p in phases)


def transition_table_markdown(table: Sequence[Transition]) -> str:
    """The rows as a Markdown table, in the order they are tried."""
    lines = ["| # | phase | when | then |", "|---|---|---|---|"]
    for i, row in enumerate(table, 1):
        lines.append(f"| {i} | {_names(row.phases)} | {row.when} | {row.then} |")
    return "\n".join(lines) + "\n"


def transition_diagram_mermaid(table: Sequence[Transition], start: Sequence = ()) -> str:
    """The rows' phase changes as a Mermaid state diagram (``start``: the phases a run may begin in),
    each arrow labelled with its row's number and guard."""
    lines = ["stateDiagram-v2"]
    lines += [f"    [*] --> {p.name}" for p in start]
    for i, row in enumerate(table, 1):
        label = f"{i}: {row.when.split(',')[0]}"        # the row's number in the table, and its guard
        lines += [f"    {a.name} --> {b.name}: {label}" for a in row.phases for b in row.to]
    return "\n".join(lines) + "\n"
