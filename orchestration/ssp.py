# ssp.py - read and write SSP 1.0 systems (SystemStructure.ssd + parameter values)
"""The system description exchanged with other tools, as SSP 1.0 archives.

Only the subset a fixed-step co-simulation needs is used: components (FMUs),
their connectors, connections, parameter bindings (inline ``ssv`` parameter
sets, or ``.ssv`` files in the archive) and the default experiment.  Elements
are written with the literal ``ssd:``/``ssc:``/``ssv:`` prefixes, which OSP
libcosim's parser requires.

What is written is valid against the SSP 1.0 XML schemas, and carries what
the engines we run it in need beyond them:

- every ``.ssv`` file names the same parameter set, :data:`PARAMETER_SET`:
  ecos applies the bindings of one set, named at ``init``;
- the SSD and its root system are named with identifiers (``-`` becomes
  ``_``), and both the root system and the default experiment carry an
  ``org.openmodelica`` vendor annotation (SSP 1.0 sec. 4): OMSimulator's
  command line creates a system only from its fixed-step master, and
  accepts only names of the form ``[A-Za-z][A-Za-z0-9_]*``.
"""
from collections.abc import Collection
from dataclasses import dataclass, field
import numbers
from pathlib import Path
import re
import tempfile
from typing import Any, Optional
import xml.etree.ElementTree as ET
import zipfile

import numpy as np

from .exceptions import SspError, WiringError
from .safe_io import PathLike

__all__ = ["Component", "Connection", "System", "read_ssp", "write_ssp", "unpack_ssp",
           "connect_by_name", "identifier", "PARAMETER_SET"]

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
_TYPES = ("Real", "Integer", "Boolean", "String")

#: The name of the parameter set every ``.ssv`` file of a written SSP carries, so that an
#: engine that applies one named set (ecos: ``sim.init(parameter_set=PARAMETER_SET)``)
#: configures every component.
PARAMETER_SET = "scenario"

OPENMODELICA = "org.openmodelica"      # the annotation type OMSimulator reads
_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


@dataclass
class Component:
    """One FMU instance: name, FMU path (relative to the archive), connectors, bound values."""

    name: str
    source: str
    connectors: dict = field(default_factory=dict)   # name -> (kind, type)
    parameters: dict = field(default_factory=dict)   # name -> value (Python type follows the SSP type)


@dataclass(frozen=True)
class Connection:
    """An output of one component feeding an input of another."""

    start_element: str
    start_connector: str
    end_element: str
    end_connector: str


@dataclass
class System:
    """A co-simulation system: components, connections and a default experiment."""

    name: str
    components: list = field(default_factory=list)
    connections: list = field(default_factory=list)
    start_time: float = 0.0
    stop_time: float = 10.0
    root: Path = None   # folder the component sources are relative to
    step_size: float = 0.1   # the fixed step an engine reads from the file (OMSimulator) [s]

    def component(self, name):
        """The component called ``name``."""
        for c in self.components:
            if c.name == name:
                return c
        raise SspError(f"system {self.name!r} has no component {name!r}")

    def fmu_path(self, component):
        """Absolute path of a component's FMU."""
        return Path(self.root) / component.source


def split_qualified(key: str, instances: Collection[str],
                    what: str = "parameter override") -> tuple[str, str]:
    """``"instance.variable"`` -> (instance, variable); an error names the key and the instances.

    Parameters
    ----------
    key : str
    instances : collection of str     the instance names it may address
    what : str                        what the key is, for the message
    """
    instance, dot, variable = str(key).partition(".")
    if not dot or not variable or instance not in instances:
        raise WiringError(f"{what} {key!r}: expected 'instance.variable' with instance in "
                          f"{sorted(instances)}")
    return instance, variable


def apply_overrides(system: "System", overrides: dict) -> None:
    """Set {"instance.variable": value} as parameters of the system's components (in place)."""
    names = [c.name for c in system.components]
    for key, value in overrides.items():
        cname, var = split_qualified(key, names)
        system.component(cname).parameters[var] = value
    return system


def connect_by_name(source: Component, target: Component) -> list:
    """Connections from every output of ``source`` to the input of ``target`` with the same name.

    This is the project's wiring convention: an input is fed by the output of
    the same name (the plant's ``psi`` feeds the controller's ``psi``).
    """
    outs = [n for n, (kind, _) in source.connectors.items() if kind == "output"]
    return [Connection(source.name, n, target.name, n) for n in outs
            if target.connectors.get(n, ("",))[0] == "input"]


def identifier(name: str) -> str:
    """``name`` as an identifier ``[A-Za-z][A-Za-z0-9_]*``: every other character becomes ``_``.

    The SSD and its root system are named so (``lane-change`` -> ``lane_change``);
    OMSimulator's command line refuses any other name.

    Raises
    ------
    SspError
        If ``name`` does not start with a letter.
    """
    ident = re.sub(r"[^A-Za-z0-9_]", "_", str(name))
    if not _IDENTIFIER.fullmatch(ident):
        raise SspError(f"system name {name!r} does not start with a letter")
    return ident


def _typed_value(param):
    for t in _TYPES:
        node = param.find(f"ssv:{t}", NS)
        if node is not None:
            text = node.get("value")
            if text is None:
                raise SspError(f"parameter {param.get('name')!r} has no value")
            convert = {"Real": float, "Integer": int,
                       "Boolean": lambda s: s.strip().lower() in ("true", "1"), "String": str}[t]
            try:
                return convert(text)
            except ValueError:
                raise SspError(f"parameter {param.get('name')!r}: {text!r} is not a {t}") from None
    raise SspError(f"parameter {param.get('name')!r} has no typed value")


def _parameter_set(node, where):
    out = {}
    for param in node.iterfind(".//ssv:Parameter", NS):
        out[param.get("name")] = _typed_value(param)
    if not out and node.find(".//ssv:Parameters", NS) is None:
        raise SspError(f"{where}: no ssv:Parameters found")
    return out


def _bindings(element, root, where):
    values = {}
    for binding in element.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        prefix = binding.get("prefix", "")
        source = binding.get("source")
        if source:
            path = Path(root) / source
            if not path.exists():
                raise SspError(f"{where}: parameter file {source!r} not found")
            params = _parameter_set(ET.parse(path).getroot(), source)
        else:
            inline = binding.find("ssd:ParameterValues", NS)
            if inline is None:
                raise SspError(f"{where}: ParameterBinding without source or values")
            params = _parameter_set(inline, where)
        for name, value in params.items():
            values[name[len(prefix):] if prefix and name.startswith(prefix) else name] = value
    return values


def unpack_ssp(path: PathLike, into: Optional[PathLike] = None) -> Path:
    """Return the folder holding SystemStructure.ssd: ``path`` itself, or an extracted copy."""
    path = Path(path)
    if path.is_dir():
        return path
    if path.suffix == ".ssd":
        return path.parent
    if not zipfile.is_zipfile(path):
        raise SspError(f"{path}: not an SSP archive, folder or .ssd file")
    into = Path(into or tempfile.mkdtemp(prefix=f"{path.stem}_"))
    with zipfile.ZipFile(path) as z:
        z.extractall(into)
    return into


def read_ssp(path: PathLike) -> System:
    """Read a system from an .ssp archive, an unpacked folder, or a SystemStructure.ssd.

    Raises
    ------
    SspError
        For a missing file, a component without FMU, or a connection to an
        unknown component or connector.
    """
    root = unpack_ssp(path)
    ssd = Path(path) if str(path).endswith(".ssd") else root / "SystemStructure.ssd"
    if not ssd.exists():
        raise SspError(f"{path}: no SystemStructure.ssd")
    try:
        doc = ET.parse(ssd).getroot()
    except ET.ParseError as exc:
        raise SspError(f"{ssd}: {exc}") from None
    sys_node = doc.find("ssd:System", NS)
    if sys_node is None:
        raise SspError(f"{ssd}: no ssd:System element")
    system = System(name=doc.get("name") or sys_node.get("name"), root=root)
    for comp in sys_node.iterfind("ssd:Elements/ssd:Component", NS):
        name, source = comp.get("name"), comp.get("source")
        if not (root / source).exists():
            raise SspError(f"component {name!r}: FMU {source!r} not found in {root}")
        connectors = {}
        for con in comp.iterfind("ssd:Connectors/ssd:Connector", NS):
            typ = next((t for t in _TYPES if con.find(f"ssc:{t}", NS) is not None), "Real")
            connectors[con.get("name")] = (con.get("kind"), typ)
        system.components.append(Component(name, source, connectors,
                                           _bindings(comp, root, f"component {name!r}")))
    # system-level bindings address variables as "component.variable"
    apply_overrides(system, _bindings(sys_node, root, "system"))
    names = {c.name for c in system.components}
    for con in sys_node.iterfind("ssd:Connections/ssd:Connection", NS):
        c = Connection(con.get("startElement"), con.get("startConnector"),
                       con.get("endElement"), con.get("endConnector"))
        for elem in (c.start_element, c.end_element):
            if elem not in names:
                raise SspError(f"connection {c}: unknown component {elem!r}")
        system.connections.append(c)
    exp = doc.find("ssd:DefaultExperiment", NS)
    if exp is not None:
        system.start_time = float(exp.get("startTime", 0.0))
        system.stop_time = float(exp.get("stopTime", system.stop_time))
    master = sys_node.find(f"ssd:Annotations/ssc:Annotation[@type='{OPENMODELICA}']/oms:Annotations/"
                           "oms:SimulationInformation/oms:FixedStepMaster", NS)
    if master is not None and master.get("stepSize"):
        system.step_size = float(master.get("stepSize"))
    return system


def typed_value(value: Any) -> tuple[str, str]:
    """(FMI type name, text) of a Python value; floats as repr, which round-trips exactly."""
    if isinstance(value, (bool, np.bool_)):
        return "Boolean", str(bool(value)).lower()
    if isinstance(value, numbers.Integral):
        return "Integer", str(int(value))
    if isinstance(value, numbers.Real):
        return "Real", repr(float(value))
    return "String", str(value)


def _ssv_value(parent, value):
    kind, text = typed_value(value)
    ET.SubElement(parent, f"ssv:{kind}", value=text)


def _openmodelica_annotation(parent):
    """Give ``parent`` an ``ssd:Annotations`` holding one ``org.openmodelica`` annotation;
    returns its ``oms:SimulationInformation`` element, for the caller to fill."""
    annotation = ET.SubElement(ET.SubElement(parent, "ssd:Annotations"), "ssc:Annotation",
                               type=OPENMODELICA)
    oms = ET.SubElement(annotation, "oms:Annotations", {"xmlns:oms": NS["oms"]})
    return ET.SubElement(oms, "oms:SimulationInformation")


def write_ssp(system: System, path: PathLike, fmus: dict) -> Path:
    """Write ``system`` as an SSP archive holding its FMUs and its parameter values.

    Parameters
    ----------
    system : System
        Component sources are written as ``resources/<file name>``; the SSD and
        its root system are named :func:`identifier` of ``system.name``.
    path : path-like
        The .ssp file to write.
    fmus : dict
        Component source (as in the system) -> FMU file to pack.
    """
    name = identifier(system.name)
    doc = ET.Element("ssd:SystemStructureDescription", {
        "xmlns:ssd": NS["ssd"], "xmlns:ssc": NS["ssc"], "xmlns:ssv": NS["ssv"],
        "version": "1.0", "name": name})
    sys_node = ET.SubElement(doc, "ssd:System", name=name)
    elements = ET.SubElement(sys_node, "ssd:Elements")
    files = {}
    for comp in system.components:
        node = ET.SubElement(elements, "ssd:Component", name=comp.name, source=comp.source,
                             type="application/x-fmu-sharedlibrary")
        cons = ET.SubElement(node, "ssd:Connectors")
        for cname, (kind, typ) in comp.connectors.items():
            ET.SubElement(ET.SubElement(cons, "ssd:Connector", name=cname, kind=kind), f"ssc:{typ}")
        if comp.parameters:
            ssv_name = f"resources/{comp.name}.ssv"
            binding = ET.SubElement(ET.SubElement(node, "ssd:ParameterBindings"),
                                    "ssd:ParameterBinding", source=ssv_name)
            binding.set("type", "application/x-ssp-parameter-set")
            pset = ET.Element("ssv:ParameterSet", {"xmlns:ssv": NS["ssv"], "xmlns:ssc": NS["ssc"],
                                                   "version": "1.0", "name": PARAMETER_SET})
            params = ET.SubElement(pset, "ssv:Parameters")
            for pname, value in comp.parameters.items():
                _ssv_value(ET.SubElement(params, "ssv:Parameter", name=pname), value)
            ET.indent(pset)
            files[ssv_name] = ET.tostring(pset, encoding="unicode", xml_declaration=True)
    if system.connections:          # the schema wants at least one Connection, or none of the element
        conns = ET.SubElement(sys_node, "ssd:Connections")
        for c in system.connections:
            ET.SubElement(conns, "ssd:Connection", startElement=c.start_element,
                          startConnector=c.start_connector, endElement=c.end_element,
                          endConnector=c.end_connector)
    # OMSimulator's defaults (a fixed-step master, every signal in <name>_res.mat at every step),
    # written out: without them its command line makes no system and warns of old content
    ET.SubElement(_openmodelica_annotation(sys_node), "oms:FixedStepMaster", description="oms-ma",
                  stepSize=repr(float(system.step_size)))
    exp = ET.SubElement(doc, "ssd:DefaultExperiment", startTime=repr(float(system.start_time)),
                        stopTime=repr(float(system.stop_time)))
    _openmodelica_annotation(exp).attrib.update(resultFile=f"{name}_res.mat", loggingInterval="0.0",
                                                bufferSize="10", signalFilter=".*")
    ET.indent(doc)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ET.tostring(doc, encoding="unicode", xml_declaration=True))
        for name, text in files.items():
            z.writestr(name, text)
        for source, fmu in fmus.items():
            z.write(fmu, source)
    return Path(path)
