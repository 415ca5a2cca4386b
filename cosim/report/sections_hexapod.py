"""Report section 11: the hexapod walking (issue 11) and carrying its weight (issue 12).

Walks made when the report is made: every standard gait once (one cycle,
kinematic leg FMU) for the gait diagrams, footprints, stability margins,
slip and joint speeds; one tripod cycle with the dynamic leg for the servo
torques and the force distribution. The payload per gait is read from
``reports/payload/GAIT/payload.json`` (``make payload``) when it was made
with the same dynamic FMU (SHA-256); the report does not run the minutes of
bisection itself.

:func:`hexapod_walks` runs the walks, :func:`hexapod_section` writes the HTML.
"""

from __future__ import annotations

import io
import json
import os

import numpy as np

from cosim import tables
from cosim.engine.results import file_sha256
from cosim.figures.common import png_bytes
from cosim.hexapod.gait import GAITS, WalkCommand, plan_walk
from cosim.report.html import esc, figure, p, table

#: Where ``make payload`` writes each gait's answer.
PAYLOAD_DIR = os.path.join("reports", "payload")

#: The commands of the report's walks: the walk's defaults, one cycle.
COMMAND = WalkCommand(cycles=1.0)


def hexapod_walks(fmu, dynamic_fmu, robot=None, step=tables.STEP, command=COMMAND):
    """The section's walks: ``{gait: WalkResults}`` on the kinematic leg, and the dynamic tripod walk.

    Returns
    -------
    kinematic : dict of str to WalkResults
    dynamic : WalkResults
    """
    from cosim.hexapod.robot import load_robot
    from cosim.hexapod.walk import walk

    r = load_robot() if robot is None else robot
    kinematic = {name: walk(r, g, command, fmu, step=step) for name, g in GAITS.items()}
    dynamic = walk(r, GAITS["tripod"], command, dynamic_fmu, step=step)
    return kinematic, dynamic


def inertial_share(robot, command=COMMAND, step=tables.STEP):
    """Largest planned accelerations as a share of g, per gait: the inertial forces the quasi-static body neglects.

    The body's acceleration is the second difference of its planned path;
    the centre of mass's includes the legs' own motion (the swings).

    Returns
    -------
    dict of str to (body share, centre-of-mass share), each ``max |a| / g``
    """
    from cosim.hexapod.loads import G
    from cosim.hexapod.walk import leg_masses, robot_com

    mass = leg_masses(robot, None, [rl.leg for rl in robot.legs])
    out = {}
    for name, g in GAITS.items():
        plan = plan_walk(robot, g, command, step)
        a_body = np.diff(plan.body[:, :3], 2, axis=0) / step ** 2
        a_com = np.diff(robot_com(robot, plan.body_T, plan.q_path, mass), 2, axis=0) / step ** 2
        out[name] = (float(np.linalg.norm(a_body, axis=1).max()) / G, float(np.linalg.norm(a_com, axis=1).max()) / G)
    return out


def read_payloads(dynamic_fmu, directory=PAYLOAD_DIR):
    """``{gait: payload.json content or None}`` for each standard gait: None if absent or made with another FMU."""
    sha = file_sha256(dynamic_fmu)
    out = {}
    for name in GAITS:
        path = os.path.join(directory, name, "payload.json")
        try:
            with open(path, encoding="utf-8") as f:
                data = json.load(f)
        except (OSError, ValueError):
            data = None
        out[name] = data if data is not None and data.get("fmu_sha256") == sha else None
    return out


def _png(draw, *args):
    buf = io.BytesIO()
    draw(*args, buf)
    return buf.getvalue()


def _viewer(res, figure_number, n):
    """The walk ``res`` in the interactive 3D viewer (cosim.figures.viewer), as a numbered figure."""
    from cosim.figures import viewer

    if not viewer.available():
        return p("(The interactive 3D view of this walk needs three.js: <code>make setup</code> fetches it.)")
    n[0] += 1
    return (f'<figure id="fig-{figure_number}-viewer" class="viewer">'
            + viewer.fragment(viewer.walk_data(res), element_id=f"viewer-{figure_number}", height="560px")
            + f"<figcaption><b>Figure {figure_number}.{n[0]}</b>: tripod, dynamic leg, interactive (drawn by "
            "three.js from the walk's outputs): drag to orbit, scroll to zoom, the slider or the step buttons for "
            "the time; support polygon in grey, the centre of mass's ground projection as a cross, the ground's "
            "force on each foot as a red arrow, beside it the gait diagram, the stability margin and the servo "
            "torques with a cursor at the time shown. The same viewer as <code>make walk</code>'s "
            "<code>walk.html</code>. In the PDF: see report.html.</figcaption></figure>")


def hexapod_section(kinematic, dynamic, robot, payloads, inertia, figure_number="11"):
    """The section's HTML.

    Parameters
    ----------
    kinematic : dict of str to WalkResults
        One walk per gait, kinematic leg.
    dynamic : WalkResults
        The tripod walk with the dynamic leg.
    robot : Robot
    payloads : dict of str to dict or None
        From :func:`read_payloads`.
    inertia : dict
        From :func:`inertial_share`.
    """
    from cosim.figures import hexapod as hf
    from cosim.figures import hexapod_loads as hl

    n = [0]

    def fig(png, caption, fid):
        n[0] += 1
        return figure(png, f"<b>Figure {figure_number}.{n[0]}</b>: {caption}", fid)

    out = [p(
        f"The study's leg, six times: the robot file <code>{esc(os.path.basename(robot.source))}</code> "
        f"({esc(robot.name)}) mounts six copies of the leg on one body ({robot.body_mass:.2f} kg without the legs), "
        "front and rear legs angled 45°, middle legs sideways; each leg is one instance of the leg FMU with its own "
        "closed-loop controller, stepped in lockstep by the master. The legs have the report's link lengths, "
        f"L1, L2, L3 = {', '.join(f'{1e3 * x:g}' for x in robot.legs[0].leg.lengths)} mm; the walks below were run "
        "when the report "
        f"was made: every gait for one cycle at {1e3 * COMMAND.speed:g} mm/s, stride "
        f"{1e3 * COMMAND.stride:g} mm, step height {1e3 * COMMAND.step_height:g} mm, on the kinematic leg; then "
        "the tripod on the dynamic leg, its stance feet carrying the robot's weight (docs/hexapod.md).")]
    rows = []
    for i, rl in enumerate(robot.legs):
        rows.append([f"leg{i + 1} {esc(rl.name)}", f"{1e3 * rl.mount.x:.0f}", f"{1e3 * rl.mount.y:.0f}",
                     f"{np.rad2deg(rl.mount.yaw):.0f}", f"{1e3 * rl.neutral[0]:.1f}", f"{1e3 * rl.neutral[1]:.1f}",
                     ", ".join(f"{x:.1f}" for x in np.rad2deg(rl.leg.q0))])
    out.append(table(["leg", "mount x [mm]", "mount y [mm]", "yaw [°]", "neutral x [mm]", "neutral y [mm]",
                      "standing θ [°]"], rows))
    out.append(fig(png_bytes(hl.layout_figure(robot)),
                   "the robot from above: hips (squares) on the body, each leg's rest direction, neutral feet.",
                   "fig-11-layout"))
    rows = []
    for name, res in kinematic.items():
        s = res.summary()
        rows.append([name, f"{s['duty_factor']:.3f}", f"{s['cycle_time_s']:.3f}", f"{1e3 * s['distance_m']:.1f}",
                     f"{s['min_stability_margin_mm']:.2f}", f"{1e3 * s['max_stance_slip_mm']:.4f}",
                     f"{s['max_tracking_error_mm']:.4f}", f"{s['max_joint_speed_rad_s']:.3f}",
                     ", ".join(s["limits_acted"]) or "none"])
    out.append(p("Per gait (kinematic leg): the static stability margin is the signed distance from the centre "
                 "of mass's ground projection to the nearest edge of the support polygon (convex hull of the "
                 "stance feet); the stance slip is the largest distance a foot moves in the world between its "
                 "touch-down and lift-off."))
    out.append(table(["gait", "duty", "cycle [s]", "distance [mm]", "min margin [mm]", "max slip [µm]",
                      "max tracking error [mm]", "max joint speed [rad/s]", "limits acted"], rows))
    for name, res in kinematic.items():
        out.append(fig(_png(hf.gait_figure, res), f"{esc(name)} gait: the gait diagram.", f"fig-11-gait-{name}"))
    for name, res in kinematic.items():
        out.append(fig(_png(hf.footprint_figure, res), f"{esc(name)} gait: footprints, body and centre-of-mass "
                       "paths, support polygons.", f"fig-11-footprints-{name}"))
    out.append(fig(png_bytes(hl.margins_figure(kinematic)), "the stability margin of every gait's walk.",
                   "fig-11-margins"))

    # The loads: the dynamic tripod.
    s = dynamic.summary()
    w = s["weakest_joint"]
    out.append(p(
        f"<b>Loads.</b> With the dynamic leg the stance feet carry the robot's {s['total_mass_kg']:.3f} kg (body "
        "and legs): at every communication step the weight is shared over the stance feet by vertical forces "
        "that balance it with no moment about the centre of mass (least norm with more than three feet), and "
        "each leg's FMU gets its foot's force in its base frame. In the tripod walk the largest foot force is "
        f"{s['max_foot_force_N']:.2f} N and the weakest joint is the {esc(w['leg'])} {esc(w['joint'])} at "
        f"{w['peak_torque_Nm']:.3f} N·m, {100 * w['peak_share_of_stall']:.1f} % of its stall torque"
        + ("; a servo saturated." if s["saturated"] else "; no servo saturated.")))
    rows = []
    for j in s["servo_loads"]["joints"]:
        rows.append([esc(j["leg"]), j["joint"], f"{j['peak_torque_Nm']:.3f}", f"{100 * j['peak_share_of_stall']:.1f}",
                     f"{100 * j['saturated_fraction']:.1f}"])
    out.append(table(["leg", "joint", "peak |τ| [N·m]", "of stall [%]", "time saturated [%]"], rows,
                     left_columns=(0, 1)))
    out.append(fig(png_bytes(hl.torque_figure(dynamic)), "tripod, dynamic leg: every servo's torque over the "
                   "gait cycle against its stall torque.", "fig-11-torques"))
    out.append(fig(png_bytes(hl.force_figure(dynamic)), "tripod, dynamic leg: the force distribution over the "
                   "walk.", "fig-11-forces"))
    out.append(_viewer(dynamic, figure_number, n))
    out.append(p(
        "The body is quasi-static: its accelerations are not fed back into the feet's forces. At these commands "
        "the planned body accelerates by at most "
        + ", ".join(f"{100 * b:.2f} % of g ({esc(name)})" for name, (b, _) in inertia.items())
        + "; with the legs' own motion (the swings) the centre of mass by at most "
        + ", ".join(f"{100 * c:.2f} %" for _, (_, c) in inertia.items())
        + ": the neglected inertial forces are that share of the weight."))
    rows, missing = [], []
    for name, data in payloads.items():
        if data is None:
            missing.append(name)
            continue
        rows.append([name, f"{data['payload_kg']:.3f}", f"{data['payload_total_kg']:.3f}",
                     f"{esc(data['limiting_leg'])} {esc(data['limiting_joint'])}", str(data["evaluations"]),
                     f"{1e3 * data['command']['speed']:g}"])
    if rows:
        out.append(p("<b>Payload.</b> The largest body mass at which no servo saturates over a walk of one cycle "
                     "(bisection over dynamic walks to 1 % or 10 g, <code>make payload</code>), read from "
                     f"<code>{esc(PAYLOAD_DIR)}/GAIT/payload.json</code> made with this dynamic FMU:"))
        out.append(table(["gait", "payload (body) [kg]", "robot with legs [kg]", "limiting joint", "walks",
                          "speed [mm/s]"], rows, left_columns=(0, 3)))
    if missing:
        out.append(p(f"Payload for {', '.join(missing)}: no <code>payload.json</code> made with this dynamic FMU "
                     f"(SHA-256) under <code>{esc(PAYLOAD_DIR)}</code>; <code>make payload "
                     f"PAYLOAD_GAITS=\"{' '.join(missing)}\"</code> makes it (about ten one-cycle walks per gait; "
                     "<code>make payload</code> alone does tripod and wave), then make the report again."))
    return "".join(out)
