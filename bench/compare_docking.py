"""Docking outcomes, today's code against a baseline revision, on conditions neither was tuned on.

Run:  python bench/compare_docking.py [--baseline REF] [--phases 8]

The ``docking`` scenario through the three FMUs at 0.1 and 0.2 m/s of
current, the launcher's heave phase varied over ``--phases`` values (the
scenario's start is made for phase 0), and ``homing-docking`` at both
currents.  For each run: captured (the launcher's judgement; for a revision
whose launcher has no judge, its controller's claim is shown), the time, the attempts, and the nose's
offset from the docking axis computed from the plant's own pose (not the
controller's claim).  Each revision runs in its own subprocess: two builds of
our FMUs cannot share one process, and that subprocess imports none of our
FMU packages itself (an FMU would then find the host's copy in sys.modules).
"""
import argparse
import json
import math
import os
import sys
import tempfile

from baseline import BASELINE_REF, build_revision, exit_now, run_json
import numpy as np

from auvdock_fmu_base.vehicle import NOSE_OFFSET

NOSE = NOSE_OFFSET  # nose ahead of the CB [m], as the guidance and the station take it


def _nose_offset(res):
    """Nose distance from the docking axis when it crosses the docking point's plane [m], or nan."""
    psi, th = res["plant.psi"], res["plant.theta"]
    body_x = np.c_[np.cos(psi) * np.cos(th), np.sin(psi) * np.cos(th), -np.sin(th)]
    nose = np.c_[res["plant.X"], res["plant.Y"], res["plant.Z"]] + NOSE * body_x
    L = np.c_[res["launcher.launcher_X"], res["launcher.launcher_Y"], res["launcher.launcher_Z"]]
    ax = np.c_[np.cos(res["launcher.launcher_psi"]), np.sin(res["launcher.launcher_psi"]),
               np.zeros(len(psi))]
    rel = nose - L
    along = np.einsum("ij,ij->i", rel, ax)
    k = np.flatnonzero((along[:-1] < 0) & (along[1:] >= 0))
    if not k.size:
        return math.nan
    k = int(k[0]) + 1
    return float(np.linalg.norm(rel[k] - along[k] * ax[k]))


def cases(phases):
    """{case: (scenario, stop time [s], parameter overrides)}."""
    from auvdock.scenarios import docking_current
    out = {}
    for current in (0.1, 0.2):
        for k in range(phases):
            phase = 2 * math.pi * k / phases
            out[f"docking c={current} phase={math.degrees(phase):.0f}"] = (
                "docking", 40.0, dict(docking_current(current, "docking"), **{"launcher.heave_phase": phase}))
        out[f"homing-docking c={current}"] = ("homing-docking", 150.0,
                                              docking_current(current, "homing-docking"))
    return out


def run_cases(ssps, todo):
    """All cases in this process: {case: outcome}."""
    from auvdock.master import SimulationSettings, simulate
    from auvdock.metrics import docking_metrics
    from auvdock.ssp import read_ssp
    out = {}
    for case, (scenario, stop, over) in todo.items():
        res = simulate(read_ssp(ssps[scenario]), SimulationSettings(stop_time=stop, parameters=over))
        m = docking_metrics(res)
        # the station's judgement where the revision has one, else the controller's claim
        out[case] = {"docked": m.get("captured", m.get("docked")),
                     "t": m.get("t_captured_s", m.get("t_docked_s")), "attempts": m["docking_attempts"],
                     "first_nose_offset_m": _nose_offset(res)}
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE_REF)
    ap.add_argument("--phases", type=int, default=8)
    ap.add_argument("--run", nargs=3, metavar=("DOCKING_SSP", "HOMING_SSP", "CASES"),
                    help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.run:
        print(json.dumps(run_cases({"docking": args.run[0], "homing-docking": args.run[1]},
                                   json.loads(args.run[2]))))
        exit_now()
    from auvdock.scenarios import build_all
    names = ["docking", "homing-docking"]
    with tempfile.TemporaryDirectory(prefix="cmp_dock_") as tmp:
        builds = {"now": build_all(os.path.join(tmp, "now"), scenarios=names),
                  "base": build_revision(args.baseline, tmp, names)}
        todo = json.dumps(cases(args.phases))
        results = {v: run_json([sys.executable, __file__, "--run", str(b["docking"]),
                                str(b["homing-docking"]), todo])
                   for v, b in builds.items()}
    base = f"base ({args.baseline})"
    print(f"{'case':>32} | {'now: docked, t, attempts, nose at entry':>40} | {base:>40}")
    for case in results["now"]:
        cells = []
        for v in ("now", "base"):
            r = results[v][case]
            cells.append(f"{'yes' if r['docked'] else 'no':>4} {r['t'] or float('nan'):6.1f} s "
                         f"{r['attempts']:2d} {100 * r['first_nose_offset_m']:7.1f} cm")
        print(f"{case:>32} | {cells[0]:>40} | {cells[1]:>40}")
    for v in ("now", "base"):
        rs = list(results[v].values())
        within = sum(r["attempts"] == 1 and r["first_nose_offset_m"] <= 0.05 for r in rs)
        print(f"{v}: {sum(r['docked'] for r in rs)}/{len(rs)} docked (the launcher's judgement where "
              f"the revision has one, else the controller's claim); "
              f"{within}/{len(rs)} with the nose within 5 cm of the axis at the first entry")
    exit_now()


if __name__ == "__main__":
    main()
