"""Bad input, tried systematically on every input and parameter of every FMU.

Each case must be answered with fmi2Error or fmi2Discard (at the call, or at the next
fmi2DoStep, which is where pythonfmu lets an FMU refuse) with a log message naming the
variable; none may be Fatal, the host must not crash, and the instance must still step
afterwards.  The cases:

* every Real input and parameter: NaN, +inf, -inf, and below its min / above its max;
* every Integer parameter: below its min / above its max;
* wrong types where the API allows: fmi2SetReal on an Integer variable and fmi2SetInteger
  on a Real one; an unknown value reference;
* calls in the wrong order, and a step size of zero, negative, off the expected
  communication point, or past the stop time.
"""
import math
import re

import pytest

from auvdock.fmu_instance import FMICallException, FmuInstance

pytestmark = pytest.mark.fmu

OK, DISCARD, ERROR, FATAL = 0, 2, 3, 4
FMUS = ("AuvPlant", "SmcController", "PidController", "Launcher", "Navigation")


def status_of(fn, *args, **kwargs):
    try:
        fn(*args, **kwargs)
        return OK
    except FMICallException as exc:
        return exc.status


class Probe:
    """One instance, reset between cases, with the checks every case shares."""

    def __init__(self, fmu_path):
        self.inst = FmuInstance("probe", fmu_path)
        self.inst.instantiate()
        self.fmu = self.inst.fmu
        self.vars = self.inst.variables
        self.failures, self.count = [], 0

    def fresh(self, stop_time=None):
        self.fmu.reset()
        self.inst.new_messages()
        kw = {"stopTime": stop_time} if stop_time is not None else {}
        self.fmu.setupExperiment(startTime=0.0, **kw)

    def init(self):
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def step(self, t=0.0, h=0.1):
        return status_of(self.fmu.doStep, currentCommunicationPoint=t, communicationStepSize=h)

    def set(self, var, value, as_type=None):
        fn = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger}[as_type or var.type]
        return status_of(fn, [var.valueReference], [value])

    def expect_refused(self, case, statuses, name):
        """Some call answered Error or Discard, none Fatal, and the log names the variable as a
        whole word (a substring test would pass for 'p' or 'r' on any message)."""
        self.count += 1
        log = " ".join(self.inst.new_messages())
        named = re.search(rf"(?<![\w.]){re.escape(name)}(?![\w.])", log)
        if FATAL in statuses or not ({ERROR, DISCARD} & set(statuses)) or not named:
            self.failures.append(f"{case}: statuses {statuses}, log {log[:200]!r}")

    def close(self):
        print(f"\n{self.inst.md.modelName}: {self.count} bad-input cases, {len(self.failures)} failed")
        self.inst.close()


@pytest.fixture(params=FMUS)
def probe(request, built):
    p = Probe(built[request.param])
    yield p
    p.close()


def bad_values(var):
    out = []
    if var.type == "Real":
        out += [("NaN", math.nan), ("+inf", math.inf), ("-inf", -math.inf)]
    lo, hi = (None if v is None else float(v) for v in (var.min, var.max))
    if lo is not None:
        out.append(("below min", lo - max(1.0, abs(lo))))
    if hi is not None:
        out.append(("above max", hi + max(1.0, abs(hi))))
    return [(label, int(v) if var.type == "Integer" else v) for label, v in out]


def test_every_parameter_and_input_refuses_bad_values(probe):
    for var in probe.vars.values():
        if var.causality not in ("parameter", "input") or var.type not in ("Real", "Integer"):
            continue
        for label, value in bad_values(var):
            probe.fresh()
            if var.causality == "parameter":          # fixed: only before initialisation
                statuses = [probe.set(var, value)]
                probe.init()
                statuses.append(probe.step(0.0))
            else:
                probe.init()
                statuses = [probe.step(0.0), probe.set(var, value), probe.step(0.1)]
            probe.expect_refused(f"{var.name} = {label}", statuses, var.name)
            if var.causality == "input":              # the value is held back, the run goes on
                good = float(var.start) if var.start is not None else 0.0
                statuses = [probe.set(var, int(good) if var.type == "Integer" else good),
                            probe.step(0.1)]
                if statuses != [OK, OK]:
                    probe.failures.append(f"{var.name}: did not recover after {label}: {statuses}")
    assert probe.failures == []
    assert probe.count >= 3 * sum(v.causality == "input" for v in probe.vars.values())


def test_wrong_types_and_references_are_refused(probe):
    real = next(v for v in probe.vars.values() if v.causality == "input" and v.type == "Real")
    ints = [v for v in probe.vars.values() if v.type == "Integer" and v.causality == "parameter"]
    cases = [(real, "Integer", 1)] + [(v, "Real", 1.0) for v in ints]
    for var, as_type, value in cases:
        probe.fresh()
        probe.init()
        statuses = [probe.set(var, value, as_type), probe.step(0.0)]
        probe.expect_refused(f"{var.name} set as {as_type}", statuses, var.name)
    probe.fresh()
    probe.init()
    statuses = [status_of(probe.fmu.setReal, [99999], [1.0]), probe.step(0.0)]
    probe.expect_refused("unknown value reference", statuses, "99999")
    assert probe.failures == []


def test_calls_in_the_wrong_order_and_bad_steps_are_refused(probe):
    def in_init_mode():
        probe.fmu.enterInitializationMode()
        return [probe.step(0.0)]

    def after_init(*steps):
        probe.init()
        return [probe.step(t, h) for t, h in steps]

    def after_terminate():
        probe.init()
        probe.fmu.terminate()
        return [probe.step(0.0)]

    cases = {
        "doStep before initialisation": lambda: [probe.step(0.0)],
        "doStep in initialisation mode": in_init_mode,
        "exitInitializationMode without enter": lambda: [
            status_of(probe.fmu.exitInitializationMode), probe.step(0.0)],
        "step size zero": lambda: after_init((0.0, 0.0)),
        "step size negative": lambda: after_init((0.0, -0.1)),
        "off the communication point": lambda: after_init((0.0, 0.1), (0.35, 0.1)),
        "doStep after terminate": after_terminate,
    }
    words = {"step size zero": "communicationStepSize", "step size negative": "communicationStepSize",
             "off the communication point": "currentCommunicationPoint"}
    for case, run in cases.items():
        probe.fresh()
        probe.expect_refused(case, run(), words.get(case, "call sequence"))
    probe.fresh(stop_time=0.2)                          # past the stop time it declared
    probe.init()
    statuses = [probe.step(0.0), probe.step(0.1), probe.step(0.2)]
    probe.expect_refused("step past the stop time", statuses, "stopTime")
    # after all of it the instance still works
    probe.fresh()
    probe.init()
    assert probe.step(0.0) == OK and probe.step(0.1) == OK
    assert probe.failures == []


def test_master_names_component_variable_and_time_and_keeps_rows(built, tmp_path):
    """A bad parameter reaching a real FMU in a three-FMU run: the master's error names the
    component, the variable and the time, and the CSV keeps the t0 row.  (A failure later in a
    run is tested with the toy FMUs in test_master.py.)"""
    from auvdock.exceptions import CosimError
    from auvdock.master import SimulationSettings, simulate
    from auvdock.results import read_csv
    from auvdock.ssp import read_ssp
    csv = tmp_path / "run.csv"
    with pytest.raises(CosimError) as err:
        simulate(read_ssp(built["docking"]),
                 SimulationSettings(output=csv, parameters={"controller.u_dock": 5.0}))
    e = err.value
    assert (e.component, e.call, e.time) == ("controller", "fmi2DoStep", 0.0)
    assert "u_dock" in str(e) and "maximum" in str(e)
    kept = read_csv(csv)
    assert len(kept) == len(e.results) == 1 and kept["plant.X"][0] == 0.0
