# exceptions.py - the master's error types
"""Errors raised by the co-simulation master, the SSP reader, and for bad input."""
from collections.abc import Iterable

__all__ = ["CosimError", "SspError", "WiringError", "InputError", "unknown_name"]


class SspError(ValueError):
    """The SSP archive or its SystemStructure.ssd is malformed or inconsistent."""


class WiringError(SspError):
    """A connection names an unknown component or variable, or joins the wrong causalities."""


class CosimError(RuntimeError):
    """A component failed during co-simulation.

    Attributes
    ----------
    component : str   instance name
    call : str        the FMI call (or 'output' for a non-finite output)
    time : float      communication point at which it failed [s]
    variable : str or None
    messages : list of str   what the FMU logged about it
    status : str or None     the FMI status the call returned ('DISCARD', 'ERROR', 'FATAL', ...)
    """

    def __init__(self, component, call, time, messages=(), variable=None, status=None):
        self.component, self.call, self.time = component, call, time
        self.variable, self.messages, self.status = variable, list(messages), status
        what = f"variable {variable!r}, " if variable else ""
        said = f"{status}, " if status else ""
        text = f"component {component!r} failed in {call} at t = {time:.6g} s ({said}{what}"
        text += "FMU log: " + (" | ".join(self.messages) if self.messages else "nothing logged") + ")"
        super().__init__(text)


class InputError(ValueError):
    """Bad input to the command line or a campaign spec; the message names the input.

    The command line prints it as one line and exits 2, before anything is written.
    """


def unknown_name(lacks: str, name: object, known: Iterable) -> InputError:
    """InputError for ``name``, which is not one of ``known``: the nearest known name is suggested.

    Parameters
    ----------
    lacks : str     what lacks the name, as the start of the message: "spec.toml [inputs]: no input"
    name : str
    known : iterable of str
    """
    import difflib
    known = sorted(set(map(str, known)))
    near = difflib.get_close_matches(str(name), known, n=1, cutoff=0.6)
    hint = (f"; did you mean {near[0]!r}?" if near
            else f" (known: {', '.join(known)})" if len(known) <= 12 else "")
    return InputError(f"{lacks} {name!r}{hint}")
