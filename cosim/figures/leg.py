"""Pictures of the leg itself, in 3D with equal axis scaling: stills and an animation of a run.

The leg is drawn as the study's Simscape model showed it in Mechanics
Explorer: links as solid rods between the joint frames, the joints with their
axes, the centres of mass of a dynamic leg, the DH frames 0..3 as small
triads (x red, y green, z blue), the body (base) and the foot path.

Positions come from the FMU's own outputs where a run provides them (knee,
ankle and foot origins in :class:`~cosim.engine.results.Results`); the frame
orientations and centres of mass follow from the sensed joint angles by
:mod:`cosim.leg.kinematics` and :mod:`cosim.fmi.params`. Lengths are in m
inside; the axes are labelled in mm.

* :func:`draw_leg` -- one leg pose into a 3D axes;
* :func:`stills_figure` -- a row of poses at several instants of a run;
* :func:`animate` -- the whole run as a looping GIF (frames rendered by Agg, written by Pillow).
"""

from __future__ import annotations

import os

import numpy as np
from matplotlib.ticker import MaxNLocator

from cosim.figures.common import equal_axes_3d, new_figure, run_caption, save
from cosim.fmi.params import body_coms, com_positions
from cosim.leg import kinematics
from cosim.leg.description import STUDY_LEG, Leg
from cosim.units import MM_PER_M

#: Colours of the triad axes x, y, z.
TRIAD_COLOURS = ("tab:red", "tab:green", "tab:blue")
LINK_COLOURS = ("#6b7b8c", "#8c9bab", "#aab8c6")
JOINT_NAMES = ("hip", "knee", "ankle")


def _rod(ax, p0, p1, radius, colour, alpha, n=10):
    """A cylinder from p0 to p1 (mm) as a surface."""
    d = p1 - p0
    length = np.linalg.norm(d)
    if length < 1e-9:
        return
    u = d / length
    a = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    v = np.cross(u, a)
    v /= np.linalg.norm(v)
    w = np.cross(u, v)
    phi = np.linspace(0, 2 * np.pi, n)
    s = np.array([0.0, 1.0])
    P, S = np.meshgrid(phi, s)
    pts = (p0[:, None, None] + d[:, None, None] * S
           + radius * (v[:, None, None] * np.cos(P) + w[:, None, None] * np.sin(P)))
    ax.plot_surface(pts[0], pts[1], pts[2], color=colour, alpha=alpha, linewidth=0, shade=True)


def draw_leg(ax, q, leg, frames=True, com=None, points=None, alpha=1.0, triad=None, radius=None,
             base=True, labels=False):
    """Draw one pose of the leg into a 3D axes (axes in mm).

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
    q : sequence of 3 floats
        Joint angles (rad).
    leg : Leg
        Its link lengths (m) are drawn.
    frames : bool
        Draw the DH frames 0..3 as small triads.
    com : 2D array, shape (3, 3), optional
        Centres of mass of the links in their joint frames (m), e.g. from
        :func:`cosim.fmi.params.body_coms`; drawn as black-and-white markers.
    points : 2D array, shape (4, 3), optional
        Origins of frames 0..3 (m) as the FMU reported them (hip, knee,
        ankle, foot); default: from :mod:`cosim.leg.kinematics`.
    alpha : float
        Opacity of the links (0..1), e.g. lower for a ghost pose.
    triad : float, optional
        Length of the triad axes in m; default 10 % of the leg's reach.
    radius : float, optional
        Radius of the link rods in m; default 2.5 % of the leg's reach.
    base : bool
        Draw the body (a plate under frame 0).
    labels : bool
        Label the joints.
    """
    q = np.asarray(q, dtype=float)
    T = kinematics.frame_transforms(q, leg)
    origins = np.array([t[:3, 3] for t in T]) if points is None else np.asarray(points, dtype=float)
    reach = float(leg.reach)
    triad = 0.10 * reach if triad is None else triad
    radius = 0.025 * reach if radius is None else radius
    O_mm = MM_PER_M * origins
    if base:
        s = 0.25 * reach * MM_PER_M
        corners = np.array([[-s, -s], [s, -s], [s, s], [-s, s], [-s, -s]])
        ax.plot(corners[:, 0] - s * 0.2, corners[:, 1], np.zeros(5), color="0.3", lw=1.2)
        ax.plot_surface(np.array([[-1.2 * s, 0.8 * s], [-1.2 * s, 0.8 * s]]),
                        np.array([[-s, -s], [s, s]]), np.zeros((2, 2)), color="0.85", alpha=0.3 * alpha)
    for i in range(3):
        _rod(ax, O_mm[i], O_mm[i + 1], MM_PER_M * radius, LINK_COLOURS[i], alpha)
    for i in range(3):
        z = T[i][:3, 2]
        seg = np.array([O_mm[i] - MM_PER_M * 0.6 * triad * z, O_mm[i] + MM_PER_M * 0.6 * triad * z])
        ax.plot(*seg.T, color="k", lw=2.5, alpha=alpha, solid_capstyle="round")
        ax.scatter(*O_mm[i], color="k", s=30, alpha=alpha, depthshade=False)
        if labels:
            ax.text(*(O_mm[i] + MM_PER_M * 0.3 * triad * np.array([0, 0, 1])), JOINT_NAMES[i], fontsize=7)
    ax.scatter(*O_mm[3], color="tab:red", s=25, alpha=alpha, depthshade=False)
    if frames:
        for i in range(4):
            for k in range(3):
                tip = O_mm[i] + MM_PER_M * triad * T[i][:3, k]
                ax.plot(*np.array([O_mm[i], tip]).T, color=TRIAD_COLOURS[k], lw=1.2, alpha=alpha)
    if com is not None:
        C = MM_PER_M * com_positions(q, leg, np.asarray(com, dtype=float))
        ax.scatter(*C.T, marker="o", s=40, facecolor="w", edgecolor="k", linewidth=1.2, alpha=alpha,
                   depthshade=False)
        ax.scatter(*C.T, marker="o", s=6, color="k", alpha=alpha, depthshade=False)


def _leg_axes(ax, bounds_mm):
    """Equal scaling, the same cube for every pose of a run (points in mm); few, small tick labels."""
    equal_axes_3d(ax, bounds_mm, margin=0.08)
    ax.set_xlabel("x [mm]", labelpad=-4)
    ax.set_ylabel("y [mm]", labelpad=-4)
    ax.set_zlabel("z [mm]", labelpad=-4)
    ax.tick_params(labelsize=6, pad=-2)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))  # fewer labels: text is most of a frame's drawing time


def _run_points(results):
    """Origins of frames 0..3 per point of a run, shape (N, 4, 3), in m, from the FMU's outputs."""
    n = len(results.time)
    return np.stack([np.zeros((n, 3)), results.knee, results.ankle, results.foot], axis=1)


def _run_leg(results):
    """The leg a run was made with (its lengths; the study's for a run that does not say)."""
    lengths = results.meta.get("lengths_m")
    return STUDY_LEG if not lengths else Leg(tuple(lengths))


def _bounds(results):
    P = MM_PER_M * _run_points(results).reshape(-1, 3)
    reach = MM_PER_M * float(_run_leg(results).reach)
    plate = np.array([[-0.3 * reach, -0.25 * reach, 0.0], [0.2 * reach, 0.25 * reach, 0.0]])
    return np.vstack([P, MM_PER_M * results.foot_des, plate])


def _draw_path(ax, results, k=None):
    ax.plot(*(MM_PER_M * results.foot_des).T, "--", color="tab:blue", lw=1.2, label="desired foot path")
    upto = len(results.time) if k is None else k + 1
    ax.plot(*(MM_PER_M * results.foot[:upto]).T, "-", color="tab:red", lw=1.0, label="foot (FMU)")


def instants(results, n=6):
    """Indices of ``n`` evenly spaced points of the run, first and last included: 1D int array."""
    return np.unique(np.round(np.linspace(0, len(results.time) - 1, n)).astype(int))


def stills_figure(results, path, n=6, com=None, view=(22, -60)):
    """The leg at n instants of a run, side by side, drawn from the FMU's outputs.

    Parameters
    ----------
    results : cosim.engine.results.Results
    path : str
        Output file; the format follows its extension.
    n : int
        Number of instants (evenly spaced, first and last included).
    com : 2D array, shape (3, 3), optional
        Centres of mass in the links' joint frames (m); default: read from
        the run's FMU (:func:`cosim.fmi.params.body_coms`), none for the kinematic leg.
    view : (elevation, azimuth) in degrees
    """
    com = body_coms(results.meta.get("fmu")) if com is None else com
    leg = _run_leg(results)
    idx = instants(results, n)
    cols = min(3, len(idx))
    rows = int(np.ceil(len(idx) / cols))
    fig = new_figure(figsize=(4.0 * cols, 3.9 * rows + 0.5))
    bounds = _bounds(results)
    pts = _run_points(results)
    for j, k in enumerate(idx):
        ax = fig.add_subplot(rows, cols, j + 1, projection="3d")
        _draw_path(ax, results)
        draw_leg(ax, results.q[k], leg, com=com, points=pts[k])
        _leg_axes(ax, bounds)
        ax.view_init(*view)
        ax.set_title(f"t = {results.time[k]:.2f} s", fontsize=9)
        if j == 0:
            ax.legend(loc="upper left", fontsize=7)
    legend = "links grey, joints black with their axes, DH frames x/y/z red/green/blue"
    legend += ", centres of mass white circles" if com is not None else ""
    fig.suptitle(f"The leg at {len(idx)} instants: {run_caption(results.meta)}\n{legend}", fontsize=9)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.03, top=0.9, wspace=0.05, hspace=0.12)
    save(fig, path, dpi=110)


def animate(results, path, frames=30, fps=8, com=None, view=(22, -60), dpi=90):
    """The whole run as an animated GIF (looping), subsampled to about ``frames`` frames.

    The axes, the desired path and the caption are drawn once; each frame
    replaces only the leg and the foot trace, renders the canvas and hands
    the pixels to Pillow, which writes the GIF. That keeps a run's GIF to a
    few seconds.

    Parameters
    ----------
    results : cosim.engine.results.Results
    path : str
        Output ``.gif``.
    frames : int
        Number of frames drawn, evenly spaced over the run, first and last included.
    fps : int
        Frames per second of the GIF (playback speed; each frame is labelled with its simulated time).
    com, view : as for :func:`stills_figure`
    dpi : int
    """
    from PIL import Image

    com = body_coms(results.meta.get("fmu")) if com is None else com
    leg = _run_leg(results)
    idx = instants(results, frames)
    pts = _run_points(results)
    fig = new_figure(figsize=(5.2, 5.2), dpi=dpi)
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.88)
    _leg_axes(ax, _bounds(results))
    ax.view_init(*view)
    ax.plot(*(MM_PER_M * results.foot_des).T, "--", color="tab:blue", lw=1.2, label="desired foot path")
    trace, = ax.plot([], [], [], "-", color="tab:red", lw=1.0, label="foot (FMU)")
    ax.legend(loc="upper left", fontsize=7)
    fixed_lines, fixed_collections = len(ax.lines), len(ax.collections)
    images = []
    for k in idx:
        for artist in ax.lines[fixed_lines:] + ax.collections[fixed_collections:] + ax.texts[:]:
            artist.remove()
        trace.set_data_3d(*(MM_PER_M * results.foot[:k + 1]).T)
        draw_leg(ax, results.q[k], leg, com=com, points=pts[k])
        ax.set_title(f"t = {results.time[k]:.2f} s of {results.time[-1]:.2f} s\n"
                     f"{os.path.basename(str(results.meta.get('fmu')))}, scenario "
                     f"'{results.meta.get('scenario')}'", fontsize=8)
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        images.append(Image.fromarray(rgba[..., :3]).convert("P", palette=Image.Palette.ADAPTIVE, colors=128))
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:],
                   duration=int(round(1000 / fps)), loop=0)
