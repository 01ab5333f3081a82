"""Wall time and results of an identification (``auvdock identify``) on each test vehicle.

Run:  python bench/bench_identify.py [--vehicles auvplant,fossen-remus100] [--out results.json]

For each vehicle of tests/vehicles (the shipped AuvPlant, Prestero's unadjusted set, the DSTO
file, the 15 deg / one-stern-plane / 25 rps variant, Fossen's REMUS 100) it builds the plant
FMU with the product's build, runs the whole identification (envelope trials, the programme
and its held-out twin, the captive tests, the fit) in this one process, one after the other,
and prints the wall time, R^2 fitted and held out per degree of freedom, the limits found
against the truth, the turning radius and the speed table.  A retarget must take at most
10 minutes on 2 cores; identification is its longest part.
"""
import argparse
import json
import math
from pathlib import Path
import sys
import tempfile
import time

sys.path.insert(0, str(Path(__file__).parents[1] / "tests"))

from vehicles import VEHICLES, build_vehicle_fmus  # noqa: E402

from auvdock.identification import run_identification  # noqa: E402
from auvdock_fmu_base.vehicle_file import vehicle_to_json  # noqa: E402


def measure(name, fmu, parameters):
    """One identification: (wall time [s], the VehicleFile)."""
    t = time.perf_counter()
    run = run_identification(fmu, parameters=parameters)
    return time.perf_counter() - t, run.vehicle


def report(name, seconds, vehicle):
    truth = VEHICLES[name].truth
    deg = 180.0 / math.pi
    fit = "  ".join(f"{d} {f.r2_fitted:.4f}/{f.r2_held_out:.4f}{'' if f.actuated else '*'}"
                    for d, f in vehicle.fit.items())
    fins = [min(-vehicle.limits[a].lower, vehicle.limits[a].upper)
            for a in ("delta_r", "delta_sp", "delta_ss")]
    print(f"{name}: {seconds:.1f} s; {VEHICLES[name].description}")
    star = "*" if not vehicle.roll_authority.present else ""
    print(f"  R^2 fitted/held out ({star}not actuated): {fit}")
    print(f"  fins {min(fins) * deg:.4f} deg (truth {truth.fin_max * deg:g}), propeller "
          f"{vehicle.limits['n'].upper:.4f} rps (truth {truth.n_max:.4g}); roll authority "
          f"{vehicle.roll_authority.present} (truth {truth.roll_authority}); lags "
          f"{vehicle.servo.T_fin:.4f} s / {vehicle.servo.T_prop:.4f} s")
    t = vehicle.turning
    print(f"  turning radius {t.radius:.2f} m at {abs(t.rudder) * deg:.1f} deg, {t.n:.3g} rps, "
          f"{t.u:.2f} m/s; "
          f"programme at {vehicle.identification.excitation:g} excitation")
    print("  speed " + ", ".join(f"{p.n:.3g}:{p.u:.3f}" for p in vehicle.speed_table.points) + " (rps:m/s)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", default=",".join(VEHICLES), help="comma-separated names (default all)")
    ap.add_argument("--out", help="also write the vehicle files and timings here (JSON)")
    args = ap.parse_args()
    names = args.vehicles.split(",")
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        fmus = build_vehicle_fmus(tmp, names)
        kinds = len({str(f) for f, _ in fmus.values()})
        print(f"built {kinds} plant FMUs in {time.perf_counter() - t:.1f} s")
        for name in names:
            seconds, vehicle = measure(name, *fmus[name])
            report(name, seconds, vehicle)
            results[name] = {"wall_time_s": seconds, "vehicle": vehicle_to_json(vehicle)}
    total = sum(r["wall_time_s"] for r in results.values())
    worst_r2 = min(f["r2_held_out"] for r in results.values() for f in r["vehicle"]["fit"].values()
                   if f["actuated"])
    print(f"total {total:.1f} s for {len(results)} identifications, one after the other; "
          f"worst {max(r['wall_time_s'] for r in results.values()):.1f} s; held-out R^2 of the actuated "
          f"DOFs at least {worst_r2:.4f}")
    if args.out:
        Path(args.out).write_text(json.dumps(results, indent=1))
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
