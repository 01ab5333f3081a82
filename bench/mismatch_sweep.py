"""How far the plant can depart from the controller's design model: one coefficient group
of the plant scaled at a time, through the FMUs.

    python bench/mismatch_sweep.py [--build DIR] [--factors 0.5,0.7,...]
                                   [--unadjusted 0.2,0.4,...] [--coefficient-set N]

``--unadjusted`` adds rows along the way to Prestero's unadjusted set (the plant's
``unadjusted_fraction``: his Table 8.2 factors undone to that power); ``--groups ""``
leaves the group rows out.  ``--coefficient-set`` flies every row on that parameter set.

For the lane change: the largest |e_Y|, |e_Z| from 40 s ("settles" if <= 3 cm).  For
the docking and the homing-docking (0.2 m/s current, the truth fed): captured by the
station or not, the attempts, and the nose miss of the capture.  Prints one table.
"""
import argparse
import os
from pathlib import Path
import sys
import tempfile

GROUPS = ("added_mass", "damping", "lift", "thrust")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", help="folder of built SSPs (default: build into a temporary folder)")
    ap.add_argument("--factors", default="0.5,0.7,0.8,1.2,1.4,1.6,2.0")
    ap.add_argument("--groups", default=",".join(GROUPS), help="comma-separated; empty for none")
    ap.add_argument("--unadjusted", default="", help="fractions toward the unadjusted set")
    ap.add_argument("--coefficient-set", type=int, default=0)
    args = ap.parse_args()
    from auvdock.master import SimulationSettings, simulate
    from auvdock.metrics import lane_change_metrics
    from auvdock.scenarios import build_all
    from auvdock.ssp import read_ssp
    build = Path(args.build) if args.build else Path(tempfile.mkdtemp(prefix="sweep_"))
    names = ("lane-change", "docking", "homing-docking")
    if not all((build / f"{n}.ssp").exists() for n in names):
        build_all(build, fmus=["AuvPlant", "SmcController", "Launcher"], scenarios=list(names))
    factors = [float(f) for f in args.factors.split(",")]
    rows = [(g, f, {f"plant.scale_{g}": f}) for g in filter(None, args.groups.split(",")) for f in factors]
    rows += [("toward unadjusted", float(f), {"plant.unadjusted_fraction": float(f)})
             for f in filter(None, args.unadjusted.split(","))]
    print(f"plant coefficient_set {args.coefficient_set}")
    print("| group | factor | lane change max |e_Y|, |e_Z| from 40 s | docking | homing-docking |")
    print("|---|---|---|---|---|")
    for g, f, over in rows:
        over = {**over, "plant.coefficient_set": args.coefficient_set}
        cells = []
        try:
            res = simulate(read_ssp(build / "lane-change.ssp"), SimulationSettings(parameters=over))
            m = lane_change_metrics(res, {"u": 2.0, "Y": 2.0, "Z": 12.0})
            cells.append(f"{m['max_abs_e_Y_after_40s']:.3g} m, {m['max_abs_e_Z_after_40s']:.3g} m")
        except Exception as exc:  # noqa: BLE001 - a failed run is a result here
            cells.append(f"error: {exc.__class__.__name__}")
        for name in ("docking", "homing-docking"):
            try:
                res = simulate(read_ssp(build / f"{name}.ssp"),
                               SimulationSettings(parameters=over, stop_time=200.0,
                                                  stop_when="launcher.captured", stop_delay=1.0))
                if res["launcher.captured"][-1]:
                    cells.append(f"captured ({int(res['launcher.capture_attempts'][-1])}), "
                                 f"{100 * res['launcher.nose_miss'][-1]:.1f} cm")
                else:
                    cells.append(f"not captured ({int(res['launcher.capture_attempts'][-1])} attempts)")
            except Exception as exc:  # noqa: BLE001 - a failed run is a result here
                cells.append(f"error: {exc.__class__.__name__}")
        print(f"| {g} | {f:g} | " + " | ".join(cells) + " |", flush=True)
    sys.stdout.flush()
    os._exit(0)       # pythonfmu's exit-time destructor (see auvdock.cli.console)


if __name__ == "__main__":
    main()
