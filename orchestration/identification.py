# identification.py - the SMC's design model identified from trials of the plant FMU
"""A repeatable identification run: trials and captive tests of the AuvPlant FMU, then least squares.

This is what a vehicle's team does at sea, done on the simulator: fly a
programme of manoeuvres, log the navigation and the actuators, and fit the
manoeuvring model the autopilot carries (:mod:`auvdock_smc.design_model`).
The plant is only touched through its FMU's inputs and outputs, as a vehicle
would be: the controller gets no plant code and no plant coefficient.

The programme (:func:`trial_programme`), at 20 Hz, in still water:

* legs of 60 s at propeller speeds of 8 to 20 rps (about 1 to 2.6 m/s);
* on each leg a trials autopilot (PD on pitch, depth, heading and roll)
  keeps the vehicle in a box while zig-zags in heading (+-30 deg, every 8 s),
  steps in depth (+-3 m, every 20 s) and random steps of every fin (held
  0.4-2 s, up to +-10 deg) and of the propeller (+-3 rps) excite it;
* the fin commands stay within +-15 deg, mostly below the fins' stall: the
  autopilot keeps them near their unstalled range too (``stall_margin``).

Free-running trials alone leave the lateral coefficients ill-determined: in a
turn v, r and the rudder move together (and the trials autopilot's feedback
ties the rudder to r), so least squares trades the sway, yaw and rudder
terms against each other; three programmes gave a yaw damping N_r of -0.4 to
-2.9 1/s about the plant's -0.66, and the SMC, cancelling a damping the hull
does not have, went into a 3.4 rad/s yaw oscillation.  A towing tank breaks
that with a planar-motion mechanism; :func:`run_captive_tests` does the same
on the FMU: 3000 short steps from random states near straight flight, each
from a reset, the actuators held, so every regressor varies independently.

The fit (:func:`fit_design_model`):

* the accelerations are central differences of the logged body velocities
  (trials) and (nu(dt) - nu(0))/dt of the captive tests;
* per degree of freedom, ordinary least squares on the regressors of
  ``REGRESSORS``, trials and captive tests stacked, at the logged actuator
  positions;
* the servo lags from the step-to-step response of the logged actuator
  positions to their commands (the exact first-order-lag update), the fin
  rate limit from the largest logged slew.  The propeller's slew is not
  reached by this programme; its rate limit is the motor's datasheet value.
"""
from collections.abc import Callable
from dataclasses import dataclass
import math
from pathlib import Path
from typing import Optional

import numpy as np

from auvdock_fmu_base.signals import ACTUATOR_STATES, COMMANDS, RIGID_BODY_STATES
from auvdock_smc.design_model import DOFS, REGRESSOR_COLUMNS, REGRESSORS, DesignModel, ServoModel, features

from .fmu_instance import FmuInstance
from .safe_io import PathLike

__all__ = ["TrialSettings", "trial_programme", "run_trials", "run_captive_tests", "fit_design_model",
           "prediction_r2", "write_coefficients", "identify"]

_STATES = RIGID_BODY_STATES + ACTUATOR_STATES
_DEG = math.pi / 180.0
# the motor's slew, from its datasheet (the programme never reaches it) [rps/s]
PROP_RATE_DATASHEET = 20.0


@dataclass(frozen=True)
class TrialSettings:
    """The identification programme: its legs, its sampling and its random seed."""

    propeller_legs: tuple = (14.0, 8.0, 20.0, 11.0, 17.0)   # [rps]
    leg_duration: float = 60.0      # [s]
    step: float = 0.05              # sampling and communication step [s]
    seed: int = 1
    # within +-15 deg the fins mostly stay below their stall (R^2 of the pitch fit 0.96, 0.74 at +-25)
    fin_limit: float = 15.0 * _DEG  # [rad]
    depth: float = 10.0             # mean depth of the trials [m]
    zigzag: float = 30.0 * _DEG     # heading zig-zag amplitude [rad]
    fin_steps: float = 10.0 * _DEG  # amplitude of the random fin steps [rad]
    heading_gain: float = 1.0       # trials autopilot: rudder per heading error [rad/rad]
    yaw_damping: float = 0.5        # and per yaw rate [rad per rad/s]


def trial_programme(settings: TrialSettings) -> Callable:
    """A function (t, y, rng-state) -> commands [n, delta_r, delta_sp, delta_ss] of the programme.

    The random steps are drawn once, from ``settings.seed``, so the programme is
    a fixed function of time and of the logged state.
    """
    rng = np.random.default_rng(settings.seed)
    total = settings.leg_duration * len(settings.propeller_legs)

    def steps(amplitude, scale):
        times, values, t = [], [], 0.0
        while t < total:
            times.append(t)
            values.append(rng.uniform(-amplitude, amplitude))
            t += rng.uniform(0.4, 2.0) * scale
        return np.array(times), np.array(values)
    excite = {k: steps(a, s) for k, a, s in (("n", 3.0, 2.0), ("r", settings.fin_steps, 0.5),
                                            ("s", settings.fin_steps, 1.0),
                                            ("rol", 0.6 * settings.fin_steps, 1.0))}

    def held(k, t):
        times, values = excite[k]
        return values[np.searchsorted(times, t, side="right") - 1]

    lim = settings.fin_limit

    def commands(t, y):
        leg = min(int(t // settings.leg_duration), len(settings.propeller_legs) - 1)
        n = min(settings.propeller_legs[leg] + held("n", t), 20.0)   # within the motor's range
        psi_ref = settings.zigzag * (1 if int(t // 8.0) % 2 == 0 else -1)
        z_ref = settings.depth + (3.0 if int(t // 20.0) % 2 == 0 else -3.0)
        theta_ref = min(max(0.1 * (y[8] - z_ref), -0.35), 0.35)   # too deep: nose up
        d_r = settings.heading_gain * (psi_ref - y[11]) - settings.yaw_damping * y[5] + held("r", t)
        # + delta_s pitches the nose down
        d_s = -(1.5 * (theta_ref - y[10]) - 0.8 * y[4]) + held("s", t)
        d_rol = -(0.5 * y[9] + 0.2 * y[3]) + held("rol", t)
        clip = lambda a: min(max(a, -lim), lim)  # noqa: E731
        return np.array([n, clip(d_r), clip(d_s + 0.5 * d_rol), clip(d_s - 0.5 * d_rol)])
    return commands


def run_trials(plant_fmu: PathLike, settings: TrialSettings = TrialSettings(),
               start_speed: float = 1.8) -> dict:
    """Fly the programme with the plant FMU through fmpy; returns {t, x (N x 16), cmd (N x 4)}.

    The plant starts at ``settings.depth`` heading north at ``start_speed``
    [m/s] with the propeller at the first leg's speed.
    """
    inst = FmuInstance("trials_plant", plant_fmu)
    h = settings.step
    n_steps = int(round(settings.leg_duration * len(settings.propeller_legs) / h))
    commands = trial_programme(settings)
    try:
        inst.instantiate()
        inst.call("fmi2SetupExperiment", 0.0, inst.fmu.setupExperiment, startTime=0.0)
        inst.call("fmi2EnterInitializationMode", 0.0, inst.fmu.enterInitializationMode)
        inst.set_values({"u_0": start_speed, "Z_0": settings.depth,
                         "n_0": settings.propeller_legs[0], "sub_step": min(h, 0.05)}, 0.0)
        inst.call("fmi2ExitInitializationMode", 0.0, inst.fmu.exitInitializationMode)
        get = inst.getter(list(_STATES))
        ts, xs, cs = [], [], []
        for k in range(n_steps + 1):
            t = k * h
            y = np.array(get(t))
            c = commands(t, y)
            ts.append(t)
            xs.append(y)
            cs.append(c)
            if k == n_steps:
                break
            inst.set_values(dict(zip(COMMANDS, c)), t)
            inst.call("fmi2DoStep", t, inst.fmu.doStep, currentCommunicationPoint=t,
                      communicationStepSize=h)
    finally:
        inst.close()
    return {"t": np.array(ts), "x": np.array(xs), "cmd": np.array(cs), "step": h}


# half-widths of the captive tests' states about straight flight, and the surge range
# (twice these would put the fins past their stall in many tests, and the fitted fin
# effectiveness would come out 20 % low)
CAPTIVE_RANGES = dict(u=(0.8, 2.6), v=0.15, w=0.15, p=0.15, q=0.15, r=0.2, phi=0.3, theta=0.35,
                      n=(5.0, 20.0), fins=7.5 * _DEG)


def run_captive_tests(plant_fmu: PathLike, samples: int = 3000, seed: int = 1, dt: float = 0.005) -> dict:
    """Captive-model tests (a planar-motion mechanism, done on the FMU): from random states,
    the plant's accelerations over one short step with the actuators held.

    Each test resets the FMU, starts it at a state drawn uniformly from
    :data:`CAPTIVE_RANGES` with the commands equal to the actuator positions,
    and steps dt; (nu(dt) - nu(0)) / dt is the acceleration, to O(dt).
    Returns {x (N x 16) at the start, nu_dot (N x 6)}.
    """
    rng = np.random.default_rng(seed)
    R = CAPTIVE_RANGES
    inst = FmuInstance("captive_plant", plant_fmu)
    get = None
    xs, accs = [], []
    try:
        inst.instantiate()
        for k in range(samples):
            x = np.zeros(16)
            x[0] = rng.uniform(*R["u"])
            x[1:6] = [rng.uniform(-R[s], R[s]) for s in ("v", "w", "p", "q", "r")]
            x[8] = 10.0
            x[9], x[10] = rng.uniform(-R["phi"], R["phi"]), rng.uniform(-R["theta"], R["theta"])
            x[12] = rng.uniform(*R["n"])
            x[13:16] = rng.uniform(-R["fins"], R["fins"], 3)
            if k:
                inst.call("fmi2Reset", 0.0, inst.fmu.reset)
            inst.call("fmi2SetupExperiment", 0.0, inst.fmu.setupExperiment, startTime=0.0)
            inst.call("fmi2EnterInitializationMode", 0.0, inst.fmu.enterInitializationMode)
            inst.set_values({f"{n}_0": v for n, v in zip(_STATES, x)}, 0.0)
            inst.set_values({"sub_step": dt, **dict(zip(COMMANDS, x[12:16]))}, 0.0)
            inst.call("fmi2ExitInitializationMode", 0.0, inst.fmu.exitInitializationMode)
            inst.call("fmi2DoStep", 0.0, inst.fmu.doStep, currentCommunicationPoint=0.0,
                      communicationStepSize=dt)
            get = get or inst.getter(list(_STATES[:6]))
            xs.append(x)
            accs.append((np.array(get(dt)) - x[0:6]) / dt)
    finally:
        inst.close()
    return {"x": np.array(xs), "nu_dot": np.array(accs)}


def _regression(data):
    """Accelerations (central differences) and the full feature matrix at the inner samples."""
    x, h = data["x"], data["step"]
    nu_dot = (x[2:, 0:6] - x[:-2, 0:6]) / (2.0 * h)
    inner = x[1:-1]
    F = np.array([features(s[0:6], s[9], s[10], s[12:16]) for s in inner])
    return nu_dot, F


def _servo_lag(a, cmd, h, slew_max):
    """T of a_{k+1} = c + (a_k - c) e^{-h/T}, from the samples whose slew is below half the limit."""
    da, off = a[1:] - cmd[:-1], a[:-1] - cmd[:-1]
    keep = (np.abs(a[1:] - a[:-1]) < 0.5 * slew_max * h) & (np.abs(off) > 1e-4)
    ratio = float(np.sum(da[keep] * off[keep]) / np.sum(off[keep] ** 2))
    return -h / math.log(ratio)


def fit_design_model(data: dict, captive: Optional[dict] = None) -> tuple[DesignModel, dict]:
    """The design model fitted to one trial log and, if given, captive tests.

    Returns
    -------
    model : DesignModel
    report : dict
        per dof: R^2 and RMS residual of the fit; the servo figures.
    """
    nu_dot, F = _regression(data)
    if captive is not None:
        F = np.vstack([F, [features(x[0:6], x[9], x[10], x[12:16]) for x in captive["x"]]])
        nu_dot = np.vstack([nu_dot, captive["nu_dot"]])
    theta, report = {}, {}
    for i, dof in enumerate(DOFS):
        A = F[:, REGRESSOR_COLUMNS[dof]]
        coef, *_ = np.linalg.lstsq(A, nu_dot[:, i], rcond=None)
        res = nu_dot[:, i] - A @ coef
        theta[dof] = tuple(float(c) for c in coef)
        report[dof] = {"r2": float(1.0 - res.var() / nu_dot[:, i].var()),
                       "rms_residual": float(np.sqrt(np.mean(res ** 2)))}
    x, cmd, h = data["x"], data["cmd"], data["step"]
    fins = x[:, 13:16]
    slew = float(np.max(np.abs(np.diff(fins, axis=0)))) / h
    T_fin = float(np.mean([_servo_lag(fins[:, j], cmd[:, j + 1], h, slew) for j in range(3)]))
    T_prop = _servo_lag(x[:, 12], cmd[:, 0], h, PROP_RATE_DATASHEET)
    servo = ServoModel(T_prop=round(T_prop, 4), T_fin=round(T_fin, 4),
                       prop_rate_max=PROP_RATE_DATASHEET, fin_rate_max=round(slew, 4))
    report["servo"] = {"T_prop": T_prop, "T_fin": T_fin, "fin_rate_max": slew}
    report["samples"] = int(F.shape[0])
    return DesignModel(theta, servo), report


def prediction_r2(model: DesignModel, data: dict) -> dict:
    """R^2 per dof of the model's accelerations on a trial log it was not fitted on."""
    nu_dot, _ = _regression(data)
    inner = data["x"][1:-1]
    pred = np.array([model.relative_accelerations(s[0:6], s[9], s[10], s[12:16]) for s in inner])
    return {dof: float(1.0 - np.var(nu_dot[:, i] - pred[:, i]) / np.var(nu_dot[:, i]))
            for i, dof in enumerate(DOFS)}


def write_coefficients(path: PathLike, model: DesignModel, report: dict, settings: TrialSettings,
                       check: Optional[dict] = None) -> None:
    """Write the coefficients as the Python module the controller FMU ships."""
    lines = ["# design_coefficients.py - written by `auvdock identify`; do not edit by hand",
             '"""The SMC design model\'s coefficients, identified from trials of the plant FMU.',
             "",
             f"Programme: {len(settings.propeller_legs)} legs of {settings.leg_duration:g} s at "
             f"{', '.join(f'{n:g}' for n in settings.propeller_legs)} rps,",
             f"sampled every {settings.step:g} s, seed {settings.seed}, with "
             f"{report['captive_tests']} captive tests ({report['samples']} samples in all;",
             "see auvdock.identification).",
             "Fit (R^2, RMS residual of nu_dot):"]
    for dof in DOFS:
        r = report[dof]
        lines.append(f"  {dof}: R^2 {r['r2']:.5f}, RMS {r['rms_residual']:.3g}")
    if check:
        lines.append(f"On a held-out programme (seed {check['seed']:d}), R^2: "
                     + ", ".join(f"{d} {check['r2'][d]:.4f}" for d in DOFS) + ".")
    lines += ['"""', "", f"SOURCE = \"auvdock identify, seed {settings.seed}\"", "",
              "# per dof, in the order of design_model.REGRESSORS[dof]", "THETA = {"]
    for dof in DOFS:
        lines.append(f"    {dof!r}: (  # " + ", ".join(REGRESSORS[dof]))
        lines += [f"        {c!r}," for c in model.theta[dof]]
        lines.append("    ),")
    s = model.servo
    lines += ["}", "", "# servo lags identified; fin slew the largest logged; the motor's from its datasheet",
              f"SERVO = dict(T_prop={s.T_prop!r}, T_fin={s.T_fin!r}, prop_rate_max={s.prop_rate_max!r}, "
              f"fin_rate_max={s.fin_rate_max!r})", ""]
    Path(path).write_text("\n".join(lines))


def identify(plant_fmu: PathLike, out: PathLike, settings: TrialSettings = TrialSettings(),
             check_seed: int = 2, captive_tests: int = 3000) -> dict:
    """Run the programme and the captive tests, fit, check on a held-out programme, and write
    ``out``; returns the report."""
    captive = run_captive_tests(plant_fmu, captive_tests, seed=settings.seed)
    model, report = fit_design_model(run_trials(plant_fmu, settings), captive)
    report["captive_tests"] = captive_tests
    held = TrialSettings(**{**settings.__dict__, "seed": check_seed})
    check = {"seed": check_seed, "r2": prediction_r2(model, run_trials(plant_fmu, held))}
    write_coefficients(out, model, report, settings, check)
    report["held_out"] = check
    return report
