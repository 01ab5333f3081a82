"""FMU state: save, step on, restore, repeat -> identical outputs; serialised too; reset; instances;
and states crafted to run code refused, naming the field, with nothing run.

The controller is driven with the inputs it was given in a docking run, so the saved state
holds a planned stage-1 path and the guidance phase, and the replay crosses stage 2 and docking.
"""
import json
import struct

import numpy as np
import pytest

from helpers import recording_controller_parameters, started, stepped

pytestmark = pytest.mark.fmu

H = 0.1
_HEAD = struct.Struct("<8sHI")


def header_of(blob):
    """(version, JSON header, array bytes) of a state blob."""
    _, version, n = _HEAD.unpack_from(blob)
    return version, json.loads(bytes(blob[_HEAD.size:_HEAD.size + n])), bytes(blob[_HEAD.size + n:])


def blob_of(version, tree, arrays):
    from auvdock_fmu_base.state_codec import MAGIC
    head = json.dumps(tree).encode()
    return _HEAD.pack(MAGIC, version, len(head)) + head + arrays


def controller_params(built):
    return recording_controller_parameters(built)


@pytest.fixture
def controller(built):
    inst = started(built["SmcController"], "controller", controller_params(built))
    yield inst
    inst.close()


def test_controller_replays_the_recorded_run(controller, controller_recording):
    """Sanity of the harness: stepping alone with the recorded inputs reproduces the run exactly."""
    inputs, outputs, _ = controller_recording
    names = list(outputs[0])
    got = stepped(controller, 0.0, H, inputs, names)
    np.testing.assert_array_equal(np.array(got), np.array([[o[n] for n in names] for o in outputs]))


@pytest.mark.parametrize("serialized", [False, True])
def test_restored_state_repeats_the_steps(controller, controller_recording, serialized):
    inputs, outputs, _ = controller_recording
    names = list(outputs[0])
    k = 15                                    # 1.5 s: in stage 1, its path planned
    stepped(controller, 0.0, H, inputs[:k], names)
    state = controller.fmu.getFMUstate()
    if serialized:
        blob = controller.fmu.serializeFMUstate(state)
        controller.fmu.freeFMUstate(state)
        state = controller.fmu.deSerializeFMUstate(blob)
    first = stepped(controller, k * H, H, inputs[k:], names)
    controller.fmu.setFMUstate(state)
    again = stepped(controller, k * H, H, inputs[k:], names)
    controller.fmu.freeFMUstate(state)
    np.testing.assert_array_equal(np.array(first), np.array(again))
    phase = np.array(first)[:, names.index("phase")]
    assert {2, 3, 4} <= set(phase.astype(int))   # the replay crossed stage 1, stage 2 and docking


def test_state_saved_mid_plan_resumes_the_plan_exactly(controller, controller_recording):
    """Saved while a path is still being planned (SLSQP paused between steps), serialised and
    restored: the plan resumes where it was and the run repeats bit for bit."""
    inputs, outputs, _ = controller_recording
    names = list(outputs[0])
    planning = [i for i, o in enumerate(outputs) if o["planning"]]
    assert planning, "the recorded run plans over more than one step"
    k = planning[0] + 1                       # the step after the plan began: it is pending
    saved = stepped(controller, 0.0, H, inputs[:k], names)
    assert saved[-1][names.index("planning")] == 1.0
    blob = controller.fmu.serializeFMUstate(controller.fmu.getFMUstate())
    first = stepped(controller, k * H, H, inputs[k:], names)
    controller.fmu.setFMUstate(controller.fmu.deSerializeFMUstate(blob))
    again = stepped(controller, k * H, H, inputs[k:], names)
    np.testing.assert_array_equal(np.array(first), np.array(again))
    assert {3, 4} <= set(np.array(first)[:, names.index("phase")].astype(int))


def test_reset_starts_over(controller, controller_recording, built):
    inputs, outputs, _ = controller_recording
    names = list(outputs[0])
    first = stepped(controller, 0.0, H, inputs[:30], names)
    controller.fmu.reset()
    controller.fmu.setupExperiment(startTime=0.0)
    controller.set_values(controller_params(built), 0.0)
    controller.fmu.enterInitializationMode()
    controller.fmu.exitInitializationMode()
    again = stepped(controller, 0.0, H, inputs[:30], names)
    np.testing.assert_array_equal(np.array(first), np.array(again))


def test_two_plants_and_two_controllers_stay_independent(built, controller_recording):
    inputs, outputs, _ = controller_recording
    names = list(outputs[0])
    plant_cmds = [{"n_cmd": 15.0, "delta_r_cmd": 0.1}, {"n_cmd": 18.0, "delta_r_cmd": -0.2}]
    plant_params = {"u_0": 2.0, "Z_0": 10.0}
    alone = []
    for cmd in plant_cmds:
        p = started(built["AuvPlant"], "plant", plant_params)
        alone.append(stepped(p, 0.0, H, [cmd] * 20, ["X", "Y", "psi"]))
        p.close()
    ctrl_params = controller_params(built)
    perturbed = [dict(v, Y=v["Y"] + 0.3) for v in inputs[:20]]    # the second sees another vehicle
    c_alone = []
    for seq in (inputs[:20], perturbed):
        c = started(built["SmcController"], "c", ctrl_params)
        c_alone.append(stepped(c, 0.0, H, seq, names))
        c.close()
    # now all four at once, interleaved step by step
    plants = [started(built["AuvPlant"], f"plant{i}", plant_params) for i in range(2)]
    ctrls = [started(built["SmcController"], f"c{i}", ctrl_params) for i in range(2)]
    together = [[], [], [], []]
    for k in range(20):
        for i, p in enumerate(plants):
            together[i] += stepped(p, k * H, H, [plant_cmds[i]], ["X", "Y", "psi"])
        for i, (c, seq) in enumerate(zip(ctrls, (inputs, perturbed))):
            together[2 + i] += stepped(c, k * H, H, [seq[k]], names)
    for inst in plants + ctrls:
        inst.close()
    for got, ref in zip(together, alone + c_alone):
        np.testing.assert_array_equal(np.array(got), np.array(ref))
    assert not np.array_equal(np.array(alone[0]), np.array(alone[1]))


def test_plant_state_holds_the_integrator_and_the_actuators(built):
    """The plant saved mid-manoeuvre (propeller and rudder still lagging their commands)."""
    plant = started(built["AuvPlant"], "plant", {"u_0": 1.0, "Z_0": 10.0})
    names = ["X", "Y", "Z", "psi", "n", "delta_r"]
    stepped(plant, 0.0, H, [{"n_cmd": 18.0, "delta_r_cmd": 0.3}] * 5, names)
    state = plant.fmu.getFMUstate()
    blob = plant.fmu.serializeFMUstate(state)
    cmds = [{"n_cmd": 18.0, "delta_r_cmd": -0.3}] * 30
    first = np.array(stepped(plant, 5 * H, H, cmds, names))
    plant.fmu.setFMUstate(plant.fmu.deSerializeFMUstate(blob))
    again = np.array(stepped(plant, 5 * H, H, cmds, names))
    plant.close()
    np.testing.assert_array_equal(first, again)
    assert 1.0 < first[0, 4] < 18.0               # the saved propeller was mid-lag


class _Payload:
    """A pickle that would create a file when unpickled (what a foreign state could do)."""

    def __init__(self, path):
        self.path = path

    def __reduce__(self):
        return (open, (str(self.path), "w"))


@pytest.mark.parametrize("fmu", ["AuvPlant", "SmcController", "PidController", "Launcher", "Navigation"])
def test_foreign_state_bytes_are_refused_without_running_them(built, tmp_path, fmu):
    """A pickle, random bytes and a state of the wrong format version are refused: nothing runs,
    the state is kept, the next step is Discarded with a message, and a real state is
    still taken afterwards."""
    import pickle
    import struct

    from auvdock.fmu_instance import FMICallException
    from auvdock_fmu_base.state_codec import MAGIC, VERSION
    marker = tmp_path / "ran"
    inst = started(built[fmu], "x", {"Z_0": 10.0, "u_0": 1.0} if fmu == "AuvPlant" else None)
    try:
        good = inst.fmu.serializeFMUstate(inst.fmu.getFMUstate())
        assert good[:8] == MAGIC
        wrong_version = bytes(good[:8]) + struct.pack("<H", VERSION + 1) + bytes(good[10:])
        for blob in (pickle.dumps(_Payload(marker)), bytes(range(256)) * 4, wrong_version):
            inst.fmu.setFMUstate(inst.fmu.deSerializeFMUstate(blob))
            with pytest.raises(FMICallException) as err:
                inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
            assert err.value.status in (2, 3)          # fmi2Discard or fmi2Error, never Fatal
            assert not marker.exists()
        inst.fmu.setFMUstate(inst.fmu.deSerializeFMUstate(good))
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
    finally:
        inst.close()


def _mid_plan(controller, controller_recording):
    """The controller stepped to the step after its first plan began (the plan pending): the
    serialised state, the inputs and output names, and that step's index."""
    inputs, outputs, _ = controller_recording
    names = list(outputs[0])
    k = next(i for i, o in enumerate(outputs) if o["planning"]) + 1
    stepped(controller, 0.0, H, inputs[:k], names)
    return bytes(controller.fmu.serializeFMUstate(controller.fmu.getFMUstate())), inputs, names, k


@pytest.mark.parametrize("into", ["a fresh instance", "an instance of other parameters"])
def test_a_state_restored_into_another_instance_resumes_the_plan_exactly(
        built, controller, controller_recording, into):
    """Saved mid-plan and set into another instance, not initialised or initialised with other
    parameters: the model is built again from the state's parameters, and the run repeats bit
    for bit."""
    blob, inputs, names, k = _mid_plan(controller, controller_recording)
    first = stepped(controller, k * H, H, inputs[k:], names)
    if into == "a fresh instance":
        from auvdock.fmu_instance import FmuInstance
        other = FmuInstance("other", built["SmcController"])
        other.instantiate(0.0)
    else:
        other = started(built["SmcController"], "other", {**controller_params(built), "u_dock": 1.6,
                                                          "stage1_rho": 9.0})
    try:
        other.fmu.setFMUstate(other.fmu.deSerializeFMUstate(blob))
        assert not [m for m in other.new_messages() if "refused" in m]
        again = stepped(other, k * H, H, inputs[k:], names)
    finally:
        other.close()
    np.testing.assert_array_equal(np.array(first), np.array(again))


def _refused_and_kept(inst, blob, k, inputs, names, marker):
    """Set ``blob``: refused with a line that names why, the next step Discarded, nothing run;
    the valid state then set again steps on. Returns the refusal."""
    from auvdock.fmu_instance import FMICallException
    inst.fmu.setFMUstate(inst.fmu.deSerializeFMUstate(blob))
    refusals = [m for m in inst.new_messages() if m.startswith("[ERROR] fmi2SetFMUstate: refused")]
    assert len(refusals) == 1
    with pytest.raises(FMICallException) as err:
        inst.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
    assert err.value.status == 2                   # fmi2Discard, never Fatal
    assert not marker.exists()
    inst.new_messages()
    return refusals[0]


def _payloads(marker):
    code = f"open({str(marker)!r}, 'w').close()"
    exec_global = {"global": "auvdock_fmu_base.state_codec:json.codecs.builtins.exec"}
    partial = {"id": 901, "partial": exec_global, "args": {"tuple": [code]},
               "keywords": {"id": 902, "dict": []}}
    return exec_global, partial


def test_a_state_naming_a_global_function_is_refused_and_runs_nothing(controller, controller_recording,
                                                                       tmp_path):
    """The blob that decoded ``...state_codec:json.codecs.builtins.exec`` (and ``os.system``) to
    the function: in an object-graph format (version 1), refused by its version; as a field of a state of this
    format, refused naming the field.  The state is kept and nothing is looked up."""
    blob, inputs, names, k = _mid_plan(controller, controller_recording)
    reference = stepped(controller, k * H, H, inputs[k:k + 5], names)
    marker = tmp_path / "ran"
    exec_global, _ = _payloads(marker)
    version, tree, arrays = header_of(blob)
    old = {"id": 0, "dict": [["_guidance", exec_global]]}
    assert "version 1" in _refused_and_kept(controller, blob_of(1, old, b""), k, inputs, names, marker)
    for entry in (exec_global, {"global": "auvdock_fmu_base.state_codec:np._pytesttester.os.system"}):
        for where in ("variables", "model", "fmi"):
            crafted = json.loads(json.dumps(tree))
            first = next(iter(crafted["state"][where]))
            crafted["state"][where][first] = entry
            line = _refused_and_kept(controller, blob_of(version, crafted, arrays), k, inputs, names, marker)
            assert f"{where}.{first}" in line
    controller.fmu.setFMUstate(controller.fmu.deSerializeFMUstate(blob))
    assert stepped(controller, k * H, H, inputs[k:k + 5], names) == reference


def test_a_partial_of_exec_in_place_of_a_method_is_refused_and_never_runs(controller, controller_recording,
                                                                          tmp_path):
    """``_advance_plan = partial(exec, code)`` on the guidance, which an object-graph format (version 1)
    would restore into its __dict__ and run at the next step: a field the guidance's state does not declare,
    refused by name, and the code, which would create a file, never runs."""
    blob, inputs, names, k = _mid_plan(controller, controller_recording)
    marker = tmp_path / "ran"
    _, partial = _payloads(marker)
    version, tree, arrays = header_of(blob)
    old = {"id": 0, "dict": [["_guidance", {"id": 1, "object": "auvdock_guidance.guidance:DockingGuidance",
                                             "state": {"id": 2, "dict": [["_advance_plan", partial]]}}]]}
    assert "version 1" in _refused_and_kept(controller, blob_of(1, old, b""), k, inputs, names, marker)
    crafted = json.loads(json.dumps(tree))
    crafted["state"]["model"]["guidance"]["state"]["_advance_plan"] = partial
    line = _refused_and_kept(controller, blob_of(version, crafted, arrays), k, inputs, names, marker)
    assert "model.guidance.state._advance_plan: not a field of this state" in line
    # and in place of a declared field: the hold, the pending plan's task
    for path in (("plan", "hold"), ("plan", "task")):
        crafted = json.loads(json.dumps(tree))
        crafted["state"]["model"]["guidance"]["state"][path[0]][path[1]] = partial
        line = _refused_and_kept(controller, blob_of(version, crafted, arrays), k, inputs, names, marker)
        assert "model.guidance.state.plan." + path[1] in line


@pytest.mark.parametrize("method", ["do_step", "advance", "step", "__class__", "__dict__"])
def test_a_state_that_would_shadow_a_method_is_refused_naming_the_field(controller, controller_recording,
                                                                        tmp_path, method):
    """A key named after a method (or the instance's class or dict), at the slave, the model and
    the guidance level: no such field is declared, so none is set."""
    blob, inputs, names, k = _mid_plan(controller, controller_recording)
    marker = tmp_path / "ran"
    _, partial = _payloads(marker)
    version, tree, arrays = header_of(blob)
    for where in ((), ("model",), ("model", "guidance", "state")):
        crafted = json.loads(json.dumps(tree))
        node = crafted["state"]
        for key in where:
            node = node[key]
        node[method] = partial
        line = _refused_and_kept(controller, blob_of(version, crafted, arrays), k, inputs, names, marker)
        assert ".".join(where + (method,)) + ": not a field of this state" in line
