# interface_docs.py - the FMU pages' interface tables, read from the built FMUs' modelDescription.xml
"""The interface table of each FMU's page (``docs/fmus/<Fmu>.md``), generated from the FMU itself.

The table lists every variable of the built FMU's ``modelDescription.xml``
(name, causality, variability, type, unit, range, start and description),
inputs first, then outputs, then parameters, each in value-reference order;
above it a line on the FMU's capabilities, default experiment and direct
feed-through (its ModelStructure).  So the page cannot drift from the FMU: a
changed variable changes the table, and ``tests/test_docs.py`` fails until
``auvdock docs`` is run again.  The rest of the page (the equations) is
written by hand, outside the markers.
"""
from collections.abc import Mapping
from pathlib import Path

from .markdown_blocks import page_with_block

__all__ = ["INTERFACE_KEY", "interface_table", "interface_pages"]

INTERFACE_KEY = "interface"

# the order of the table: what a host wires first, then what it reads, then what it sets
_CAUSALITY_ORDER = ("input", "output", "parameter", "calculatedParameter", "local", "independent")


def _cell(text) -> str:
    return "" if text is None else str(text).replace("|", "\\|").replace("\n", " ")


def _number(text, kind: str) -> str:
    if text is None:
        return ""
    if kind == "Real":
        return f"{float(text):.6g}"
    return str(text)


def _range(var) -> str:
    lo, hi = _number(var.min, var.type), _number(var.max, var.type)
    if lo and hi:
        return f"[{lo}, {hi}]"
    if lo:
        return f"≥ {lo}"
    if hi:
        return f"≤ {hi}"
    return ""


def _feed_through(md) -> str:
    """One sentence on which outputs depend directly on inputs (the FMU's ModelStructure)."""
    order = {v.name: v.valueReference for v in md.modelVariables}
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    direct = {u.variable.name: {d.name for d in u.dependencies or []} & inputs for u in md.outputs}
    direct = {name: deps for name, deps in direct.items() if deps}
    if not direct:
        return ("Direct feed-through: none (ModelStructure); every output is computed in fmi2DoStep, "
                "so a host sees no algebraic loop through this FMU.")
    on = set().union(*direct.values())
    if len(direct) == len(md.outputs) and all(deps == inputs for deps in direct.values()):
        return (f"Direct feed-through (ModelStructure): every output depends on every input of the "
                f"same communication point ({len(direct)} outputs, {len(inputs)} inputs).")
    names = ", ".join(f"`{n}`" for n in sorted(direct, key=order.get))
    return (f"Direct feed-through (ModelStructure): {len(direct)} outputs ({names}) depend on the "
            f"inputs {', '.join(f'`{n}`' for n in sorted(on, key=order.get))} of the same "
            f"communication point.")


def interface_table(fmu: Path) -> str:
    """The Markdown interface of one FMU: a summary paragraph and a table of every variable.

    Parameters
    ----------
    fmu : path-like
        A built ``.fmu`` file.
    """
    from fmpy import read_model_description
    md = read_model_description(str(fmu))
    cs = md.coSimulation
    ex = md.defaultExperiment
    variables = sorted(md.modelVariables,
                       key=lambda v: (_CAUSALITY_ORDER.index(v.causality)
                                      if v.causality in _CAUSALITY_ORDER else len(_CAUSALITY_ORDER),
                                      v.valueReference))
    counts = {c: sum(v.causality == c for v in variables) for c in ("input", "output", "parameter")}
    yes = {True: "yes", False: "no"}
    lines = [f"`{Path(fmu).name}`: FMI {md.fmiVersion} co-simulation, model identifier "
             f"`{cs.modelIdentifier}`, {len(variables)} variables ({counts['input']} inputs, "
             f"{counts['output']} outputs, {counts['parameter']} parameters). Default experiment: "
             f"{float(ex.startTime or 0):g} to {float(ex.stopTime):g} s, step {float(ex.stepSize):g} s. "
             f"Get and set FMU state: {yes[bool(cs.canGetAndSetFMUstate)]}; serialise it: "
             f"{yes[bool(cs.canSerializeFMUstate)]}.",
             "",
             f"> {_cell(md.description)}",
             "",
             _feed_through(md),
             "",
             "| variable | causality | variability | type | unit | range | start | description |",
             "|---|---|---|---|---|---|---|---|"]
    for v in variables:
        lines.append(f"| `{v.name}` | {v.causality} | {v.variability} | {v.type} | {_cell(v.unit)} | "
                     f"{_range(v)} | {_number(v.start, v.type)} | {_cell(v.description)} |")
    return "\n".join(lines)


def interface_pages(fmus: Mapping[str, Path], docs_dir: Path) -> dict:
    """``docs_dir/fmus/<name>.md`` -> its text with the interface block regenerated, for each FMU.

    Parameters
    ----------
    fmus : mapping
        FMU name (``AuvPlant``, ...) -> built ``.fmu`` file.
    docs_dir : path-like
        The documentation folder (``docs``).
    """
    pages = {}
    for name, fmu in fmus.items():
        page = Path(docs_dir) / "fmus" / f"{name}.md"
        pages[page] = page_with_block(page, INTERFACE_KEY, interface_table(fmu), title=f"{name}.fmu")
    return pages
