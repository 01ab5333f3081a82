# identification.py - a plant FMU's design model and envelope, identified through its interface
"""A repeatable identification run: envelope trials, a manoeuvring programme and captive tests
of a plant FMU, then least squares; the result is a vehicle file.

This is what a vehicle's team does at sea, done on the simulator: find what
the actuators can do, fly a programme of manoeuvres within that, log the
navigation and the actuators, and fit the manoeuvring model the autopilot
carries (:mod:`auvdock_smc.design_model`).  The plant is only touched
through its FMU's inputs, outputs and start values, as a vehicle would be:
the controller gets no plant code and no plant coefficient.  Any FMU with
AuvPlant's variable names can be identified (:func:`check_plant`).

1. **The envelope** (:func:`identify_envelope`), each a named trial from a
   reset, logged at the actuators' outputs, in this order:

   * ``fin-limits``, ``propeller-limits`` (on the :func:`bench`: the hull held
     in straight flight): every fin, then the propeller, commanded far past any
     plausible limit each way and held until the logged actual position
     settles; where it settles is that side's limit (a flag gives it where the
     FMU's outputs do not show it).  The first slew of each far step, against
     what the lag alone would give, shows a rate limit;
   * ``servo-steps`` (bench): steps within the limits; the lag T of each servo
     from the exact first-order update a_{k+1} = c + (a_k - c) e^{-h/T};
   * ``fin-sweep``: captive steps from straight flight with the rudder, then
     the stern planes, at 10 % to 100 % of the limit: the largest deflection at
     which the fin's moment stays within 10 % of linear (past it the fin
     stalls, which the design model leaves out);
   * ``speed-table``: straight and level at 40 % to 100 % of the propeller
     limit, each held until steady: the speed each rps gives (and the lowest
     speed the hull can be held level at, if it cannot at 40 %);
   * ``differential``: straight flight with the stern-plane halves commanded
     apart in random steps; whether they split, and the roll acceleration per
     u^2 (delta_sp - delta_ss), with its t-statistic: roll authority;
   * ``turn-port``, ``turn-starboard``: the rudder at its limit, depth held,
     until 1.5 turns: the steady turning radius (a circle fitted to the track);
   * ``yaw-recovery``, ``pitch-recovery``: the largest yaw rate and pitch the
     trials autopilot brings the vehicle back from (:func:`_recovery`).

2. **The programme** (:func:`trial_programme`), scaled to that envelope: legs
   of 60 s at 70, 40, 100, 55 and 85 % of the propeller limit; on each a
   trials autopilot (yaw rate under heading, pitch under depth and, with roll
   authority, roll) keeps the vehicle in a box while zig-zags in heading
   (+-30 deg, each held 8 s or as long as the vehicle needs to swing it at its
   turn rate), steps in depth (+-3 m every 20 s) and random steps of every fin
   (up to 2/3 of the fins' linear range) and of the propeller (+-15 % of its
   limit) excite it.  No fin command leaves the linear range, no reference the
   recovered yaw rate or pitch.  A second programme, on another seed, is held
   out; if either leaves its box, both are flown again at half the
   excitation, and so on (:func:`_programmes`).

3. **Captive tests** (:func:`run_captive_tests`): free-running trials leave
   the lateral coefficients ill-determined (in a turn v, r and the rudder move
   together, and the trials autopilot ties the rudder to r, so least squares
   trades the sway, yaw and rudder terms against each other; the SMC,
   cancelling a damping the hull does not have, then oscillated in yaw).  A
   towing tank breaks that with a planar-motion mechanism; here, short steps
   from random states, each from a reset with the actuators held, so every
   regressor varies independently.  The states are drawn within what the
   programme flew (up to the 99.5th percentile of each): captive tests far
   outside the flown envelope weight the fit toward motions the vehicle never
   makes (on a vehicle that rolls 0.7 deg the tests at +-17 deg drove the
   roll fit's held-out R^2 to -3), and sharper turns than flown stall the fins
   (drawn 1.5 times wider, the shipped hull's yaw damping came out 21 % high).

4. **The fit** (:func:`fit_design_model`): per degree of freedom, ordinary
   least squares on the regressors of ``REGRESSORS`` (the plane's
   manoeuvring-model terms), programme and captive tests stacked, at the
   logged actuator positions; the accelerations are central differences of
   the logged velocities (programme) and (nu(dt) - nu(0))/dt (captive tests).
   R^2 is reported on that data and on the held-out programme.

Every trial is watched: a non-finite output, an FMU error, a depth out of its
box, a speed collapse or a pitch past 60 deg stops the identification with
:class:`TrialDiverged`, naming the trial and the time; a plant FMU without a
variable this needs is refused with :class:`PlantInterfaceError` naming it.
"""
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
import hashlib
import math
from pathlib import Path
import tempfile
from typing import Any, Optional

from fmpy import extract, read_model_description
import numpy as np
from numpy.typing import ArrayLike

from auvdock_fmu_base.signals import ACTUATOR_STATES, RIGID_BODY_STATES
from auvdock_fmu_base.vehicle_file import (
    FEATURES,
    ActuatorLimits,
    DofFit,
    Limit,
    Programme,
    Recovery,
    RollAuthority,
    Servo,
    SourceFmu,
    SpeedPoint,
    SpeedTable,
    Turn,
    VehicleFile,
    fin_limit,
    write_vehicle_file,
)
from auvdock_smc.design_model import DOFS, REGRESSOR_COLUMNS, REGRESSORS, DesignModel, ServoModel, features

from .exceptions import CosimError
from .fmu_instance import FmuInstance
from .safe_io import PathLike

__all__ = ["IdentificationError", "PlantInterfaceError", "TrialDiverged", "Plant", "check_plant",
           "TrialSettings", "Envelope", "TrialLog", "identify_envelope", "trial_programme", "run_trials",
           "run_captive_tests", "fit_design_model", "servo_model", "prediction_r2", "IdentificationRun",
           "run_identification",
           "identify", "format_vehicle"]

STATES = RIGID_BODY_STATES + ACTUATOR_STATES
COMMANDS = ("n_cmd", "delta_r_cmd", "delta_sp_cmd", "delta_ss_cmd")
_IDX = {name: k for k, name in enumerate(STATES)}
_U, _Z, _PHI, _THETA, _PSI = (_IDX[k] for k in ("u", "Z", "phi", "theta", "psi"))
_FINS = slice(_IDX["delta_r"], _IDX["delta_ss"] + 1)
_DEG = math.pi / 180.0
# what a command input is driven to when its FMU declares no maximum: past any fin's
# travel [rad] and any small AUV's propeller [rps]
_FAR = {"fin": 1.4, "n": 100.0}
# an identified limit is known to rounding (an extrapolation of the approach to it): start
# values at "the limit" are set this much inside it, where the FMU cannot refuse them
_INSIDE = 1.0 - 1e-6
# a trial's commands: (t, logged state) -> [n, delta_r, delta_sp, delta_ss]; its early end:
# (t, the logged states so far) -> done
Commands = Callable[[float, np.ndarray], Sequence[float]]
Until = Callable[[float, list], bool]


class IdentificationError(ValueError):
    """The identification cannot go on: a bad plant FMU, a bad flag or a trial that failed."""


class PlantInterfaceError(IdentificationError):
    """The plant FMU lacks a variable the identification needs (``variable``)."""

    def __init__(self, fmu, variable, why):
        super().__init__(f"{fmu}: no variable {variable!r} ({why})")
        self.variable = variable


class TrialDiverged(IdentificationError):
    """A trial left its envelope or failed: ``trial``, at ``time`` [s], ``what``."""

    def __init__(self, trial, time, what, log=None):
        super().__init__(f"trial {trial!r} refused at t = {time:.2f} s: {what}")
        self.trial, self.time, self.what = trial, time, what
        self.log = log            # the trial up to its refusal (TrialLog), if it was flown


# ------------------------------------------------------------------------------ the plant
@dataclass(frozen=True)
class Plant:
    """A plant FMU checked for the interface, and the start values it is flown with."""

    fmu: Path
    parameters: dict[str, float]
    model_name: str
    guid: str
    actuator_outputs: bool        # it outputs the actual n, delta_r, delta_sp, delta_ss
    command_max: dict[str, float]  # the largest value each command input may be sent
    initial: tuple[str, ...]      # the <state>_0 parameters it has
    # without actuator outputs: the flagged limits [n, fin, fin, fin] of an ideal servo
    ideal_limits: Optional[tuple[float, ...]] = None
    # one extracted copy for every instance of the run: pythonfmu's binary does not survive
    # being loaded again from another folder once an instance was freed
    extracted: object = field(default=None, repr=False, compare=False)

    @property
    def unzip_dir(self):
        return self.extracted.name


def check_plant(fmu: PathLike, parameters: Optional[dict[str, float]] = None, fin_max: Optional[float] = None,
                n_max: Optional[float] = None) -> "Plant":
    """The plant FMU's interface, checked: the commands (inputs), the rigid-body states
    (outputs) and their start values (parameters) are needed, the actual actuator positions
    (outputs, with their start values) are used if present; without them the flags
    ``fin_max`` [rad] and ``n_max`` [rps] must say the limits, and the servos are taken as
    ideal (positions = commands within those limits).

    Raises
    ------
    PlantInterfaceError
        Naming the first missing variable, or a given parameter the FMU does not have.
    """
    fmu = Path(fmu)
    md = read_model_description(str(fmu))
    by_name = {v.name: v for v in md.modelVariables}

    def need(name, causality, why):
        v = by_name.get(name)
        if v is None or v.causality not in causality:
            raise PlantInterfaceError(fmu.name, name, why)
        return v
    cmax = {}
    for name in COMMANDS:
        v = need(name, ("input",), "an actuator command input")
        far = _FAR["n"] if name == "n_cmd" else _FAR["fin"]
        cmax[name] = far if v.max is None else min(far, float(v.max))
    for name in RIGID_BODY_STATES:
        need(name, ("output",), "a rigid-body state output")
        need(f"{name}_0", ("parameter",), "the start value of a rigid-body state")
    present = [n for n in ACTUATOR_STATES if n in by_name and by_name[n].causality == "output"]
    if present and len(present) < len(ACTUATOR_STATES):
        missing = next(n for n in ACTUATOR_STATES if n not in present)
        raise PlantInterfaceError(fmu.name, missing, "the other actual actuator positions are outputs")
    if present:
        for name in ACTUATOR_STATES:
            need(f"{name}_0", ("parameter",), "the start value of an actual actuator position")
    for name in (parameters or {}):
        need(name, ("parameter", "input"), "given as a start value")
    ideal = None
    if not present:
        if fin_max is None or n_max is None:
            raise PlantInterfaceError(fmu.name, "n" if n_max is None else "delta_r",
                                      "the actual actuator positions are not outputs: give the limits "
                                      "with --fin-max and --n-max")
        ideal = (n_max, fin_max, fin_max, fin_max)
    initial = tuple(f"{n}_0" for n in (STATES if present else RIGID_BODY_STATES))
    extracted = tempfile.TemporaryDirectory(prefix="auvdock_ident_")
    extract(str(fmu), extracted.name)
    return Plant(fmu, dict(parameters or {}), md.modelName, md.guid, bool(present), cmax, initial,
                 ideal, extracted)


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# ------------------------------------------------------------------------------ trials
@dataclass(frozen=True)
class TrialLog:
    """One trial: its name, times, logged states (N x 16: STATES order) and commands (N x 4)."""

    name: str
    t: np.ndarray
    x: np.ndarray
    cmd: np.ndarray
    step: float


@dataclass(frozen=True)
class Watch:
    """The box a flown trial must stay in; None: not watched."""

    min_depth: Optional[float] = None     # [m]
    max_depth: Optional[float] = None
    min_speed: Optional[float] = None     # [m/s], after ``settle``
    max_pitch: Optional[float] = None     # [rad]
    settle: float = 10.0                  # [s]


def _watch_problem(watch, t, y):
    if watch.min_depth is not None and y[_Z] < watch.min_depth:
        return f"depth Z = {y[_Z]:.2f} m, above the {watch.min_depth:g} m floor of the trial's box"
    if watch.max_depth is not None and y[_Z] > watch.max_depth:
        return f"depth Z = {y[_Z]:.2f} m, below the {watch.max_depth:g} m bottom of the trial's box"
    if watch.max_pitch is not None and abs(y[_THETA]) > watch.max_pitch:
        return (f"pitch theta = {math.degrees(y[_THETA]):.1f} deg, past "
                f"+-{math.degrees(watch.max_pitch):.0f} deg")
    if watch.min_speed is not None and t >= watch.settle and y[_U] < watch.min_speed:
        return f"surge u = {y[_U]:.3f} m/s: the speed collapsed (below {watch.min_speed:g} m/s)"
    return None


def _start_values(plant, state):
    """{<state>_0: value} for the plant's start parameters, from a 16-state vector."""
    return {name: float(state[_IDX[name[:-2]]]) for name in plant.initial}


def _open(plant, name):
    inst = FmuInstance(name, plant.fmu, unzip_dir=plant.unzip_dir)
    inst.instantiate()
    return inst


def _initialise(inst, plant, state, commands, t0=0.0):
    """setup, start values (the plant's parameters, the state, the commands), init; returns the
    state the FMU reports at t0 (it may clip or tie the actuators)."""
    inst.call("fmi2SetupExperiment", t0, inst.fmu.setupExperiment, startTime=t0)
    inst.call("fmi2EnterInitializationMode", t0, inst.fmu.enterInitializationMode)
    inst.set_values({**plant.parameters, **_start_values(plant, state),
                     **dict(zip(COMMANDS, commands))}, t0)
    inst.call("fmi2ExitInitializationMode", t0, inst.fmu.exitInitializationMode)


def _getter(inst, plant):
    """A function t -> the 16 logged states; without actuator outputs, NaN in their place."""
    names = list(STATES if plant.actuator_outputs else RIGID_BODY_STATES)
    get = inst.getter(names)
    if plant.actuator_outputs:
        return lambda t: np.array(get(t))
    return lambda t: np.r_[get(t), np.full(len(ACTUATOR_STATES), np.nan)]


def fly(plant: Plant, name: str, commands: Commands, duration: float, step: float, start: ArrayLike,
        watch: "Watch" = Watch(), until: Optional[Until] = None) -> "TrialLog":
    """Fly one trial from a reset: ``commands(t, y) -> [n, d_r, d_sp, d_ss]`` each step.

    Parameters
    ----------
    start : sequence of 16 floats     the initial state (STATES order)
    watch : Watch                     the box the trial must stay in
    until : callable (t, x_rows) -> bool, optional   stop early once true

    Without actuator outputs, the actual positions are logged as the commands clipped to the
    flagged limits (``plant.ideal_limits``: an ideal servo).

    Raises
    ------
    TrialDiverged
        A non-finite output, an FMU error, or the state out of ``watch``.
    """
    inst = _open(plant, name)
    ts, xs, cs = [], [], []
    steps = int(round(duration / step))
    try:
        try:
            y0 = np.asarray(start, float)
            _initialise(inst, plant, y0, commands(0.0, y0))
            get = _getter(inst, plant)
            for k in range(steps + 1):
                t = k * step
                y = get(t)
                bad = [STATES[i] for i in range(len(RIGID_BODY_STATES)) if not math.isfinite(y[i])]
                problem = f"{', '.join(bad)} not finite" if bad else _watch_problem(watch, t, y)
                if problem:
                    raise TrialDiverged(name, t, problem, _log(name, ts, xs, cs, step))
                c = np.asarray(commands(t, y), float)
                if not plant.actuator_outputs:
                    y[12:16] = np.clip(c, -np.asarray(plant.ideal_limits), np.asarray(plant.ideal_limits))
                if _record(ts, xs, cs, t, y, c, until) or k == steps:
                    break
                _step(inst, c, t, step)
        except CosimError as exc:
            raise TrialDiverged(name, exc.time, "the FMU failed: " + (" | ".join(exc.messages) or str(exc)),
                                _log(name, ts, xs, cs, step)) from None
    finally:
        inst.close()
    return _log(name, ts, xs, cs, step)


def _record(ts, xs, cs, t, y, c, until):
    """Log one sample; whether ``until`` says the trial is over."""
    ts.append(t)
    xs.append(y)
    cs.append(c)
    return until is not None and until(t, xs)


def _step(inst, c, t, h):
    """The commands ``c`` set and one step of h taken from t (the FMU's own time)."""
    inst.set_values(dict(zip(COMMANDS, c)), t)
    inst.call("fmi2DoStep", t, inst.fmu.doStep, currentCommunicationPoint=t, communicationStepSize=h)


def _log(name, ts, xs, cs, step):
    return TrialLog(name, np.array(ts), np.array(xs), np.array(cs), step)


def bench(plant: Plant, name: str, commands: Commands, duration: float, step: float, hull: ArrayLike,
          until: Optional[Until] = None, segment: float = 0.5) -> TrialLog:
    """The servos on a bench: ``commands(t, y)`` with the hull held in straight flight.

    Every ``segment`` seconds the FMU is reset to the hull state ``hull`` with its actuators
    started where they had got to, so the servos see one continuous command history while
    the hull never leaves straight flight (a hull that cannot be left to itself at full
    thrust or full fin survives the test).  The actuators' state is taken to be their
    positions, as a first-order lag with a rate limit has it.  Returns the TrialLog.
    """
    inst = _open(plant, name)
    ts, xs, cs = [], [], []
    per = max(1, int(round(segment / step)))
    steps = int(round(duration / step))
    act = np.asarray(hull, float)[12:16].copy()
    try:
        try:
            get, local = None, 0.0
            for k in range(steps + 1):
                t = k * step
                if k % per == 0:
                    if k:
                        inst.call("fmi2Reset", local, inst.fmu.reset)
                    x = np.array(hull, float)
                    x[12:16] = act
                    # the inputs start at the last command; this step's is set before it is taken
                    _initialise(inst, plant, x, cs[-1] if cs else np.zeros(len(COMMANDS)))
                    get, local = get or _getter(inst, plant), 0.0
                y = get(local)
                c = np.asarray(commands(t, y), float)
                if _record(ts, xs, cs, t, y, c, until) or k == steps:
                    break
                _step(inst, c, local, step)
                local = (k % per + 1) * step
                act = np.asarray(get(local), float)[12:16]
        except CosimError as exc:
            raise TrialDiverged(name, t, "the FMU failed: "
                                + (" | ".join(exc.messages) or str(exc))) from None
    finally:
        inst.close()
    return TrialLog(name, np.array(ts), np.array(xs), np.array(cs), step)


def _state(u=0.0, Z=10.0, n=0.0, psi=0.0):
    x = np.zeros(len(STATES))
    x[_U], x[_Z], x[_IDX["n"]], x[_PSI] = u, Z, n, psi
    return x


def _telegraph(rng, total, amplitude, hold):
    """Random steps: values uniform in +-amplitude, each held a time uniform in ``hold``."""
    times, values, t = [], [], 0.0
    while t < total:
        times.append(t)
        values.append(rng.uniform(-amplitude, amplitude))
        t += rng.uniform(*hold)
    times, values = np.array(times), np.array(values)
    return lambda t: values[np.searchsorted(times, t, side="right") - 1]


# ------------------------------------------------------------------------------ settings
@dataclass(frozen=True)
class TrialSettings:
    """The identification programme: its legs, excitation, trials autopilot and captive tests.

    Speeds are fractions of the identified propeller limit and fin amplitudes
    fractions of the fins' identified linear range, so the programme is the
    same manoeuvres on any vehicle, within what that vehicle can do.
    """

    leg_fractions: tuple[float, ...] = (0.7, 0.4, 1.0, 0.55, 0.85)   # of n_max
    leg_duration: float = 60.0      # [s]
    step: float = 0.05              # sampling and communication step [s]
    seed: int = 1
    held_out_seed: int = 2
    depth: float = 10.0             # mean depth of the trials [m]
    depth_step: float = 3.0         # depth steps +- [m], every depth_period
    depth_period: float = 20.0      # [s]
    zigzag: float = 30.0 * _DEG     # heading zig-zag amplitude [rad]
    zigzag_hold: float = 8.0        # shortest hold of each zig-zag side [s]
    fin_steps: float = 2.0 / 3.0    # random fin steps, of the fins' linear range
    prop_steps: float = 0.15        # random propeller steps, of n_max
    # the trials autopilot: rudder per heading error [rad/rad] and per yaw rate [rad per
    # rad/s]; stern plane per pitch error and per pitch rate.  A REMUS hull is unstable in
    # yaw and pitch on its own (the Munk moment); these hold it at 1 to 2.7 m/s with margin
    # (closed-loop poles of Prestero's hull, linearised at trim: real parts -0.29 to -0.71
    # 1/s in yaw, -0.07 to -0.35 in pitch), where a yaw damping of 0.5 left the heading
    # loop unstable below 2.5 m/s
    heading_gain: float = 1.0
    yaw_damping: float = 2.0
    pitch_gain: float = 1.5
    pitch_damping: float = 1.5
    captive_tests: int = 3000
    captive_step: float = 0.005     # [s]
    captive_spread: float = 1.0     # captive states within this times the flown 99.5th percentile
    # the envelope trials
    bench_hold: float = 30.0        # longest hold of each side of a limit trial [s]
    bench_step: float = 0.02        # [s]
    speed_fractions: tuple[float, ...] = (0.4, 0.55, 0.7, 0.85, 1.0)   # of n_max, as the legs
    speed_hold: float = 60.0        # longest hold of each speed-table level [s]
    cruise_fraction: float = 0.7    # turns, sweep and differential trial at this n / n_max
    linear_tolerance: float = 0.1   # a fin is linear while its effectiveness is within 10 %
    differential_duration: float = 40.0   # [s]
    recovery_hold: float = 8.0      # each level of the recovery trials, and its return [s]
    excitations: tuple[float, ...] = (1.0, 0.5, 0.25, 0.125, 0.0625)   # the programme's, in turn
    pitch_max: float = 0.35         # the trials autopilot's largest pitch reference [rad]
    roll_t_threshold: float = 5.0   # |t| of the differential effectiveness for roll authority
    turn_max_duration: float = 150.0      # [s]


@dataclass(frozen=True)
class Envelope(ActuatorLimits):
    """What the envelope trials found (:func:`identify_envelope`)."""

    limits: dict[str, Limit]
    servo: Servo
    speed_table: SpeedTable
    fin_linear: float               # the fins' linear range [rad]
    turning: Optional[Turn]
    roll_authority: Optional[RollAuthority]
    recovery: Optional[Recovery] = None
    logs: dict[str, TrialLog] = field(default_factory=dict, repr=False, compare=False)
    # the state at the end of each speed-table level, n -> 16 states: where trials at that
    # speed start from, near the hull's own trim
    trims: dict[float, np.ndarray] = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_min(self):
        """The lowest propeller speed the speed table could hold level [rps]."""
        return min(pt.n for pt in self.speed_table.points)

    def speed_at(self, n):
        """The steady speed at n [rps], interpolated in the speed table [m/s]."""
        pts = self.speed_table.points
        return float(np.interp(n, [0.0, *(p.n for p in pts)], [0.0, *(p.u for p in pts)]))

    def cruise_n(self, settings):
        """The propeller speed of the turns and the differential trial [rps]."""
        return max(settings.cruise_fraction * self.n_max, self.n_min)

    def trim_state(self, n):
        """A start state at propeller speed n: the speed-table state nearest it, at the origin,
        heading north, with the propeller at n."""
        near = min(self.trims, key=lambda m: abs(m - n))
        x = self.trims[near].copy()
        x[[_IDX["X"], _IDX["Y"], _PSI]] = 0.0
        x[_IDX["n"]] = n
        x[_U] = self.speed_at(n)
        return x


# ------------------------------------------------------------------------------ the envelope
def _settled_value(pos):
    """Where a position sampled at equal steps is settling: Aitken's extrapolation of its last
    three samples (exact for a first-order approach), or the last sample if it no longer moves."""
    x1, x2, x3 = pos[-3], pos[-2], pos[-1]
    den = x1 + x3 - 2.0 * x2
    if abs(den) < 1e-12 or abs(x3 - x2) < 1e-12:
        return float(x3)
    value = (x1 * x3 - x2 * x2) / den
    # a geometric approach (ratio of successive gaps below 0.9) extrapolates to within ten
    # times the last two gaps; beyond that the samples are no such approach
    return float(value) if abs(value - x3) <= 10.0 * abs(x3 - x1) else float(x3)


def _end_point(pos, step):
    """Where a position sampled every ``step`` s is settling, if it is: Aitken's extrapolation of
    its last samples 0.25 s apart, if the last two triples give the same end point (to 1e-6,
    relative); else None."""
    every = max(1, int(round(0.25 / step)))
    if len(pos) <= 3 * every:
        return None
    a = _settled_value([pos[-1 - 3 * every], pos[-1 - 2 * every], pos[-1 - every]])
    b = _settled_value([pos[-1 - 2 * every], pos[-1 - every], pos[-1]])
    return b if abs(b - a) <= 1e-6 * max(1.0, abs(b)) else None


def _limit_from_hold(log, column, command, sign, far):
    """One side's limit: where the actual position settles while commanded to ``sign * far``
    (Aitken's extrapolation of its last samples 0.25 s apart, as the trial judged it settled).

    Returns (limit or None, text): None if the position followed the command all the way
    (no limit short of it) or did not settle.
    """
    idx = np.flatnonzero(log.cmd[:, command] == sign * far)
    pos = log.x[idx, column]
    value = _end_point(pos, log.step)
    if value is None:
        return None, (f"not settled: still moving at {pos[-1]:+.4g} under a command of {sign * far:+g} "
                      f"in trial {log.name!r}")
    if abs(value) >= far * 0.999:
        return None, (f"not reached: the position followed a command of {sign * far:+g} "
                      f"to {pos[-1]:+.4g} in trial {log.name!r}")
    return value, (f"identified in trial {log.name!r}: settles at {value:+.6g} under a "
                   f"command of {sign * far:+g} (t = {log.t[idx[0]]:.2f}-{log.t[idx[-1]]:.2f} s)")


def _limits_trial(plant, settings, kind):
    """On the bench, every fin (kind 'fin') or the propeller (kind 'n') commanded far past its
    travel, one way then the other, each held until the logged positions settle (at most
    ``bench_hold``).

    A position has settled when Aitken's extrapolation of its approach gives the same end point
    from two successive triples of samples 0.25 s apart (:func:`_end_point`: a first-order
    lag's approach is seen in 0.75 s instead of its whole tail, and a position held at its
    limit trivially).
    """
    if kind == "fin":
        far = min(plant.command_max[c] for c in COMMANDS[1:])
        columns, name = [_IDX["delta_r"], _IDX["delta_sp"], _IDX["delta_ss"]], "fin-limits"
    else:
        far = plant.command_max["n_cmd"]
        columns, name = [_IDX["n"]], "propeller-limits"
    phase = {"side": 1.0, "since": 0.0, "done": False, "settled": False}
    history = []

    def settled(t):
        if t - phase["since"] >= settings.bench_hold:
            return True
        ends = [_end_point([h[c] for h in history], settings.bench_step) for c in range(len(columns))]
        return t - phase["since"] >= 1.0 and all(e is not None for e in ends)

    def commands(t, y):
        if phase["settled"]:             # the sample that settled is logged under its own side
            phase["settled"] = False
            if phase["side"] > 0:
                phase.update(side=-1.0, since=t)
                history.clear()
            else:
                phase["done"] = True
        history.append(y[columns].copy())
        phase["settled"] = settled(t)
        s = phase["side"] * far
        return (0.0, s, s, s) if kind == "fin" else (s, 0.0, 0.0, 0.0)
    log = bench(plant, name, commands, 2.0 * settings.bench_hold + 1.0, settings.bench_step,
                _state(u=1.0, Z=settings.depth), until=lambda t, xs: phase["done"])
    return log, far


def _rate_limit(log, column, command, T, limit_lo, limit_hi):
    """The largest slew seen, and whether it was capped: the first step after each change of
    command toward the far side, against what the lag alone gives there."""
    h = log.step
    slew = np.abs(np.diff(log.x[:, column])) / h
    changes = np.flatnonzero(np.diff(log.cmd[:, command]) != 0.0) + 1
    capped = []
    for k in changes:
        target = min(max(log.cmd[k, command], limit_lo), limit_hi)
        lag_slew = abs(target - log.x[k, column]) * (1.0 - math.exp(-h / T)) / h
        if k < len(slew) and lag_slew > 0.0:
            capped.append(slew[k] < 0.8 * lag_slew)
    return float(slew.max()), bool(capped) and all(capped)


def _servo_lag(a, cmd, h, lo, hi, slew_max):
    """T of a_{k+1} = c + (a_k - c) e^{-h/T}, from the samples with the command inside the
    limits and the slew below half its limit (where the servo is the lag alone)."""
    da, off = a[1:] - cmd[:-1], a[:-1] - cmd[:-1]
    inside = (cmd[:-1] > lo) & (cmd[:-1] < hi)
    keep = inside & (np.abs(a[1:] - a[:-1]) < 0.5 * slew_max * h) & (np.abs(off) > 1e-4 * max(1.0, hi))
    if keep.sum() < 5:
        return None
    ratio = float(np.sum(da[keep] * off[keep]) / np.sum(off[keep] ** 2))
    return -h / math.log(ratio) if 0.0 < ratio < 1.0 else 0.0


def _servo_steps_trial(plant, settings, fin_lim, n_lim):
    """On the bench, steps of the rudder and of the stern planes (both halves together: a
    single plane follows their mean) within +-40 % of the limit (held 0.3-0.8 s) and of the
    propeller within 10-40 % of its limit (held 2-4 s)."""
    rng = np.random.default_rng(settings.seed + 100)
    duration = 20.0
    rudder, stern = (_telegraph(rng, duration, 0.4 * fin_lim, (0.3, 0.8)) for _ in range(2))
    prop = _telegraph(rng, duration, 0.15 * n_lim, (2.0, 4.0))

    def commands(t, y):
        return (0.25 * n_lim + prop(t), rudder(t), stern(t), stern(t))
    return bench(plant, "servo-steps", commands, duration, settings.bench_step,
                 _state(u=1.0, Z=settings.depth, n=0.25 * n_lim))


def _autopilot(settings, fin_limit, roll_authority, r_max=math.inf, theta_max=None):
    """The trials autopilot: fin commands (d_r, d_sp, d_ss) holding heading psi_ref (or the yaw
    rate r_ref), depth z_ref (or the pitch theta_ref) and level roll, plus excitations, each
    clipped to +-fin_limit.  Depth is held through theta_ref = 0.1 (Z - z_ref), at most
    +-theta_max (default ``settings.pitch_max``).

    The heading loop is a yaw-rate loop under a heading loop: the rudder holds
    r_ref = (heading_gain / yaw_damping) (psi_ref - psi), at most +-r_max, with the gain
    yaw_damping (without the bound: the PD law heading_gain (psi - psi_ref) + yaw_damping r).
    """
    lim = fin_limit
    k_psi = settings.heading_gain / settings.yaw_damping
    theta_max = settings.pitch_max if theta_max is None else theta_max

    def fins(y, psi_ref, z_ref, extra_r=0.0, extra_s=0.0, extra_rol=0.0, r_ref=None, theta_ref=None):
        if theta_ref is None:        # too deep: nose up
            theta_ref = min(max(0.1 * (y[_Z] - z_ref), -theta_max), theta_max)
        if r_ref is None:
            r_ref = min(max(k_psi * (psi_ref - y[_PSI]), -r_max), r_max)
        # + delta_r turns the nose to port (r < 0): a yaw rate short of r_ref asks for - delta_r
        d_r = settings.yaw_damping * (y[_IDX["r"]] - r_ref) + extra_r
        # + delta_s pitches the nose down
        d_s = settings.pitch_gain * (y[_THETA] - theta_ref) + settings.pitch_damping * y[_IDX["q"]] + extra_s
        d_rol = (-(0.5 * y[_PHI] + 0.2 * y[_IDX["p"]]) + extra_rol) if roll_authority else 0.0
        # the sum first, within the limit, then the difference in what is left
        d_r = min(max(d_r, -lim), lim)
        d_s = min(max(d_s, -lim), lim)
        room = lim - abs(d_s)
        d_rol = min(max(d_rol, -2.0 * room), 2.0 * room)
        return d_r, d_s + 0.5 * d_rol, d_s - 0.5 * d_rol
    return fins


def _flight_watch(settings):
    return Watch(min_depth=1.0, max_depth=settings.depth + 30.0, min_speed=0.2,
                 max_pitch=60.0 * _DEG, settle=10.0)


def _speed_table(plant, settings, fin_lim, n_lim, roll_authority):
    """Straight and level at each of ``speed_fractions`` of n_max, from the top down, each level
    held until the surge no longer changes (at most ``speed_hold``): one continuous trial, each
    level flown on from the last, as a vehicle changes its speed setting.

    The fins have the most authority at speed, where an unstable hull most needs it; a level
    below the top that the trials autopilot cannot hold ends the table there (the hull cannot
    fly level that slowly: the table says so, and the programme stays above it).

    Returns (points sorted by n, text, {n: state at the end of that level}, log).
    """
    fins = _autopilot(settings, fin_lim, roll_authority)
    # (just inside the limit: it was found to rounding, and a start value past it is refused)
    levels = sorted((f * n_lim * _INSIDE for f in settings.speed_fractions), reverse=True)
    level = {"k": 0, "since": 0.0, "done": False}
    ends = {}
    window = int(round(5.0 / settings.step))

    def commands(t, y):
        return (levels[level["k"]], *fins(y, 0.0, settings.depth))

    def steady(t, xs):
        since = t - level["since"]
        if since < 15.0:
            return False
        recent = [x[_U] for x in xs[-window:]]
        if abs(recent[-1] - recent[0]) < 2e-4 * max(1.0, recent[-1]) or since >= settings.speed_hold:
            ends[levels[level["k"]]] = len(xs) - 1
            if level["k"] == len(levels) - 1:
                return True
            level.update(k=level["k"] + 1, since=t)
        return False
    text = (f"trial 'speed-table': each level held until u changed less than 2e-4 m/s in 5 s "
            f"(at most {settings.speed_hold:g} s)")
    try:
        log = fly(plant, "speed-table", commands, settings.speed_hold * len(levels), settings.step,
                  _state(u=1.0, Z=settings.depth, n=levels[0]), _flight_watch(settings), until=steady)
    except TrialDiverged as exc:
        if len(ends) < 2:
            raise
        log = exc.log
        text += (f"; below n = {min(ends):.4g} rps the hull could not be held level (the level at "
                 f"{levels[level['k']]:.4g} rps was refused at t = {exc.time:.2f} s: {exc.what})")
    every = int(round(2.5 / settings.step))
    points, states = [], {}
    for n, k in ends.items():
        points.append(SpeedPoint(n=n, u=_settled_value(log.x[k::-every, _U][:3][::-1])))
        states[n] = log.x[k].copy()
    return tuple(sorted(points, key=lambda pt: pt.n)), text, states, log


def _fin_sweep(plant, settings, fin_lim, n_cruise, u_cruise):
    """The fins' linear range: captive steps from straight flight at cruise with the rudder,
    then the stern planes (together), at 10 %, 20 %, ... 100 % of the limit."""
    # just inside the limit: it was found to rounding, and a start value past it is refused
    fractions = np.linspace(0.1, 1.0, 10) * _INSIDE
    inst = _open(plant, "fin-sweep")
    acc = {"rudder": [], "stern": []}
    dt = settings.captive_step
    try:
        get = None
        for k, (plane, f) in enumerate([(p, f) for p in acc for f in (0.0, *fractions)]):
            x = _state(u=u_cruise, Z=settings.depth, n=n_cruise)
            d = f * fin_lim
            x[_FINS] = (d, 0.0, 0.0) if plane == "rudder" else (0.0, d, d)
            if k:
                inst.call("fmi2Reset", 0.0, inst.fmu.reset)
            _initialise(inst, plant, x, x[12:16])
            get = get or _getter(inst, plant)
            y0 = get(0.0)
            inst.call("fmi2DoStep", 0.0, inst.fmu.doStep, currentCommunicationPoint=0.0,
                      communicationStepSize=dt)
            y1 = get(dt)
            col = _IDX["r"] if plane == "rudder" else _IDX["q"]
            fin = _IDX["delta_r"] if plane == "rudder" else _IDX["delta_sp"]
            acc[plane].append(((y1[col] - y0[col]) / dt, y0[fin]))
    except CosimError as exc:
        raise TrialDiverged("fin-sweep", exc.time, "the FMU failed: " + " | ".join(exc.messages)) from None
    finally:
        inst.close()
    ranges = []
    for rows in acc.values():
        a0 = rows[0][0]
        eff = [(a - a0) / d for a, d in rows[1:]]
        # the largest deflection up to which every smaller one stayed linear (the first,
        # 10 % of the limit, is the reference)
        linear = fractions[0] * fin_lim
        for f, e in zip(fractions, eff):
            if abs(e / eff[0] - 1.0) > settings.linear_tolerance:
                break
            linear = f * fin_lim
        ranges.append(linear)
    return min(ranges)


def _circle_radius(x, y):
    """Least-squares circle through (x, y): (x - a)^2 + (y - b)^2 = R^2."""
    A = np.c_[2.0 * x, 2.0 * y, np.ones_like(x)]
    c, *_ = np.linalg.lstsq(A, x ** 2 + y ** 2, rcond=None)
    return math.sqrt(c[2] + c[0] ** 2 + c[1] ** 2)


def _turn(plant, settings, fin_lim, rudder, n_cruise, start, roll_authority, side):
    """The rudder held at ``rudder``, depth held, until 1.5 turns (at most turn_max_duration)."""
    fins = _autopilot(settings, fin_lim, roll_authority)

    def commands(t, y):
        _, d_sp, d_ss = fins(y, y[_PSI], settings.depth)
        return (n_cruise, rudder, d_sp, d_ss)

    def turned(t, xs):
        return t > 20.0 and abs(xs[-1][_PSI] - xs[0][_PSI]) > 3.0 * math.pi
    log = fly(plant, f"turn-{side}", commands, settings.turn_max_duration, settings.step,
              start, _flight_watch(settings), until=turned)
    psi = log.x[:, _PSI]
    # the last full circle, once the yaw rate has settled
    last = np.flatnonzero(np.abs(psi - psi[-1]) <= 2.0 * math.pi)
    k0 = max(last[0], int(len(psi) // 3))
    seg = log.x[k0:]
    radius = _circle_radius(seg[:, _IDX["X"]], seg[:, _IDX["Y"]])
    return Turn(radius=radius, rudder=float(log.x[-1, _IDX["delta_r"]]), n=n_cruise,
                u=float(seg[:, _U].mean()), yaw_rate=float(seg[:, _IDX["r"]].mean()),
                how=f"trial {log.name!r}: circle fitted to t = {log.t[k0]:.1f}-{log.t[-1]:.1f} s"), log


def _recovery(plant, settings, kind, full, fin_lin, n_cruise, start, roll_authority):
    """The largest yaw rate (``kind`` 'yaw') or pitch angle ('pitch') the vehicle comes back from.

    One flight at cruise, the trials autopilot (fins within their linear range) holding the
    reference r_ref, or theta_ref about the starting pitch, at 25, 50, 75 and 100 % of ``full``
    (the full-rudder turn's rate; the autopilot's largest pitch), each way in turn, each for
    ``recovery_hold`` s and then back for as long.  A level is recovered from when, by the end
    of its return, the yaw rate is back under 10 % of the first level, or the pitch rate is
    (per second) with the pitch within a level of where it started (the pitch loop has no
    integral: it settles off its reference by the trim's stern plane).  If even the first
    level is not, the flight is flown again at a quarter of the levels (twice at most).

    Returns (the largest level recovered from, or None if from every one; text; logs).  A hull
    that spins once it turns hard, or runs away in pitch once pitched far, recovers only from
    the lower levels; the programme keeps its references below them.
    """
    column = _IDX["r"] if kind == "yaw" else _THETA
    hold = settings.recovery_hold
    fins = _autopilot(settings, fin_lin, roll_authority)
    logs, texts = [], []
    for attempt in range(3):
        scale = abs(full) * 0.25 ** attempt
        levels = [f * scale * (1 if k % 2 == 0 else -1) for k, f in enumerate((0.25, 0.5, 0.75, 1.0))]

        def reference(t, levels=levels):
            k, holding = int(t // (2.0 * hold)), (t % (2.0 * hold)) < hold
            return levels[min(k, len(levels) - 1)] if holding else 0.0

        def commands(t, y, reference=reference):
            ref = reference(t)
            if kind == "yaw":
                return (n_cruise, *fins(y, 0.0, settings.depth, r_ref=ref))
            return (n_cruise, *fins(y, 0.0, settings.depth, theta_ref=start[_THETA] + ref))
        tol = 0.1 * abs(levels[0])
        recovered = []
        per = int(round(2.0 * hold / settings.step))

        def check(t, xs, recovered=recovered, tol=tol, levels=levels, per=per):
            k = int(round(t / settings.step))
            if k > 0 and k % per == 0:                   # the end of a level's return
                y = xs[-1]
                if kind == "yaw":
                    ok = abs(y[column]) < tol
                else:
                    level = abs(levels[len(recovered)])
                    ok = abs(y[_IDX["q"]]) < tol and abs(y[_THETA] - start[_THETA]) < level
                recovered.append(bool(ok))
                return not ok
            return False
        name = f"{kind}-recovery" + (f" at 1/{4 ** attempt} scale" if attempt else "")
        try:
            log = fly(plant, name, commands, 2.0 * hold * len(levels), settings.step, start,
                      _flight_watch(settings), until=check)
        except TrialDiverged as exc:         # lost: as not recovered, at the level being flown
            log = exc.log
            recovered.append(False)
        logs.append(log)
        unit = "rad/s" if kind == "yaw" else "rad"
        if all(recovered) and len(recovered) == len(levels):
            texts.append(f"trial {name!r}: recovered from every level up to {scale:.3g} {unit}")
            return (None if attempt == 0 else scale), "; ".join(texts), logs
        good = [abs(lv) for lv, ok in zip(levels, recovered) if ok]
        failed = abs(levels[len(recovered) - 1])
        texts.append(f"trial {name!r}: not recovered from {failed:.3g} {unit} (t = {log.t[-1]:.1f} s)"
                     + (f", recovered from {max(good):.3g} {unit}" if good else ""))
        if good:
            return max(good), "; ".join(texts), logs
    raise TrialDiverged(logs[-1].name, float(logs[-1].t[-1]),
                        f"not recovered even from {abs(levels[0]):.3g}: the trials autopilot cannot fly "
                        f"this hull")


_ROLL_TERMS = ("p", "u p", "p|p|", "cos theta sin phi", "u r", "u v", "u2 d_r", "n|n|", "u2 d_rol")


def _differential(plant, settings, fin_lim, fin_lin, n_cruise, start):
    """Roll authority: the stern-plane halves commanded apart (random steps of +-fin_lin/2
    each way, held 0.5-2 s) on straight flight; the roll acceleration per u^2 (d_sp - d_ss)
    and its t-statistic, fitted with the roll terms of the model."""
    rng = np.random.default_rng(settings.seed + 200)
    amplitude = 0.5 * fin_lin
    diff = _telegraph(rng, settings.differential_duration, amplitude, (0.5, 2.0))
    fins = _autopilot(settings, fin_lim, False)

    def commands(t, y):
        d_r, d_s, _ = fins(y, 0.0, settings.depth)
        d_s = min(max(d_s, amplitude - fin_lim), fin_lim - amplitude)     # room for the difference
        return (n_cruise, d_r, d_s + diff(t), d_s - diff(t))
    log = fly(plant, "differential", commands, settings.differential_duration, settings.step,
              start, _flight_watch(settings))
    split = float(np.abs(log.x[:, _IDX["delta_sp"]] - log.x[:, _IDX["delta_ss"]]).max())
    min_split = 0.1 * amplitude
    if split < min_split:
        return RollAuthority(present=False, effectiveness=0.0, t_statistic=0.0,
                             threshold=settings.roll_t_threshold, differential=split,
                             min_differential=float(min_split),
                             how=f"trial 'differential': the halves did not split (largest "
                                 f"|delta_sp - delta_ss| {split:.3g} rad under commands 2 x {amplitude:.3g} "
                                 f"rad apart): one stern plane"), log
    nu_dot, X = _accelerations(log)
    cols = [FEATURES.index(k) for k in _ROLL_TERMS]
    A = np.c_[np.ones(len(X)), X[:, cols]]
    y = nu_dot[:, DOFS.index("p")]
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    res = y - A @ coef
    dof = max(1, len(y) - A.shape[1])
    cov = np.linalg.pinv(A.T @ A) * float(res @ res) / dof
    k = A.shape[1] - 1
    se = math.sqrt(max(cov[k, k], 0.0))
    t_stat = float(coef[k] / se) if se > 0.0 else math.inf
    present = abs(t_stat) > settings.roll_t_threshold
    return RollAuthority(present=present, effectiveness=float(coef[k]), t_statistic=min(t_stat, 1e12),
                         threshold=settings.roll_t_threshold, differential=split,
                         min_differential=float(min_split),
                         how=f"trial 'differential': p_dot on {', '.join(_ROLL_TERMS)} and a constant, "
                             f"{len(y)} samples; the halves split by up to {split:.3g} rad"), log


def _limit_or_flag(found, text, flag, flag_name, side):
    if flag is not None:
        return side * flag, "given", f"{flag_name} {flag:g}"
    if found is None:
        raise IdentificationError(f"the {text.split(':')[0]} limit was not found ({text}); give it "
                                  f"with {flag_name}")
    return found, "identified", text


def identify_envelope(plant: Plant, settings: TrialSettings = TrialSettings(),
                      fin_max: Optional[float] = None, n_max: Optional[float] = None) -> Envelope:
    """The envelope trials (module docstring, 1): limits, servos, speeds, fin linearity, turns,
    roll authority.

    Parameters
    ----------
    plant : Plant
    fin_max, n_max : float, optional
        Flags [rad, rps]: the fins' and the propeller's limit where the FMU's outputs do not
        show them; given, they replace what the trials find.
    """
    logs = {}
    limits = {}
    if plant.actuator_outputs:
        fin_log, far_fin = _limits_trial(plant, settings, "fin")
        prop_log, far_n = _limits_trial(plant, settings, "n")
        logs.update({fin_log.name: fin_log, prop_log.name: prop_log})
    for name, col in (("n", _IDX["n"]), ("delta_r", _IDX["delta_r"]), ("delta_sp", _IDX["delta_sp"]),
                      ("delta_ss", _IDX["delta_ss"])):
        flag, flag_name = (n_max, "--n-max") if name == "n" else (fin_max, "--fin-max")
        sides = []
        for sign in (1.0, -1.0):
            if plant.actuator_outputs:
                log, far = (prop_log, far_n) if name == "n" else (fin_log, far_fin)
                found, text = _limit_from_hold(log, col, STATES.index(name) - 12, sign, far)
                text = f"{name}: {text}"
            else:
                found, text = None, f"{name}: no actual position output"
            sides.append(_limit_or_flag(found, text, flag, flag_name, sign))
        (upper, f_up, how_up), (lower, f_lo, how_lo) = sides
        limits[name] = Limit(lower=lower, upper=upper, found=f_up if f_up == f_lo else "given",
                             how=how_up if how_up == how_lo else f"upper {how_up}; lower {how_lo}")
    fin_lim = fin_limit(limits)
    n_lim = limits["n"].upper

    # servos: lags from the steps within the limits, away from the largest slew the limit
    # trials showed (a rate limit, if there is one); then whether that slew was a cap
    if plant.actuator_outputs:
        steps = _servo_steps_trial(plant, settings, fin_lim, n_lim)
        logs[steps.name] = steps
        T = {}
        for name in ACTUATOR_STATES:
            col = _IDX[name]
            log = prop_log if name == "n" else fin_log
            slew_seen = float(np.abs(np.diff(log.x[:, col])).max()) / log.step
            T[name] = _servo_lag(steps.x[:, col], steps.cmd[:, col - 12], steps.step,
                                 limits[name].lower, limits[name].upper, slew_seen)
            if T[name] is None:
                raise IdentificationError(f"trial 'servo-steps': too few samples to fit the lag of {name}")
        T_fin = float(np.mean([T[a] for a in ACTUATOR_STATES[1:]]))
        T_prop = float(T["n"])
        fin_slew, fin_capped = max(_rate_limit(fin_log, _IDX[a], _IDX[a] - 12, max(T_fin, 1e-6),
                                               limits[a].lower, limits[a].upper)
                                   for a in ACTUATOR_STATES[1:])
        prop_slew, prop_capped = _rate_limit(prop_log, _IDX["n"], 0, max(T_prop, 1e-6), limits["n"].lower,
                                             n_lim)
        # a rate limit not reached is none the servo model needs: the lag's own largest slew
        fin_rate = fin_slew if fin_capped else 2.0 * fin_lim / max(T_fin, 1e-3)
        prop_rate = prop_slew if prop_capped else 2.0 * n_lim / max(T_prop, 1e-3)
        servo = Servo(T_prop=T_prop, T_fin=T_fin, prop_rate_max=prop_rate, fin_rate_max=fin_rate,
                      how=(f"lags from trial 'servo-steps' (exact first-order update, commands inside the "
                           f"limits); fin rate {'capped' if fin_capped else 'not capped (the lag alone)'}"
                           f" in trial 'fin-limits', propeller rate "
                           f"{'capped' if prop_capped else 'not capped (the lag alone)'} in trial "
                           f"'propeller-limits'"))
    else:
        servo = Servo(T_prop=0.0, T_fin=0.0, prop_rate_max=1e3, fin_rate_max=1e3,
                      how="not identified: the FMU outputs no actual positions (an ideal servo)")

    # the fins' linear range (captive, at 1 m/s: the stall goes with the angle, not the
    # speed), roll authority, then the speed table and the turns, whose trials autopilot holds
    # heading and depth within that range and roll if it can
    fin_linear = _fin_sweep(plant, settings, fin_lim, settings.cruise_fraction * n_lim, 1.0)
    table, table_how, trims, tlog = _speed_table(plant, settings, fin_lim, n_lim, False)
    logs[tlog.name] = tlog
    env = Envelope(limits, servo, SpeedTable(table, table_how), fin_linear, turning=None,
                   roll_authority=None, logs=logs, trims=trims)
    n_cruise = env.cruise_n(settings)
    roll, dlog = _differential(plant, settings, fin_lim, fin_linear, n_cruise, env.trim_state(n_cruise))
    logs[dlog.name] = dlog
    turns = []
    for side, rudder in (("port", fin_lim), ("starboard", -fin_lim)):
        turn, log = _turn(plant, settings, fin_lim, rudder, n_cruise, env.trim_state(n_cruise), roll.present,
                          side)
        turns.append(turn)
        logs[log.name] = log
    turning = max(turns, key=lambda tr: tr.radius)
    found = {}
    for kind, full in (("yaw", turning.yaw_rate), ("pitch", settings.pitch_max)):
        found[kind] = _recovery(plant, settings, kind, full, fin_linear, n_cruise,
                                env.trim_state(n_cruise), roll.present)
        logs.update({lg.name: lg for lg in found[kind][2]})
    recovery = Recovery(yaw_rate=found["yaw"][0], pitch=found["pitch"][0],
                        how=f"{found['yaw'][1]}; {found['pitch'][1]}")
    return replace(env, turning=turning, roll_authority=roll, recovery=recovery, logs=logs)


# ------------------------------------------------------------------------------ the programme
def _has_floor(settings, envelope):
    """Whether the speed table found the hull cannot fly level at the programme's lowest leg."""
    return envelope.n_min > min(settings.leg_fractions) * envelope.n_max * (1.0 + 1e-6)


def _leg_speeds(settings, envelope):
    """The legs' propeller speeds [rps]: ``leg_fractions`` of n_max, or, on a hull the speed
    table found cannot fly level that slowly, the same spread over [n_min, n_max]."""
    if not _has_floor(settings, envelope):
        return [f * envelope.n_max for f in settings.leg_fractions]
    lo = min(settings.leg_fractions)
    return [envelope.n_min + (f - lo) / (1.0 - lo) * (envelope.n_max - envelope.n_min)
            for f in settings.leg_fractions]


def trial_programme(settings: TrialSettings, envelope: Envelope, seed: Optional[int] = None,
                    excitation: float = 1.0) -> Commands:
    """A function (t, y) -> commands [n, delta_r, delta_sp, delta_ss] of the programme, scaled
    to ``envelope`` (module docstring, 2), its excitations (zig-zag, depth steps, fin and
    propeller steps) scaled by ``excitation``.

    The random steps are drawn once, from ``seed`` (default ``settings.seed``), so the
    programme is a fixed function of time and of the logged state.
    """
    rng = np.random.default_rng(settings.seed if seed is None else seed)
    n_max, fin = envelope.n_max, envelope.fin_linear
    legs = _leg_speeds(settings, envelope)
    floor = envelope.n_min if _has_floor(settings, envelope) else -n_max
    total = settings.leg_duration * len(settings.leg_fractions)
    fin_steps = settings.fin_steps * fin * excitation
    zigzag, depth_step = settings.zigzag * excitation, settings.depth_step * excitation
    roll = envelope.roll_authority.present
    excite_n = _telegraph(rng, total, settings.prop_steps * n_max * excitation, (0.8, 4.0))
    excite_r = _telegraph(rng, total, fin_steps, (0.2, 1.0))
    excite_s = _telegraph(rng, total, fin_steps, (0.4, 2.0))
    excite_rol = _telegraph(rng, total, 0.6 * fin_steps, (0.4, 2.0))
    # each zig-zag side held long enough to swing 2 x zigzag at the vehicle's turn rate
    r_max = abs(envelope.turning.yaw_rate) or 1.0
    hold = max(settings.zigzag_hold, 2.0 * 2.0 * zigzag / r_max)
    rec = envelope.recovery
    # the depth loop swings theta_ref from one bound to the other: half the pitch recovered from
    fins = _autopilot(settings, fin, roll, math.inf if rec.yaw_rate is None else rec.yaw_rate,
                      settings.pitch_max if rec.pitch is None else 0.5 * rec.pitch)

    def commands(t, y):
        leg = min(int(t // settings.leg_duration), len(legs) - 1)
        n = min(max(legs[leg] + excite_n(t), floor), n_max)
        psi_ref = zigzag * (1 if int(t // hold) % 2 == 0 else -1)
        z_ref = settings.depth + depth_step * (1 if int(t // settings.depth_period) % 2 == 0 else -1)
        return (n, *fins(y, psi_ref, z_ref, excite_r(t), excite_s(t), excite_rol(t) if roll else 0.0))
    return commands


def run_trials(plant: Plant, envelope: Envelope, settings: TrialSettings = TrialSettings(),
               seed: Optional[int] = None, excitation: float = 1.0) -> TrialLog:
    """Fly the programme of ``seed`` (default ``settings.seed``); returns its TrialLog.

    The plant starts at ``settings.depth`` heading north in the speed table's state nearest
    the first leg.
    """
    seed = settings.seed if seed is None else seed
    n0 = _leg_speeds(settings, envelope)[0]
    name = f"programme seed {seed}" + (f" at {excitation:g} excitation" if excitation != 1.0 else "")
    return fly(plant, name, trial_programme(settings, envelope, seed, excitation),
               settings.leg_duration * len(settings.leg_fractions), settings.step,
               envelope.trim_state(n0), _flight_watch(settings))


def captive_ranges(log: TrialLog, envelope: Envelope, settings: TrialSettings = TrialSettings()) -> dict:
    """Half-widths of the captive tests' states (and the surge and propeller ranges): what the
    programme flew, ``captive_spread`` times the 99.5th percentile of each; the fins within
    half their linear range (beyond it the lift the model leaves out starts)."""
    x, k = log.x, settings.captive_spread

    def span(name, floor):
        return max(k * float(np.percentile(np.abs(x[:, _IDX[name]]), 99.5)), floor)
    u = x[:, _U]
    n = x[:, _IDX["n"]]
    return dict(u=(max(0.8 * float(u.min()), 0.1), 1.1 * float(u.max())),
                v=span("v", 0.01), w=span("w", 0.01), p=span("p", 0.02), q=span("q", 0.01),
                r=span("r", 0.01), phi=span("phi", 0.02), theta=span("theta", 0.02),
                n=(float(n.min()), float(n.max())), fins=0.5 * envelope.fin_linear)


def run_captive_tests(plant: Plant, ranges: dict, samples: int = 3000, seed: int = 1,
                      dt: float = 0.005) -> dict[str, np.ndarray]:
    """Captive-model tests (a planar-motion mechanism, done on the FMU): from random states,
    the plant's accelerations over one short step with the actuators held.

    Each test resets the FMU, starts it at a state drawn uniformly from ``ranges``
    (:func:`captive_ranges`) with the commands equal to the actuator positions, and steps dt;
    (nu(dt) - nu(0)) / dt is the acceleration, to O(dt).  The state is the one the FMU
    reports at the start (it may tie or clip the actuators).  Returns {x (N x 16), nu_dot (N x 6)}.
    """
    rng = np.random.default_rng(seed)
    R = ranges
    inst = _open(plant, "captive")
    xs, accs = [], []
    try:
        get = None
        for k in range(samples):
            x = _state(Z=10.0)
            x[_U] = rng.uniform(*R["u"])
            for name in ("v", "w", "p", "q", "r", "phi", "theta"):
                x[_IDX[name]] = rng.uniform(-R[name], R[name])
            x[_IDX["n"]] = rng.uniform(*R["n"])
            x[_FINS] = rng.uniform(-R["fins"], R["fins"], 3)
            if k:
                inst.call("fmi2Reset", 0.0, inst.fmu.reset)
            _initialise(inst, plant, x, x[12:16])
            get = get or _getter(inst, plant)
            x0 = get(0.0)
            if not plant.actuator_outputs:
                x0[12:16] = x[12:16]
            inst.call("fmi2DoStep", 0.0, inst.fmu.doStep, currentCommunicationPoint=0.0,
                      communicationStepSize=dt)
            xs.append(x0)
            accs.append((get(dt)[0:6] - x0[0:6]) / dt)
    except CosimError as exc:
        raise TrialDiverged("captive tests", exc.time,
                            "the FMU failed: " + " | ".join(exc.messages)) from None
    finally:
        inst.close()
    return {"x": np.array(xs), "nu_dot": np.array(accs)}


# ------------------------------------------------------------------------------ the fit
def _feature_matrix(x):
    return np.array([features(s[0:6], s[_PHI], s[_THETA], s[12:16]) for s in x])


def _accelerations(log):
    """Accelerations (central differences) and the full feature matrix at the inner samples."""
    x, h = log.x, log.step
    nu_dot = (x[2:, 0:6] - x[:-2, 0:6]) / (2.0 * h)
    return nu_dot, _feature_matrix(x[1:-1])


def fit_design_model(log: TrialLog, servo: ServoModel,
                     captive: Optional[dict[str, np.ndarray]] = None) -> tuple[DesignModel, dict]:
    """The design model fitted to one programme log and, if given, captive tests, with the
    servos ``servo`` (a ServoModel: the envelope's, :func:`servo_model`).

    Returns
    -------
    model : DesignModel
    report : dict
        per dof: R^2 and RMS residual of the fit; ``samples``.
    """
    nu_dot, F = _accelerations(log)
    if captive is not None:
        F = np.vstack([F, _feature_matrix(captive["x"])])
        nu_dot = np.vstack([nu_dot, captive["nu_dot"]])
    theta, report = {}, {}
    for i, dof in enumerate(DOFS):
        A = F[:, REGRESSOR_COLUMNS[dof]]
        coef, *_ = np.linalg.lstsq(A, nu_dot[:, i], rcond=None)
        res = nu_dot[:, i] - A @ coef
        theta[dof] = tuple(float(c) for c in coef)
        report[dof] = {"r2": float(1.0 - res.var() / nu_dot[:, i].var()),
                       "rms_residual": float(np.sqrt(np.mean(res ** 2)))}
    report["samples"] = int(F.shape[0])
    return DesignModel(theta, servo), report


def servo_model(envelope: Envelope) -> ServoModel:
    """The design model's servos of an envelope: its lags, rate limits and position limits."""
    s = envelope.servo
    return ServoModel(T_prop=s.T_prop, T_fin=s.T_fin, prop_rate_max=s.prop_rate_max,
                      fin_rate_max=s.fin_rate_max, n_max=envelope.n_max, fin_max=envelope.fin_max)


def prediction_r2(model: DesignModel, log: TrialLog) -> dict[str, float]:
    """R^2 per dof of the model's accelerations on a trial log it was not fitted on."""
    nu_dot, _ = _accelerations(log)
    inner = log.x[1:-1]
    pred = np.array([model.relative_accelerations(s[0:6], s[_PHI], s[_THETA], s[12:16]) for s in inner])
    return {dof: float(1.0 - np.var(nu_dot[:, i] - pred[:, i]) / np.var(nu_dot[:, i]))
            for i, dof in enumerate(DOFS)}


def _programmes(plant, envelope, settings):
    """The programme and the held-out one, at full excitation or, where either leaves its box,
    at half, then a quarter (a trials team backs off a manoeuvre the vehicle cannot fly):
    returns (programme log, held-out log, the excitation flown).

    Raises
    ------
    TrialDiverged
        If the programme leaves its box even at the smallest excitation.
    """
    for excitation in settings.excitations:
        try:
            return (run_trials(plant, envelope, settings, excitation=excitation),
                    run_trials(plant, envelope, settings, seed=settings.held_out_seed, excitation=excitation),
                    excitation)
        except TrialDiverged as exc:
            last = exc
    raise last


# ------------------------------------------------------------------------------ the whole run
@dataclass(frozen=True)
class IdentificationRun:
    """Everything one identification flew and fitted: the envelope (with its trials' logs), the
    programme and the held-out one, the captive tests, and the vehicle file made of them."""

    plant: Plant
    envelope: Envelope
    programme: TrialLog
    held_out: TrialLog
    captive: dict
    model: DesignModel
    vehicle: VehicleFile


def run_identification(plant_fmu: PathLike, *, parameters: Optional[dict[str, float]] = None,
                       settings: TrialSettings = TrialSettings(), fin_max: Optional[float] = None,
                       n_max: Optional[float] = None,
                       progress: Optional[Callable[[str], None]] = None) -> "IdentificationRun":
    """Identify a plant FMU (module docstring): returns the :class:`IdentificationRun`.

    Parameters
    ----------
    plant_fmu : path-like
    parameters : dict, optional      start values the plant is flown with (name -> value)
    settings : TrialSettings
    fin_max, n_max : float, optional  flags [rad, rps] overriding the identified limits
    progress : callable (str) -> None, optional   told each stage as it starts

    Raises
    ------
    PlantInterfaceError, TrialDiverged, IdentificationError
    """
    say = progress or (lambda text: None)
    plant = check_plant(plant_fmu, parameters, fin_max=fin_max, n_max=n_max)
    say("envelope trials")
    env = identify_envelope(plant, settings, fin_max=fin_max, n_max=n_max)
    say("programme")
    trials, held_log, excitation = _programmes(plant, env, settings)
    say("captive tests")
    captive = run_captive_tests(plant, captive_ranges(trials, env, settings), settings.captive_tests,
                                seed=settings.seed, dt=settings.captive_step)
    model, report = fit_design_model(trials, servo_model(env), captive)
    held = prediction_r2(model, held_log)
    actuated = {"u": True, "v": True, "w": True, "p": env.roll_authority.present, "q": True, "r": True}
    vehicle = VehicleFile(
        source=SourceFmu(file=plant.fmu.name, model_name=plant.model_name, guid=plant.guid,
                         sha256=_sha256(plant.fmu),
                         parameters={k: float(v) for k, v in plant.parameters.items()}),
        identification=Programme(seed=settings.seed, held_out_seed=settings.held_out_seed,
                                 legs=tuple(_leg_speeds(settings, env)),
                                 leg_duration=settings.leg_duration, step=settings.step,
                                 fin_amplitude=env.fin_linear, excitation=excitation,
                                 captive_tests=settings.captive_tests,
                                 samples=report["samples"]),
        coefficients={d: dict(zip(REGRESSORS[d], model.theta[d])) for d in DOFS},
        fit={d: DofFit(actuated=actuated[d], r2_fitted=min(report[d]["r2"], 1.0),
                       r2_held_out=min(held[d], 1.0), rms_residual=report[d]["rms_residual"]) for d in DOFS},
        limits=env.limits, servo=env.servo, roll_authority=env.roll_authority,
        speed_table=env.speed_table, turning=env.turning, recovery=env.recovery)
    return IdentificationRun(plant, env, trials, held_log, captive, model, vehicle)


def identify(plant_fmu: PathLike, out: Optional[PathLike] = None, **options: Any) -> VehicleFile:
    """Identify a plant FMU (:func:`run_identification`, same options) and write its vehicle
    file to ``out`` (if given; only once the whole run has succeeded).  Returns the VehicleFile."""
    vehicle = run_identification(plant_fmu, **options).vehicle
    if out is not None:
        write_vehicle_file(out, vehicle)
    return vehicle


def format_vehicle(vehicle: VehicleFile) -> str:
    """A few lines on what a vehicle file says: the fit, the envelope, the speeds and the turn."""
    deg = 180.0 / math.pi
    lines = [f"{vehicle.source.file} ({vehicle.source.model_name}), "
             f"{', '.join(f'{k} = {v:g}' for k, v in vehicle.source.parameters.items()) or 'its defaults'}"]
    for d, f in vehicle.fit.items():
        lines.append(f"  {d}: R^2 {f.r2_fitted:.4f} (fit), {f.r2_held_out:.4f} (held out)"
                     + ("" if f.actuated else ", not actuated"))
    for name, lim in vehicle.limits.items():
        scale, unit = (1.0, "rps") if name == "n" else (deg, "deg")
        lines.append(f"  {name}: {lim.lower * scale:+.4g} .. {lim.upper * scale:+.4g} {unit} ({lim.found})")
    s = vehicle.servo
    lines.append(f"  servos: T_prop {s.T_prop:.4g} s, T_fin {s.T_fin:.4g} s, propeller rate "
                 f"{s.prop_rate_max:.4g} rps/s, fin rate {s.fin_rate_max * deg:.4g} deg/s")
    ra = vehicle.roll_authority
    lines.append(f"  roll authority: {'yes' if ra.present else 'no'} (effectiveness {ra.effectiveness:.4g}, "
                 f"t = {ra.t_statistic:.3g}, split {ra.differential * deg:.3g} deg)")
    lines.append("  speed: " + ", ".join(f"{p.n:.4g} rps {p.u:.3f} m/s" for p in vehicle.speed_table.points))
    t = vehicle.turning
    lines.append(f"  turning radius {t.radius:.2f} m at {t.rudder * deg:+.1f} deg rudder, {t.n:.4g} rps "
                 f"({t.u:.2f} m/s)")
    r = vehicle.recovery
    yaw = "any tried" if r.yaw_rate is None else f"{r.yaw_rate:.3g} rad/s"
    lines.append(f"  recovered from: yaw rate {yaw}, "
                 f"pitch {'any tried' if r.pitch is None else f'{r.pitch * deg:.3g} deg'}; programme at "
                 f"{vehicle.identification.excitation:g} excitation")
    return "\n".join(lines)
