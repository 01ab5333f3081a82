"""Every SSP that ``auvdock build`` writes is valid SSP 1.0, and carries what other engines need.

The schemas are the official SSP 1.0 XSDs, vendored in tests/ssp_schema/ (see its LICENSE
for where they come from); validation is by ``xmlschema``.  Beyond the schema, the
archives carry OMSimulator's ``org.openmodelica`` annotations and names its command line
accepts, and one parameter-set name across their ``.ssv`` files, which ecos needs.
"""
import hashlib
from pathlib import Path
import re
import xml.etree.ElementTree as ET
import zipfile

import pytest
import xmlschema

from auvdock.exceptions import SspError
from auvdock.ssp import NS, PARAMETER_SET, Component, System, identifier, read_ssp, write_ssp

SCHEMAS = Path(__file__).parent / "ssp_schema"
# modelica/ssp-standard, tag v1.0.1, schema/: the vendored copies must be these files
V1_0_1_SHA256 = {
    "SystemStructureCommon.xsd": "c6d7c7bd110738589ef1c8876665d3af08c6efadea07f7f3658614f1039401d0",
    "SystemStructureDescription.xsd": "4835b99aee3b0c9ec410518c1eeb9dbd998f901b5c65283c75f442ff169f66dd",
    "SystemStructureParameterValues.xsd": "3b513f1f0d8fcaf9ee0d81b007131ab689fba8d4c4c7b950166e3a5482863960",
}
OMS_IDENT = re.compile(r"[A-Za-z][A-Za-z0-9_]*")     # OMSimulator's ComRef::isValidIdent


@pytest.fixture(scope="module")
def schemas():
    return {"ssd": xmlschema.XMLSchema(str(SCHEMAS / "SystemStructureDescription.xsd")),
            "ssv": xmlschema.XMLSchema(str(SCHEMAS / "SystemStructureParameterValues.xsd"))}


@pytest.fixture(scope="module")
def archives(built):
    """SSP file name -> {member name: XML text} of the SSD and the .ssv files, for every SSP built."""
    out = {}
    for path in built.values():
        if Path(path).suffix == ".ssp":
            with zipfile.ZipFile(path) as z:
                out[Path(path).name] = {n: z.read(n).decode() for n in z.namelist()
                                        if n.endswith((".ssd", ".ssv"))}
    return out


def problems(schemas, files):
    """Schema errors of an archive's SSD and .ssv files, as 'member: reason' lines."""
    found = []
    for name, text in files.items():
        schema = schemas["ssd" if name.endswith(".ssd") else "ssv"]
        found += [f"{name}: {e.reason}" for e in schema.iter_errors(text)]
    return found


@pytest.mark.unit
def test_vendored_schemas_are_the_ssp_1_0_1_files():
    for name, digest in V1_0_1_SHA256.items():
        assert hashlib.sha256((SCHEMAS / name).read_bytes()).hexdigest() == digest, name


@pytest.mark.fmu
def test_every_built_ssp_is_schema_valid(schemas, archives):
    # every scenario, turning-circle (a single component, no connections) among them
    assert "turning-circle.ssp" in archives and len(archives) >= 14
    for ssp, files in archives.items():
        assert "SystemStructure.ssd" in files, ssp
        assert problems(schemas, files) == [], ssp


@pytest.mark.fmu
def test_the_schema_refuses_an_empty_connections_element(schemas, archives):
    """The validation can fail: an empty ssd:Connections is what the schema forbids."""
    files = dict(archives["turning-circle.ssp"])
    ssd = files["SystemStructure.ssd"]
    files["SystemStructure.ssd"] = ssd.replace("</ssd:Elements>", "</ssd:Elements>\n<ssd:Connections />", 1)
    assert any("ssd:Connections" in p for p in problems(schemas, files))


def openmodelica_information(parent):
    """``oms:SimulationInformation`` of the org.openmodelica annotation that is ``parent``'s last child."""
    annotations = list(parent)[-1]
    assert annotations.tag == f"{{{NS['ssd']}}}Annotations"
    info = annotations.find("ssc:Annotation[@type='org.openmodelica']/oms:Annotations/"
                            "oms:SimulationInformation", NS)
    assert info is not None
    return info


@pytest.mark.fmu
def test_omsimulator_annotations_and_names_are_in_every_ssp(archives):
    """OMSimulator's command line makes the root system from a FixedStepMaster annotation, its
    last child, reads its result settings from one on the DefaultExperiment, and accepts only
    identifiers as SSD and system names; the archive keeps the name users type."""
    for ssp, files in archives.items():
        doc = ET.fromstring(files["SystemStructure.ssd"])
        system = doc.find("ssd:System", NS)
        assert doc.get("name") == system.get("name") == Path(ssp).stem.replace("-", "_"), ssp
        assert OMS_IDENT.fullmatch(system.get("name")), ssp
        master = openmodelica_information(system).find("oms:FixedStepMaster", NS)
        assert master.attrib == {"description": "oms-ma", "stepSize": "0.1"}, ssp
        info = openmodelica_information(doc.find("ssd:DefaultExperiment", NS))
        assert info.attrib == {"resultFile": f"{system.get('name')}_res.mat", "loggingInterval": "0.0",
                               "bufferSize": "10", "signalFilter": ".*"}, ssp


@pytest.mark.fmu
def test_every_parameter_file_names_the_one_parameter_set(archives):
    """ecos applies the bindings of one named set: all of them must carry PARAMETER_SET."""
    for ssp, files in archives.items():
        sets = [ET.fromstring(text) for name, text in files.items() if name.endswith(".ssv")]
        assert sets, ssp
        assert {s.get("name") for s in sets} == {PARAMETER_SET}, ssp


@pytest.mark.fmu
def test_a_written_system_reads_back_with_its_step_and_without_connections(built, tmp_path):
    comp = Component("plant", "resources/AuvPlant.fmu", {"X_0": ("parameter", "Real")}, {"X_0": 1.5})
    path = write_ssp(System("one-plant", [comp], [], 0.0, 2.0, step_size=0.05), tmp_path / "one-plant.ssp",
                     {comp.source: built["AuvPlant"]})
    system = read_ssp(path)
    assert system.name == "one_plant" and system.step_size == 0.05 and system.connections == []
    assert system.component("plant").parameters == {"X_0": 1.5}


@pytest.mark.unit
def test_system_names_become_identifiers_or_are_refused():
    assert identifier("homing-docking-nav-pid") == "homing_docking_nav_pid"
    with pytest.raises(SspError, match="start with a letter"):
        identifier("2-plants")
