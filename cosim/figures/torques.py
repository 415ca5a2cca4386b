"""Joint torques of a dynamic leg run against the servos' stall torque, and the servo lag."""

from __future__ import annotations

import numpy as np

from cosim.figures.common import new_figure, run_caption, save
from cosim.fmi.params import stall_torques

JOINT_NAMES = ("hip", "knee", "ankle")


def torque_figure(results, path, stall=None):
    """Actuator torque per joint with the stall-torque limits, gravity torque and saturation; speeds below.

    Parameters
    ----------
    results : cosim.engine.results.Results
        A run of a dynamic leg FMU (outputs tau_i; qd_i, sat_i, tau_grav_i if present).
    path : str
        Output file; the format follows its extension.
    stall : sequence of 3 floats, optional
        Stall torques in N.m; default: the run's FMU's parameters.
    """
    out = results.outputs
    t = results.time
    stall = stall_torques(results.meta.get("fmu")) if stall is None else np.asarray(stall, dtype=float)
    fig = new_figure(figsize=(12, 6), constrained_layout=True)
    axes = fig.subplots(2, 3, sharex=True)
    for j in range(3):
        ax = axes[0, j]
        tau = out[f"tau_{j + 1}"]
        ax.plot(t, tau, color="tab:red", lw=1.2, label="actuator torque")
        if f"tau_grav_{j + 1}" in out:
            ax.plot(t, out[f"tau_grav_{j + 1}"], ":", color="k", lw=1.0, label="gravity torque g(q)")
        if stall is not None:
            for sign in (1, -1):
                ax.axhline(sign * stall[j], color="tab:purple", ls="--", lw=1.0,
                           label="stall torque" if sign > 0 else None)
        if f"sat_{j + 1}" in out and np.any(out[f"sat_{j + 1}"] > 0.5):
            ax.fill_between(t, 0, 1, where=out[f"sat_{j + 1}"] > 0.5, transform=ax.get_xaxis_transform(),
                            color="tab:orange", alpha=0.25, label="saturated")
        peak = float(np.max(np.abs(tau)))
        ax.set_title(f"{JOINT_NAMES[j]}: peak |torque| {peak:.3f} N·m", fontsize=9)
        ax.set_ylabel("torque [N·m]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
        ax = axes[1, j]
        ax.plot(t, results.qdot_cmd[:, j], "--", color="tab:blue", lw=1.2, label="speed command")
        if f"qd_{j + 1}" in out:
            ax.plot(t, out[f"qd_{j + 1}"], "-", color="tab:red", lw=1.0, label="sensed speed")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("joint speed [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(f"Servo torques and speeds: {run_caption(results.meta)}", fontsize=9)
    save(fig, path, dpi=130)
