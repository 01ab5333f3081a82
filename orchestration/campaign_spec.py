# campaign_spec.py - the campaign spec (TOML): its schema, its canonical form, and the draw of a run
"""A campaign spec names a campaign system and the distributions of its inputs::

    [campaign]
    name = "paper"
    system = "docking"          # a key of auvdock.scenarios.CAMPAIGN_SYSTEMS
    runs = 100                  # an integer, 1 to 10**6
    seed = 1                    # an integer >= 0

    [inputs]                    # only the inputs the campaign system reads
    heave_phase_deg = {uniform = [-180, 180]}
    current_speed = {choice = [0.1, 0.2]}
    current_down = {ref = "current_speed", factor = -1.0}
    start_speed = {normal = [2.0, 0.1], clip = [1.5, 2.5]}
    heave_amplitude = 0.25

    [overrides]                 # optional: "instance.variable" = number or true/false, in every run
    "controller.u_dock" = 2.0

Distributions: ``uniform = [low, high]`` (low <= high), ``normal = [mean, std]`` (std >= 0,
optionally ``clip = [low, high]``), ``choice = [a, b, ...]``, a constant (number, or a word
the input takes), or ``ref`` to an input drawn earlier times ``factor`` (default 1); every
number finite.  Run ``index`` draws its inputs in the spec's order from
``numpy.random.default_rng([seed, index])``, so any run can be redrawn alone.

:func:`load_spec` refuses anything else with an :class:`~auvdock.exceptions.InputError`
that names the table and key (and the nearest valid name for a misspelt one).  The
overrides are checked against the FMUs' model descriptions by
:func:`auvdock.overrides.resolve_overrides` once the systems are built.
"""
from dataclasses import dataclass, field, replace
import hashlib
import json
import math
import os
from pathlib import Path
import tomllib
from typing import Optional, Union

import numpy as np

from .choices import Controller, Navigation
from .exceptions import InputError, unknown_name

__all__ = ["CampaignSpec", "load_spec", "parse_spec", "canonical_form", "spec_digest", "spec_differences",
           "draw",
           "with_navigation", "with_controller", "with_overrides", "MAX_RUNS", "NAVIGATION_MODES",
           "CONTROLLERS"]

MAX_RUNS = 10 ** 6
TABLES = ("campaign", "inputs", "overrides")
CAMPAIGN_KEYS = ("name", "system", "runs", "seed")
DISTRIBUTIONS = ("uniform", "normal", "choice", "ref")
OPTIONS = {"uniform": (), "normal": ("clip",), "choice": (), "ref": ("factor",)}
NAVIGATION_MODES = tuple(m.value for m in Navigation)
CONTROLLERS = tuple(c.value for c in Controller)


@dataclass
class CampaignSpec:
    """A parsed campaign spec: the system, the run count and seed, the input distributions."""

    name: str
    system: str
    runs: int
    seed: int
    inputs: dict        # name -> distribution table or constant, in the spec's order
    text: str           # the TOML as written, kept beside the results
    overrides: dict = field(default_factory=dict)   # "instance.variable" -> value, in every run


def _is_number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _finite(where, x):
    if not _is_number(x) or not math.isfinite(x):
        raise InputError(f"{where}: {x!r} is not a finite number")
    return x


def _pair(where, x, ordered):
    if not (isinstance(x, list) and len(x) == 2):
        raise InputError(f"{where}: expected [two numbers], got {x!r}")
    a, b = (_finite(where, v) for v in x)
    if ordered and not a <= b:
        raise InputError(f"{where}: [{a}, {b}] is not ordered (low <= high)")
    return a, b


def _check_distribution(where, name, d, words, earlier):
    """Check input ``name``'s entry ``d``; ``words`` are the words it takes (None: a number)."""
    at = f"{where} [inputs] {name}"
    if not isinstance(d, dict):
        if isinstance(d, str):
            if words is None:
                raise InputError(f"{at}: {d!r} is not a number")
            if d not in words:
                raise unknown_name(f"{at}: takes no value", d, words)
        elif words is not None:
            raise InputError(f"{at}: {d!r} is not one of {', '.join(words)}")
        else:
            _finite(at, d)
        return
    kinds = [k for k in DISTRIBUTIONS if k in d]
    if len(kinds) != 1:
        for key in d:
            if key not in DISTRIBUTIONS and not any(key in o for o in OPTIONS.values()):
                raise unknown_name(f"{at}: no distribution", key, DISTRIBUTIONS)
        raise InputError(f"{at}: give exactly one of {', '.join(DISTRIBUTIONS)}")
    kind = kinds[0]
    for key in d:
        if key != kind and key not in OPTIONS[kind]:
            raise unknown_name(f"{at}: a {kind} distribution takes no key", key, (kind, *OPTIONS[kind]))
    if words is not None and kind != "choice":
        raise InputError(f"{at}: takes one of {', '.join(words)} (a constant or a choice), not {kind}")
    if kind == "uniform":
        _pair(f"{at} uniform", d[kind], ordered=True)
    elif kind == "normal":
        _, std = _pair(f"{at} normal", d[kind], ordered=False)
        if std < 0:
            raise InputError(f"{at} normal: the std {std} is negative")
        if "clip" in d:
            _pair(f"{at} clip", d["clip"], ordered=True)
    elif kind == "choice":
        if not (isinstance(d[kind], list) and d[kind]):
            raise InputError(f"{at} choice: expected a non-empty list, got {d[kind]!r}")
        for c in d[kind]:
            if isinstance(c, (dict, list)):
                raise InputError(f"{at} choice: {c!r} is not a constant")
            _check_distribution(where, name, c, words, earlier)
    else:
        if d[kind] not in earlier:
            raise InputError(f"{at}: ref {d[kind]!r} must name an input listed before it")
        if earlier[d[kind]] is not None:
            raise InputError(f"{at}: ref {d[kind]!r} is a word input; a ref takes a number")
        _finite(f"{at} factor", d.get("factor", 1.0))


def _check_overrides(where, overrides):
    if not isinstance(overrides, dict):
        raise InputError(f"{where} [overrides]: expected a table")
    for key, value in overrides.items():
        instance, dot, variable = key.partition(".")
        if not (instance and dot and variable):
            raise InputError(f"{where} [overrides] {key!r}: expected \"instance.variable\"")
        if isinstance(value, bool):
            continue
        if not _is_number(value) or not math.isfinite(value):
            raise InputError(f"{where} [overrides] {key!r} = {value!r}: expected a finite number or "
                             f"true/false")


def parse_spec(text: str, where: str = "spec", systems: Optional[dict] = None) -> CampaignSpec:
    """Check a spec's TOML text against the schema; returns a :class:`CampaignSpec`.

    Parameters
    ----------
    text : str
    where : str
        How to name the spec in messages (its path).
    systems : dict, optional
        The campaign systems (default :data:`auvdock.scenarios.CAMPAIGN_SYSTEMS`): the spec's
        system must be one, and its inputs must be the system's.

    Raises
    ------
    InputError
        Naming the table and key: unknown tables, keys and inputs (with the nearest valid
        name), a run count outside 1..10**6, a negative seed, a distribution that is not
        finite and ordered, an override that is not ``"instance.variable" = value``.
    """
    if systems is None:
        from .scenarios import CAMPAIGN_SYSTEMS as systems
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{where}: not valid TOML ({exc})") from None
    for table, value in doc.items():
        if table not in TABLES:
            raise unknown_name(f"{where}: no table", table, TABLES)
        if not isinstance(value, dict):
            raise InputError(f"{where}: {table!r} must be a table ([{table}])")
    camp = doc.get("campaign", {})
    for key in camp:
        if key not in CAMPAIGN_KEYS:
            raise unknown_name(f"{where} [campaign]: no key", key, CAMPAIGN_KEYS)
    if "system" not in camp:
        raise InputError(f"{where} [campaign]: needs 'system' (one of {', '.join(sorted(systems))})")
    if camp["system"] not in systems:
        raise unknown_name(f"{where} [campaign] system: no campaign system", camp["system"], systems)
    name = camp.get("name", Path(where).stem)
    if not isinstance(name, str) or not name:
        raise InputError(f"{where} [campaign] name: expected a non-empty string, got {name!r}")
    runs, seed = camp.get("runs", 100), camp.get("seed", 0)
    check_runs(f"{where} [campaign] runs", runs)
    check_seed(f"{where} [campaign] seed", seed)
    declared = systems[camp["system"]].inputs
    inputs = doc.get("inputs", {})
    earlier = {}
    for key, d in inputs.items():
        if key not in declared:
            raise unknown_name(f"{where} [inputs]: system {camp['system']!r} has no input", key, declared)
        _check_distribution(where, key, d, declared[key], earlier)
        earlier[key] = declared[key]
    overrides = doc.get("overrides", {})
    _check_overrides(where, overrides)
    return CampaignSpec(name=name, system=camp["system"], runs=runs, seed=seed, inputs=dict(inputs),
                        text=text, overrides=dict(overrides))


def check_runs(what: str, runs: object) -> int:
    """``runs`` if it is an integer from 1 to :data:`MAX_RUNS`, else InputError naming ``what``."""
    if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= MAX_RUNS:
        raise InputError(f"{what}: {runs!r} is not an integer from 1 to {MAX_RUNS}")
    return runs


def check_seed(what: str, seed: object) -> int:
    """``seed`` if it is an integer >= 0 (numpy's seed sequences take no negative), else InputError."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"{what}: {seed!r} is not an integer >= 0")
    return seed


def load_spec(path: Union[str, os.PathLike], systems: Optional[dict] = None) -> CampaignSpec:
    """Read and check a campaign spec (TOML file); see :func:`parse_spec`."""
    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the spec ({exc.strerror or exc})") from None
    return parse_spec(text, str(path), systems)


def canonical_form(spec: CampaignSpec) -> dict:
    """The spec as data, free of its layout, its comments and its name (which no run reads): the
    inputs in their order (which the draws follow), the overrides sorted by key."""
    return {"campaign": {"system": spec.system, "runs": spec.runs, "seed": spec.seed},
            "inputs": [[k, v] for k, v in spec.inputs.items()],
            "overrides": dict(sorted((spec.overrides or {}).items()))}


def spec_digest(spec: CampaignSpec) -> str:
    """SHA-256 of :func:`canonical_form` as compact JSON."""
    text = json.dumps(canonical_form(spec), separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def spec_differences(old: dict, new: dict) -> list:
    """What differs between two :func:`canonical_form` of a spec, as "[table] key" phrases."""
    out = [f"[campaign] {k}" for k in old["campaign"] if old["campaign"][k] != new["campaign"].get(k)]
    a, b = dict(map(tuple, old["inputs"])), dict(map(tuple, new["inputs"]))
    out += [f"[inputs] {k} {'removed' if k not in b else 'changed'}" for k in a if a[k] != b.get(k, ...)]
    out += [f"[inputs] {k} added" for k in b if k not in a]
    if not out and list(a) != list(b):
        out.append("[inputs] order (the draws follow it)")
    keys = set(old["overrides"]) | set(new["overrides"])
    out += [f"[overrides] {k}" for k in sorted(keys)
            if old["overrides"].get(k, ...) != new["overrides"].get(k, ...)]
    return out


def _amended_table(text, table, keys, lines):
    """``text`` with the ``[table]`` lines of ``keys`` replaced by ``lines`` at the table's end (a key
    given twice would not parse); the table is appended if the text has none."""
    old = text.splitlines()
    start = next((i for i, line in enumerate(old) if line.strip() == f"[{table}]"), None)
    if start is None:
        old += ["", f"[{table}]"]
        start = len(old) - 1
    end = next((i for i in range(start + 1, len(old)) if old[i].lstrip().startswith("[")), len(old))
    body = [line for line in old[start + 1:end] if line.split("=")[0].strip().strip('"') not in keys]
    return "\n".join(old[:start + 1] + body + lines + old[end:]) + "\n"


def _with_inputs(spec, added, lines):
    """The spec with ``added`` inputs at the end of ``[inputs]`` (so that every other input
    draws as before), its text amended with ``lines`` so that ``campaign rerun`` repeats it."""
    inputs = {k: v for k, v in spec.inputs.items() if k not in added}
    inputs.update(added)
    return replace(spec, inputs=inputs, text=_amended_table(spec.text, "inputs", added, lines))


def with_navigation(spec: CampaignSpec, mode: str) -> CampaignSpec:
    """The spec with every run flown on ``mode`` navigation: ``perfect`` (the truth fed to the
    controller) or ``sensors`` (the Navigation FMU, its noise seeded per run by the added
    input ``navigation_seed``)."""
    if mode not in NAVIGATION_MODES:
        raise InputError(f"navigation must be one of {NAVIGATION_MODES}, not {mode!r}")
    added = {"navigation": Navigation(mode).value}
    lines = [f'navigation = "{mode}"                       # auvdock campaign --navigation']
    if "navigation_seed" not in spec.inputs:
        added["navigation_seed"] = {"uniform": [0.0, 2147483647.0]}
        lines.append("navigation_seed = {uniform = [0.0, 2147483647.0]}   # the sensors' noise, per run")
    return _with_inputs(spec, added, lines)


def with_controller(spec: CampaignSpec, controller: str) -> CampaignSpec:
    """The spec with every run flown by ``controller``: ``smc`` or ``pid`` (the baseline)."""
    if controller not in CONTROLLERS:
        raise InputError(f"controller must be one of {CONTROLLERS}, not {controller!r}")
    return _with_inputs(spec, {"controller": Controller(controller).value},
                        [f'controller = "{controller}"'
                         '                       # auvdock campaign --controller'])


def with_overrides(spec: CampaignSpec, overrides: dict) -> CampaignSpec:
    """The spec with ``overrides`` ("instance.variable" -> value) applied to every run, on top of
    its own ``[overrides]``; its text amended so that ``campaign rerun`` repeats them."""
    if not overrides:
        return spec
    lines = [f'"{k}" = {str(v).lower() if isinstance(v, bool) else repr(v)}      # auvdock campaign --set'
             for k, v in overrides.items()]
    return replace(spec, overrides={**(spec.overrides or {}), **overrides},
                   text=_amended_table(spec.text, "overrides", overrides, lines))


def draw(inputs: dict, seed: int, index: int) -> dict:
    """The inputs of run ``index``: one draw per input, in order, from rng([seed, index])."""
    rng = np.random.default_rng([int(seed), int(index)])
    out = {}
    for name, d in inputs.items():
        if not isinstance(d, dict):
            out[name] = d if isinstance(d, str) else float(d)
        elif "uniform" in d:
            out[name] = float(rng.uniform(*d["uniform"]))
        elif "normal" in d:
            x = float(rng.normal(*d["normal"]))
            out[name] = float(np.clip(x, *d["clip"])) if "clip" in d else x
        elif "choice" in d:
            c = d["choice"][int(rng.integers(len(d["choice"])))]
            out[name] = c if isinstance(c, str) else float(c)
        else:
            out[name] = out[d["ref"]] * float(d.get("factor", 1.0))
    return out
