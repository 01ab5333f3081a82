"""Bad values and calls on the plant FMU: fmi2Discard (never Fatal) with a message naming the variable."""
import math

import pytest

from auvdock.fmu_instance import FMICallException
from auvdock_fmu_base.signals import COMMANDS, CURRENT

pytestmark = pytest.mark.fmu

DISCARD, FATAL = 2, 4


def vr(inst, name):
    return inst.variable(name).valueReference


def start(inst, **params):
    for name, value in params.items():
        inst.fmu.setReal([vr(inst, name)], [value])
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()


def step_status(inst, t, h=0.1):
    try:
        inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        return 0
    except FMICallException as exc:
        return exc.status


def logged(inst):
    return " ".join(inst.new_messages())


@pytest.mark.parametrize("name", COMMANDS + CURRENT)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_discarded_and_named(plant_instance, name, value):
    inst = plant_instance
    start(inst, u_0=2.0, Z_0=10.0)
    assert step_status(inst, 0.0) == 0
    X_before = inst.fmu.getReal([vr(inst, "X")])[0]
    inst.fmu.setReal([vr(inst, name)], [value])           # pythonfmu cannot refuse here ...
    assert step_status(inst, 0.1) == DISCARD               # ... so the next step is discarded
    assert f"{name} = " in logged(inst)                    # named, as 'name = value rejected'
    assert inst.fmu.getReal([vr(inst, "X")])[0] == X_before   # state not advanced, nothing lost
    inst.fmu.setReal([vr(inst, name)], [0.0])
    assert step_status(inst, 0.1) == 0                     # and the run can go on from t = 0.1


@pytest.mark.parametrize("name,value", [("scale_lift", 5.0), ("scale_damping", 0.0),
                                        ("theta_0", 1.6), ("sub_step", 0.0), ("u_0", math.nan),
                                        ("n_0", 25.0), ("current_x", 9.0)])
def test_out_of_range_value_is_discarded_and_named(plant_instance, name, value):
    inst = plant_instance
    start(inst, **{name: value})
    assert step_status(inst, 0.0) == DISCARD
    msg = logged(inst)
    assert f"{name} = " in msg and "rejected" in msg


def test_wrong_calls_are_discarded_not_fatal(plant_instance):
    inst = plant_instance
    inst.fmu.enterInitializationMode()
    assert step_status(inst, 0.0) == DISCARD               # doStep inside initialization mode
    assert "illegal call sequence" in logged(inst)
    inst.fmu.exitInitializationMode()
    assert step_status(inst, 0.0, h=0.0) == DISCARD
    assert step_status(inst, 0.0, h=-0.1) == DISCARD
    assert step_status(inst, 0.5) == DISCARD               # not the expected communication point
    assert "expected currentCommunicationPoint" in logged(inst)
    inst.fmu.setReal([vr(inst, "u_0")], [1.0])              # fixed parameter after initialisation
    assert step_status(inst, 0.0) == DISCARD
    assert "u_0" in logged(inst)
    inst.fmu.setReal([999], [1.0])                         # unknown value reference
    assert step_status(inst, 0.0) == DISCARD
    assert "999" in logged(inst)
    assert step_status(inst, 0.0) == 0                     # still alive, still at t = 0


def test_euler_singularity_is_discarded(plant_instance):
    """A pitch past 85 deg is refused with a message naming theta, not a crash."""
    inst = plant_instance
    start(inst, theta_0=math.radians(84.9), q_0=1.0, u_0=1.0)
    statuses = [step_status(inst, 0.1 * k) for k in range(3)]
    assert DISCARD in statuses and FATAL not in statuses
    assert "theta" in logged(inst)
