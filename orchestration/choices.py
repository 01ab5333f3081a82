# choices.py - the autopilot and the navigation a docking system is flown with
"""The two choices of a docking system, as the command line, the campaign specs and the scenario
names spell them.

The words are the enums' values: campaign specs and their ``summary.json`` store them as these
strings (``controller = "pid"``), the command line takes them (``--controller pid``,
``--navigation sensors``), and a scenario flown on a choice other than the default carries
its suffix (``docking-nav-pid``).  Being ``str`` enums, the members compare equal to their
words and print as them.
"""
from enum import StrEnum

__all__ = ["Controller", "Navigation", "parse_choice"]


class Controller(StrEnum):
    """The autopilot FMU: the sliding-mode controller of the paper, or the PID/ILOS baseline."""

    SMC = "smc"
    PID = "pid"

    @property
    def fmu(self) -> str:
        """The name of the autopilot's FMU (the SSPs' ``controller`` component)."""
        return {Controller.SMC: "SmcController", Controller.PID: "PidController"}[self]

    @property
    def suffix(self) -> str:
        """The suffix of a scenario flown by this autopilot ('' for the default, the SMC)."""
        return "" if self is Controller.SMC else f"-{self.value}"


class Navigation(StrEnum):
    """What the autopilot reads: the truth (``perfect``) or the Navigation FMU's estimates from
    its sensors (``sensors``)."""

    PERFECT = "perfect"
    SENSORS = "sensors"

    @property
    def suffix(self) -> str:
        """The suffix of a scenario flown on this navigation ('' for the truth)."""
        return "" if self is Navigation.PERFECT else "-nav"


def parse_choice(kind: type, value: str, what: str) -> StrEnum:
    """``kind(value)``; ValueError naming ``what`` and the words it takes for any other value."""
    try:
        return kind(value)
    except ValueError:
        words = " or ".join(repr(m.value) for m in kind)
        raise ValueError(f"{what} must be {words}, not {value!r}") from None
