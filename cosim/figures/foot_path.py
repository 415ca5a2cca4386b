"""The foot path of a run: desired against simulated, in 3D and two planes (mm), and the tracking error."""

from __future__ import annotations

import numpy as np

from cosim.figures.common import equal_axes_3d, fmu_label, new_figure, run_label, save


def foot_path_figure(results, path):
    """Desired vs simulated foot path (3D view, x-y and x-z planes, in mm) and tracking error over time.

    Parameters
    ----------
    results : cosim.engine.results.Results
    path : str
        Output file; the format follows its extension (.png, .svg, .pdf).
    """
    des = 1e3 * results.foot_des
    sim = 1e3 * results.foot
    meta = results.meta
    fig = new_figure(figsize=(11, 8.5), constrained_layout=True)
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
        f"Foot path: {run_label(meta)}, step {1e3 * meta.get('step', float('nan')):g} ms, "
        f"max error {err:.4f} mm\n{fmu_label(meta)}",
        fontsize=9,
    )
    save(fig, path, dpi=150)
