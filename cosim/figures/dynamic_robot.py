"""Figures of the dynamic robot against the quasi-static model: the load swap between the feet.

Units on the axes: s, N, N m.
"""

from __future__ import annotations

import numpy as np

from cosim.figures.common import new_figure, save

#: How each model is drawn: (label, line style).
MODELS = {"quasi": ("quasi-static (planned body, least-norm forces)", "--"),
          "dynamic": ("dynamic (free body, foot contact)", "-")}


def swap_figure(quasi, dynamic, landing, lifting, window, joint=2, path=None):
    """The load swap: two feet's normal forces and the landing leg's servo torque, both models, around a touch-down.

    Parameters
    ----------
    quasi, dynamic : WalkResults
        The same walk (same plan and time points) with the planned body and the dynamic leg FMU, and with the
        dynamic robot FMU.
    landing, lifting : int
        Indices (0-5) of the leg whose foot lands and of the leg whose foot lifts in the swap.
    window : tuple of 2 floats
        Start and end time shown, s.
    joint : int
        The landing leg's joint whose torque is drawn, 1-3 (hip, knee, ankle).
    path : str, optional

    Returns
    -------
    Figure
    """
    names = quasi.meta["leg_names"]
    stall = dynamic.meta["stall_torque_Nm"][joint - 1]
    fig = new_figure(figsize=(7.2, 5.6), constrained_layout=True)
    ax_f, ax_t = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2, sharex=None)
    colours = {landing: "tab:blue", lifting: "tab:red"}
    for key, res in (("quasi", quasi), ("dynamic", dynamic)):
        label, ls = MODELS[key]
        rows = (res.time >= window[0]) & (res.time <= window[1])
        t = res.time[rows]
        for i in (landing, lifting):
            verb = "lands" if i == landing else "lifts"
            ax_f.plot(t, res.forces[i][rows, 2], ls=ls, color=colours[i], lw=1.4,
                      label=f"leg{i + 1} {names[i]} ({verb}), {key}")
        ax_t.plot(t, np.abs(res.outputs[landing][f"tau_{joint}"][rows]), ls=ls, color=colours[landing], lw=1.4,
                  label=label)
    ax_t.axhline(stall, color="k", ls=":", lw=1, label=f"stall torque {stall:.2f} N m")
    ax_f.set_ylabel("vertical foot force f_z (N)")
    ax_f.set_title("Load swap: the planned body switches the weight in one step,\nthe compliant contact shares "
                   "it over time", fontsize=9)
    ax_t.set_ylabel(f"|τ| leg{landing + 1} {('hip', 'knee', 'ankle')[joint - 1]} (N m)")
    for ax in (ax_f, ax_t):
        ax.set_xlabel("time (s)")
        ax.set_xlim(*window)
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, loc="best")
    if path is not None:
        save(fig, path, dpi=150)
    return fig
