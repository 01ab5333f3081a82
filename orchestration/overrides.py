# overrides.py - "instance.variable" = value, checked against the FMUs' model descriptions
"""Parameter and start-value overrides resolved before any run starts.

An override names a component of an SSP system and a variable of its FMU.  It is
accepted only if the component and the variable exist (a misspelt name gets the
nearest valid one suggested), the variable is a parameter or an input, and the value
has the variable's declared type and lies within its declared min and max:

* a Boolean takes only true or false;
* an Integer takes only an integer (not 1.9, not true);
* a Real takes a finite number, not a Boolean;
* a String takes any text.

Values come typed from a TOML spec, or as text from ``--set INSTANCE.VAR=VALUE``.
"""
import math
import os
from pathlib import Path
import re
import tempfile
from typing import Union
import zipfile
import zlib

from .exceptions import InputError, SspError, unknown_name

__all__ = ["split_assignment", "typed_value", "system_variables", "resolve_overrides", "READ_ERRORS"]

_INTEGER = re.compile(r"[+-]?\d+")
# what reading a damaged archive raises: zipfile, zlib, the XML parser (a SyntaxError), the SSP reader
READ_ERRORS = (SspError, zipfile.BadZipFile, zlib.error, OSError, EOFError, ValueError, SyntaxError, KeyError)


def split_assignment(text: str) -> tuple:
    """``"instance.variable=value"`` -> (key, value text); InputError unless it has that shape."""
    key, sep, value = str(text).partition("=")
    instance, dot, variable = key.strip().partition(".")
    if not sep or not (instance and dot and variable) or not value.strip():
        raise InputError(f"--set {text!r}: expected INSTANCE.VAR=VALUE")
    return key.strip(), value.strip()


def _from_text(key, typ, text):
    words = {"true": True, "false": False}
    if typ == "Boolean":
        if text.lower() not in words:
            raise InputError(f"{key} is a Boolean: give true or false, not {text!r}")
        return words[text.lower()]
    if typ == "Integer":
        if not _INTEGER.fullmatch(text):
            raise InputError(f"{key} is an Integer: give an integer, not {text!r}")
        return int(text)
    if typ == "Real":
        try:
            return float(text) if text.lower() not in words else None
        except ValueError:
            return None
    return text


def typed_value(key: str, variable: object, value: object) -> object:
    """``value`` for the fmpy ModelVariable ``variable``, of its declared type and in its range.

    ``value`` is text (from the command line) or a Python bool, int or float (from TOML).
    InputError names ``key``, the type expected and the value refused.
    """
    typ = variable.type
    if isinstance(value, str) and typ != "String":
        converted = _from_text(key, typ, value)
        if converted is None:
            raise InputError(f"{key} is a Real: give a number, not {value!r}")
        value = converted
    if typ == "Boolean" and not isinstance(value, bool):
        raise InputError(f"{key} is a Boolean: give true or false, not {value!r}")
    if typ == "Integer" and (isinstance(value, bool) or not isinstance(value, int)):
        raise InputError(f"{key} is an Integer: give an integer, not {value!r}")
    if typ == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{key} is a Real: give a number, not {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise InputError(f"{key} is a Real: give a finite number, not {value!r}")
    if typ == "String" and not isinstance(value, str):
        raise InputError(f"{key} is a String: give text, not {value!r}")
    if typ in ("Integer", "Real"):
        for bound, below in ((variable.min, True), (variable.max, False)):
            if bound is not None and (value < float(bound) if below else value > float(bound)):
                which = "below its minimum" if below else "above its maximum"
                raise InputError(f"{key} = {value!r} is {which} {bound}")
    return value


def system_variables(ssp_path: Union[str, os.PathLike]) -> dict:
    """{component: {variable name: fmpy ModelVariable}} of the SSP archive or folder at ``ssp_path``.

    Raises
    ------
    InputError
        If it is not a readable SSP or one of its FMUs is not a readable FMU.
    """
    from fmpy import read_model_description

    from .ssp import read_ssp, unpack_ssp
    with tempfile.TemporaryDirectory(prefix="auvdock_ssp_") as tmp:
        try:
            system = read_ssp(unpack_ssp(ssp_path, into=tmp))
        except READ_ERRORS as exc:
            raise InputError(f"{ssp_path}: not a readable SSP ({exc})") from None
        out = {}
        for comp in system.components:
            fmu = system.fmu_path(comp)
            try:
                md = read_model_description(str(fmu))
            except Exception as exc:  # noqa: BLE001 - fmpy raises many types for a bad archive
                raise InputError(f"{ssp_path}: component {comp.name!r}: {Path(comp.source).name} is not "
                                 f"a readable FMU ({type(exc).__name__}: {exc})") from None
            out[comp.name] = {v.name: v for v in md.modelVariables}
    return out


def resolve_overrides(overrides: dict, systems: dict) -> dict:
    """``overrides`` ({"instance.variable": value}) typed and checked in each of ``systems``.

    Parameters
    ----------
    overrides : dict
    systems : dict
        system name -> the :func:`system_variables` of that system; every override must
        resolve in each (a campaign's runs may use any of them).

    Returns
    -------
    dict
        The same keys, each value of its variable's type.
    """
    out = {}
    for key, value in overrides.items():
        instance, _, name = key.partition(".")
        typed = None
        for system, components in systems.items():
            if instance not in components:
                raise unknown_name(f"{key}: system {system!r} has no component", instance, components)
            variables = components[instance]
            if name not in variables:
                settable = [n for n, v in variables.items() if v.causality in ("parameter", "input")]
                raise unknown_name(f"{key}: {instance} has no parameter or input", name,
                                   settable)
            var = variables[name]
            if var.causality not in ("parameter", "input"):
                raise InputError(f"override {key!r}: {instance}.{name} is {var.causality}, not a parameter "
                                 f"or input")
            typed = typed_value(key, var, value)
        out[key] = typed if systems else value
    return out
