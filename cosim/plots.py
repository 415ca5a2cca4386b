"""Figures of a run, readable in print: labelled axes with units, legends, captions."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")  # files only; no display is needed or assumed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def foot_path_figure(results, path):
    """Desired vs simulated foot path (3D view, x-y and x-z planes, in mm) and tracking error over time.

    Parameters
    ----------
    results : cosim.results.Results
    path : str
        Output file; the format follows its extension (.png, .svg, .pdf).
    """
    des = 1e3 * results.foot_des
    sim = 1e3 * results.foot
    meta = results.meta
    fig = plt.figure(figsize=(11, 8.5), constrained_layout=True)
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    ax3.plot(*des.T, "--", color="tab:blue", lw=2, label="desired")
    ax3.plot(*sim.T, "-", color="tab:red", lw=1, label="simulated (FMU)")
    ax3.scatter(*sim[0], color="k", s=20, label="start")
    ax3.set_xlabel("x [mm]")
    ax3.set_ylabel("y [mm]")
    ax3.set_zlabel("z [mm]", labelpad=8)
    ax3.tick_params(axis="z", pad=4)
    ax3.set_title("foot path, base frame 0")
    equal_axes_3d(ax3, np.vstack([des, sim]))
    ax3.legend(loc="upper left", fontsize=8)

    for i, (a, b, name) in enumerate([(0, 1, "x–y plane (top view)"), (0, 2, "x–z plane (side view)")]):
        ax = fig.add_subplot(2, 2, 2 + i)
        ax.plot(des[:, a], des[:, b], "--", color="tab:blue", lw=2, label="desired")
        ax.plot(sim[:, a], sim[:, b], "-", color="tab:red", lw=1, label="simulated (FMU)")
        ax.plot(sim[0, a], sim[0, b], "ko", ms=4, label="start")
        ax.set_xlabel("xyz"[a] + " [mm]")
        ax.set_ylabel("xyz"[b] + " [mm]")
        ax.set_title(name)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    ax = fig.add_subplot(2, 2, 4)
    ax.plot(results.time, 1e3 * results.error, color="tab:red", lw=1, label="|foot − desired|")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tracking error [mm]")
    ax.set_title("tracking error, FMU outputs")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    err = 1e3 * results.error.max()
    fig.suptitle(
        f"Foot path: scenario '{meta.get('scenario')}', controller '{meta.get('controller')}', "
        f"step {1e3 * meta.get('step', float('nan')):g} ms, max error {err:.4f} mm\n"
        f"FMU {os.path.basename(str(meta.get('fmu')))} sha256 {str(meta.get('fmu_sha256'))[:12]}",
        fontsize=9,
    )
    fig.savefig(path, dpi=150, format=os.path.splitext(path)[1][1:] or "png")
    plt.close(fig)


def equal_axes_3d(ax, pts):
    """Equal scaling on the three axes of a 3D plot around points ``pts`` (shape (N, 3), any one unit)."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c, r = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1.0)
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))
