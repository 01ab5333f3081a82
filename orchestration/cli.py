# cli.py - the auvdock command line: argparse and dispatch to the library
"""auvdock build | run | campaign | analyse | floor | identify | paths | validate."""
import argparse
import json
from pathlib import Path
import shlex
import sys

__all__ = ["main"]


def _progress(t, t_stop):
    print(f"  t = {t:7.1f} / {t_stop:.1f} s ({100 * t / t_stop:3.0f} %)", file=sys.stderr, flush=True)


def _assignment(text):
    name, sep, value = text.partition("=")
    if not sep or "." not in name:
        raise argparse.ArgumentTypeError(f"expected INSTANCE.VAR=VALUE, got {text!r}")
    if value.strip().lower() in ("true", "false"):       # a Boolean parameter
        return name, value.strip().lower() == "true"
    try:
        return name, int(value) if value.strip().lstrip("-").isdigit() else float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{value!r} is not a number, true or false") from None


def _cmd_build(args):
    from .scenarios import build_all
    for name, path in build_all(args.out).items():
        print(f"{name}: {path}")
    return 0


def _cmd_run(args):
    from .exceptions import CosimError, SspError
    from .scenarios import SCENARIOS, build_all
    from .master import SimulationSettings, simulate
    from .ssp import apply_overrides, read_ssp
    name = args.scenario
    if args.controller == "pid" and not name.endswith("-pid"):
        if f"{name}-pid" not in SCENARIOS:
            print(f"error: {name} has no PID variant", file=sys.stderr)
            return 2
        name = f"{name}-pid"
    sc = SCENARIOS[name]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ssp = Path(args.ssp) if args.ssp else out / f"{sc.name}.ssp"
    if not ssp.exists():
        print(f"building {ssp} ...", file=sys.stderr)
        build_all(out, fmus=sc.fmus, scenarios=[sc.name])
    overrides = dict(args.set)
    if args.current is not None:
        from .scenarios import DOCKING_SCENARIOS, docking_current
        if sc.name not in DOCKING_SCENARIOS:
            print("error: --current applies to the docking scenarios", file=sys.stderr)
            return 2
        overrides.update(docking_current(args.current, sc.name))
    settings = SimulationSettings(step_size=args.step, stop_time=args.stop_time,
                                  coupling=args.coupling, output=out / f"{sc.name}.csv",
                                  progress=_progress, parameters=overrides)
    print(f"running {sc.name}: {sc.description}", file=sys.stderr)
    try:
        system = read_ssp(ssp)
        apply_overrides(system, settings.parameters)     # so metrics see the overrides too
        if args.engine == "libcosim":
            from .libcosim_runner import simulate_libcosim
            res = simulate_libcosim(ssp, settings)
        else:
            res = simulate(system, settings)
    except CosimError as exc:
        print(f"error: {exc}\n(results up to the failure are in {settings.output})", file=sys.stderr)
        return 2
    except (SspError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    summary = sc.metrics(res, system) if sc.metrics else {}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    figures = sc.figures(res, out, system) if sc.figures else []
    print(json.dumps(summary, indent=2))
    for f in [settings.output, out / "summary.json", *figures]:
        print(f"wrote {f}")
    return 0


def _campaign_ssps(spec, args):
    """The SSPs a campaign system needs, built once into OUT/build (or taken from --build)."""
    return _system_ssps(spec.system, args)


def _system_ssps(system, args):
    from .scenarios import CAMPAIGN_SYSTEMS, SCENARIOS, build_all
    names = CAMPAIGN_SYSTEMS[system].ssps
    build = Path(args.build) if args.build else Path(args.out) / "build"
    if args.build and all((build / f"{n}.ssp").exists() for n in names):
        return {n: build / f"{n}.ssp" for n in names}
    fmus = sorted({f for n in names for f in SCENARIOS[n].fmus})
    print(f"building {', '.join(names)} into {build} ...", file=sys.stderr)
    built = build_all(build, fmus=fmus, scenarios=list(names))
    return {n: built[n] for n in names}


def _campaign_both(spec, args):
    """The campaign flown by each autopilot into OUT/smc and OUT/pid, then compared side by side."""
    from .campaign import compare_campaigns, run_campaign, with_controller
    out = Path(args.out)
    ssps = _campaign_ssps(spec, args)
    dirs = {}
    for ctrl in ("smc", "pid"):
        dirs[ctrl] = out / ctrl
        run_campaign(with_controller(spec, ctrl), dirs[ctrl], ssps, runs=args.runs, workers=args.workers,
                     dask=args.dask, scheduler=args.scheduler, seed=args.seed)
    for path in compare_campaigns(dirs, out):
        print(f"wrote {path}")
    return 0


def _cmd_campaign(args):
    from .campaign import load_spec, rerun, run_campaign
    if args.target[0] == "rerun":
        if len(args.target) != 3:
            print("usage: auvdock campaign rerun DIR INDEX --out D", file=sys.stderr)
            return 2
        from .campaign import stored_ssps
        system, ssps = stored_ssps(args.target[1])
        # a shipped or copied campaign has lost its /tmp build: rebuild (or take --build)
        if args.build or ssps is None:
            ssps = _system_ssps(system, args)
        row, stored = rerun(args.target[1], int(args.target[2]), args.out, ssps=ssps)
        same = stored is not None and all(row.get(k) == stored.get(k) or _both_nan(row.get(k), stored.get(k))
                                          for k in stored if k not in ("wall_time_s", "figures"))
        print(json.dumps({k: v for k, v in row.items()}, indent=2, default=str))
        print(f"wrote {args.out}; the row {'reproduces' if same else 'DIFFERS FROM'} the stored one",
              file=sys.stderr)
        return 0 if same else 1
    if len(args.target) != 1:
        print("usage: auvdock campaign SPEC.toml --out DIR", file=sys.stderr)
        return 2
    from .scenarios import CAMPAIGN_SYSTEMS
    try:
        spec = load_spec(args.target[0])
        if spec.system not in CAMPAIGN_SYSTEMS:
            raise ValueError(f"unknown campaign system {spec.system!r}; known: {sorted(CAMPAIGN_SYSTEMS)}")
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.navigation:
        from .campaign import with_navigation
        spec = with_navigation(spec, args.navigation)
    if args.set:
        from .campaign import with_overrides
        spec = with_overrides(spec, dict(args.set))
    if args.controller == "both":
        return _campaign_both(spec, args)
    if args.controller:
        from .campaign import with_controller
        spec = with_controller(spec, args.controller)
    ssps = _campaign_ssps(spec, args)
    rows = run_campaign(spec, args.out, ssps, runs=args.runs, workers=args.workers,
                        dask=args.dask, scheduler=args.scheduler, seed=args.seed)
    summary = json.loads((Path(args.out) / "summary.json").read_text())
    for name, r in summary["rates"].items():
        lo, hi = r["wilson95"]
        print(f"{name:>28}: {r['count']:5d}/{len(rows)} = {100 * r['rate']:5.1f} % "
              f"(95 % {100 * lo:.1f}-{100 * hi:.1f} %)")
    for f in ("runs.parquet", "summary.json", "failures.csv", "envelope.png"):
        print(f"wrote {Path(args.out) / f}")
    return 0


def _both_nan(a, b):
    return isinstance(a, float) and isinstance(b, float) and a != a and b != b


def _cmd_crosscheck(args):
    import tempfile
    from .crosscheck import write_crosscheck
    from .scenarios import FMUS, build_all
    with tempfile.TemporaryDirectory(prefix="auvdock_xc_") as tmp:
        fmus = build_all(tmp, fmus=list(FMUS), scenarios=[])
        for name, folder in write_crosscheck(fmus, args.out).items():
            print(f"wrote {folder}")
    return 0


def _cmd_host_env(args):
    from .host_env import python_host_env
    try:
        env = python_host_env()
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for key, value in env.items():
        print(f"export {key}={shlex.quote(value)}")
    return 0


def _gain_override(text):
    key, sep, value = text.partition("=")
    mode, dot, attr = key.partition(".")
    if not sep or not dot:
        raise argparse.ArgumentTypeError(f"expected MODE.ATTR=VALUE, got {text!r}")
    try:
        numbers = tuple(float(v) for v in value.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{value!r} is not a number list") from None
    return mode, attr, numbers


def _pid_report(args):
    import warnings
    from .pid_design import defaults_match_the_procedure, pid_loop_margins
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # scipy's conditioning notes on ss2tf
        ok, table = defaults_match_the_procedure()
        margins = pid_loop_margins()
    print("PID/ILOS autopilot: the design model's constants (PidGains default, from the linearisation)")
    for k, (d, v) in table.items():
        print(f"  {k:>12}: {d:10.4g}  {v:10.4g}")
    for loop, m in margins.items():
        print(f"  {loop:>9}: " + ", ".join(f"{k} {v:.3g}" for k, v in m.items()))
    passed = ok and margins["all_loops"]["closed_loop_stable"]
    print("PASSED" if passed else "FAILED")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({"constants": {k: list(map(float, v)) for k, v in table.items()},
                                              "margins": margins, "passed": passed}, indent=2))
        print(f"wrote {args.out}")
    return 0 if passed else 1


def _figure_override(text):
    from dataclasses import fields
    from auvdock_navigation.parameters import NavigationParams
    name, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"expected FIGURE=VALUE, got {text!r}")
    # the figures are the numeric parameters (a switch such as ``station`` is not one)
    if name not in {f.name for f in fields(NavigationParams) if not isinstance(f.default, bool)}:
        raise argparse.ArgumentTypeError(f"the navigation has no figure {name!r}")
    try:
        return name, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{value!r} is not a number") from None


def _cmd_floor(args):
    from auvdock_navigation.parameters import NavigationParams
    from .navigation_floor import cross_track_floor, depth_floor
    params = NavigationParams(**dict(args.set))
    if params.problems() or args.speed <= 0.0 or not 0.0 <= args.since < args.duration:
        print("error: " + "; ".join(params.problems() or ["--speed must be > 0 and 0 <= --since < "
                                                          "--duration"]), file=sys.stderr)
        return 2
    t, sigma = cross_track_floor(params, args.speed, args.duration)
    late = sigma[t >= args.since]
    print(f"cross-track floor from {args.since:g} to {args.duration:g} s at {args.speed:g} m/s: "
          f"{100 * late.min():.1f}-{100 * late.max():.1f} cm (1 sigma; LBL {params.lbl_noise:g} m "
          f"every {params.lbl_period:g} s)")
    print(f"depth floor: {100 * depth_floor(params):.1f} cm (1 sigma, the pressure cell's bias)")
    return 0


def _cmd_analyse(args):
    from dataclasses import replace
    if args.controller == "pid":
        return _pid_report(args)
    from .analysis import format_report, sliding_mode_report
    from auvdock_smc.parameters import DEFAULT_GAINS
    gains = DEFAULT_GAINS
    for mode, attr, numbers in args.set:
        mg = gains.mode(mode)
        value = numbers if attr == "poles" else numbers[0]
        gains = replace(gains, **{mode: replace(mg, **{attr: value})})
    from auvdock_plant.parameters import COEFFICIENT_SETS, toward_unadjusted
    # the plant FMU's ranges: beyond them the analysis would extrapolate
    if args.plant_set not in COEFFICIENT_SETS:
        print(f"error: --plant-set {args.plant_set}: the plant has sets {sorted(COEFFICIENT_SETS)}",
              file=sys.stderr)
        return 2
    if not 0.0 <= args.unadjusted_fraction <= 1.0:
        print(f"error: --unadjusted-fraction {args.unadjusted_fraction}: must be within [0, 1]",
              file=sys.stderr)
        return 2
    plant = toward_unadjusted(COEFFICIENT_SETS[args.plant_set], args.unadjusted_fraction)
    report = sliding_mode_report(gains, h=args.step, uncertainty=args.uncertainty, plant=plant)
    report["plant"] = {"coefficient_set": args.plant_set, "unadjusted_fraction": args.unadjusted_fraction}
    print(format_report(report))
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(report, indent=2))
        print(f"wrote {args.out}")
    return 0 if report["passed"] else 1


def _cmd_identify(args):
    import math
    import tempfile
    import time
    from auvdock_fmu_base.vehicle_file import VehicleFileError
    from .identification import IdentificationError, TrialSettings, format_vehicle, identify
    from .scenarios import build_all
    parameters = {}
    for name, value in args.set:
        instance, _, var = name.partition(".")
        if instance != "plant":
            print(f"error: --set {name}: identify sets the plant's start values (plant.VAR=VALUE)",
                  file=sys.stderr)
            return 2
        parameters[var] = value
    for flag, value in (("--fin-max", args.fin_max), ("--n-max", args.n_max)):
        if value is not None and not value > 0.0:
            print(f"error: {flag} {value}: must be > 0", file=sys.stderr)
            return 2
    t0 = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory(prefix="auvdock_ident_") as tmp:
            plant = Path(args.plant) if args.plant else build_all(tmp, fmus=["AuvPlant"], scenarios=[])["AuvPlant"]
            vehicle = identify(plant, args.out, parameters=parameters, settings=TrialSettings(seed=args.seed),
                               fin_max=None if args.fin_max is None else math.radians(args.fin_max),
                               n_max=args.n_max,
                               progress=lambda stage: print(f"  {stage} ...", file=sys.stderr, flush=True))
    except (IdentificationError, VehicleFileError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(format_vehicle(vehicle))
    print(f"identified in {time.perf_counter() - t0:.0f} s")
    print(f"wrote {args.out}")
    return 0


def _cmd_paths(args):
    from .planning import planning_report
    rows, files = planning_report(args.out)
    print(f"{'goal (x, y, hdg)':>22} {'SQP [m]':>9} {'Dubins [m]':>10} {'ratio':>7} {'R_min':>6} {'t [s]':>6}")
    for r in rows:
        print(f"{str(tuple(r['goal'])):>22} {r['sqp_length_m']:9.2f} {r['dubins_m']:10.2f} "
              f"{r['ratio']:7.4f} {r['min_radius_m']:6.2f} {r['plan_time_s']:6.2f}")
    for f in files:
        print(f"wrote {f}")
    return 0 if all(r["feasible"] and r["ratio"] >= 1 - 1e-6 for r in rows) else 1


def _cmd_validate(args):
    from fmpy.validation import validate_fmu
    problems = 0
    for fmu in args.fmus:
        found = validate_fmu(fmu)
        problems += len(found)
        print(f"{fmu}: " + ("no problems" if not found else "\n  ".join(["problems:"] + found)))
    return min(problems, 1)


def console():
    """The ``auvdock`` console script and ``python -m auvdock``: :func:`main`, then a hard exit.

    pythonfmu 0.7.0's binary has a destructor (``finalizePythonInterpreter``)
    that reads memory its own C++ exit handler has already freed; valgrind
    shows it, and depending on the heap layout the process aborts with
    "corrupted double-linked list" after all work is done.  Every file is
    closed by then, so the command line skips the exit handlers.
    """
    import os
    rc = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(rc if isinstance(rc, int) else 1)


def main(argv=None):
    """Run the command line; returns the exit code."""
    from .scenarios import SCENARIOS
    ap = argparse.ArgumentParser(prog="auvdock", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="build the FMUs and the scenario SSP archives")
    b.add_argument("--out", default="build", help="output folder (default: build)")
    b.set_defaults(fn=_cmd_build)
    r = sub.add_parser("run", help="run a scenario through the FMUs and write CSV, PNG and summary.json")
    r.add_argument("scenario", choices=sorted(SCENARIOS))
    r.add_argument("--out", default="out", help="output folder (default: out)")
    r.add_argument("--ssp", help="run this SSP instead of building <out>/<scenario>.ssp")
    r.add_argument("--controller", choices=("smc", "pid"), default="smc",
                   help="the autopilot: smc (default) or the PID/ILOS baseline (the scenario's -pid variant)")
    r.add_argument("--step", type=float, default=0.1, help="communication step [s] (default 0.1)")
    r.add_argument("--stop-time", type=float, default=None, help="override the stop time [s]")
    r.add_argument("--coupling", choices=("jacobi", "gauss-seidel"), default="jacobi")
    r.add_argument("--engine", choices=("fmpy", "libcosim"), default="fmpy",
                   help="our fmpy master (default) or DNV's OSP libcosim, on the same SSP")
    r.add_argument("--current", type=float, default=None,
                   help="docking: current speed [m/s] toward -Y and -Z (launcher drifts against it)")
    r.add_argument("--set", metavar="INSTANCE.VAR=VALUE", type=_assignment, action="append",
                   default=[], help="override a parameter or input start value, e.g. "
                                    "plant.delta_r_cmd=0.5236 (SI units, rad)")
    r.set_defaults(fn=_cmd_run)
    c = sub.add_parser("campaign", help="Monte Carlo campaign of a TOML spec (or: campaign rerun DIR INDEX)")
    c.add_argument("target", nargs="+", metavar="SPEC.toml | rerun DIR INDEX")
    c.add_argument("--out", required=True, help="output folder")
    c.add_argument("--runs", type=int, help="number of runs (default: the spec's)")
    c.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    c.add_argument("--dask", action="store_true", help="run on a Dask LocalCluster")
    c.add_argument("--scheduler", help="run on the Dask scheduler at this address (tcp://host:8786)")
    c.add_argument("--seed", type=int, help="seed (default: the spec's)")
    c.add_argument("--build", help="folder of built SSPs to reuse (default: build into OUT/build)")
    c.add_argument("--controller", choices=("smc", "pid", "both"),
                   help="fly every run with the SMC or the PID/ILOS baseline (default: the spec's "
                        "controller input, else smc); both: each, into OUT/smc and OUT/pid, and "
                        "OUT/comparison.md and comparison.png side by side")
    c.add_argument("--navigation", choices=("perfect", "sensors"),
                   help="fly every run on the truth (perfect) or on the Navigation FMU's sensors, "
                        "seeded per run (default: the spec's navigation input, else perfect)")
    c.add_argument("--set", metavar="INSTANCE.VAR=VALUE", type=_assignment, action="append",
                   default=[], help="override a parameter in every run, on top of the spec's "
                                    "[overrides], e.g. plant.coefficient_set=2")
    c.set_defaults(fn=_cmd_campaign)
    x = sub.add_parser("crosscheck", help="write FMI cross-check artefacts (_in.csv, _ref.csv, "
                                          "_ref.opt) for each FMU")
    x.add_argument("--out", default="crosscheck", help="output folder (default: crosscheck)")
    x.set_defaults(fn=_cmd_crosscheck)
    e = sub.add_parser("host-env", help="print the environment a non-Python FMI host needs "
                                        "(LD_PRELOAD, PYTHONHOME, PYTHONPATH) as export lines")
    e.set_defaults(fn=_cmd_host_env)
    a = sub.add_parser("analyse", help="python-control report on the SMC design (exit 1 if a check fails)")
    a.add_argument("--out", help="also write the report as JSON here")
    a.add_argument("--step", type=float, default=0.1, help="control step [s] (default 0.1)")
    a.add_argument("--uncertainty", type=float, default=0.2,
                   help="declared relative uncertainty of each coefficient group (default 0.2)")
    a.add_argument("--set", metavar="MODE.ATTR=VALUE", type=_gain_override, action="append",
                   default=[], help="override a gain, e.g. dive.poles=-0.3,-0.4,-0.5 or roll.lam=3")
    a.add_argument("--plant-set", type=int, default=0,
                   help="the plant's coefficient_set to check the design against (default 0, the "
                        "set the design model was identified on)")
    a.add_argument("--unadjusted-fraction", type=float, default=0.0,
                   help="the plant's unadjusted_fraction (default 0)")
    a.add_argument("--controller", choices=("smc", "pid"), default="smc",
                   help="smc: the sliding-mode design (default); pid: the PID/ILOS baseline's "
                        "constants and stability margins")
    a.set_defaults(fn=_cmd_analyse)
    f = sub.add_parser("floor", help="the best position and depth error the navigation's sensor "
                                     "figures allow on a straight run (no filter beats it)")
    f.add_argument("--set", metavar="FIGURE=VALUE", type=_figure_override, action="append", default=[],
                   help="a Navigation FMU figure, e.g. lbl_noise=0.05")
    f.add_argument("--speed", type=float, default=2.0, help="speed over ground [m/s] (default 2)")
    f.add_argument("--since", type=float, default=40.0, help="report from this time [s] (default 40)")
    f.add_argument("--duration", type=float, default=80.0, help="length of the run [s] (default 80)")
    f.set_defaults(fn=_cmd_floor)
    i = sub.add_parser("identify", help="identify a plant FMU through its interface (envelope trials, "
                                        "a programme, captive tests) and write its vehicle file")
    i.add_argument("--out", required=True,
                   help="vehicle file to write (JSON; the shipped one is fmus/smc_controller/vehicle.json)")
    i.add_argument("--plant", help="the plant FMU to fly, with AuvPlant's variable names "
                                   "(default: build AuvPlant)")
    i.add_argument("--set", metavar="plant.VAR=VALUE", type=_assignment, action="append", default=[],
                   help="a start value the plant is flown with, e.g. plant.coefficient_set=1")
    i.add_argument("--seed", type=int, default=1, help="seed of the trial programme (default 1; "
                                                       "the held-out one is seed 2)")
    i.add_argument("--fin-max", type=float, metavar="DEG",
                   help="the fins' limit [deg], where the FMU's outputs do not show it (replaces "
                        "the identified one)")
    i.add_argument("--n-max", type=float, metavar="RPS",
                   help="the propeller's limit [rps], where the FMU's outputs do not show it")
    i.set_defaults(fn=_cmd_identify)
    pa = sub.add_parser("paths", help="homing-path figures (paper Figs. 3, 4, 13) and SQP vs Dubins")
    pa.add_argument("--out", default="out/paths", help="output folder (default: out/paths)")
    pa.set_defaults(fn=_cmd_paths)
    v = sub.add_parser("validate", help="fmpy validation of FMU files")
    v.add_argument("fmus", nargs="+")
    v.set_defaults(fn=_cmd_validate)
    args = ap.parse_args(argv)
    return args.fn(args)
