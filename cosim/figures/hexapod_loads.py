"""Figures of the hexapod's layout and loads: the robot from above, the servo torques, the feet's forces.

* :func:`layout_figure` -- mounts, leg directions and neutral feet from above (the robot file);
* :func:`torque_figure` -- each joint's servo torque over a walk against the stall torque (dynamic leg);
* :func:`force_figure` -- the ground's vertical force on every foot over a walk, with the weight;
* :func:`margins_figure` -- the stability margin of several walks over time, one line per gait.

Each returns its :class:`matplotlib.figure.Figure` (and saves it when given a path). Lengths in mm,
forces in N, torques in N m, times in s.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.figures.common import new_figure, save
from cosim.figures.hexapod import LEG_COLOURS, _caption
from cosim.units import MM_PER_M

JOINTS = ("hip", "knee", "ankle")


def _done(fig, path, dpi=150):
    if path is not None:
        save(fig, path, dpi=dpi)
    return fig


def layout_figure(robot, path=None):
    """The robot from above: body through the hips, each leg's rest direction, the neutral feet."""
    fig = new_figure(figsize=(7.5, 6.5), constrained_layout=True)
    ax = fig.add_subplot(1, 1, 1)
    hips = np.array([[rl.mount.x, rl.mount.y] for rl in robot.legs])
    order = [0, 1, 2, 5, 4, 3, 0] if len(hips) == 6 else list(range(len(hips))) + [0]
    ax.fill(*(MM_PER_M * hips[order]).T, color="0.85", zorder=0)
    ax.plot(*(MM_PER_M * hips[order]).T, "-", color="0.3", lw=2, label="body (through the hips)")
    for i, rl in enumerate(robot.legs):
        c = LEG_COLOURS[i % len(LEG_COLOURS)]
        h = np.array([rl.mount.x, rl.mount.y])
        n = np.array(rl.neutral)
        # At theta_1 = 90 deg the leg points along its base frame's +y: (-sin yaw, cos yaw) in the body.
        d = np.array([-math.sin(rl.mount.yaw), math.cos(rl.mount.yaw)])
        ax.annotate("", MM_PER_M * (h + 0.05 * d), MM_PER_M * h, arrowprops={"arrowstyle": "->", "color": c, "lw": 1.5})
        ax.plot(*(MM_PER_M * np.vstack([h, n])).T, ":", color=c, lw=1)
        ax.plot(*(MM_PER_M * n), "o", color=c, ms=8)
        ax.plot(*(MM_PER_M * h), "s", color=c, ms=6)
        ax.annotate(f"leg{i + 1} {rl.name}\nmount ({MM_PER_M * rl.mount.x:.0f}, {MM_PER_M * rl.mount.y:.0f}) mm, "
                    f"yaw {math.degrees(rl.mount.yaw):.0f}°\nneutral ({MM_PER_M * n[0]:.0f}, {MM_PER_M * n[1]:.0f}) mm",
                    MM_PER_M * n, xytext=(0, 12 if n[1] > 0 else -34), textcoords="offset points", ha="center",
                    fontsize=7, color=c)
    ax.plot(*(MM_PER_M * np.array(robot.body_com[:2])), "kx", ms=9, label="body centre of mass")
    ax.plot([], [], "ks", ms=6, label="hip (mount)")
    ax.plot([], [], "ko", ms=8, label="neutral foot")
    ax.set_aspect("equal")
    ax.margins(0.25)
    ax.grid(True, lw=0.3)
    ax.set_xlabel("body x (mm, forward)")
    ax.set_ylabel("body y (mm, left)")
    ax.legend(fontsize=7, loc="center")
    ax.set_title(f"{robot.name}: layout from above (arrows: each leg's rest direction, θ1 = 90°)", fontsize=9)
    return _done(fig, path)


def torque_figure(res, path=None):
    """Each joint's servo torque (``tau_1..3`` outputs) over the walk, one line per leg, with ±stall."""
    stall = res.meta["stall_torque_Nm"]
    fig = new_figure(figsize=(11, 7.5), constrained_layout=True)
    for j, joint in enumerate(JOINTS):
        ax = fig.add_subplot(3, 1, j + 1)
        for i, name in enumerate(res.meta["leg_names"]):
            ax.plot(res.time, res.outputs[i][f"tau_{j + 1}"], color=LEG_COLOURS[i], lw=1, label=f"leg{i + 1} {name}")
        for s in (stall[j], -stall[j]):
            ax.axhline(s, color="k", ls="--", lw=1)
        ax.set_ylabel(f"{joint} τ (N m)")
        ax.grid(True, lw=0.3)
        ax.set_xlim(0, res.time[-1])
        if j == 0:
            ax.legend(fontsize=7, ncol=3, loc="lower right")
    ax.set_xlabel("time (s)")
    fig.suptitle(f"Servo torques of the dynamic leg over the walk, stall ±{stall[0]:.2f} N m (dashed); body "
                 f"{res.meta['robot']['body_mass_kg']:.2f} kg, robot {res.meta['mass']['total_kg']:.2f} kg\n"
                 f"{_caption(res)}", fontsize=9)
    return _done(fig, path)


def force_figure(res, path=None):
    """The ground's vertical force on each foot over the walk (0 in swing), and the robot's weight."""
    fig = new_figure(figsize=(11, 4.2), constrained_layout=True)
    ax = fig.add_subplot(1, 1, 1)
    for i, name in enumerate(res.meta["leg_names"]):
        ax.plot(res.time, res.forces[i, :, 2], color=LEG_COLOURS[i], lw=1.1, label=f"leg{i + 1} {name}")
    ax.plot(res.time, res.forces[:, :, 2].sum(axis=0), "k-", lw=0.8, label="sum (= weight)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("f_z on the foot (N)")
    ax.set_xlim(0, res.time[-1])
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=7, ncol=4, loc="center right")
    ax.set_title("Force distribution: the ground's vertical force on every foot (least norm, no moment about "
                 f"the centre of mass), robot {res.meta['mass']['total_kg']:.2f} kg\n{_caption(res)}", fontsize=9)
    return _done(fig, path)


def margins_figure(walks, path=None):
    """Static stability margin over time of several walks (``{gait name: WalkResults}``), one line each."""
    fig = new_figure(figsize=(10, 4.0), constrained_layout=True)
    ax = fig.add_subplot(1, 1, 1)
    for k, (name, res) in enumerate(walks.items()):
        ax.plot(res.time, MM_PER_M * res.margin, color=LEG_COLOURS[k % len(LEG_COLOURS)], lw=1.1,
                label=f"{name}: min {MM_PER_M * res.margin.min():.1f} mm")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("stability margin (mm)")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Static stability margin of each gait's walk (centre of mass to the nearest support-polygon "
                 "edge, negative outside)", fontsize=9)
    return _done(fig, path)
