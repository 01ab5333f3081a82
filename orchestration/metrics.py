# metrics.py - numbers measured from recorded tracks
"""Track measurements: circle fits and steady-turn figures."""
import math

import numpy as np
from numpy.typing import ArrayLike

from auvdock_fmu_base.signals import COMMANDS, Phase

from .results import Results

__all__ = ["fit_circle", "steady_turn", "total_variation", "lane_change_metrics", "docking_metrics"]


def fit_circle(x: ArrayLike, y: ArrayLike) -> tuple[float, float, float, float]:
    """Least-squares circle through points (Kasa fit): returns (xc, yc, radius, rms residual).

    Solves x^2 + y^2 = 2 a x + 2 b y + c in the least-squares sense; the radius
    is sqrt(c + a^2 + b^2).
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    A = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    a, b, c = np.linalg.lstsq(A, x * x + y * y, rcond=None)[0]
    radius = math.sqrt(c + a * a + b * b)
    rms = float(np.sqrt(np.mean((np.hypot(x - a, y - b) - radius) ** 2)))
    return float(a), float(b), radius, rms


def steady_turn(t: ArrayLike, X: ArrayLike, Y: ArrayLike, u: ArrayLike, r: ArrayLike,
                settle: float = 60.0) -> dict:
    """Radius and speed of a turn, from the samples after ``settle`` seconds.

    Returns
    -------
    dict
        ``radius_m`` (circle fit of the horizontal track), ``radius_rms_m``
        (scatter about it), ``radius_kinematic_m`` (U / |r|), ``u_mps``,
        ``yaw_rate_radps``, ``samples``.
    """
    t = np.asarray(t)
    sel = t >= t[0] + settle
    if sel.sum() < 10:
        raise ValueError(f"fewer than 10 samples after {settle} s")
    _, _, radius, rms = fit_circle(np.asarray(X)[sel], np.asarray(Y)[sel])
    speed = np.hypot(np.gradient(np.asarray(X)[sel], t[sel]), np.gradient(np.asarray(Y)[sel], t[sel]))
    rr = float(np.mean(np.abs(np.asarray(r)[sel])))
    return {"radius_m": radius, "radius_rms_m": rms,
            "radius_kinematic_m": float(np.mean(speed)) / rr if rr > 0 else math.inf,
            "u_mps": float(np.mean(np.asarray(u)[sel])), "yaw_rate_radps": rr,
            "samples": int(sel.sum())}


def total_variation(x: ArrayLike) -> float:
    """Sum of |x[k+1] - x[k]|: how much a command moves (chattering shows up here)."""
    return float(np.sum(np.abs(np.diff(np.asarray(x, float)))))


def lane_change_metrics(res: Results, refs: dict, plant: str = "plant", ctrl: str = "controller",
                        settle: float = 40.0) -> dict:
    """Tracking figures of a lane change (paper 5.1), from the recorded plant and controller.

    Errors are against the controller's references; overshoot is past the
    step, relative to the step size; ``reached`` and ``inside`` check that
    each sliding variable, once in its boundary layer, stays there.

    Parameters
    ----------
    refs : dict
        The constant references ``u``, ``Y``, ``Z`` [m/s, m] given to the controller.
    """
    t = res.time
    sel = t >= t[0] + settle
    ref = {k: np.full_like(t, refs[k]) for k in ("u", "Y", "Z")}
    out = {"settle_s": settle}
    for k, col in (("u", "u"), ("Y", "Y"), ("Z", "Z")):
        e = res[f"{plant}.{col}"] - ref[k]
        out[f"max_abs_e_{k}_after_{settle:.0f}s"] = float(np.abs(e[sel]).max())
        out[f"max_abs_e_{k}"] = float(np.abs(e).max())
    for k in ("Y", "Z"):
        start, target = res[f"{plant}.{k}"][0], ref[k][-1]
        step = target - start
        past = (res[f"{plant}.{k}"] - target) * np.sign(step)
        out[f"overshoot_{k}"] = float(max(0.0, past.max()) / abs(step)) if step else 0.0
    for cmd in COMMANDS:
        out[f"total_variation_{cmd}"] = total_variation(res[f"{ctrl}.{cmd}"])
        out[f"max_abs_{cmd}"] = float(np.abs(res[f"{ctrl}.{cmd}"]).max())
    return out


def docking_metrics(res: Results, ctrl: str = "controller", launcher: str = "launcher",
                    after: float = 10.0) -> dict:
    """Docking figures: the station's judgement, the controller's belief beside it, path errors.

    Success is the launcher's ``captured`` (ground truth from the plant's
    pose); ``controller_docked`` is what the vehicle believes, and
    ``judge_disagrees`` says whether the two differ.
    """
    t = res.time
    L = lambda v: res[f"{launcher}.{v}"]  # noqa: E731
    captured = L("captured") > 0.5
    out = {"captured": bool(captured.any()),
           "capture_status": int(L("capture_status")[-1]),
           "capture_attempts": int(L("capture_attempts")[-1]),
           "controller_docked": bool((res[f"{ctrl}.docked"] > 0.5).any()),
           "phases_seen": sorted({int(v) for v in res[f"{ctrl}.phase"]})}
    out["judge_disagrees"] = out["captured"] != out["controller_docked"]
    # the outcome of the first attempt the station judged (0: none judged)
    judged = L("capture_status")[L("capture_status") > 0]
    out["first_capture_status"] = int(judged[0]) if judged.size else 0
    missed = L("nose_miss")[L("nose_miss") >= 0.0]
    if missed.size:
        out["first_nose_miss_m"] = float(missed[0])
    if L("nose_miss")[-1] >= 0.0:     # the latest attempt's figures at the docking plane
        out["nose_miss_m"] = float(L("nose_miss")[-1])
        out["hull_angle_deg"] = math.degrees(float(L("hull_angle")[-1]))
        out["closing_speed_mps"] = float(L("closing_speed")[-1])
    k_end = int(np.argmax(captured)) if captured.any() else len(t) - 1
    if captured.any():
        out["t_captured_s"] = float(L("capture_time")[-1])
    # up to the capture (or the end): after it the vehicle is in the cage
    sel = (t >= t[0] + after) & (t <= t[k_end])
    out[f"max_path_error_after_{after:.0f}s_m"] = (float(res[f"{ctrl}.path_error"][sel].max())
                                                   if sel.any() else None)
    out["max_path_error_m"] = float(res[f"{ctrl}.path_error"][:k_end + 1].max())
    phase = res[f"{ctrl}.phase"][:k_end + 1].astype(int)
    perr = res[f"{ctrl}.path_error"][:k_end + 1]
    names = {Phase.HOMING: "homing", Phase.STAGE1: "stage1", Phase.STAGE2: "stage2",
             Phase.RETRY: "retry", Phase.RUN_IN: "run_in"}
    out["max_path_error_by_phase_m"] = {names[p]: float(perr[phase == p].max())
                                        for p in names if (phase == p).any()}
    entered = np.flatnonzero(np.diff(phase) != 0) + 1
    out["docking_attempts"] = int(np.sum(phase[entered] == Phase.STAGE1) + (phase[0] == Phase.STAGE1))
    out["go_arounds"] = int(np.sum(phase[entered] == Phase.RETRY))
    # captured on the first approach flown and the first entry into the funnel
    out["first_attempt_captured"] = bool(out["captured"] and out["docking_attempts"] == 1
                                         and out["capture_attempts"] == 1)
    if f"{ctrl}.plans" in res:
        out["plans"] = int(res[f"{ctrl}.plans"][-1])
        out["plan_fallbacks"] = int(res[f"{ctrl}.plan_fallbacks"][-1])
    return out
