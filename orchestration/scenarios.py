# scenarios.py - the product's FMUs and the named scenario systems
"""What ``auvdock build`` makes and ``auvdock run`` runs.

This is the one module of the orchestration package that knows the vehicle:
which FMUs exist, how the scenarios are wired and parameterised, and which
figures and metrics each produces.  The master itself stays generic.
"""
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
import importlib
import math
from pathlib import Path
from typing import Optional

from fmpy import read_model_description
import numpy as np

from auvdock_fmu_base.variables import connectors, osp_groups

from .build import build_fmu, package_dir
from .choices import Controller, Navigation, parse_choice
from .osp import write_osp_config, write_osp_model_description
from .safe_io import PathLike
from .ssp import Component, Connection, System, connect_by_name, split_qualified, write_ssp

__all__ = ["FMUS", "BASES", "SCENARIOS", "CAMPAIGN_SYSTEMS", "Scenario", "build_all", "fmu_connectors",
           "make_system", "system_name"]


@dataclass(frozen=True)
class FmuSpec:
    """One of our FMUs: its slave script, the packages bundled with it, and its variable table."""

    name: str            # file name without .fmu (= slave class name)
    package: str         # package holding the slave script
    script: str          # slave script file name, unique across FMUs
    bundles: tuple       # import names copied into resources/
    interface: str       # module whose VARIABLES is the FMU's variable table (auvdock_fmu_base.variables)

    def script_path(self) -> Path:
        return package_dir(self.package) / self.script

    def variables(self) -> tuple:
        """The FMU's variable table, in registration order."""
        return importlib.import_module(self.interface).VARIABLES

    def connectors(self) -> dict:
        """Its SSP connectors, name -> (kind, type), from its variable table."""
        return connectors(self.variables())


FMUS = {
    "AuvPlant": FmuSpec("AuvPlant", "auvdock_plant", "auvdock_plant_fmu.py",
                        ("auvdock_plant", "auvdock_fmu_base"), "auvdock_plant.interface"),
    "SmcController": FmuSpec("SmcController", "auvdock_smc", "auvdock_smc_fmu.py",
                             ("auvdock_smc", "auvdock_guidance", "auvdock_fmu_base"),
                             "auvdock_smc.interface"),
    "PidController": FmuSpec("PidController", "auvdock_pid", "auvdock_pid_fmu.py",
                             ("auvdock_pid", "auvdock_guidance", "auvdock_fmu_base"),
                             "auvdock_pid.interface"),
    "Launcher": FmuSpec("Launcher", "auvdock_launcher", "auvdock_launcher_fmu.py",
                        ("auvdock_launcher", "auvdock_fmu_base"), "auvdock_launcher.interface"),
    "Navigation": FmuSpec("Navigation", "auvdock_navigation", "auvdock_navigation_fmu.py",
                          ("auvdock_navigation", "auvdock_fmu_base"), "auvdock_navigation.interface"),
}


def fmu_connectors(fmu_path: PathLike) -> dict:
    """SSP connectors (kind, type) for every input, output and parameter of a built FMU (ours
    take theirs from their variable tables: :meth:`FmuSpec.connectors`)."""
    md = read_model_description(str(fmu_path))
    return {v.name: (v.causality, v.type) for v in md.modelVariables
            if v.causality in ("input", "output", "parameter")}


@dataclass(frozen=True)
class Scenario:
    """A named system: how to make its SSP and how long it runs."""

    name: str
    description: str
    system: Callable           # () -> System
    fmus: tuple
    stop_time: float
    metrics: Optional[Callable] = None     # (Results, System) -> dict
    figures: Optional[Callable] = None     # (Results, out_dir, System) -> list of paths


def _turning_circle_system(rudder_deg=13.6, n=20.0, stop_time=120.0):
    from auvdock_plant.trim import trim_straight_level
    trim = trim_straight_level(n)
    x0 = dict(zip(("u", "v", "w", "phi", "theta"), (trim.u, trim.v, trim.w, trim.phi, trim.theta)))
    params = {f"{k}_0": float(v) for k, v in x0.items()}
    params.update(n_0=float(n), delta_sp_0=trim.delta_s, delta_ss_0=trim.delta_s,
                  delta_r_0=trim.delta_r, n_cmd=float(n), delta_r_cmd=math.radians(rudder_deg),
                  delta_sp_cmd=trim.delta_s, delta_ss_cmd=trim.delta_s, Z_0=20.0)
    plant = Component("plant", "resources/AuvPlant.fmu", FMUS["AuvPlant"].connectors(),
                      params)
    return System("turning-circle", [plant], [], 0.0, stop_time)


def _turning_circle_metrics(res, system):
    from .metrics import steady_turn
    return steady_turn(res["time"], res["plant.X"], res["plant.Y"], res["plant.u"], res["plant.r"])


def _turning_circle_figures(res, out_dir, system):
    from .plots import plot_turning_circle
    return plot_turning_circle(res, out_dir)


def _plant_at_trim(u, X=0.0, Y=0.0, Z=10.0, psi=0.0):
    """The plant component, started in straight, level trim at speed u [m/s] at (X, Y, Z, psi)."""
    from auvdock_plant.dynamics import STATE_NAMES
    from auvdock_plant.trim import trim_at_speed
    x0 = trim_at_speed(u).state(X=X, Y=Y, Z=Z, psi=psi)
    return Component("plant", "resources/AuvPlant.fmu", FMUS["AuvPlant"].connectors(),
                     {f"{k}_0": float(v) for k, v in zip(STATE_NAMES, x0)})


def _lane_change_system(Y_step=2.0, Z_step=2.0, Z0=10.0, u_ref=2.0):
    plant = _plant_at_trim(u_ref, Z=Z0)
    ctrl = Component("controller", "resources/SmcController.fmu",
                     FMUS["SmcController"].connectors(),
                     {"u_ref": float(u_ref), "Y_ref": float(Y_step), "Z_ref": float(Z0 + Z_step)})
    return System("lane-change", [plant, ctrl],
                  connect_by_name(plant, ctrl) + connect_by_name(ctrl, plant), 0.0, 80.0)


def _controller_refs(system):
    p = system.component("controller").parameters
    return {"u": p["u_ref"], "Y": p["Y_ref"], "Z": p["Z_ref"]}


def _lane_change_metrics(res, system):
    from .metrics import lane_change_metrics
    return lane_change_metrics(res, _controller_refs(system))


def _lane_change_figures(res, out_dir, system):
    from .plots import plot_lane_change
    return plot_lane_change(res, out_dir, _controller_refs(system))


def _steady_flight_attitude(u, ground_velocity, current):
    """Heading and pitch offset [rad] of a vehicle in trim at u through the water
    whose ground velocity points along ``ground_velocity`` in ``current`` [m/s, NED].

    The hull points along its velocity through the water: it crabs into a cross
    current and pitches into a vertical one.
    """
    g = np.asarray(ground_velocity, float)
    c = np.asarray(current, float)
    g = g / np.linalg.norm(g)
    # |k g - c| = u for the ground speed k: the water-relative speed stays u
    k = g @ c + math.sqrt((g @ c) ** 2 - c @ c + u * u)
    d = k * g - c
    return math.atan2(d[1], d[0]), -math.asin(d[2] / np.linalg.norm(d))


def _docking_start(current, u0=2.0):
    """Plant start overrides for the docking run: on the axis, in steady flight.

    The vehicle arrives as the run-in of a homing leaves it: holding the
    drifting docking axis at the heave's mean depth (ground velocity along the
    axis plus the cage's drift), in trim through the water.  It does not
    follow the heave: the guidance aims at the heave where the nose will meet
    the cage (DockingGuidance._heave_aim), so a start tailored to the
    heave's phase at t0 would only mislead it.
    """
    from auvdock_plant.trim import trim_at_speed
    psi, dtheta = _steady_flight_attitude(u0, (u0, current, 0.0), (0.0, -current, -current))
    return {"plant.psi_0": psi, "plant.theta_0": float(trim_at_speed(u0).theta) + dtheta}


def _docking_system(current=0.2, start_distance=10.0, Z0=10.0, u0=2.0,
                    start_phase=2, start_xy_psi=None, u_dock=2.2, name="docking",
                    stop_time=60.0, heave_period=7.0):
    """Paper 5.2: the AUV 10 m in front of the launcher; current toward -Y and -Z.

    "0.2 m/s toward negative Y and Z" is read as the components: current
    (0, -0.2, -0.2) m/s NED (east -0.2, and -0.2 down, i.e. upward flow); the
    launcher drifts against it horizontally at the same speed, (0, +0.2) m/s,
    and heaves 0.25 m at 7 s.  The docking axis points north (the AUV enters
    moving north).  The heave period is one value, given to the launcher and,
    as the paper takes it known, to the controller.

    Without ``start_xy_psi`` the vehicle starts on the axis in steady flight
    (:func:`_docking_start`); with it, in level trim at (X, Y, psi).

    The controller docks at 2.2 m/s with its integral states off (``e_int``
    = 0): the whole approach lasts about 5 s, too short for an integral to
    help, and its lag costs centimetres at the cage.
    """
    X, Y, psi = start_xy_psi or (0.0, 0.0, 0.0)
    plant = _plant_at_trim(u0, X, Y, Z0, psi)
    if start_xy_psi is None:
        plant.parameters.update({split_qualified(k, ["plant"])[1]: v
                                 for k, v in _docking_start(current, u0).items()})
    ctrl = Component("controller", "resources/SmcController.fmu",
                     FMUS["SmcController"].connectors(),
                     {"mode": 1, "start_phase": int(start_phase), "u_dock": float(u_dock),
                      "e_int": 0.0, "heave_period": float(heave_period), "heave_mean_known": True})
    launcher = Component("launcher", "resources/Launcher.fmu", FMUS["Launcher"].connectors(),
                         {"launcher_X0": float(start_distance), "launcher_Z0": float(Z0),
                          "drift_vy": float(current), "current_east": -float(current),
                          "current_down": -float(current), "heave_period": float(heave_period)})
    wires = (connect_by_name(plant, ctrl) + connect_by_name(ctrl, plant)
             + connect_by_name(launcher, plant) + connect_by_name(launcher, ctrl)
             + connect_by_name(plant, launcher))
    return System(name, [plant, ctrl, launcher], wires, 0.0, stop_time)


def _homing_docking_system():
    """Homing from 112 m away, facing away from the launcher at 200 deg, then docking."""
    return _docking_system(start_phase=1, start_xy_psi=(-90.0, -50.0, math.radians(200.0)),
                           name="homing-docking", stop_time=200.0)


def _docking_retry_system():
    """A start from which docking is not possible: 8 m in front but heading 80 deg off the axis.

    The failure judgement (paper sec. 6) refuses, the go-around is flown, and
    the next approach docks.
    """
    return _docking_system(start_distance=8.0, start_xy_psi=(0.0, 0.0, math.radians(80.0)),
                           name="docking-retry", stop_time=120.0)


# What the navigation knows of the station when a docking starts 10 m in front: what a
# homing leaves.  Measured in homing-docking-nav (seeds 1-4) at the start of stage 1: the
# station relative to the vehicle within 0.05-0.12 m, its drift within 0.03 m/s, its heave
# rate within 0.09-0.12 m/s (about 0.1 m of excursion at 7 s); 1 sigma per axis here.
DOCKING_START_KNOWLEDGE = {"launcher_prior": 0.1, "drift_prior": 0.03, "heave_prior": 0.1}


def _navigated(make_system, name):
    """The system ``make_system`` builds, with the controller reading a Navigation FMU.

    The Navigation FMU takes the plant's and the launcher's outputs (inputs of
    the same names) and feeds every controller input it estimates through
    explicit connections, ``navigation.<name>_nav -> controller.<name>``, and
    its LBL fix count to the controller (homing re-plans at each fix).  Its
    heave period is the controller's, one value.  ``navigation.perfect`` =
    true passes the truth through (the master resolves the direct
    feed-through, so that is exactly the system without the Navigation FMU,
    in a scenario without a swell: the controller's ``follow_flow`` is off).
    """
    from auvdock_fmu_base.signals import NAVIGATED, navigated

    def make():
        system = make_system()
        ctrl = system.component("controller")
        params = {"seed": 1}
        if "heave_period" in ctrl.parameters:
            params["heave_period"] = ctrl.parameters["heave_period"]
        if ctrl.parameters.get("start_phase") == 2:
            params.update(DOCKING_START_KNOWLEDGE)
        if not any(c.name == "launcher" for c in system.components):
            # no station: LBL throughout, and no relative fixes
            params.update(docking_range=0.0, station=False)
        nav = Component("navigation", "resources/Navigation.fmu",
                        FMUS["Navigation"].connectors(), params)
        # the navigation's estimate of the water's acceleration lags a swell too far to be
        # fed forward: it costs first attempts (docs/design/navigation-filter.md, told the swell)
        ctrl.parameters["follow_flow"] = False
        wires = [c for c in system.connections
                 if not (c.end_element == "controller" and c.end_connector in NAVIGATED)]
        for src in system.components:
            if src.name != "controller":
                wires += connect_by_name(src, nav)
        wires += [Connection("navigation", navigated(n), "controller", n) for n in NAVIGATED
                  if ctrl.connectors.get(n, ("",))[0] == "input"]
        wires.append(Connection("navigation", "lbl_fixes", "controller", "lbl_fixes"))
        return System(name, system.components + [nav], wires, system.start_time, system.stop_time)
    return make


def _docking_metrics(res, system):
    from .metrics import docking_metrics
    return docking_metrics(res)


def _docking_figures(res, out_dir, system):
    from .plots import plot_docking
    return plot_docking(res, out_dir)


def docking_current(current: float, scenario: str = "docking") -> dict:
    """Parameter overrides of a docking system for another current speed [m/s]."""
    out = {"launcher.drift_vy": current, "launcher.current_east": -current,
           "launcher.current_down": -current}
    if scenario.startswith("docking") and not scenario.startswith("docking-retry"):
        # its start is in steady flight in that current
        out.update(_docking_start(current))
    return out


def _with_controller(make_system, name, fmu):
    """The system ``make_system`` builds, with another autopilot FMU as the controller.

    The autopilots share one interface (``auvdock_guidance.autopilot_slave``), so only the
    component's source changes; parameters the other autopilot does not have (the SMC's
    gains, such as ``e_int``) are left out.
    """
    def make():
        system = make_system()
        old = system.component("controller")
        connectors = FMUS[fmu].connectors()
        ctrl = Component("controller", f"resources/{fmu}.fmu", connectors,
                         {k: v for k, v in old.parameters.items() if k in connectors})
        comps = [ctrl if c.name == "controller" else c for c in system.components]
        return System(name, comps, system.connections, system.start_time, system.stop_time)
    return make


# the systems flown as they are: the paper's runs, on the truth and by the SMC
BASES = {
    "turning-circle": Scenario(
        "turning-circle",
        "open-loop turning circle at 20 rps and 13.6 deg rudder, stern planes at trim",
        _turning_circle_system, ("AuvPlant",), 120.0,
        _turning_circle_metrics, _turning_circle_figures),
    "lane-change": Scenario(
        "lane-change",
        "paper 5.1: u_ref = 2 m/s, lane change of 2 m in Y and 2 m in Z, SMC at 10 Hz",
        _lane_change_system, ("AuvPlant", "SmcController"), 80.0,
        _lane_change_metrics, _lane_change_figures),
    "docking": Scenario(
        "docking",
        "paper 5.2: docking from 10 m in front of a drifting, heaving launcher in a 0.2 m/s current",
        _docking_system, ("AuvPlant", "SmcController", "Launcher"), 60.0,
        _docking_metrics, _docking_figures),
    "homing-docking": Scenario(
        "homing-docking",
        "homing from 112 m away facing away (200 deg), then two-stage docking, 0.2 m/s current",
        _homing_docking_system, ("AuvPlant", "SmcController", "Launcher"), 200.0,
        _docking_metrics, _docking_figures),
    "docking-retry": Scenario(
        "docking-retry",
        "failure judgement: 8 m in front heading 80 deg off; go-around, then docking",
        _docking_retry_system, ("AuvPlant", "SmcController", "Launcher"), 120.0,
        _docking_metrics, _docking_figures),
}

# the bases that are also flown on the Navigation FMU's estimates, and what that run is
_NAVIGATED = {"lane-change": "paper 5.1 flown on the Navigation FMU's estimates (sensors of sec. 4)",
              "docking": "paper 5.2 docking flown on the Navigation FMU's estimates",
              "homing-docking": "homing (re-planned at each LBL fix) and docking on the Navigation "
                                "FMU's estimates"}
# the (navigation, controller) pairs ``auvdock build`` makes a system of, each for the bases it
# applies to: every base but the open-loop one is flown by either autopilot, and on the sensors
# where a station's navigation is part of the run
_FLOWN = ((Navigation.PERFECT, Controller.SMC, tuple(BASES)),
          (Navigation.SENSORS, Controller.SMC, tuple(_NAVIGATED)),
          (Navigation.PERFECT, Controller.PID, ("lane-change", "docking", "homing-docking", "docking-retry")),
          (Navigation.SENSORS, Controller.PID, ("docking", "homing-docking")))


def system_name(base: str, navigation: Navigation = Navigation.PERFECT,
                controller: Controller = Controller.SMC) -> str:
    """The name of ``base`` flown on ``navigation`` by ``controller`` (``docking-nav-pid``): the
    scenario's and its SSP's."""
    return base + Navigation(navigation).suffix + Controller(controller).suffix


def make_system(base: str, navigation: Navigation = Navigation.PERFECT,
                controller: Controller = Controller.SMC) -> Scenario:
    """The scenario ``base`` (a key of :data:`BASES`) flown on ``navigation`` by ``controller``.

    On the sensors, a Navigation FMU stands between the plant and launcher and the controller
    (:func:`_navigated`); another autopilot takes the controller's place with the same wiring
    (:func:`_with_controller`).  The figures, metrics and stop time are the base's.
    """
    sc = BASES[base]
    navigation, controller = Navigation(navigation), Controller(controller)
    name = system_name(base, navigation, controller)
    description, system, fmus = sc.description, sc.system, sc.fmus
    if navigation is Navigation.SENSORS:
        description, system = _NAVIGATED[base], _navigated(system, name)
        fmus += ("Navigation",)
    if controller is not Controller.SMC:
        description += ", flown by the PID/ILOS autopilot"
        system = _with_controller(system, name, controller.fmu)
        fmus = tuple(controller.fmu if f == Controller.SMC.fmu else f for f in fmus)
    return replace(sc, name=name, description=description, system=system, fmus=fmus)


SCENARIOS = {system_name(base, nav, ctrl): make_system(base, nav, ctrl)
             for nav, ctrl, bases in _FLOWN for base in bases}

DOCKING_SCENARIOS = tuple(n for n in SCENARIOS if n.startswith(("docking", "homing-docking")))


def build_all(out_dir: PathLike, fmus: Optional[Sequence[str]] = None,
              scenarios: Optional[Sequence[str]] = None) -> dict:
    """Build the FMUs and the scenario SSP archives into ``out_dir``.

    Returns
    -------
    dict
        name -> path, for every FMU (``AuvPlant``) and SSP (``turning-circle``), and
        ``docking-osp``, the docking system as an OSP configuration folder.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    built = {}
    for name in FMUS if fmus is None else fmus:
        spec = FMUS[name]
        built[name] = build_fmu(spec.script_path(), spec.bundles, out_dir,
                                canGetAndSetFMUstate=True, canSerializeFMUstate=True)
    for name in SCENARIOS if scenarios is None else scenarios:
        sc = SCENARIOS[name]
        system = sc.system()
        system.stop_time = sc.stop_time
        fmus_by_source = {f"resources/{f}.fmu": built[f] for f in sc.fmus}
        built[name] = write_ssp(system, out_dir / f"{name}.ssp", fmus_by_source)
        if name == "docking":            # the same system for OSP tools
            osp = write_osp_config(system, out_dir / "docking-osp", fmus_by_source)
            for fmu in sc.fmus:
                groups = osp_groups(FMUS[fmu].variables())
                if groups:
                    write_osp_model_description(osp / f"{fmu}.fmu", groups,
                                                osp / f"{fmu}_OspModelDescription.xml")
            built["docking-osp"] = osp
    return built


# ---------------------------------------------------------------------------- campaigns
@dataclass
class RunConfig:
    """One campaign run: which built SSP, its overrides, and when it ends."""

    ssp: str
    overrides: dict
    stop_time: float
    stop_when: str = None
    stop_delay: float = 0.0


@dataclass
class CampaignSystem:
    """What a campaign needs to know of a system (used by :mod:`auvdock.campaign`).

    ``configure(sample) -> RunConfig``; ``evaluate(results) -> row fields``;
    ``figures(results, out_dir) -> paths``; ``rates``: name -> test of a row,
    reported with Wilson intervals; ``success``: the rate shown while running;
    ``statistics``: row fields summarised by median; ``heatmaps``: (x, y)
    pairs of inputs over which ``success`` is mapped; ``inputs``: the inputs a
    spec may give, name -> None for a number or the tuple of words it may take.
    """

    ssps: tuple
    configure: object
    evaluate: object
    figures: object
    rates: dict
    success: str
    statistics: tuple
    heatmaps: tuple
    inputs: dict


DOCK_DEPTH = 10.0           # docking-point mean depth in the docking SSPs [m]
DOCK_DISTANCE = 10.0        # docking start: the launcher this far ahead [m] (paper 5.2)
# a docking start's swell estimate, 1 sigma per axis [m/s] (see _docking_campaign_config)
WATER_PRIOR = 0.02


# the inputs _docking_campaign_config reads: None for a number, else the words it takes
DOCKING_CAMPAIGN_INPUTS = {
    "start": ("docking", "homing"), "navigation": tuple(m.value for m in Navigation),
    "controller": tuple(c.value for c in Controller),
    **dict.fromkeys((
        "heave_amplitude", "heave_period", "heave_phase_deg", "current_speed", "current_direction_deg",
        "current_down", "wave_amplitude", "wave_period", "wave_direction_deg", "drift_speed",
        "drift_direction_deg", "scale_added_mass", "scale_damping", "scale_lift", "scale_thrust",
        "navigation_seed", "start_speed", "start_depth_offset", "start_heading_deg", "homing_distance",
        "homing_bearing_deg", "homing_heading_deg", "stop_time")),
}


def _docking_campaign_config(s):
    """A sample of the docking envelope -> the docking or homing-docking SSP with overrides.

    Angles in the sample are in degrees (``_deg``), NED, "toward" for the
    current, wave and drift; everything else SI.  Missing inputs take the
    nominal values (no current, no wave, the paper's heave, nominal plant).
    ``navigation = "sensors"`` flies the run on the Navigation FMU (the ``-nav``
    SSPs), its noise seeded by ``navigation_seed``; the default is the truth.
    """
    from auvdock_fmu_base.kinematics import rotation_zyx
    from auvdock_plant.dynamics import STATE_NAMES
    from auvdock_plant.trim import trim_at_speed
    rad = lambda k, d=0.0: math.radians(s.get(k, d))  # noqa: E731
    T = s.get("heave_period", 7.0)
    cs, cd = s.get("current_speed", 0.0), rad("current_direction_deg")
    ds, dd = s.get("drift_speed", 0.0), rad("drift_direction_deg")
    over = {"launcher.heave_amplitude": s.get("heave_amplitude", 0.25), "launcher.heave_period": T,
            "launcher.heave_phase": math.remainder(rad("heave_phase_deg"), 2 * math.pi),
            "launcher.current_north": cs * math.cos(cd), "launcher.current_east": cs * math.sin(cd),
            "launcher.current_down": s.get("current_down", 0.0),
            "launcher.wave_amplitude": s.get("wave_amplitude", 0.0),
            "launcher.wave_period": s.get("wave_period", 7.0),
            "launcher.wave_direction": math.remainder(rad("wave_direction_deg"), 2 * math.pi),
            "launcher.drift_vx": ds * math.cos(dd), "launcher.drift_vy": ds * math.sin(dd),
            "controller.heave_period": T}      # the period is known to the controller (paper 5.2)
    for g in ("added_mass", "damping", "lift", "thrust"):
        over[f"plant.scale_{g}"] = s.get(f"scale_{g}", 1.0)
    navigation = parse_choice(Navigation, s.get("navigation", Navigation.PERFECT), "navigation")
    if navigation is Navigation.SENSORS:
        over["navigation.heave_period"] = T
        over["navigation.seed"] = int(s.get("navigation_seed", 0.0))
        if s.get("wave_amplitude", 0.0) > 0.0:
            # the swell's period and direction from a sea-state report (the support ship's wave
            # buoy), as the heave's period; the water filter then models the orbital velocity
            # instead of lagging it (auvdock_navigation.estimator, docs/design/navigation-filter.md)
            over["navigation.wave_period"] = over["launcher.wave_period"]
            over["navigation.wave_direction"] = over["launcher.wave_direction"] % (2 * math.pi)
    start = s.get("start", "docking")
    current = np.array([cs * math.cos(cd), cs * math.sin(cd), s.get("current_down", 0.0)])
    u = s.get("start_speed", 2.0)
    Z = DOCK_DEPTH + s.get("start_depth_offset", 0.0)
    if start == "docking":
        # 10 m in front of the cage as homing leaves a vehicle: in steady flight
        # through the water on the drifting mean axis (crabbed into the cross
        # flow, pitched into the vertical current), not following the heave,
        # whose phase it does not know yet; then perturbed in heading, depth
        # and speed
        # (the docking SSPs' axis points north: the ground track is north plus
        # the cage's drift across it)
        psi0, dtheta = _steady_flight_attitude(u, (u, over["launcher.drift_vy"], 0.0), current)
        psi = math.remainder(psi0 + rad("start_heading_deg"), 2 * math.pi)
        X, Y = 0.0, 0.0
        # long enough for three approaches (a go-around takes about 50 s)
        ssp, stop = "docking", s.get("stop_time", 200.0)
    elif start == "homing":        # d from the docking point at a bearing, any heading
        d, b = s.get("homing_distance", 100.0), rad("homing_bearing_deg", 180.0)
        X, Y = DOCK_DISTANCE + d * math.cos(b), d * math.sin(b)
        psi, dtheta = math.remainder(rad("homing_heading_deg"), 2 * math.pi), 0.0
        ssp, stop = "homing-docking", s.get("stop_time", d / 2.0 + 200.0)
    else:
        raise ValueError(f"start must be 'docking' or 'homing', not {start!r}")
    trim = trim_at_speed(u)
    controller = parse_choice(Controller, s.get("controller", Controller.SMC), "controller")
    ssp = system_name(ssp, navigation, controller)
    if controller is Controller.SMC and "navigation.wave_period" in over:
        # told the swell, the navigation estimates the water's rate without the constant-
        # velocity filter's lag, and the SMC takes it forward as on the truth (its -nav SSPs
        # leave follow_flow off: without a swell the filter's rate is only noise); it halves
        # the median miss at the same first-attempt captures (docs/design/navigation-filter.md)
        over["controller.follow_flow"] = True
    if start == "docking" and "navigation.wave_period" in over:
        # a docking start stands for the end of a homing, whose water filter has had minutes to
        # settle on the swell: it starts from the mean it found and the swell's phase, within
        # 2 cm/s (the told filter's 1.6 cm/s rms on a straight run, tests/test_navigation.py),
        # as the station's position and heave start within their priors
        over.update({"navigation.water_prior": WATER_PRIOR, "navigation.water_mean_x": float(current[0]),
                     "navigation.water_mean_y": float(current[1]),
                     "navigation.water_mean_z": float(current[2])})
    x0 = trim.state(X=X, Y=Y, Z=Z, psi=psi)
    x0[10] += dtheta
    # the plant's velocities are over ground, in body axes: through the water
    # at trim plus the current
    x0[0:3] += rotation_zyx(x0[9], x0[10], x0[11]).T @ current
    over.update({f"plant.{k}_0": float(v) for k, v in zip(STATE_NAMES, x0)})
    return RunConfig(ssp, over, float(round(stop)), stop_when="launcher.captured", stop_delay=1.0)


def _docking_campaign_row(res):
    from auvdock_launcher.capture import PAPER_GRADE_MISS

    from .metrics import docking_metrics
    m = docking_metrics(res)
    first = m["first_attempt_captured"]
    row = {"captured": m["captured"], "first_attempt_captured": first,
           "attempts": m["docking_attempts"], "station_attempts": m["capture_attempts"],
           "capture_status": m["capture_status"], "first_capture_status": m["first_capture_status"],
           "first_nose_miss": m.get("first_nose_miss_m", math.nan),
           "capture_time": m.get("t_captured_s", math.nan),
           "nose_miss": m.get("nose_miss_m", math.nan),
           "hull_angle": math.radians(m["hull_angle_deg"]) if "hull_angle_deg" in m else math.nan,
           "closing_speed": m.get("closing_speed_mps", math.nan),
           "controller_docked": m["controller_docked"], "judge_disagrees": m["judge_disagrees"],
           "go_arounds": m["go_arounds"], "plan_fallbacks": m.get("plan_fallbacks", 0),
           "t_end": float(res.time[-1])}
    row["paper_grade"] = bool(first and row["nose_miss"] <= PAPER_GRADE_MISS)
    return row


def _docking_campaign_figures(res, out_dir):
    from .plots import plot_docking
    return plot_docking(res, out_dir)


CAMPAIGN_SYSTEMS = {
    "docking": CampaignSystem(
        ssps=("docking", "homing-docking", "docking-nav", "homing-docking-nav", "docking-pid",
              "homing-docking-pid", "docking-nav-pid", "homing-docking-nav-pid"),
        configure=_docking_campaign_config, evaluate=_docking_campaign_row,
        figures=_docking_campaign_figures,
        rates={"first_attempt_captured": lambda r: r.get("first_attempt_captured"),
               "captured_within_3_attempts": lambda r: r.get("captured") and r.get("attempts", 9) <= 3,
               "captured": lambda r: r.get("captured"),
               "paper_grade_first_attempt": lambda r: r.get("paper_grade"),
               "judge_disagrees": lambda r: r.get("judge_disagrees"),
               "errors": lambda r: bool(r.get("error"))},
        success="first_attempt_captured",
        statistics=("nose_miss", "hull_angle", "closing_speed", "capture_time", "wall_time_s"),
        heatmaps=(("current_speed", "heave_amplitude"), ("current_direction_deg", "current_speed")),
        inputs=DOCKING_CAMPAIGN_INPUTS),
}
