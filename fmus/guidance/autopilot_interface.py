# autopilot_interface.py - the variable table the autopilot FMUs share (auvdock_fmu_base.variables)
"""The variables every autopilot FMU has (SmcController, PidController), in registration order.

The inputs (the measured state, the water, the launcher, the position fixes, the setpoint
references), the outputs (the commands and the guidance's state), then the guidance's
parameters.  A control law's own outputs and parameters follow them
(:func:`autopilot_variables` ``+`` the law's rows, numbered from :func:`shared_count`), so
that both autopilots have every shared variable at the same value reference and an SSP swaps
one for the other by changing only the component's source.
"""
from auvdock_fmu_base.signals import (
    COMMANDS,
    CURRENT,
    CURRENT_RATE,
    LAUNCHER,
    RIGID_BODY_STATES,
    SIGNAL_UNITS,
    phase_legend,
)
from auvdock_fmu_base.variables import Causality, Variable

from .parameters import GuidanceParams

__all__ = ["GUIDANCE_PARAMETERS", "MODES", "autopilot_variables", "shared_count"]

IN, OUT, PAR = Causality.INPUT, Causality.OUTPUT, Causality.PARAMETER
MODES = {0: "setpoint tracking (lane change): line along +X at Y_ref, Z_ref, speed u_ref",
         1: "homing and docking to the launcher (inputs launcher_*)"}
# the GuidanceParams fields an autopilot FMU has as parameters: name, unit, min, max, description
GUIDANCE_PARAMETERS = (
    ("u_home", "m/s", 0.8, 2.6, "homing speed"), ("u_dock", "m/s", 0.8, 2.6, "docking speed"),
    ("heave_period", "s", 0.5, 60.0, "known launcher heave period"),
    ("stage1_rho", "m", 1.0, 100.0, "minimum radius of curvature of the stage-1 path"),
    ("retry_rho", "m", 1.0, 100.0, "minimum radius of curvature of a go-around path"),
    ("retry_offset", "m", 10.0, 200.0, "a go-around aims this far in front of the launcher, on "
                                       "the docking axis; a straight run-in to 10 m follows"),
    ("stage2_offset", "m", 0.5, 50.0, "stage 2 (the docking axis tracked) starts this far "
                                      "in front of the docking point (paper: 5 m)"),
    ("capture_radius", "m", 0.01, 5.0, "docked (belief): the nose entered the funnel's mouth "
                                      "within this of the axis (the mouth radius)"),
    ("funnel_length", "m", 0.0, 20.0, "the funnel's mouth plane is this far in front of "
                                      "the docking point"),
    ("align_tol", "rad", 0.01, 1.5, "docked (belief): hull x axis within this of the "
                                    "docking axis at the docking plane (the cone's half-angle)"),
    ("pursuit_time", "s", 0.0, 60.0, "terminal pursuit: in docking stages 1 and 2 the reference "
                                      "turns from the path toward the line of sight to the "
                                      "docking aim point by 1 - t_go / pursuit_time (0: off)"),
    ("max_closing_speed", "m/s", 0.5, 10.0, "the station's largest closing speed: docked "
                                            "(belief) only below it, and the docking speed is "
                                            "lowered to keep 90 % of it"))

_WATER = tuple(zip(CURRENT + CURRENT_RATE, ("north", "east", "down") * 2))
_COMMANDS = dict(zip(COMMANDS, ("propeller speed command [rps]", "rudder command",
                                "port stern-plane command, (delta_s + delta_rol)/2",
                                "starboard stern-plane command, (delta_s - delta_rol)/2")))
_LAUNCHER_UNITS = {"launcher_X": "m", "launcher_Y": "m", "launcher_Z": "m", "launcher_vx": "m/s",
                   "launcher_vy": "m/s", "launcher_vz": "m/s", "launcher_psi": "rad"}


def _inputs(u_ref: float) -> tuple:
    measured = [(n, f"measured {n} (feed from the plant output {n})", SIGNAL_UNITS[n], None, None)
                for n in RIGID_BODY_STATES]
    water = [(n, f"measured ocean current, {text}, NED (e.g. DVL; 0 if unknown)", "m/s", -5.0, 5.0)
             if n in CURRENT else
             (n, f"rate of the measured water velocity, {text}, NED (a wave's orbital acceleration; "
                 "0 if unknown)", "m/s2", -10.0, 10.0) for n, text in _WATER]
    launcher = [(n, f"launcher docking point / axis (from the launcher output {n})", _LAUNCHER_UNITS[n],
                 None, None) for n in LAUNCHER[:7]]
    launcher.append(("launcher_Z_mean", "mean depth of the docking point's heave, NED (from the launcher or "
                     "navigation output launcher_Z_mean); used if heave_mean_known", "m", None, None))
    rows = [Variable(i, name, IN, text, unit=unit, min=lo, max=hi, start=0.0)
            for i, (name, text, unit, lo, hi) in enumerate(measured + water + launcher)]
    n = len(rows)
    return tuple(rows) + (
        Variable(n, "lbl_fixes", IN, "position fixes (LBL) the navigation has taken so far; in homing each "
                 "new one re-plans the path (from the Navigation output lbl_fixes; 0 if unknown)",
                 type="Integer", min=0, start=0),
        Variable(n + 1, "u_ref", IN, "surge speed reference", unit="m/s", min=-3.0, max=3.0, start=u_ref),
        Variable(n + 2, "Y_ref", IN, "east offset of the line, NED", unit="m", start=0.0),
        Variable(n + 3, "Z_ref", IN, "depth of the line, NED", unit="m", start=0.0))


def _outputs(first: int) -> tuple:
    rows = [(n, f"{text}, within the limits", "Real", SIGNAL_UNITS[n]) for n, text in _COMMANDS.items()]
    rows += [("phase", phase_legend(), "Integer", None),
             ("docked", "nose in the cage within the capture tolerances", "Boolean", None),
             ("path_error", "distance to the active reference path (stage 2: to the docking axis)",
              "Real", "m"),
             ("plans", "homing, docking and go-around paths planned so far", "Integer", None),
             ("plan_fallbacks", "plan iterations with no feasible cubic path (the Dubins path is flown "
              "instead; each is logged as a warning)", "Integer", None),
             ("planning", "a path is being planned, a slice per step; the vehicle holds its course or "
              "the docking axis meanwhile", "Boolean", None)]
    rows += [(n, "reference point tracked now, NED", "Real", "m")
             for n in ("X_ref", "Y_ref_out", "Z_ref_out")]
    return tuple(Variable(first + i, name, OUT, text, type=kind, unit=unit)
                 for i, (name, text, kind, unit) in enumerate(rows))


def _parameters(first: int, guidance: GuidanceParams, follow_flow: bool, pursuit_time: float) -> tuple:
    rows = [Variable(first, "mode", PAR, "0: " + MODES[0] + "; 1: " + MODES[1], type="Integer", min=0, max=1,
                     start=0, variability="fixed"),
            Variable(first + 1, "start_phase", PAR, "mode 1 starts with 1 homing or 2 docking stage 1",
                     type="Integer", min=1, max=2, start=1, variability="fixed")]
    rows += [Variable(first + 2 + i, name, PAR, text, unit=unit, min=lo, max=hi,
                      start=pursuit_time if name == "pursuit_time" else getattr(guidance, name))
             for i, (name, unit, lo, hi, text) in enumerate(GUIDANCE_PARAMETERS)]
    n = first + 2 + len(GUIDANCE_PARAMETERS)
    return tuple(rows) + (
        Variable(n, "stage1_maxiter", PAR, "SLSQP iterations of a stage-1 path solve (the start line is "
                 "flown until the path is ready)", type="Integer", min=1, max=10000,
                 start=guidance.stage1_maxiter, variability="fixed"),
        Variable(n + 1, "slice_work", PAR, "path planning per step: SLSQP iterations times path segments "
                 "(bounds each step's work; a plan spreads over steps)", type="Integer", min=1, max=10000,
                 start=guidance.slice_work, variability="fixed"),
        Variable(n + 2, "heave_mean_known", PAR, "true: the input launcher_Z_mean is wired; false: the "
                 "heave's mean is reconstructed from launcher_vz and heave_period", type="Boolean",
                 start=False, variability="fixed"),
        Variable(n + 3, "follow_flow", PAR, "true: the water's acceleration (inputs current_dot_*, a wave) "
                 "is fed forward: the nose's offset across the docking axis follows the water's velocity, "
                 "and the control law takes the turning it gives the ground velocity out of its rate "
                 "references (where it can); false: both are left to the feedback "
                 f"(default {str(follow_flow).lower()})", type="Boolean", start=follow_flow,
                 variability="fixed"))


def autopilot_variables(u_ref: float, follow_flow: bool, pursuit_time: float,
                        guidance: GuidanceParams = GuidanceParams()) -> tuple:
    """The shared rows, value references 0 to :func:`shared_count` - 1, with the autopilot's own
    defaults: the speed reference ``u_ref`` [m/s], whether it feeds the water's acceleration
    forward (``follow_flow``) and its terminal pursuit [s] (the guidance's other parameters
    start at ``guidance``'s values)."""
    inputs = _inputs(u_ref)
    outputs = _outputs(len(inputs))
    return inputs + outputs + _parameters(len(inputs) + len(outputs), guidance, follow_flow, pursuit_time)


def shared_count() -> int:
    """How many variables every autopilot has: a control law's own rows start at this value reference."""
    return len(autopilot_variables(2.0, True, 0.0))
