# crosscheck.py - FMI cross-check artefacts (<Model>_in.csv, _ref.csv, _ref.opt) for our FMUs
"""Reference runs of each FMU with its default parameters, in the layout of the
FMI cross-check repository (``fmi-cross-check``): an input table, the
reference outputs, and the options they were made with.  Another importer
re-simulates ``_in.csv`` with the ``_ref.opt`` settings and compares its
outputs with ``_ref.csv``.

Made by :func:`write_crosscheck` (``auvdock crosscheck``) through fmpy's
``simulate_fmu``; re-checked by :func:`rerun_crosscheck`.
"""
import csv
from pathlib import Path

from fmpy import read_model_description, simulate_fmu
import numpy as np

from .safe_io import PathLike

__all__ = ["CROSSCHECK_INPUTS", "write_crosscheck", "rerun_crosscheck"]

STOP_TIME, STEP = 30.0, 0.1


def _plant_inputs(t):
    # 15 rps from rest, then a 10 deg rudder step at 10 s: speed-up and a turn
    return {"n_cmd": np.full_like(t, 15.0), "delta_r_cmd": np.where(t >= 10.0, np.radians(10.0), 0.0)}


def _controller_inputs(t):
    # a vehicle gliding north at 2 m/s, 1 m to port of the line and 0.5 m above it:
    # the SMC (mode 0) commands a correction; one open-loop input history
    return {"u": np.full_like(t, 2.0), "X": 2.0 * t, "Y": np.full_like(t, -1.0),
            "Z": np.full_like(t, 9.5), "u_ref": np.full_like(t, 2.0), "Z_ref": np.full_like(t, 10.0)}


def _launcher_inputs(t):
    # a vehicle running level at 2 m/s north through the docking point, 5 cm to starboard:
    # the station judges its entry into the heaving cage (captured near t = 14.7 s)
    zero = np.zeros_like(t)
    return {"X": -30.0 + 2.0 * t, "Y": np.full_like(t, 0.05), "Z": np.full_like(t, 10.0),
            "phi": zero, "theta": zero, "psi": zero, "u": np.full_like(t, 2.0), "v": zero,
            "w": zero, "p": zero, "q": zero, "r": zero}


CROSSCHECK_INPUTS = {"AuvPlant": _plant_inputs, "SmcController": _controller_inputs,
                     "Launcher": _launcher_inputs}


def _write_table(path, names, columns):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for row in zip(*columns):
            w.writerow([repr(float(v)) for v in row])


def _read_table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names, data = rows[0], np.array(rows[1:], dtype=float)
    return names, data


def _simulate(fmu, in_names, in_data, stop_time, step):
    md = read_model_description(str(fmu))
    signals = np.array([tuple(r) for r in in_data], dtype=[(n, float) for n in in_names])
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    res = simulate_fmu(str(fmu), start_time=0.0, stop_time=stop_time, output_interval=step,
                       input=signals, output=outputs)
    return ["time"] + outputs, np.column_stack([res[n] for n in ["time"] + outputs]).astype(float)


def write_crosscheck(fmus: dict, out_dir: PathLike, stop_time: float = STOP_TIME,
                     step: float = STEP) -> dict:
    """Write ``out_dir/<Model>/<Model>_{in.csv,ref.csv,ref.opt}`` for each FMU in ``fmus``.

    Parameters
    ----------
    fmus : dict
        Model name -> FMU path (names as in :data:`CROSSCHECK_INPUTS`).

    Returns
    -------
    dict
        Model name -> its folder.
    """
    out = {}
    t = np.round(np.arange(0.0, stop_time + step / 2, step), 12)
    for name, inputs in CROSSCHECK_INPUTS.items():
        folder = Path(out_dir) / name
        folder.mkdir(parents=True, exist_ok=True)
        signals = inputs(t)
        in_names = ["time"] + list(signals)
        in_data = np.column_stack([t] + [signals[k] for k in signals])
        _write_table(folder / f"{name}_in.csv", in_names, in_data.T)
        names, data = _simulate(fmus[name], in_names, in_data, stop_time, step)
        _write_table(folder / f"{name}_ref.csv", names, data.T)
        (folder / f"{name}_ref.opt").write_text(
            f"StartTime, 0.0\nStopTime, {stop_time!r}\nStepSize, {step!r}\nRelTol, 1e-06\n")
        out[name] = folder
    return out


def rerun_crosscheck(fmu: PathLike, folder: PathLike) -> tuple[list, np.ndarray, np.ndarray]:
    """Re-simulate ``folder``'s ``_in.csv`` with its ``_ref.opt``; (names, reference, new result)."""
    folder = Path(folder)
    name = folder.name
    opt = dict(line.split(",", 1) for line in (folder / f"{name}_ref.opt").read_text().splitlines()
               if "," in line)
    in_names, in_data = _read_table(folder / f"{name}_in.csv")
    ref_names, ref = _read_table(folder / f"{name}_ref.csv")
    names, new = _simulate(fmu, in_names, in_data, float(opt["StopTime"]), float(opt["StepSize"]))
    if names != ref_names:
        raise ValueError(f"{name}: outputs {names} differ from the reference's {ref_names}")
    return names, ref, new
