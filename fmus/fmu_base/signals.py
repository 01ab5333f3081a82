# signals.py - the names of the signals the auvdock FMUs exchange (one source for all of them)
"""Variable names shared across the FMUs' interfaces, wired by name in the SSPs.

An input has the name of the output that feeds it (the wiring convention of
``auvdock.ssp.connect_by_name``), so these lists are the interface contract:
the plant writes them, the controller and the launcher read them.
"""

from enum import IntEnum

__all__ = ["RIGID_BODY_STATES", "ACTUATOR_STATES", "COMMANDS", "COMMAND_SUFFIX", "CURRENT", "CURRENT_RATE",
           "LAUNCHER", "NAVIGATED", "NAV_SUFFIX", "SIGNAL_UNITS", "OSP_GROUPS", "command", "navigated",
           "Phase", "phase_legend"]

# body velocities [m/s, rad/s], NED position [m], ZYX Euler angles [rad]
RIGID_BODY_STATES = ("u", "v", "w", "p", "q", "r", "X", "Y", "Z", "phi", "theta", "psi")
# propeller [rps] and fins [rad], as the plant's actuators are
ACTUATOR_STATES = ("n", "delta_r", "delta_sp", "delta_ss")
# the autopilot's commands to those actuators, in the same order and units (the plant's inputs)
COMMAND_SUFFIX = "_cmd"
COMMANDS = tuple(a + COMMAND_SUFFIX for a in ACTUATOR_STATES)
# the water velocity at the vehicle [m/s, NED] and its rate [m/s^2] (the Launcher's outputs)
CURRENT = ("current_x", "current_y", "current_z")
CURRENT_RATE = ("current_dot_x", "current_dot_y", "current_dot_z")
# the docking point [m, NED], its velocity [m/s], the docking axis heading [rad] and the
# heave's mean depth [m]
LAUNCHER = ("launcher_X", "launcher_Y", "launcher_Z", "launcher_vx", "launcher_vy", "launcher_vz",
            "launcher_psi", "launcher_Z_mean")
# what the autopilot reads: the Navigation FMU outputs each as name + NAV_SUFFIX (its
# inputs carry the true signals under their own names, and an FMU cannot hold both)
NAVIGATED = RIGID_BODY_STATES + CURRENT + CURRENT_RATE + LAUNCHER
NAV_SUFFIX = "_nav"

# SI unit of each signal above (names of variables.UNITS)
SIGNAL_UNITS = {**dict.fromkeys(("u", "v", "w"), "m/s"), **dict.fromkeys(("p", "q", "r"), "rad/s"),
         **dict.fromkeys(("X", "Y", "Z"), "m"), **dict.fromkeys(("phi", "theta", "psi"), "rad"),
         **dict.fromkeys(CURRENT, "m/s"), **dict.fromkeys(CURRENT_RATE, "m/s2"),
         **dict.fromkeys(("launcher_X", "launcher_Y", "launcher_Z", "launcher_Z_mean"), "m"),
         **dict.fromkeys(("launcher_vx", "launcher_vy", "launcher_vz"), "m/s"), "launcher_psi": "rad",
         **dict(zip(ACTUATOR_STATES + COMMANDS, ("1/s", "rad", "rad", "rad") * 2))}

# the OSP-IS variable groups (OspModelDescription) the signals form: (group type, group name,
# members); an FMU's groups are those its variables fill (auvdock_fmu_base.variables.osp_groups)
OSP_GROUPS = (("LinearVelocity", "body_velocity", ("u", "v", "w")),
              ("AngularVelocity", "body_rates", ("p", "q", "r")),
              ("LinearDisplacement", "position_ned", ("X", "Y", "Z")),
              ("AngularDisplacement", "euler_angles", ("phi", "theta", "psi")),
              ("Generic", "actuator_commands", COMMANDS),
              ("LinearVelocity", "current_ned", CURRENT),
              ("LinearAcceleration", "current_rate_ned", CURRENT_RATE),
              ("LinearDisplacement", "docking_point", LAUNCHER[0:3]),
              ("LinearVelocity", "docking_point_velocity", LAUNCHER[3:6]),
              ("Generic", "docking_axis", ("launcher_psi",)))


def command(actuator: str) -> str:
    """The command input (the autopilot's output) that drives the plant's ``actuator``."""
    return actuator + COMMAND_SUFFIX


def navigated(name: str) -> str:
    """The Navigation FMU's output that estimates the true signal ``name``."""
    return name + NAV_SUFFIX


class Phase(IntEnum):
    """The guidance phase, the controller's ``phase`` output (Integer)."""

    SETPOINT = 0
    HOMING = 1
    STAGE1 = 2       # docking stage 1: the predicted path to the stage-2 entry
    STAGE2 = 3       # docking stage 2: the moving docking axis in real time
    DOCKED = 4
    RETRY = 5        # a go-around after a failed judgement or a missed cage
    RUN_IN = 6       # on the docking axis after a homing or a go-around, to homing_offset


_LEGEND = {Phase.SETPOINT: "setpoint", Phase.HOMING: "homing", Phase.STAGE1: "docking stage 1",
           Phase.STAGE2: "docking stage 2", Phase.DOCKED: "docked", Phase.RETRY: "retry",
           Phase.RUN_IN: "run-in on the axis"}


def phase_legend() -> str:
    """'0 setpoint, 1 homing, ...': the codes as the FMU and the README describe them."""
    return ", ".join(f"{int(p)} {_LEGEND[p]}" for p in Phase)
