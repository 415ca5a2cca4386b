"""The hexapod as URDF, for ROS, MuJoCo, Pinocchio and other rigid-body tools.

Per leg i (robot-file order, 1..6) the chain is::

    body --(fixed mount)--> [leg{i}_hip]  -> leg{i}_coxa
         --Trans_x(L1) Rot_x(-pi/2)--> [leg{i}_knee]  -> leg{i}_femur
         --Trans_x(L2)-->              [leg{i}_ankle] -> leg{i}_tibia
         --Trans_x(L3)--> (fixed leg{i}_foot_joint)   -> leg{i}_foot

Each revolute joint turns about its z axis by the study's theta_i: the DH
transform ``Rot_z(theta_i) Trans_x(a_i) Rot_x(alpha_i)`` is the joint's
rotation followed by the next joint's fixed origin, so a URDF joint angle of
zero is the DH theta of zero. The hip joints sit on the mounts
``Trans(x, y, z) Rot_z(yaw)`` of the robot file; the body is the root link,
so the URDF's frame is the body frame. A link's frame is its joint frame
(x along the link, z on the joint axis): the frame the dynamic leg resolves
its bodies in, so the masses, centres of mass and inertias are its
parameters as they are (:func:`link_inertials`). The body link is a uniform
box spanning the hips, 40 mm thick, of the robot file's body mass.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

import numpy as np

from cosim import tables
from cosim.leg import kinematics

#: Link names of a leg, proximal to distal.
LINK_NAMES = ("coxa", "femur", "tibia")
#: Joint names of a leg, hip to ankle.
JOINT_NAMES = ("hip", "knee", "ankle")
#: Thickness of the body's box, m.
BODY_THICKNESS = 0.04



#: The servos' stall torque (N m) and no-load speed (rad/s, stall torque over friction) per joint, the URDF's
#: effort and velocity limits: the dynamic leg's defaults (cosim.tables.SERVO).
_SERVO = {d.name: d.values for d in tables.SERVO}
STALL = _SERVO["tau_stall"]
NO_LOAD_SPEED = tuple(t / b for t, b in zip(_SERVO["tau_stall"], _SERVO["b"]))

def link_inertials(dynamic_fmu, robot):
    """Mass, centre of mass and inertia of every link of every leg, read from the dynamic leg FMU.

    The FMU computes its bodies from its link lengths (tubes scale with
    them, servos do not), so each leg's are read from an instance set to
    that leg's lengths.

    Parameters
    ----------
    dynamic_fmu : str
        ``fmus/HexapodLegDynamic.fmu``.
    robot : Robot

    Returns
    -------
    list of 6 lists of 3 tuples (mass kg, com (3,) m, inertia (3, 3) kg m^2)
    """
    from cosim.fmi.fmu import CoSimulationFMU
    from cosim.fmi.leg_fmu import start_values
    from cosim.fmi.params import link_bodies

    out, cache = [], {}
    for rl in robot.legs:
        key = rl.leg.lengths
        if key not in cache:
            with CoSimulationFMU(dynamic_fmu, start_values=start_values(rl.leg), instance_name="inertials") as fmu:
                masses, coms, inertias = link_bodies(fmu)
            cache[key] = [(float(masses[i]), coms[i], inertias[i]) for i in range(3)]
        out.append(cache[key])
    return out


def _origin(xyz, rpy=(0.0, 0.0, 0.0)):
    return (f'<origin xyz="{xyz[0]:.17g} {xyz[1]:.17g} {xyz[2]:.17g}" '
            f'rpy="{rpy[0]:.17g} {rpy[1]:.17g} {rpy[2]:.17g}"/>')


def _inertial(mass, com, inertia):
    I = inertia
    return (f"    <inertial>{_origin(com)}<mass value=\"{mass:.17g}\"/>"
            f"<inertia ixx=\"{I[0][0]:.17g}\" ixy=\"{I[0][1]:.17g}\" ixz=\"{I[0][2]:.17g}\" "
            f"iyy=\"{I[1][1]:.17g}\" iyz=\"{I[1][2]:.17g}\" izz=\"{I[2][2]:.17g}\"/></inertial>")


def body_box(robot):
    """The body link's inertial: (mass kg, com (3,) m, inertia (3, 3) kg m^2) of a box spanning the hips."""
    xs = [rl.mount.x for rl in robot.legs]
    ys = [rl.mount.y for rl in robot.legs]
    a, b, c = max(xs) - min(xs), max(ys) - min(ys), BODY_THICKNESS
    m = robot.body_mass
    inertia = np.diag([m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12])
    return m, np.array(robot.body_com), inertia


def urdf_text(robot, inertials):
    """The URDF document of ``robot`` with link inertials ``inertials`` (see :func:`link_inertials`).

    Returns
    -------
    str
    """
    lines = ['<?xml version="1.0"?>',
             f"<!-- {robot.name}: written by python -m cosim urdf; SI units (m, rad, kg). -->",
             f"<robot name={quoteattr(robot.name.replace(' ', '_'))}>"]
    m, com, inertia = body_box(robot)
    lines += ['  <link name="body">', _inertial(max(m, 1e-9), com, inertia), "  </link>"]
    for i, rl in enumerate(robot.legs, 1):
        dh = kinematics.dh_table(rl.leg)
        # Fixed origins of the three joints and the foot in the previous link's frame: DH Trans_x(a) Rot_x(alpha).
        origins = [((rl.mount.x, rl.mount.y, rl.mount.z), (0.0, 0.0, rl.mount.yaw)),
                   ((dh[0].a, 0.0, 0.0), (dh[0].alpha, 0.0, 0.0)),
                   ((dh[1].a, 0.0, 0.0), (dh[1].alpha, 0.0, 0.0))]
        parent = "body"
        for j in range(3):
            link = f"leg{i}_{LINK_NAMES[j]}"
            mass, c, I = inertials[i - 1][j]
            lo, hi = rl.leg.qlim[j]
            lines += [f'  <link name="{link}">', _inertial(mass, c, I), "  </link>",
                      f'  <joint name="leg{i}_{JOINT_NAMES[j]}" type="revolute">',
                      f'    <parent link="{parent}"/><child link="{link}"/>',
                      f"    {_origin(*origins[j])}",
                      '    <axis xyz="0 0 1"/>',
                      f'    <limit lower="{lo:.17g}" upper="{hi:.17g}" effort="{STALL[j]:g}" '
                      f'velocity="{NO_LOAD_SPEED[j]:.3g}"/>',
                      "  </joint>"]
            parent = link
        lines += [f'  <link name="leg{i}_foot"/>',
                  f'  <joint name="leg{i}_foot_joint" type="fixed">',
                  f'    <parent link="{parent}"/><child link="leg{i}_foot"/>',
                  f"    {_origin((dh[2].a, 0.0, 0.0))}",
                  "  </joint>"]
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
