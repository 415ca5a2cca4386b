"""The payload search's figure: each joint's peak torque against the body mass, with the stall torque.

Drawn from ``payload.json`` content (:func:`cosim.hexapod.payload.payload_json`):
one panel per joint (hip, knee, ankle), one line per leg through the
walked masses, the stall torque, and the payload found.
"""

from __future__ import annotations

import os

import numpy as np

from cosim.figures.common import new_figure, save
from cosim.figures.hexapod import LEG_COLOURS

JOINTS = ("hip", "knee", "ankle")


def payload_figure(data, path=None):
    """Peak ``|tau|`` of every joint against body mass; returns the Figure, saved to ``path`` if given.

    Parameters
    ----------
    data : dict
        payload.json's content.
    path : str, optional
    """
    steps = sorted(data["steps"], key=lambda s: s["body_mass_kg"])
    m = np.array([s["body_mass_kg"] for s in steps])
    carries = np.array([s["carries"] for s in steps])
    fig = new_figure(figsize=(12, 4.4), constrained_layout=True)
    for j, joint in enumerate(JOINTS):
        ax = fig.add_subplot(1, 3, j + 1)
        for i, leg in enumerate(data["leg_names"]):
            tau = np.array([s["peak_torque_Nm"][leg][j] for s in steps])
            ax.plot(m, tau, "-", color=LEG_COLOURS[i % len(LEG_COLOURS)], lw=1, label=f"leg{i + 1} {leg}")
            ax.plot(m[carries], tau[carries], "o", color=LEG_COLOURS[i % len(LEG_COLOURS)], ms=3)
            ax.plot(m[~carries], tau[~carries], "x", color=LEG_COLOURS[i % len(LEG_COLOURS)], ms=5)
        ax.axhline(data["stall_torque_Nm"][j], color="k", ls="--", lw=1, label="stall torque")
        ax.axvline(data["payload_kg"], color="tab:green", ls=":", lw=1.2,
                   label=f"payload {data['payload_kg']:.3f} kg")
        ax.set_xlabel("body mass (kg)")
        ax.set_ylabel("peak |τ| over the walk (N m)")
        ax.set_title(joint, fontsize=10)
        ax.grid(True, lw=0.3)
        if j == 0:
            ax.legend(fontsize=7, loc="upper left")
    c = data["command"]
    fig.suptitle(
        f"Payload search, {data['gait']['name']} gait at {1e3 * c['speed']:g} mm/s: peak joint torque per walk "
        f"(o carries, x saturates), {data['evaluations']} walks; limiting: {data['limiting_leg']} "
        f"{data['limiting_joint']}\nFMU {os.path.basename(str(data['fmu']))} sha256 {str(data['fmu_sha256'])[:12]}",
        fontsize=9)
    if path is not None:
        save(fig, path, dpi=150)
    return fig


def slope_figure(rows, path=None, reference=None):
    """The payload against the slope's angle, one line per direction; returns the Figure, saved to ``path`` if given.

    Parameters
    ----------
    rows : list of dict
        :func:`cosim.jobs.runs.slope_payload_run`'s searches (``direction``, ``angle_rad``, ``payload_kg``,
        ``saturating_kg``, ``gait``, ``command``).
    path : str, optional
    reference : tuple (label str, mass kg), optional
        A payload to draw as a horizontal line (e.g. the quasi-static one on the flat).
    """
    fig = new_figure(figsize=(6.4, 4.2), constrained_layout=True)
    ax = fig.add_subplot(1, 1, 1)
    styles = {"up": ("tab:blue", "o", "-"), "across": ("tab:orange", "s", "--")}
    for direction in dict.fromkeys(r["direction"] for r in rows):
        rs = sorted((r for r in rows if r["direction"] == direction), key=lambda r: r["angle_rad"])
        a = np.degrees([r["angle_rad"] for r in rs])
        colour, marker, ls = styles.get(direction, ("k", "^", ":"))
        ax.plot(a, [r["payload_kg"] for r in rs], ls=ls, marker=marker, color=colour, lw=1.5,
                label=f"{direction} the slope: carries")
        ax.plot(a, [r["saturating_kg"] for r in rs], ls="none", marker="x", color=colour, ms=5,
                label=f"{direction}: the next mass walked fails")
    if reference is not None:
        ax.axhline(reference[1], color="k", ls=":", lw=1, label=reference[0])
    ax.set_xlabel("slope angle (deg)")
    ax.set_ylabel("payload: largest body mass carried (kg)")
    ax.set_ylim(bottom=0)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8, loc="lower left")
    r0 = rows[0]
    ax.set_title(f"Payload against slope, {r0['gait']['name']} gait, dynamic robot, "
                 f"{1e3 * r0['command']['speed']:g} mm/s", fontsize=9)
    if path is not None:
        save(fig, path, dpi=150)
    return fig
