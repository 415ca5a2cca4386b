"""The report's figures, each returned as PNG bytes (axes with units, legends).

* :func:`singularity_map` -- the study's Figure 2, with the singular curves solved exactly;
* :func:`leg_drawing` -- the leg in a configuration with its DH frames as triads;
* :func:`loop_diagram` -- the co-simulation loop (FMU, master, controller, signals);
* :func:`foot_path` and :func:`time_histories` -- a co-simulation run (the study's Figure 8);
* :func:`comparison_figure` -- the ideal against the dynamic leg on one scenario (section 9).
"""

from __future__ import annotations

import numpy as np
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

from cosim.figures.common import drawn_png, equal_axes_3d, fmu_label, new_figure, png_bytes
from cosim.figures.foot_path import foot_path_figure
from cosim.leg import kinematics, symbolic
from cosim.units import mm_list

JOINT_NAMES = ("hip", "knee", "ankle")


def singularity_map(leg, joint_path=None):
    """The determinant det J_v over theta_2, theta_3 in [-360, 360] deg with every singular family drawn exactly.

    The families are solved analytically (see :mod:`cosim.leg.symbolic`):
    theta_3 = k pi lines, the foot-on-hip-axis curve
    theta_3 = +/- arccos(-(L1 + L2 cos theta_2) / L3) - theta_2 + 2 pi n, and
    the rank-1 points where both meet. The background is the normalised
    determinant det J_v / (L2 L3 (L1 + L2 + L3)) on a grid, for orientation only.

    Parameters
    ----------
    leg : Leg
        Its link lengths (m); its initial angles q0 (rad) are marked.
    joint_path : 2D array (N, 3), rad, optional -- a run's joint angles, drawn
    """
    L1, L2, L3 = leg.lengths
    q0 = leg.q0
    lim = 2 * np.pi
    fig = new_figure(figsize=(7.6, 6.4), constrained_layout=True)
    ax = fig.add_subplot()
    g = np.linspace(-lim, lim, 361)
    T2, T3 = np.meshgrid(g, g)
    det = L2 * L3 * np.sin(T3) * (L1 + L2 * np.cos(T2) + L3 * np.cos(T2 + T3)) / (L2 * L3 * (L1 + L2 + L3))
    vmax = float(np.abs(det).max())
    mesh = ax.pcolormesh(np.rad2deg(T2), np.rad2deg(T3), det, cmap="RdBu_r", vmin=-vmax, vmax=vmax,
                         shading="auto", alpha=0.55, rasterized=True)
    cb = fig.colorbar(mesh, ax=ax, shrink=0.85)
    cb.set_label("det J_v / (L2 L3 (L1+L2+L3))  [1]")

    for k in range(-2, 3):
        stretched = k % 2 == 0
        ax.axhline(180 * k, color="k", lw=2.0 if stretched else 1.6, ls="-" if stretched else "--",
                   label=None if k not in (0, 1) else ("θ3 = 0 mod 360°: leg stretched (rank J_v = 2)" if stretched
                                                        else "θ3 = 180° mod 360°: leg folded (rank J_v = 2)"))
    first = True
    for lo, hi in symbolic.hip_axis_theta2_intervals(leg):
        # Cosine spacing resolves the square-root ends of arccos, where the two branches meet.
        s = np.linspace(0.0, 1.0, 1201)
        t2 = lo + (hi - lo) * 0.5 * (1 - np.cos(np.pi * s))
        plus, minus = symbolic.hip_axis_theta3(t2, leg)
        for m in range(-2, 3):
            for n in range(-3, 4):
                for branch in (plus, minus):
                    ax.plot(np.rad2deg(t2 + 2 * np.pi * m), np.rad2deg(branch + 2 * np.pi * n), color="tab:orange",
                            lw=2.0, label="foot on the hip axis: L1 + L2 cos θ2 + L3 cos(θ2+θ3) = 0 (rank 2)"
                            if first else None)
                    first = False
    pts = []
    for t3, denom in ((0.0, L2 + L3), (np.pi, L2 - L3)):
        if denom != 0 and abs(L1 / denom) <= 1:
            a = float(np.arccos(-L1 / denom))
            for m in range(-2, 3):
                for n in range(-2, 3):
                    for t2 in (a, -a):
                        pts.append((t2 + 2 * np.pi * m, t3 + 2 * np.pi * n))
    pts = np.array([p for p in pts if abs(p[0]) <= lim + 1e-9 and abs(p[1]) <= lim + 1e-9])
    if len(pts):
        ax.plot(*np.rad2deg(pts).T, "*", color="crimson", ms=13, mec="k", mew=0.6, ls="none",
                label="both at once: rank J_v = 1")
    if joint_path is not None:
        jp = np.rad2deg(np.asarray(joint_path))
        ax.plot(jp[:, 1], jp[:, 2], "-", color="tab:green", lw=3, label="simulated stroke (joint space)")
    ax.plot(np.rad2deg(q0[1]), np.rad2deg(q0[2]), "o", color="tab:green", mec="k", ms=8, ls="none",
            label=f"initial configuration ({np.rad2deg(q0[1]):.0f}°, {np.rad2deg(q0[2]):.0f}°)")
    ax.set_xlim(-360, 360)
    ax.set_ylim(-360, 360)
    ax.set_xticks(np.arange(-360, 361, 90))
    ax.set_yticks(np.arange(-360, 361, 90))
    ax.set_xlabel("θ2 (knee) [deg]")
    ax.set_ylabel("θ3 (ankle) [deg]")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_title(f"Singular configurations of J_v (any θ1), L1, L2, L3 = {mm_list(leg.lengths)} mm", fontsize=10)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), fontsize=8, ncol=1, framealpha=0.95)
    return png_bytes(fig)


def leg_drawing(q, leg, triad=None):
    """The leg at joint angles ``q`` (rad) with DH frames 0..3 as x/y/z triads: 3D view and leg-plane view.

    Parameters
    ----------
    q : 3 floats, rad
    leg : Leg
        Its link lengths, m.
    triad : float, optional
        Triad axis length in m (default a fifth of the leg's length).
    """
    frames = kinematics.frame_transforms(q, leg)
    P = 1e3 * np.array([T[:3, 3] for T in frames])
    size = 1e3 * (triad or leg.reach / 5)
    colors = ("tab:red", "tab:green", "tab:blue")
    fig = new_figure(figsize=(11, 5.0), constrained_layout=True)
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(*P.T, "-", color="0.25", lw=4, solid_capstyle="round", label="links 1–3")
    ax.plot(*P[:3].T, "o", color="k", ms=6, label="joint axes z0, z1, z2 (hip, knee, ankle)")
    ax.plot(*P[3], "s", color="tab:purple", ms=7, label="foot (frame 3 origin)")
    for i, T in enumerate(frames):
        for k in range(3):
            end = P[i] + size * T[:3, k]
            ax.plot(*np.column_stack([P[i], end]), color=colors[k], lw=1.6,
                    label=("x", "y", "z")[k] + "_i axis" if i == 0 else None)
        ax.text(*(P[i] + 0.25 * size * np.array([1, 1, 1])), f"{i}", fontsize=10, weight="bold")
    ax.set_xlabel("x0 [mm]")
    ax.set_ylabel("y0 [mm]")
    ax.set_zlabel("z0 [mm]")
    equal_axes_3d(ax, np.vstack([P, P + size, P - size]))
    ax.set_title("3D view, base frame 0", fontsize=10)
    ax.legend(loc="upper left", fontsize=7.5)

    # The leg moves in the vertical plane through z0 spanned by e_r = (cos t1, sin t1, 0) and z0.
    t1 = q[0]
    e_r = np.array([np.cos(t1), np.sin(t1), 0.0])
    ax2 = fig.add_subplot(1, 2, 2)
    r, z = P @ e_r, P[:, 2]
    ax2.plot(r, z, "-", color="0.25", lw=4, solid_capstyle="round", label="links 1–3")
    ax2.plot(r[:3], z[:3], "o", color="k", ms=6, label="joints (hip, knee, ankle)")
    ax2.plot(r[3], z[3], "s", color="tab:purple", ms=7, label="foot")
    for i, T in enumerate(frames):
        for k in range(3):
            d = T[:3, k]
            dr, dz = d @ e_r, d[2]
            if np.hypot(dr, dz) < 1e-9:
                # Axis normal to the leg plane: drawn as a dot (out of the page) or a cross (into it).
                n = np.cross(e_r, [0, 0, 1]) @ d
                ax2.plot(r[i], z[i], "o" if n > 0 else "x", mfc="none", color=colors[k], ms=11, mew=1.5)
            else:
                ax2.annotate("", xy=(r[i] + size * dr, z[i] + size * dz), xytext=(r[i], z[i]),
                             arrowprops=dict(arrowstyle="->", color=colors[k], lw=1.4))
        ax2.text(r[i] + 3, z[i] + 3, f"{i}", fontsize=10, weight="bold")
    ax2.axvline(0, color="0.5", ls=":", lw=1, label="hip axis z0")
    ax2.set_xlabel("r: horizontal distance from z0 in the leg plane [mm]")
    ax2.set_ylabel("z0 [mm]")
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.grid(True, alpha=0.3)
    ax2.set_title("Leg plane (axes normal to it: ⊙ out of, × into the page)", fontsize=10)
    ax2.legend(loc="best", fontsize=7.5)
    deg = ", ".join(f"{x:.0f}" for x in np.rad2deg(q))
    fig.suptitle(f"Leg at q = ({deg})°, L1, L2, L3 = {mm_list(leg.lengths)} mm; DH frames: x red, y green, z blue",
                 fontsize=10)
    return png_bytes(fig)


def loop_diagram(step, fmu_name):
    """Block diagram of one co-simulation step: trajectory, controller, master, FMU and their signals."""
    fig = new_figure(figsize=(10, 4.6), constrained_layout=True)
    ax = fig.add_subplot()
    ax.set_xlim(0, 100)
    ax.set_ylim(0, 50)
    ax.axis("off")

    def box(x, y, w, h, title, lines, color):
        ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.6", fc=color, ec="k", lw=1.2))
        ax.text(x + w / 2, y + h - 2.2, title, ha="center", va="top", fontsize=10, weight="bold")
        ax.text(x + w / 2, y + h - 6.8, "\n".join(lines), ha="center", va="top", fontsize=8.2)

    def arrow(a, b, label, offset=(0, 1.6), rad=0.0):
        ax.add_patch(FancyArrowPatch(a, b, arrowstyle="-|>", mutation_scale=14, lw=1.4, color="k",
                                     connectionstyle=f"arc3,rad={rad}"))
        ax.text((a[0] + b[0]) / 2 + offset[0], (a[1] + b[1]) / 2 + offset[1], label, ha="center",
                fontsize=8.2, color="navy")

    box(2, 30, 24, 17, "Desired path",
        ["cosim/leg/trajectory.py", "x_d(t_k) [m], chord velocity", "ẋ_d = (x_d(t_k+1) − x_d(t_k)) / h"], "#e8f1fb")
    box(37, 30, 25, 17, "Controller",
        ["cosim/control/", "solve J_v(q_k) q̇_k = ẋ_d,k (LU)", "stop if |det J_v| small"], "#eaf7e8")
    box(75, 30, 23, 17, "FMU (FMI 3.0 CS)", [fmu_name, "joints: θ̇_i = q̇_cmd,i", "rumoca RK45 inside each step"],
        "#fdf0e2")
    box(30, 3, 40, 14, "Master (cosim/engine/master.py)", [f"t_k = k·h, h = {1e3 * step:g} ms (never accumulated)",
                                                    "reads y_k, calls controller, writes u_k, fmi3DoStep(t_k, h)",
                                                    "inputs held over [t_k, t_k+1] (zero-order hold)"], "#f2f2f2")
    arrow((26.8, 38.5), (36.2, 38.5), "x_d, ẋ_d\n[m, m/s]", offset=(0, 1.4))
    arrow((62.8, 41), (74.2, 41), "u_k = q̇_cmd\n[rad/s]", offset=(0, 1.4))
    arrow((74.2, 35), (62.8, 35), "y_k = q [rad]", offset=(0, -3.6))
    arrow((86, 29), (70.6, 12), "foot x, knee, ankle [m]", offset=(9, -1), rad=-0.2)
    arrow((50, 17.6), (50, 29.2), "t_k, step h", offset=(6, 0))
    ax.set_title("One communication step of the co-simulation", fontsize=11)
    return png_bytes(fig)


def foot_path(results):
    """Desired vs simulated foot path (3D, top and side views, mm): :func:`cosim.figures.foot_path.foot_path_figure`."""
    return drawn_png(foot_path_figure, results)


def time_histories(results):
    """Tracking error, joint angles, joint speed commands and |det J_v| over time, for one run."""
    t = results.time
    fig = new_figure(figsize=(11, 6.4), constrained_layout=True)
    axs = fig.subplots(2, 2, sharex=True)
    ax = axs[0, 0]
    ax.plot(t, 1e6 * results.error, color="tab:red", label="|x − x_d| (FMU foot vs desired)")
    ax.set_ylabel("tracking error [µm]")
    ax.set_title("foot tracking error")
    ax = axs[0, 1]
    names = ("θ1 hip", "θ2 knee", "θ3 ankle")
    for i in range(3):
        ax.plot(t, np.rad2deg(results.q[:, i]), label=names[i])
    ax.set_ylabel("joint angle [deg]")
    ax.set_title("joint angles (FMU outputs q_1..q_3)")
    ax = axs[1, 0]
    for i in range(3):
        ax.plot(t, np.rad2deg(results.qdot_cmd[:, i]), label=names[i])
    ax.set_ylabel("joint speed command [deg/s]")
    ax.set_title("joint speeds (controller → FMU inputs)")
    ax = axs[1, 1]
    ax.plot(t, 1e9 * np.abs(results.det_Jv), color="tab:purple", label="|det J_v(q(t))|")
    ax.set_ylabel("|det J_v| [mm³]")
    ax.set_ylim(bottom=0)
    ax.set_title("distance from singularity along the path")
    for ax in axs.flat:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    for ax in axs[1]:
        ax.set_xlabel("time t [s]")
    meta = results.meta
    fig.suptitle(f"Run: scenario '{meta.get('scenario')}', step {1e3 * meta.get('step'):g} ms, {fmu_label(meta)}",
                 fontsize=9)
    return png_bytes(fig)


def comparison_figure(name, ideal, dyn, stall):
    """Foot error of both legs over time, and the dynamic leg's torques against the stall torque (PNG bytes).

    Parameters
    ----------
    name : str
        The scenario, for the titles.
    ideal, dyn : cosim.engine.results.Results
        The kinematic and the dynamic leg's runs (``dyn.outputs`` has ``tau_1..3``, N.m).
    stall : 1D array, shape (3,), N.m, or None
        The servos' stall torques (:func:`cosim.fmi.params.stall_torques`).
    """
    fig = new_figure(figsize=(9.5, 3.8), constrained_layout=True)  # ~0.75 scale on A4: 7 pt labels
    axes = fig.subplots(1, 2)
    ax = axes[0]
    ax.plot(ideal.time, 1e3 * ideal.error, color="tab:blue", lw=1.2, label="ideal leg (HexapodLeg)")
    ax.plot(dyn.time, 1e3 * dyn.error, color="tab:red", lw=1.2, label="dynamic leg (HexapodLegDynamic)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("foot tracking error [mm]")
    ax.set_title(f"{name}: foot tracking error", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax = axes[1]
    colours = ("tab:green", "tab:orange", "tab:purple")
    for j in range(3):
        ax.plot(dyn.time, dyn.outputs[f"tau_{j + 1}"], color=colours[j], lw=1.2, label=f"{JOINT_NAMES[j]} torque")
    if stall is not None:
        ax.axhline(stall.max(), color="k", ls="--", lw=1.0, label=f"± stall torque {stall.max():.2f} N·m")
        ax.axhline(-stall.max(), color="k", ls="--", lw=1.0)
        # Headroom above the stall line: the torques never go there, so the legend hides no data.
        ax.set_ylim(-1.15 * stall.max(), 1.75 * stall.max())
    ax.set_xlabel("time [s]")
    ax.set_ylabel("actuator torque [N·m]")
    ax.set_title(f"{name}: dynamic leg, servo torques", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=2, loc="upper center")
    return png_bytes(fig)
