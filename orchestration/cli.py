# cli.py - the auvdock command line: argparse and dispatch to the library
"""auvdock build | run | campaign | analyse | floor | identify | paths | validate.

Bad input exits 2 with one line naming it (no traceback) before anything is written; a
command that writes results refuses an output folder that is not empty unless --force,
and moves its files in only when it has succeeded.
"""
import argparse
from contextlib import contextmanager
from dataclasses import replace
import json
import math
from pathlib import Path
import shlex
import shutil
import signal
import sys
import threading
from typing import Optional

from .choices import Controller, Navigation
from .exceptions import InputError, unknown_name

CONTROLLERS = tuple(c.value for c in Controller)

__all__ = ["main", "console"]


def _progress(t, t_stop):
    print(f"  t = {t:7.1f} / {t_stop:.1f} s ({100 * t / t_stop:3.0f} %)", file=sys.stderr, flush=True)


@contextmanager
def _interrupts_between_steps():
    """While FMUs run in this process, SIGINT and SIGTERM are noted and raised as KeyboardInterrupt
    by the progress report (about once a second), outside the FMUs' code: raised inside it,
    pythonfmu would turn the interrupt into the FMU's fatal error.  Yields the progress report."""
    noted = []

    def report(t, t_stop):
        if noted:
            raise KeyboardInterrupt
        _progress(t, t_stop)

    if threading.current_thread() is not threading.main_thread():
        yield report
        return
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s, handler in old.items():
        if handler is not signal.SIG_IGN:             # nohup's choice stands
            signal.signal(s, lambda signum, frame: noted.append(signum))
    try:
        yield report
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors on one line (exit status 2)."""

    def error(self, message):
        self.exit(2, f"error: {self.prog}: {message}\n")


def _number(text, kind, test, wanted):
    try:
        value = kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {wanted}") from None
    if not (math.isfinite(value) and test(value)):
        raise argparse.ArgumentTypeError(f"{text!r} is not {wanted}")
    return value


def _at_least_one(text):
    return _number(text, int, lambda v: v >= 1, "an integer >= 1")


def _not_negative_int(text):
    return _number(text, int, lambda v: v >= 0, "an integer >= 0")


def _positive(text):
    return _number(text, float, lambda v: v > 0.0, "a finite number > 0")


def _not_negative(text):
    return _number(text, float, lambda v: v >= 0.0, "a finite number >= 0")


def _finite(text):
    return _number(text, float, lambda v: True, "a finite number")


def _run_count(text):
    from .campaign_spec import MAX_RUNS
    return _number(text, int, lambda v: 1 <= v <= MAX_RUNS, f"an integer from 1 to {MAX_RUNS}")


def _assignment(text):
    """INSTANCE.VAR=VALUE, kept as text: its type is the variable's, known once the FMU is read."""
    from .overrides import split_assignment
    try:
        return split_assignment(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _refuse_nonempty(out, force, option="--out"):
    """Refuse an output folder that holds anything, unless ``force``."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"{option} {out}: is a file, not a folder")
    if not force and out.exists() and any(out.iterdir()):
        raise InputError(f"{option} {out}: not empty; give --force to write over it")


def _cmd_build(args):
    from .scenarios import build_all
    for name, path in build_all(args.out).items():
        print(f"{name}: {path}")
    return 0


def _scenario(args):
    from .scenarios import SCENARIOS
    name, suffix = args.scenario, Controller(args.controller).suffix
    if suffix and not name.endswith(suffix):
        if f"{name}{suffix}" not in SCENARIOS:
            raise InputError(f"--controller {args.controller}: {name} has no such variant")
        name = f"{name}{suffix}"
    return SCENARIOS[name]


def _run_overrides(sc, ssp, args):
    """--set and --current as typed overrides, checked against the SSP's FMUs."""
    from .overrides import resolve_overrides, system_variables
    overrides = dict(args.set)
    if args.current is not None:
        from .scenarios import DOCKING_SCENARIOS, docking_current
        if sc.name not in DOCKING_SCENARIOS:
            raise InputError(f"--current {args.current:g}: applies to the docking scenarios, not {sc.name}")
        try:
            overrides.update(docking_current(args.current, sc.name))
        except (ValueError, ArithmeticError):
            raise InputError(f"--current {args.current:g}: no steady flight along the docking axis in that "
                             f"current") from None
    return resolve_overrides(overrides, {sc.name: system_variables(ssp)})


def _cmd_run(args):
    from .exceptions import CosimError
    from .master import SimulationSettings, simulate, step_count
    from .safe_io import Staging, redirected_tempdir
    from .scenarios import build_all
    from .ssp import apply_overrides, read_ssp, unpack_ssp
    sc = _scenario(args)
    out = Path(args.out)
    _refuse_nonempty(out, args.force)
    if args.ssp and not Path(args.ssp).is_file():
        raise InputError(f"--ssp {args.ssp}: no such file")
    stage = Staging(out)
    try:
        with redirected_tempdir(stage.path / ".tmp") as tmp:
            ssp = Path(args.ssp) if args.ssp else out / f"{sc.name}.ssp"
            if not ssp.exists():
                print(f"building {sc.name}.ssp ...", file=sys.stderr)
                ssp = build_all(stage.path, fmus=sc.fmus, scenarios=[sc.name])[sc.name]
            overrides = _run_overrides(sc, ssp, args)
            system = read_ssp(unpack_ssp(ssp, into=tmp / "ssp"))
            apply_overrides(system, overrides)     # so metrics see the overrides too
            settings = SimulationSettings(step_size=args.step, stop_time=args.stop_time,
                                          coupling=args.coupling, output=stage.path / f"{sc.name}.csv",
                                          parameters=overrides)
            try:
                step_count(system.start_time, system.stop_time if args.stop_time is None else args.stop_time,
                           args.step)
            except ValueError as exc:
                raise InputError(f"--stop-time/--step: {exc}") from None
            print(f"running {sc.name}: {sc.description}", file=sys.stderr)
            try:
                if args.engine == "libcosim":
                    from .libcosim_runner import simulate_libcosim
                    res = simulate_libcosim(ssp, settings)
                elif args.engine == "ecos":
                    from .ecos_runner import simulate_ecos
                    res = simulate_ecos(ssp, settings)
                else:
                    with _interrupts_between_steps() as report:
                        res = simulate(system, replace(settings, progress=report))
            except CosimError as exc:
                kept = _keep_failed(stage, settings.output, out)
                print(f"error: {exc} (results up to the failure are in {kept}; {out} is unchanged)",
                      file=sys.stderr)
                return 2
            summary = sc.metrics(res, system) if sc.metrics else {}
            (stage.path / "summary.json").write_text(json.dumps(summary, indent=2))
            figures = sc.figures(res, stage.path, system) if sc.figures else []
        shutil.rmtree(stage.path / ".tmp", ignore_errors=True)
        shutil.rmtree(out / "failed", ignore_errors=True)      # superseded by this good run
        written = {p.name for p in [settings.output, stage.path / "summary.json", *map(Path, figures)]}
        stage.commit()
    finally:
        stage.discard()
    print(json.dumps(summary, indent=2))
    for name in sorted(written):
        print(f"wrote {out / name}")
    return 0


def _keep_failed(stage, csv, out):
    """Move a failed run's CSV into OUT/failed/, beside (never over) the results in OUT."""
    import os
    failed = out / "failed"
    failed.mkdir(parents=True, exist_ok=True)
    target = failed / Path(csv).name
    if Path(csv).exists():
        os.replace(csv, target)
    return target


def _system_ssps(system, args, folder):
    """The SSPs a campaign system needs: from --build if they are all there, else built into
    --build or FOLDER/build."""
    from .scenarios import CAMPAIGN_SYSTEMS, SCENARIOS, build_all
    names = CAMPAIGN_SYSTEMS[system].ssps
    build = Path(args.build) if args.build else Path(folder) / "build"
    if args.build and all((build / f"{n}.ssp").exists() for n in names):
        return {n: build / f"{n}.ssp" for n in names}
    fmus = sorted({f for n in names for f in SCENARIOS[n].fmus})
    print(f"building {', '.join(names)} into {build} ...", file=sys.stderr)
    built = build_all(build, fmus=fmus, scenarios=list(names))
    return {n: built[n] for n in names}


def _spec_of(args, target):
    """The spec at ``target`` with --navigation and a single --controller applied."""
    from .campaign import load_spec, with_controller, with_navigation
    spec = load_spec(target)
    if args.navigation:
        spec = with_navigation(spec, args.navigation)
    if args.controller in CONTROLLERS:
        spec = with_controller(spec, args.controller)
    return spec


def _with_sets(spec, ssps, args):
    """The spec with --set, each typed by its variable in every system the runs can use (the spec's
    own [overrides] checked there too, before anything runs)."""
    from .campaign import campaign_variables, with_overrides
    from .overrides import resolve_overrides
    if not (args.set or spec.overrides):
        return spec
    variables = campaign_variables(spec, ssps)
    resolve_overrides(spec.overrides, variables)
    return with_overrides(spec, resolve_overrides(dict(args.set), variables))


def _report(out, rows):
    summary = json.loads((Path(out) / "summary.json").read_text())
    for name, r in summary["rates"].items():
        lo, hi = r["wilson95"]
        print(f"{name:>28}: {r['count']:5d}/{len(rows)} = {100 * r['rate']:5.1f} % "
              f"(95 % {100 * lo:.1f}-{100 * hi:.1f} %)")
    for f in ("runs.parquet", "summary.json", "failures.csv", "envelope.png"):
        print(f"wrote {Path(out) / f}")


def _campaign_run(spec, out, ssps, args, resume=False):
    """run_campaign; the exit status: 0, or 130 after an interrupt and 1 after the loss of every
    worker, each told in one line (the rows done are kept, and --resume finishes the campaign)."""
    from .campaign import NoWorkersError, run_campaign
    try:
        rows = run_campaign(spec, out, ssps, runs=args.runs, workers=args.workers, scheduler=args.scheduler,
                            seed=args.seed, resume=resume, force=args.force)
    except (KeyboardInterrupt, NoWorkersError) as exc:
        try:
            counts = json.loads((Path(out) / "summary.json").read_text()).get("counts", {})
        except (OSError, ValueError):
            counts = {}
        why = "interrupted" if isinstance(exc, KeyboardInterrupt) else f"error: {exc}"
        print(f"{why}: {counts.get('done', 0)} of {counts.get('requested', '?')} runs kept in {out}; "
              f"finish with: auvdock campaign --resume {out}", file=sys.stderr)
        return 130 if isinstance(exc, KeyboardInterrupt) else 1
    _report(out, rows)
    return 0


def _cmd_campaign(args):
    if args.target[:1] == ["rerun"]:
        return _campaign_rerun(args)
    if args.resume:
        return _campaign_resume(args)
    if len(args.target) != 1:
        raise InputError("campaign: give one SPEC.toml (or --resume DIR, or rerun DIR INDEX --out D)")
    if not args.out:
        raise InputError("campaign: --out DIR is needed (the campaign's folder)")
    out = Path(args.out)
    spec = _spec_of(args, args.target[0])
    _refuse_nonempty(out, args.force)
    existed = out.exists()
    had_build = (out / "build").exists()
    try:
        ssps = _system_ssps(spec.system, args, out)
        if args.controller == "both":
            return _campaign_both(spec, ssps, args)
        spec = _with_sets(spec, ssps, args)
    except InputError:
        # leave the folder as it was: what the check needed built goes again
        if not existed:
            shutil.rmtree(out, ignore_errors=True)
        elif not had_build and not args.build:
            shutil.rmtree(out / "build", ignore_errors=True)
        raise
    return _campaign_run(spec, out, ssps, args)


def _campaign_both(spec, ssps, args):
    """The campaign flown by each autopilot into OUT/smc and OUT/pid, then compared side by side."""
    from .campaign import compare_campaigns, with_controller
    out = Path(args.out)
    specs = {ctrl: _with_sets(with_controller(spec, ctrl), ssps, args) for ctrl in CONTROLLERS}
    for ctrl, s in specs.items():
        status = _campaign_run(s, out / ctrl, ssps, args)
        if status:
            return status
    for path in compare_campaigns({ctrl: out / ctrl for ctrl in specs}, out):
        print(f"wrote {path}")
    return 0


def _campaign_resume(args):
    from .campaign import SPEC_COPY, load_spec, read_manifest
    from .campaign_spec import canonical_form, spec_differences, spec_digest
    folder = Path(args.resume)
    if args.out and Path(args.out).resolve() != folder.resolve():
        raise InputError(f"--out {args.out} and --resume {folder}: name the same folder, or only --resume")
    if len(args.target) > 1:
        raise InputError("campaign --resume DIR: give at most the SPEC.toml the campaign was started with")
    if not args.target and (args.set or args.navigation or args.controller):
        raise InputError("campaign --resume DIR: runs the stored spec; give the SPEC.toml too to repeat "
                         "--set, --navigation or --controller")
    if args.controller == "both":
        raise InputError("campaign --resume: resume OUT/smc and OUT/pid one at a time")
    manifest = read_manifest(folder)
    spec = load_spec(folder / SPEC_COPY)
    stored = manifest.get("ssps", {})
    if not args.build and stored and all(Path(p).exists() for p in stored.values()):
        ssps = {k: Path(p) for k, p in stored.items()}
    else:
        ssps = _system_ssps(spec.system, args, folder)
    if args.target:
        given = _with_sets(_spec_of(args, args.target[0]), ssps, args)
        if spec_digest(given) != spec_digest(spec):
            diff = spec_differences(canonical_form(spec), canonical_form(given)) or ["its canonical form"]
            raise InputError(f"{args.target[0]}: differs from the spec of the campaign in {folder} "
                             f"({'; '.join(diff)})")
    return _campaign_run(spec, folder, ssps, args, resume=True)


def _campaign_rerun(args):
    from .campaign import rerun, stored_runs, stored_ssps
    from .safe_io import Staging
    if len(args.target) != 3:
        raise InputError("campaign rerun: give DIR INDEX (and --out D)")
    folder, text = Path(args.target[1]), args.target[2]
    if not folder.is_dir():
        raise InputError(f"campaign rerun {folder}: no such campaign folder")
    try:
        index = int(text)
    except ValueError:
        raise InputError(f"campaign rerun INDEX {text!r}: not an integer") from None
    system, ssps = stored_ssps(folder)
    try:
        count, _ = stored_runs(folder)
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"campaign rerun {folder}: no readable record of its runs ({exc})") from None
    if not 0 <= index < count:
        raise InputError(f"campaign rerun INDEX {index}: {folder} has no such run "
                         f"({count} runs, 0..{count - 1})")
    if not args.out:
        raise InputError("campaign rerun: --out D is needed (the run's CSV and figures)")
    out = Path(args.out)
    _refuse_nonempty(out, args.force)
    # a shipped or copied campaign has lost its /tmp build: rebuild (or take --build)
    if args.build or ssps is None:
        ssps = _system_ssps(system, args, out)
    stage = Staging(out)
    try:
        row, stored = rerun(folder, index, stage.path, ssps=ssps)
        row["figures"] = [str(out / Path(p).name) for p in row.get("figures", [])]   # where they are moved
        (stage.path / "row.json").write_text(json.dumps(row, indent=2, default=str))
        stage.commit()
    finally:
        stage.discard()
    same = stored is not None and all(
        row.get(k) == stored.get(k) or _both_nan(row.get(k), stored.get(k))
        for k in stored if k not in ("wall_time_s", "figures"))
    print(json.dumps(row, indent=2, default=str))
    if stored is None:
        print(f"wrote {out}; {folder} keeps no row of run {index} to compare it with", file=sys.stderr)
        return 0
    print(f"wrote {out}; the row {'reproduces' if same else 'DIFFERS FROM'} the stored one", file=sys.stderr)
    return 0 if same else 1


def _both_nan(a, b):
    return isinstance(a, float) and isinstance(b, float) and a != a and b != b


def _cmd_crosscheck(args):
    import tempfile

    from .crosscheck import write_crosscheck
    from .scenarios import FMUS, build_all
    with tempfile.TemporaryDirectory(prefix="auvdock_xc_") as tmp:
        fmus = build_all(tmp, fmus=list(FMUS), scenarios=[])
        for folder in write_crosscheck(fmus, args.out).values():
            print(f"wrote {folder}")
    return 0


def _cmd_host_env(args):
    from .host_env import python_host_env
    try:
        env = python_host_env()
    except RuntimeError as exc:
        raise InputError(str(exc)) from None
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
    if not all(math.isfinite(v) for v in numbers):
        raise argparse.ArgumentTypeError(f"{value!r}: every number must be finite")
    return mode, attr, numbers


def _with_gains(gains, assignments):
    """``gains`` with the --set MODE.ATTR=VALUE of analyse applied; InputError names a bad one."""
    from dataclasses import fields, replace

    from auvdock_smc.parameters import ModeGains
    modes = [f.name for f in fields(gains) if isinstance(getattr(gains, f.name), ModeGains)]
    attrs = [f.name for f in fields(ModeGains) if f.name != "integral"]
    for mode, attr, numbers in assignments:
        if mode not in modes:
            raise unknown_name(f"--set {mode}.{attr}: the SMC has no mode", mode, modes)
        if attr not in attrs:
            raise unknown_name(f"--set {mode}.{attr}: a mode has no gain", attr, attrs)
        mg = gains.mode(mode)
        if attr == "poles" and len(numbers) != len(mg.poles):
            raise InputError(f"--set {mode}.poles: takes {len(mg.poles)} poles, got {len(numbers)}")
        if attr != "poles" and len(numbers) != 1:
            raise InputError(f"--set {mode}.{attr}: takes one number, got {len(numbers)}")
        gains = replace(gains, **{mode: replace(mg, **{attr: numbers if attr == "poles" else numbers[0]})})
    return gains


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
        raise InputError("; ".join(params.problems()
                                   or ["--speed must be > 0 and 0 <= --since < --duration"]))
    t, sigma = cross_track_floor(params, args.speed, args.duration)
    late = sigma[t >= args.since]
    print(f"cross-track floor from {args.since:g} to {args.duration:g} s at {args.speed:g} m/s: "
          f"{100 * late.min():.1f}-{100 * late.max():.1f} cm (1 sigma; LBL {params.lbl_noise:g} m "
          f"every {params.lbl_period:g} s)")
    print(f"depth floor: {100 * depth_floor(params):.1f} cm (1 sigma, the pressure cell's bias)")
    return 0


def _cmd_analyse(args):
    if args.controller == Controller.PID:
        return _pid_report(args)
    from auvdock_smc.parameters import DEFAULT_GAINS

    from .analysis import format_report, sliding_mode_report
    gains = _with_gains(DEFAULT_GAINS, args.set)
    from auvdock_plant.parameters import COEFFICIENT_SETS, toward_unadjusted
    # the plant FMU's ranges: beyond them the analysis would extrapolate
    if args.plant_set not in COEFFICIENT_SETS:
        raise InputError(f"--plant-set {args.plant_set}: the plant has sets {sorted(COEFFICIENT_SETS)}")
    if not 0.0 <= args.unadjusted_fraction <= 1.0:
        raise InputError(f"--unadjusted-fraction {args.unadjusted_fraction}: must be within [0, 1]")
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
            plant = (Path(args.plant) if args.plant
                     else build_all(tmp, fmus=["AuvPlant"], scenarios=[])["AuvPlant"])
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
    print(f"{'goal (x, y, hdg)':>22} {'SQP [m]':>9} {'Dubins [m]':>10} {'ratio':>7} {'R_min':>6} "
          f"{'t [s]':>6}")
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
        if not Path(fmu).is_file():
            raise InputError(f"validate {fmu}: no such file")
        try:
            found = validate_fmu(fmu)
        except Exception as exc:  # noqa: BLE001 - fmpy raises many types for a damaged archive
            raise InputError(f"validate {fmu}: not a readable FMU ({type(exc).__name__}: {exc})") from None
        problems += len(found)
        print(f"{fmu}: " + ("no problems" if not found else "\n  ".join(["problems:"] + found)))
    return min(problems, 1)


def _cmd_docs(args):
    import tempfile

    from .markdown_blocks import stale_pages, write_pages
    root = Path(args.root)
    pages = {}
    try:
        if args.only in (None, "results"):
            from .results_docs import results_pages
            pages.update(results_pages(root))
        if args.only in (None, "interfaces"):
            from .interface_docs import interface_pages
            from .scenarios import FMUS, build_all
            with tempfile.TemporaryDirectory(prefix="auvdock_docs_") as tmp:
                build = Path(args.build) if args.build else None
                fmus = ({n: build / f"{n}.fmu" for n in FMUS} if build
                        else build_all(tmp, fmus=list(FMUS), scenarios=[]))
                missing = [str(p) for p in fmus.values() if not Path(p).exists()]
                if missing:
                    raise ValueError(f"--build {args.build}: no {', '.join(missing)}")
                pages.update(interface_pages(fmus, root / "docs"))
    except ValueError as exc:
        raise InputError(str(exc)) from None
    if args.check:
        stale = stale_pages(pages)
        for p in stale:
            print(f"stale: {p}")
        return 1 if stale else 0
    for p in write_pages(pages):
        print(f"wrote {p}")
    return 0



def _interrupt(signum, frame):
    raise KeyboardInterrupt


def console() -> None:
    """The ``auvdock`` console script and ``python -m auvdock``: :func:`main`, with SIGTERM taken
    as an interrupt (a campaign then keeps its rows, as on Ctrl-C)."""
    signal.signal(signal.SIGTERM, _interrupt)
    sys.exit(main())


def _parser():
    from .scenarios import SCENARIOS
    ap = _Parser(prog="auvdock", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="build the FMUs and the scenario SSP archives")
    b.add_argument("--out", default="build", help="output folder (default: build)")
    b.set_defaults(fn=_cmd_build)
    r = sub.add_parser("run", help="run a scenario through the FMUs and write CSV, PNG and summary.json")
    r.add_argument("scenario", choices=sorted(SCENARIOS))
    r.add_argument("--out", default="out", help="output folder (default: out); must be empty unless --force")
    r.add_argument("--force", action="store_true",
                   help="write into a folder that is not empty (its files of the same name are replaced)")
    r.add_argument("--ssp", help="run this SSP instead of building <out>/<scenario>.ssp")
    r.add_argument("--controller", choices=CONTROLLERS, default=Controller.SMC.value,
                   help="the autopilot: smc (default) or the PID/ILOS baseline (the scenario's -pid variant)")
    r.add_argument("--step", type=_positive, default=0.1, help="communication step [s] (default 0.1)")
    r.add_argument("--stop-time", type=_positive, default=None, help="override the stop time [s]")
    r.add_argument("--coupling", choices=("jacobi", "gauss-seidel"), default="jacobi")
    r.add_argument("--engine", choices=("fmpy", "libcosim", "ecos"), default="fmpy",
                   help="our fmpy master (default), DNV's OSP libcosim or NTNU's ecos, on the same SSP")
    r.add_argument("--current", type=_finite, default=None,
                   help="docking: current speed [m/s] toward -Y and -Z (launcher drifts against it)")
    r.add_argument("--set", metavar="INSTANCE.VAR=VALUE", type=_assignment, action="append",
                   default=[], help="override a parameter or input start value, of its declared type, "
                                    "e.g. plant.delta_r_cmd=0.5236 (SI units, rad) or "
                                    "controller.follow_flow=false")
    r.set_defaults(fn=_cmd_run)
    c = sub.add_parser("campaign", help="Monte Carlo campaign of a TOML spec (or: campaign --resume DIR, "
                                        "campaign rerun DIR INDEX)")
    c.add_argument("target", nargs="*", metavar="SPEC.toml | rerun DIR INDEX")
    c.add_argument("--out", help="output folder; must be empty unless --force")
    c.add_argument("--resume", metavar="DIR",
                   help="finish the campaign in DIR from the rows it has (refused if its spec or built "
                        "systems changed)")
    c.add_argument("--force", action="store_true", help="replace the campaign (or files) in --out")
    c.add_argument("--runs", type=_run_count, help="number of runs, 1 to 10^6 (default: the spec's)")
    c.add_argument("--workers", type=_at_least_one, default=2, help="worker processes, >= 1 (default 2)")
    c.add_argument("--dask", action="store_true",
                   help="accepted for older command lines: every campaign runs on a Dask LocalCluster")
    c.add_argument("--scheduler", help="run on the Dask scheduler at this address (tcp://host:8786)")
    c.add_argument("--seed", type=_not_negative_int, help="seed, >= 0 (default: the spec's)")
    c.add_argument("--build", help="folder of built SSPs to reuse (default: build into OUT/build)")
    c.add_argument("--controller", choices=CONTROLLERS + ("both",),
                   help="fly every run with the SMC or the PID/ILOS baseline (default: the spec's "
                        "controller input, else smc); both: each, into OUT/smc and OUT/pid, and "
                        "OUT/comparison.md and comparison.png side by side")
    c.add_argument("--navigation", choices=tuple(m.value for m in Navigation),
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
    a.add_argument("--step", type=_positive, default=0.1, help="control step [s] (default 0.1)")
    a.add_argument("--uncertainty", type=_not_negative, default=0.2,
                   help="declared relative uncertainty of each coefficient group (default 0.2)")
    a.add_argument("--set", metavar="MODE.ATTR=VALUE", type=_gain_override, action="append",
                   default=[], help="override a gain, e.g. dive.poles=-0.3,-0.4,-0.5 or roll.lam=3")
    a.add_argument("--plant-set", type=int, default=0,
                   help="the plant's coefficient_set to check the design against (default 0, the "
                        "set the design model was identified on)")
    a.add_argument("--unadjusted-fraction", type=_finite, default=0.0,
                   help="the plant's unadjusted_fraction (default 0)")
    a.add_argument("--controller", choices=CONTROLLERS, default=Controller.SMC.value,
                   help="smc: the sliding-mode design (default); pid: the PID/ILOS baseline's "
                        "constants and stability margins")
    a.set_defaults(fn=_cmd_analyse)
    f = sub.add_parser("floor", help="the best position and depth error the navigation's sensor "
                                     "figures allow on a straight run (no filter beats it)")
    f.add_argument("--set", metavar="FIGURE=VALUE", type=_figure_override, action="append", default=[],
                   help="a Navigation FMU figure, e.g. lbl_noise=0.05")
    f.add_argument("--speed", type=_finite, default=2.0, help="speed over ground [m/s] (default 2)")
    f.add_argument("--since", type=_finite, default=40.0, help="report from this time [s] (default 40)")
    f.add_argument("--duration", type=_finite, default=80.0, help="length of the run [s] (default 80)")
    f.set_defaults(fn=_cmd_floor)
    i = sub.add_parser("identify", help="identify a plant FMU through its interface (envelope trials, "
                                        "a programme, captive tests) and write its vehicle file")
    i.add_argument("--out", required=True,
                   help="vehicle file to write (JSON; the shipped one is fmus/smc_controller/vehicle.json)")
    i.add_argument("--plant", help="the plant FMU to fly, with AuvPlant's variable names "
                                   "(default: build AuvPlant)")
    i.add_argument("--set", metavar="plant.VAR=VALUE", type=_assignment, action="append", default=[],
                   help="a start value the plant is flown with, e.g. plant.coefficient_set=1")
    i.add_argument("--seed", type=_not_negative_int, default=1,
                   help="seed of the trial programme (default 1; the held-out one is seed 2)")
    i.add_argument("--fin-max", type=_positive, metavar="DEG",
                   help="the fins' limit [deg], where the FMU's outputs do not show it (replaces "
                        "the identified one)")
    i.add_argument("--n-max", type=_positive, metavar="RPS",
                   help="the propeller's limit [rps], where the FMU's outputs do not show it")
    i.set_defaults(fn=_cmd_identify)
    pa = sub.add_parser("paths", help="homing-path figures (paper Figs. 3, 4, 13) and SQP vs Dubins")
    pa.add_argument("--out", default="out/paths", help="output folder (default: out/paths)")
    pa.set_defaults(fn=_cmd_paths)
    v = sub.add_parser("validate", help="fmpy validation of FMU files")
    v.add_argument("fmus", nargs="+")
    v.set_defaults(fn=_cmd_validate)
    d = sub.add_parser("docs", help="regenerate the generated tables of the docs: the FMU pages' "
                                    "interfaces (from the built FMUs) and the results (from "
                                    "docs/campaigns/*/summary.json)")
    d.add_argument("--root", default=".", help="the repository root (default: the current folder)")
    d.add_argument("--build", help="folder of built FMUs to read (default: build them)")
    d.add_argument("--only", choices=("interfaces", "results"), help="regenerate only these pages")
    d.add_argument("--check", action="store_true", help="write nothing; exit 1 if a page is stale")
    d.set_defaults(fn=_cmd_docs)
    return ap


def main(argv: Optional[list] = None) -> int:
    """Run the command line; returns the exit code (2 for bad input, with one line on stderr)."""
    from .exceptions import SspError
    args = _parser().parse_args(argv)
    try:
        return args.fn(args)
    except (InputError, SspError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
