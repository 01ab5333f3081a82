# plots.py - figures of recorded runs (each function returns the files it wrote)
"""Matplotlib figures, written as PNG without a display."""
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .metrics import fit_circle  # noqa: E402

__all__ = ["plot_turning_circle"]


def plot_turning_circle(res, out_dir, instance="plant"):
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
