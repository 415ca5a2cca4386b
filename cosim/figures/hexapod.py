"""Figures of a hexapod walk (:class:`cosim.hexapod.walk.WalkResults`), drawn from the FMUs' outputs.

* :func:`gait_figure` -- the gait diagram: stance bars per leg over time;
* :func:`footprint_figure` -- from above: footprints, body and centre-of-mass
  paths, the support polygon at several instants;
* :func:`margin_figure` -- the static stability margin over time;
* :func:`stills_figure` and :func:`animate` -- the whole robot in 3D.

Lengths in mm, times in s.
"""

from __future__ import annotations

import os

import numpy as np

from cosim.figures.common import new_figure, save
from cosim.hexapod.stability import support_polygon
from cosim.units import MM_PER_M

#: One colour per leg, in robot-file order.
LEG_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def _caption(res):
    m = res.meta
    c = m["command"]
    return (f"{m['gait']['name']} gait, {MM_PER_M * c['speed']:g} mm/s at {np.rad2deg(c['heading']):g} deg, "
            f"yaw rate {np.rad2deg(c['yaw_rate']):g} deg/s, step {MM_PER_M * m['step']:g} ms; "
            f"FMU {os.path.basename(str(m['fmu']))} sha256 {str(m['fmu_sha256'])[:12]} (6 instances)")


def instants(res, n=6):
    """``n`` sample indices spread over the walk, first and last included."""
    return np.unique(np.linspace(0, len(res.time) - 1, n).round().astype(int))


def gait_figure(res, path):
    """Gait diagram: a bar per leg where its foot is on the ground."""
    names = res.meta["leg_names"]
    fig = new_figure(figsize=(10, 3.6), constrained_layout=True)
    ax = fig.add_subplot(1, 1, 1)
    h = res.meta["step"]
    for i in range(len(names)):
        for a, b in res.stance_intervals(i):
            ax.broken_barh([(res.time[a], res.time[b] - res.time[a] + h)], (i - 0.35, 0.7),
                           color=LEG_COLOURS[i])
    ax.set_yticks(range(len(names)), [f"leg{i + 1} {n}" for i, n in enumerate(names)])
    ax.invert_yaxis()
    ax.set_xlabel("time (s)")
    ax.set_xlim(0, res.time[-1])
    t_walk = res.meta["walk_time_s"]
    if t_walk < res.time[-1] - h:
        # After the commanded walk no foot lifts off; the swings under way land.
        ax.axvline(t_walk, color="k", ls=":", lw=1)
        ax.annotate("end of the commanded walk", (t_walk, -0.6), xytext=(-4, 0), textcoords="offset points",
                    ha="right", va="center", fontsize=7, annotation_clip=False)
    ax.set_title(f"Gait diagram (bars: foot on the ground), duty factor {res.meta['gait']['duty']:.3f}, "
                 f"cycle {res.meta['cycle_time_s']:.3f} s\n{_caption(res)}", fontsize=9)
    save(fig, path, dpi=150)


def footprint_figure(res, path, n=5):
    """From above: stance footprints, the body's and the centre of mass's paths, support polygons."""
    fig = new_figure(figsize=(9, 8), constrained_layout=True)
    ax = fig.add_subplot(1, 1, 1)
    for i in range(6):
        pts = np.array([res.foot[i, a] for a, _ in res.stance_intervals(i)])
        ax.plot(*(MM_PER_M * res.foot[i, :, :2]).T, "-", color=LEG_COLOURS[i], lw=0.6, alpha=0.6)
        ax.plot(*(MM_PER_M * pts[:, :2]).T, "o", color=LEG_COLOURS[i], ms=5, label=f"leg{i + 1} footholds")
    ax.plot(*(MM_PER_M * res.body[:, :2]).T, "k-", lw=1.5, label="body origin")
    ax.plot(*(MM_PER_M * res.com[:, :2]).T, "--", color="0.4", lw=1.2, label="centre of mass")
    for j, k in enumerate(instants(res, n)):
        stance = res.stance[k]
        poly = support_polygon(res.foot[stance, k])
        if len(poly) >= 3:
            closed = np.vstack([poly, poly[:1]])
            ax.fill(*(MM_PER_M * closed).T, alpha=0.10, color="tab:gray")
            ax.plot(*(MM_PER_M * closed).T, "-", color="tab:gray", lw=1)
        ax.plot(*(MM_PER_M * res.com[k, :2]), "kx", ms=8)
        ax.annotate(f"t = {res.time[k]:.2f} s\nmargin {MM_PER_M * res.margin[k]:.0f} mm", MM_PER_M * res.com[k, :2],
                    xytext=(6, 6 + 14 * (j % 2)), textcoords="offset points", fontsize=7)
    ax.set_aspect("equal")
    ax.set_xlabel("world x (mm)")
    ax.set_ylabel("world y (mm)")
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper left", fontsize=7, ncol=2)
    ax.set_title("From above: footholds, paths, support polygons (grey) and centre of mass (x) at "
                 f"{len(instants(res, n))} instants\n{_caption(res)}", fontsize=9)
    save(fig, path, dpi=150)


def margin_figure(res, path):
    """Static stability margin over time, with the number of feet on the ground."""
    fig = new_figure(figsize=(10, 4.2), constrained_layout=True)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(res.time, MM_PER_M * res.margin, color="tab:blue", lw=1.2, label="stability margin")
    ax.axhline(0.0, color="k", lw=0.8)
    k = int(np.argmin(res.margin))
    ax.plot(res.time[k], MM_PER_M * res.margin[k], "v", color="tab:red",
            label=f"minimum {MM_PER_M * res.margin[k]:.1f} mm at t = {res.time[k]:.2f} s")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("margin (mm)")
    ax2 = ax.twinx()
    ax2.step(res.time, res.stance.sum(axis=1), where="post", color="tab:gray", lw=0.8, alpha=0.7,
             label="feet on the ground")
    ax2.set_ylabel("feet on the ground")
    ax2.set_ylim(0, 6.5)
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], loc="lower right", fontsize=8)
    ax.set_xlim(0, res.time[-1])
    ax.set_title("Static stability margin: distance from the centre of mass's ground projection to the "
                 f"nearest edge of the support polygon\n{_caption(res)}", fontsize=9)
    save(fig, path, dpi=150)


def draw_robot(ax, res, k, alpha=1.0):
    """The robot at sample ``k``: body outline through the hips, each leg hip-knee-ankle-foot, in mm."""
    J = MM_PER_M * res.joints[:, k]  # (6, 4, 3)
    hips = J[:, 0]
    order = [0, 1, 2, 5, 4, 3, 0] if len(hips) == 6 else list(range(len(hips))) + [0]
    ax.plot(*hips[order].T, "-", color="0.2", lw=2.5, alpha=alpha)
    ax.plot_trisurf(*hips.T, color="0.8", alpha=0.35 * alpha) if len(hips) >= 3 else None
    for i in range(len(J)):
        colour = LEG_COLOURS[i % len(LEG_COLOURS)]
        ax.plot(*J[i].T, "-o", color=colour, lw=2, ms=3, alpha=alpha)
        if res.stance[k, i]:
            ax.plot(*J[i, 3], "s", color=colour, ms=6, alpha=alpha)
    ax.plot(*(MM_PER_M * res.com[k, :2]), 0.0, "kx", ms=7, alpha=alpha)


def _bounds(res):
    return np.concatenate([MM_PER_M * res.joints.reshape(-1, 3), [[0, 0, 0]]])


def _axes(ax, res):
    # Equal scale on all axes, but a box shaped like the walk (long and flat), not a cube.
    pts = _bounds(res)
    lo, hi = pts.min(axis=0) - 20.0, pts.max(axis=0) + 20.0
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo))
    ax.set_xlabel("x (mm)", fontsize=7)
    ax.set_ylabel("y (mm)", fontsize=7)
    ax.set_zlabel("z (mm)", fontsize=7)
    ax.tick_params(labelsize=6)


def stills_source(meta):
    """What the stills are drawn from, for the caption: one robot FMU, or six leg FMU instances (a walk's ``meta``)."""
    return "the dynamic robot FMU's outputs" if meta.get("body") == "dynamic" else "the six leg FMU instances' outputs"


def stills_figure(res, path, n=6, view=(25, -60)):
    """The robot at ``n`` instants (3D), feet in stance as squares, centre of mass projected (x)."""
    idx = instants(res, n)
    fig = new_figure(figsize=(12, 7.5))
    for j, k in enumerate(idx):
        ax = fig.add_subplot(2, 3, j + 1, projection="3d")
        _axes(ax, res)
        ax.view_init(*view)
        for i in range(6):
            ax.plot(*(MM_PER_M * res.foot_des[i, :k + 1]).T, "-", color=LEG_COLOURS[i], lw=0.5, alpha=0.5)
        draw_robot(ax, res, k)
        ax.set_title(f"t = {res.time[k]:.2f} s, {int(res.stance[k].sum())} feet down", fontsize=8)
    fig.suptitle(f"The hexapod at {len(idx)} instants, drawn from {stills_source(res.meta)} "
                 f"(stance feet: squares; centre of mass on the ground: x)\n{_caption(res)}", fontsize=9)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.02, top=0.88, wspace=0.02, hspace=0.1)
    save(fig, path, dpi=110)


def animate(res, path, frames=40, fps=8, view=(25, -60), dpi=80):
    """The walk as a looping GIF of about ``frames`` frames (Pillow)."""
    from PIL import Image

    idx = instants(res, frames)
    fig = new_figure(figsize=(6, 5), dpi=dpi)
    images = []
    for k in idx:
        fig.clear()
        ax = fig.add_subplot(1, 1, 1, projection="3d")
        _axes(ax, res)
        ax.view_init(*view)
        draw_robot(ax, res, k)
        ax.set_title(f"t = {res.time[k]:.2f} s of {res.time[-1]:.2f} s, {res.meta['gait']['name']} gait",
                     fontsize=8)
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        images.append(Image.fromarray(rgba[..., :3]).convert("P", palette=Image.Palette.ADAPTIVE, colors=128))
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:],
                   duration=int(round(1000 / fps)), loop=0)


#: The walk's figures: file name, drawing function ``draw(res, path)``.
WALK_FIGURES = (("gait.png", gait_figure), ("footprints.png", footprint_figure), ("stability.png", margin_figure),
                ("hexapod_stills.png", stills_figure), ("hexapod.gif", animate))


def figure_writer(name, draw):
    """A writer (``writer(res, target) -> [name]``) of one figure ``name`` drawn by ``draw(res, path)``."""
    def write(res, target):
        draw(res, target(name))
        return [name]

    write.label = name  # what a progress bar over the writers shows (cosim.jobs.progress.counted)
    return write


def walk_writer(res, target):
    """Every walk figure, written through ``target(name) -> path``; returns the names."""
    return [n for name, draw in WALK_FIGURES for n in figure_writer(name, draw)(res, target)]
