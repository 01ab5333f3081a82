"""Each FMU's variable table (auvdock_fmu_base.variables) is what the FMU registers and declares.

The tables are the one source of the interfaces: registration, the SSP connectors and the
OSP-IS groups come from them.  The unit tests check the tables themselves and that a wrong one
cannot be registered; the fmu tests check the built FMUs against them, name by name.
"""
from fmpy import read_model_description
import pytest
from pythonfmu import Fmi2Slave

from auvdock.scenarios import FMUS, fmu_connectors
from auvdock_fmu_base.checked_slave import CheckedSlave
from auvdock_fmu_base.variables import (
    Causality,
    Variable,
    VariableTableError,
    connectors,
    osp_groups,
    table_problems,
)
from auvdock_guidance.autopilot_interface import shared_count

IN, OUT, PAR = Causality.INPUT, Causality.OUTPUT, Causality.PARAMETER
ORDER = {IN: 0, OUT: 1, PAR: 2}


def _in_causality_order(rows):
    return [ORDER[v.causality] for v in rows] == sorted(ORDER[v.causality] for v in rows)


@pytest.mark.unit
@pytest.mark.parametrize("name", sorted(FMUS))
def test_every_table_numbers_its_rows_in_order_and_declares_them_fully(name):
    table = FMUS[name].variables()
    assert table_problems(table) == []
    assert [v.vr for v in table] == list(range(len(table)))


@pytest.mark.unit
@pytest.mark.parametrize("name", ["AuvPlant", "Launcher", "Navigation"])
def test_a_model_fmu_lists_its_inputs_then_its_outputs_then_its_parameters(name):
    assert _in_causality_order(FMUS[name].variables())


@pytest.mark.unit
def test_both_autopilots_have_the_shared_interface_at_the_same_value_references():
    """The shared rows come first, in causality order, and match field by field but for the
    defaults each autopilot chooses (follow_flow and pursuit_time, and the text naming the
    default); each law's own rows follow, outputs before parameters."""
    smc, pid = (FMUS[n].variables() for n in ("SmcController", "PidController"))
    n = shared_count()
    assert _in_causality_order(smc[:n]) and _in_causality_order(smc[n:]) and _in_causality_order(pid[n:])
    chosen = {"follow_flow", "pursuit_time"}
    for a, b in zip(smc[:n], pid[:n]):
        assert (a.vr, a.name, a.causality, a.type, a.unit, a.min, a.max) == \
               (b.vr, b.name, b.causality, b.type, b.unit, b.min, b.max)
        assert a.name in chosen or (a.start, a.description) == (b.start, b.description), a.name
    assert {v.name for v in smc[:n] if v.start != pid[v.vr].start} == chosen


@pytest.mark.unit
def test_the_osp_groups_are_the_signal_groups_the_plant_fills():
    groups = {name: members for _, name, members in osp_groups(FMUS["AuvPlant"].variables())}
    assert groups == {"actuator_commands": ("n_cmd", "delta_r_cmd", "delta_sp_cmd", "delta_ss_cmd"),
                      "current_ned": ("current_x", "current_y", "current_z"),
                      "current_rate_ned": ("current_dot_x", "current_dot_y", "current_dot_z"),
                      "body_velocity": ("u", "v", "w"), "body_rates": ("p", "q", "r"),
                      "position_ned": ("X", "Y", "Z"), "euler_angles": ("phi", "theta", "psi")}


class _Probe(CheckedSlave):
    """A slave registering the table it is given (to check what registration refuses)."""

    table: tuple = ()
    getters: dict = {}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.register_variables(self.table, self.getters)


def _probe(table, getters):
    return type("Probe", (_Probe,), {"table": table, "getters": getters})(instance_name="probe")


@pytest.mark.unit
def test_registration_refuses_a_value_reference_out_of_place_naming_the_variable():
    rows = (Variable(0, "x", IN, "an input", start=0.0), Variable(2, "y", OUT, "an output"))
    with pytest.raises(VariableTableError, match=r"y \(vr 2\): registered as number 1"):
        _probe(rows, {"y": lambda: 0.0})
    ok = _probe((rows[0], Variable(1, "y", OUT, "an output")), {"y": lambda: 0.0})
    assert isinstance(ok, Fmi2Slave) and [v.value_reference for v in ok.vars.values()] == [0, 1]
    assert ok.x == 0.0


@pytest.mark.unit
def test_registration_refuses_an_output_without_its_getter_and_a_start_of_the_wrong_type():
    with pytest.raises(VariableTableError, match="y: an output without a getter"):
        _probe((Variable(0, "y", OUT, "an output"),), {})
    with pytest.raises(VariableTableError, match="start 0.5 is not a Integer"):
        _probe((Variable(0, "k", PAR, "a count", type="Integer", start=0.5),), {})


@pytest.mark.fmu
@pytest.mark.parametrize("name", sorted(FMUS))
def test_the_built_fmu_declares_its_table_name_by_name(built, name):
    """Value reference, causality, variability, type, unit, range and description of every
    variable of the modelDescription are the table's (the range as written there, to 16
    significant digits); the SSP connectors read from the table are those of the built FMU."""
    table = FMUS[name].variables()
    md = read_model_description(str(built[name]))
    declared = {v.name: (v.valueReference, v.causality, v.variability, v.type, v.unit, _written(v.min),
                         _written(v.max), v.description) for v in md.modelVariables}
    assert declared == {v.name: (v.vr, str(v.causality), v.fmi_variability, v.type, v.unit, _written(v.min),
                                 _written(v.max), v.description) for v in table}
    assert connectors(table) == fmu_connectors(built[name])


def _written(bound):
    """A range bound as the modelDescription holds it (``%.16g``), or None."""
    return None if bound is None else float(f"{float(bound):.16g}")
