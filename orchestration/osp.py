# osp.py - OSP system structure (OspSystemStructure.xml) for the same systems as the SSPs
"""Write a :class:`~auvdock.ssp.System` as an OSP configuration folder.

``OspSystemStructure.xml`` (namespace MSMI/OSPSystemStructure 0.1) lists the
simulators with their initial values, the variable connections, the base step
and libcosim's ``fixedStep`` algorithm; the FMUs are copied beside it.  OSP
tools (libcosim's ``from_osp_config_file``, cosim CLI, Kopl) read it.
"""
from collections.abc import Sequence
import math
from pathlib import Path
import shutil
import xml.etree.ElementTree as ET

from .safe_io import PathLike
from .ssp import System, typed_value

__all__ = ["write_osp_config", "read_osp_simulators", "write_osp_model_description"]

NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"


def _typed(parent, value):
    kind, text = typed_value(value)
    ET.SubElement(parent, kind, value=text)


def write_osp_config(system: System, out_dir: PathLike, fmus: dict, step_size: float = 0.1) -> Path:
    """Write ``out_dir/OspSystemStructure.xml`` and copy the FMUs beside it.

    Parameters
    ----------
    system : System
    out_dir : path-like
    fmus : dict
        Component source (as in the system) -> FMU file.
    step_size : float
        Base step [s].

    Returns
    -------
    Path
        The configuration folder.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    root = ET.Element("OspSystemStructure", {"xmlns": NS, "version": "0.1"})
    ET.SubElement(root, "StartTime").text = repr(float(system.start_time))
    ET.SubElement(root, "BaseStepSize").text = repr(float(step_size))
    ET.SubElement(root, "Algorithm").text = "fixedStep"
    sims = ET.SubElement(root, "Simulators")
    for comp in system.components:
        name = Path(comp.source).name
        sim = ET.SubElement(sims, "Simulator", name=comp.name, source=name,
                            stepSize=repr(float(step_size)))
        if comp.parameters:
            init = ET.SubElement(sim, "InitialValues")
            for var, value in comp.parameters.items():
                _typed(ET.SubElement(init, "InitialValue", variable=var), value)
        shutil.copyfile(fmus[comp.source], out_dir / name)
    conns = ET.SubElement(root, "Connections")
    for c in system.connections:
        vc = ET.SubElement(conns, "VariableConnection")
        ET.SubElement(vc, "Variable", simulator=c.start_element, name=c.start_connector)
        ET.SubElement(vc, "Variable", simulator=c.end_element, name=c.end_connector)
    ET.indent(root)
    (out_dir / "OspSystemStructure.xml").write_text(
        ET.tostring(root, encoding="unicode", xml_declaration=True))
    return out_dir


def read_osp_simulators(config_dir: PathLike) -> tuple[float, float, list]:
    """(start time [s], base step [s], [(simulator name, FMU path)] in file order) of an OSP configuration."""
    config_dir = Path(config_dir)
    root = ET.parse(config_dir / "OspSystemStructure.xml").getroot()
    q = lambda tag: f"{{{NS}}}{tag}"  # noqa: E731
    start, step = root.find(q("StartTime")), root.find(q("BaseStepSize"))
    sims = [(sim.get("name"), config_dir / sim.get("source"))
            for sim in root.iter(q("Simulator"))]
    return (float(start.text) if start is not None else 0.0,
            float(step.text) if step is not None else math.nan, sims)


MD_NS = "https://open-simulation-platform.com/OspModelDescription/1.0.0"


def write_osp_model_description(fmu_path: PathLike, groups: Sequence[tuple], out_path: PathLike) -> Path:
    """Write an OspModelDescription (OSP-IS variable groups with units) for one FMU.

    Parameters
    ----------
    fmu_path : path-like
    groups : sequence of (group type, group name, variable names)
        e.g. ``("LinearVelocity", "body_velocity", ("u", "v", "w"))``; the
        variables must exist in the FMU.
    out_path : path-like
        ``<FMU name>_OspModelDescription.xml`` beside the FMU, where OSP tools look.
    """
    from fmpy import read_model_description
    md = read_model_description(str(fmu_path))
    var = {v.name: v for v in md.modelVariables}
    units = {u.name: u for u in (md.unitDefinitions or [])}
    root = ET.Element("OspModelDescription", {"xmlns": MD_NS, "version": "1.0"})
    used = sorted({var[n].unit for _, _, names in groups for n in names if var[n].unit})
    defs = ET.SubElement(root, "UnitDefinitions")
    for name in used:
        unit = ET.SubElement(defs, "Unit", name=name)
        base = units[name].baseUnit if name in units else None
        attrs = {k: str(getattr(base, k)) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
                 if base is not None and getattr(base, k, 0)}
        ET.SubElement(unit, "BaseUnit", attrs)
    vg = ET.SubElement(root, "VariableGroups")
    for kind, gname, names in groups:
        g = ET.SubElement(vg, kind, name=gname)
        for n in names:
            attrs = {"ref": var[n].name}
            if var[n].unit:
                attrs["unit"] = var[n].unit
            ET.SubElement(g, "Variable", attrs)
    ET.indent(root)
    Path(out_path).write_text(ET.tostring(root, encoding="unicode", xml_declaration=True))
    return Path(out_path)
