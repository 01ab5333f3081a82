# plots.py - figures of recorded runs (each function returns the files it wrote)
"""Matplotlib figures, written as PNG without a display."""
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

from .results import Results
from .safe_io import PathLike

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .metrics import fit_circle  # noqa: E402

if TYPE_CHECKING:
    from .scenarios import CampaignSystem

__all__ = ["plot_turning_circle", "plot_navigation", "plot_envelope_comparison", "plot_lane_change",
           "plot_homing_candidates", "plot_judgement", "plot_docking", "plot_envelope"]


def plot_turning_circle(res: Results, out_dir: PathLike, instance: str = "plant") -> list:
    """Track (X-Y, NED: north up, east right), speed, roll and pitch of a turning run."""
    out_dir = Path(out_dir)
    g = lambda v: res[f"{instance}.{v}"]  # noqa: E731
    t = res.time
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.8))
    ax[0].plot(g("Y"), g("X"), lw=1.2)
    ax[0].plot(g("Y")[0], g("X")[0], "go", label="start")
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    xc, yc, radius, _ = fit_circle(g("X")[half], g("Y")[half])
    ang = np.linspace(0, 2 * np.pi, 200)
    ax[0].plot(yc + radius * np.sin(ang), xc + radius * np.cos(ang), "k--", lw=0.8,
               label=f"fitted circle, R = {radius:.2f} m")
    ax[0].set_xlabel("Y east [m]")
    ax[0].set_ylabel("X north [m]")
    ax[0].set_aspect("equal", adjustable="datalim")
    ax[0].grid(True)
    ax[0].legend()
    ax[0].set_title("Horizontal track (NED)")
    ax[1].plot(t, g("Z"))
    ax[1].invert_yaxis()
    ax[1].set_xlabel("time [s]")
    ax[1].set_ylabel("depth Z [m]")
    ax[1].grid(True)
    ax[1].set_title("Depth")
    fig.tight_layout()
    track = out_dir / "track.png"
    fig.savefig(track, dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    ax[0].plot(t, g("u"), label="u")
    ax[0].plot(t, g("v"), label="v")
    ax[0].plot(t, g("w"), label="w")
    ax[0].set_ylabel("body velocity [m/s]")
    ax[0].legend()
    ax[1].plot(t, np.degrees(g("phi")))
    ax[1].set_ylabel("roll phi [deg]")
    ax[2].plot(t, np.degrees(g("theta")))
    ax[2].set_ylabel("pitch theta [deg]")
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.grid(True)
    fig.tight_layout()
    states = out_dir / "speed_roll_pitch.png"
    fig.savefig(states, dpi=110)
    plt.close(fig)
    return [track, states]


def _stacked(t, series, ylabels, title, path):
    """One column of time plots sharing the time axis; returns the PNG path."""
    fig, ax = plt.subplots(len(series), 1, figsize=(8, 2.1 * len(series) + 0.6), sharex=True)
    for a, y, label in zip(ax, series, ylabels):
        a.plot(t, y)
        a.set_ylabel(label)
        a.grid(True)
    ax[-1].set_xlabel("time [s]")
    ax[0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


_SLIDING_MODES = (("surge", "m/s"), ("dive", "rad/s"), ("steer", "rad/s"), ("roll", "rad/s"))


def plot_lane_change(res: Results, out_dir: PathLike, refs: dict, plant: str = "plant",
                     ctrl: str = "controller") -> list:
    """Paper Figs. 7-10: errors, inputs, and, for a sliding-mode controller (one that records
    its sliding variables ``s_<mode>``), those variables and the mode II state on its plane.

    Parameters
    ----------
    refs : dict
        ``u``, ``Y``, ``Z`` references [m/s, m].
    """
    out_dir = Path(out_dir)
    t = res.time
    P = lambda v: res[f"{plant}.{v}"]  # noqa: E731
    C = lambda v: res[f"{ctrl}.{v}"]  # noqa: E731
    files = []

    files.append(_stacked(t, [P("u") - refs["u"], P("Y") - refs["Y"], P("Z") - refs["Z"]],
                          ["e_u [m/s]", "e_Y [m]", "e_Z [m]"],
                          "Errors during the lane change (cf. paper Fig. 7)", out_dir / "errors.png"))

    fig, ax = plt.subplots(4, 1, figsize=(8, 8.5), sharex=True)
    ax[0].plot(t, C("n_cmd"), label="command")
    ax[0].plot(t, P("n"), "--", label="actual")
    ax[0].set_ylabel("propeller [rps]")
    ax[0].legend()
    ax[1].plot(t, np.degrees(C("delta_sp_cmd") - C("delta_ss_cmd")))
    ax[1].set_ylabel("δ_rol = δ_sp − δ_ss [deg]")
    ax[2].plot(t, np.degrees(C("delta_sp_cmd") + C("delta_ss_cmd")))
    ax[2].set_ylabel("δ_s = δ_sp + δ_ss [deg]")
    ax[3].plot(t, np.degrees(C("delta_r_cmd")))
    ax[3].set_ylabel("δ_r [deg]")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.grid(True)
    ax[0].set_title("Inputs during the lane change (cf. paper Fig. 8)")
    fig.tight_layout()
    files.append(out_dir / "inputs.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    if all(f"{ctrl}.s_{m}" in res for m, _ in _SLIDING_MODES):
        files += _plot_sliding_modes(res, out_dir, refs, plant, ctrl)
    return files


def _plot_sliding_modes(res, out_dir, refs, plant, ctrl):
    """Paper Figs. 9-10: the four sliding variables, and the dive-mode state on its plane."""
    from auvdock_smc.sliding_mode import SlidingModeController
    t = res.time
    P = lambda v: res[f"{plant}.{v}"]  # noqa: E731
    files = [_stacked(t, [res[f"{ctrl}.s_{m}"] for m, _ in _SLIDING_MODES],
                      [f"s_{m} [{u}]" for m, u in _SLIDING_MODES],
                      "Sliding variables of the four modes (cf. paper Fig. 9)",
                      out_dir / "sliding_surfaces.png")]

    # Fig. 10: the dive-mode state (flight-path angle, e_Z, q) and its sliding plane
    ctl = SlidingModeController()
    S = ctl.surfaces["dive"].S[0]     # [q, theta, Z, zeta]
    # flight-path angle of the ground velocity; the surface sees e_Z clipped to +-e_max
    Xd, Yd, Zd = (np.gradient(P(k), t) for k in ("X", "Y", "Z"))
    th, q = np.arctan2(-Zd, np.hypot(Xd, Yd)), P("q")
    ez = np.clip(P("Z") - refs["Z"], -ctl.gains.e_max, ctl.gains.e_max)
    fig = plt.figure(figsize=(7.5, 6))
    ax3 = fig.add_subplot(projection="3d")
    ax3.plot(th, ez, q, lw=1.2, label="state")
    g1, g2 = np.meshgrid(np.linspace(th.min(), th.max(), 10), np.linspace(ez.min(), ez.max(), 10))
    ax3.plot_surface(g1, g2, -(S[1] * g1 + S[2] * g2), alpha=0.25, color="tab:orange")
    ax3.set_xlabel("flight-path angle γ [rad]")
    ax3.set_ylabel("e_Z, clipped [m]")
    ax3.set_zlabel("q [rad/s]")
    ax3.set_title("Dive mode on its sliding plane s = 0 (integral state at 0; cf. Fig. 10)")
    fig.tight_layout()
    files.append(out_dir / "dive_sliding_plane.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    return files


def plot_homing_candidates(paths: dict, rho: float, out_dir: PathLike) -> list:
    """Paper Figs. 3-4: candidate cubic paths and their radius of curvature against rho."""
    out_dir = Path(out_dir)
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.6))
    for name, path in paths.items():
        pts = path.sample(400)
        label = f"{name}: L = {path.length:.2f} m, R_min = {path.min_radius:.2f} m"
        ax[0].plot(pts[:, 1], pts[:, 0], label=label)
        s = np.linspace(0, 1, len(pts))
        ax[1].plot(s, np.minimum(path.radius_profile(400), 60.0), label=name)
    ax[0].set_xlabel("Y east [m]")
    ax[0].set_ylabel("X north [m]")
    ax[0].set_aspect("equal", adjustable="datalim")
    ax[0].legend(fontsize=8)
    ax[0].set_title("Homing path candidates (cf. paper Fig. 3)")
    ax[1].axhline(rho, color="k", ls="--", lw=1, label=f"{rho:g} m limit")
    ax[1].set_xlabel("path parameter τ")
    ax[1].set_ylabel("radius of curvature [m] (clipped at 60)")
    ax[1].set_title("Radius of curvature along the paths (cf. Fig. 4)")
    ax[1].legend(fontsize=8)
    for a in ax:
        a.grid(True)
    fig.tight_layout()
    path = out_dir / "homing_candidates.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def plot_judgement(cases: Sequence, rho: float, out_dir: PathLike) -> list:
    """Paper Fig. 13: the two rho-circles through P1 and the target, their tangents, the direction."""
    out_dir = Path(out_dir)
    fig, axes = plt.subplots(1, len(cases), figsize=(6 * len(cases), 5))
    ang = np.linspace(0, 2 * np.pi, 200)
    for ax, (name, (p, d, t, j)) in zip(np.atleast_1d(axes), cases.items()):
        p, d, t = (np.asarray(v, float)[[0, 1]] for v in (p, d, t))
        for c in j.centres:
            ax.plot(c[1] + rho * np.sin(ang), c[0] + rho * np.cos(ang), "k:", lw=0.8)
        for tan in j.tangents:
            ax.plot([p[1], p[1] + 14 * tan[1]], [p[0], p[0] + 14 * tan[0]], "g--", lw=1)
        dn = d / np.linalg.norm(d)
        ax.annotate("", xy=(p[1] + 6 * dn[1], p[0] + 6 * dn[0]), xytext=(p[1], p[0]),
                    arrowprops=dict(arrowstyle="->", color="tab:red", lw=2))
        ax.plot(p[1], p[0], "bo", label="P1 (AUV)")
        ax.plot(t[1], t[0], "ks", label="target")
        ax.set_title(f"docking {name} (angle {np.degrees(j.angle):.0f}°, "
                     f"cone ±{np.degrees(j.half_angle):.0f}°)")
        ax.set_xlabel("Y east [m]")
        ax.set_ylabel("X north [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = out_dir / "failure_judgement.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def plot_navigation(res: Results, out_dir: PathLike, plant: str = "plant", launcher: str = "launcher",
                    nav: str = "navigation") -> Path:
    """The navigation's errors against the truth, with the 3-sigma the filter believes."""
    t = res.time
    P = lambda v: res[f"{plant}.{v}"]  # noqa: E731
    N = lambda v: res[f"{nav}.{v}_nav"]  # noqa: E731
    L = lambda v: res[f"{launcher}.launcher_{v}"]  # noqa: E731
    pos = np.hypot(N("X") - P("X"), N("Y") - P("Y"))
    rel = np.sqrt(sum((N(f"launcher_{a}") - N(a) - L(a) + P(a)) ** 2 for a in "XYZ"))
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    ax[0].plot(t, pos, label="|error|")
    ax[0].plot(t, 3 * res[f"{nav}.position_sigma"], "--", label="3 sigma believed")
    ax[0].set_ylabel("horizontal position [m]")
    ax[1].plot(t, rel, label="|error|")
    ax[1].plot(t, 3 * res[f"{nav}.relative_sigma"], "--", label="3 sigma believed")
    ax[1].set_ylabel("station relative [m]")
    ax[1].set_yscale("log")
    for a in "xyz":
        ax[2].plot(t, N(f"current_{a}") - res[f"{launcher}.current_{a}"], label=f"current {a}")
    ax[2].set_ylabel("current error [m/s]")
    for a in ax:
        a.grid(True)
        a.legend(loc="upper right", fontsize=8)
    ax[-1].set_xlabel("time [s]")
    ax[0].set_title("Navigation against the truth")
    fig.tight_layout()
    path = Path(out_dir) / "navigation_errors.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_docking(res: Results, out_dir: PathLike, plant: str = "plant", ctrl: str = "controller",
                 launcher: str = "launcher") -> list:
    """Paper Figs. 11-12: 3-D motion, and tracking/launcher errors in the horizontal and vertical planes."""
    out_dir = Path(out_dir)
    captured = res[f"{launcher}.captured"] > 0.5
    # the plant has no cage contact model: show the run up to 2 s after the capture
    end = min(len(res), int(np.argmax(captured)) + 21) if captured.any() else len(res)
    t = res.time[:end]
    P = lambda v: res[f"{plant}.{v}"][:end]  # noqa: E731
    L = lambda v: res[f"{launcher}.launcher_{v}"][:end]  # noqa: E731
    C = lambda v: res[f"{ctrl}.{v}"][:end]  # noqa: E731
    fig = plt.figure(figsize=(8, 6))
    ax = fig.add_subplot(projection="3d")
    ax.plot(P("X"), P("Y"), P("Z"), label="AUV")
    ax.plot(L("X"), L("Y"), L("Z"), label="docking point")
    # the reference outputs exist from the first step on: skip the t0 row
    ax.plot(C("X_ref")[1:], C("Y_ref_out")[1:], C("Z_ref_out")[1:], ":", label="reference")
    ax.invert_zaxis()
    ax.set_xlabel("X north [m]")
    ax.set_ylabel("Y east [m]")
    ax.set_zlabel("Z depth [m]")
    ax.legend()
    ax.set_title("Docking motion (cf. paper Fig. 11)")
    files = [out_dir / "docking_3d.png"]
    fig.tight_layout()
    fig.savefig(files[0], dpi=110)
    plt.close(fig)
    files.append(_stacked(t, [C("path_error"), P("Y") - L("Y"), P("Z") - L("Z"), C("phase")],
                          ["path error [m]", "Y − Y_launcher [m]", "Z − Z_launcher [m]", "phase"],
                          "Tracking and launcher errors (cf. paper Fig. 12)", out_dir / "docking_errors.png"))
    if "navigation.position_sigma" in res:
        files.append(plot_navigation(res, out_dir, plant, launcher))
    return files


def _rate_grid(rows, x, y, test, bins=5):
    """Success rate of ``test`` over equal bins of inputs x and y: (x edges, y edges, rate, count)."""
    xs = np.array([r.get(x, np.nan) for r in rows], float)
    ys = np.array([r.get(y, np.nan) for r in rows], float)
    ok = np.array([bool(test(r)) for r in rows])

    def edges(v):
        lo, hi = np.nanmin(v), np.nanmax(v)
        return np.linspace(lo, hi, bins + 1) if hi > lo else np.array([lo - 0.5, lo + 0.5])
    ex, ey = edges(xs), edges(ys)
    n, _, _ = np.histogram2d(xs, ys, [ex, ey])
    k, _, _ = np.histogram2d(xs[ok], ys[ok], [ex, ey])
    with np.errstate(invalid="ignore", divide="ignore"):
        return ex, ey, np.where(n > 0, k / n, np.nan), n


def _heatmaps(axes, fig, rows, csys, pairs):
    """One row of success-rate heatmaps, a pair of inputs per axis."""
    test = csys.rates[csys.success]
    for ax, (x, y) in zip(axes, pairs):
        ex, ey, rate, n = _rate_grid(rows, x, y, test)
        mesh = ax.pcolormesh(ex, ey, rate.T, vmin=0.0, vmax=1.0, cmap="RdYlGn")
        for i in range(len(ex) - 1):
            for j in range(len(ey) - 1):
                if n[i, j]:
                    ax.text((ex[i] + ex[i + 1]) / 2, (ey[j] + ey[j + 1]) / 2,
                            f"{100 * rate[i, j]:.0f}%\n{int(n[i, j])}", ha="center", va="center", fontsize=7)
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        fig.colorbar(mesh, ax=ax, label=csys.success.replace("_", " ") + " rate")
    return sum(bool(test(r)) for r in rows)


def _pairs(rows, csys):
    return [(x, y) for x, y in csys.heatmaps if all(x in r and y in r for r in rows[:1])]


def plot_envelope(rows: Sequence[dict], path: PathLike, csys: "CampaignSystem") -> Path:
    """Campaign heatmaps: the success rate over each pair of inputs in ``csys.heatmaps``."""
    pairs = _pairs(rows, csys)
    fig, axes = plt.subplots(1, max(1, len(pairs)), figsize=(6 * max(1, len(pairs)), 4.8), squeeze=False)
    ok = _heatmaps(axes[0], fig, rows, csys, pairs)
    fig.suptitle(f"{csys.success.replace('_', ' ')}: {ok}/{len(rows)} runs")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_envelope_comparison(rows_by_name: dict, path: PathLike, csys: "CampaignSystem") -> Path:
    """The heatmaps of several campaigns of the same spec, a row each (e.g. SMC against PID)."""
    names = list(rows_by_name)
    pairs = _pairs(rows_by_name[names[0]], csys)
    fig, axes = plt.subplots(len(names), max(1, len(pairs)),
                             figsize=(6 * max(1, len(pairs)), 4.6 * len(names)), squeeze=False)
    for row, name in zip(axes, names):
        rows = rows_by_name[name]
        ok = _heatmaps(row, fig, rows, csys, pairs)
        row[0].set_title(f"{name}: {csys.success.replace('_', ' ')} {ok}/{len(rows)}", loc="left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
