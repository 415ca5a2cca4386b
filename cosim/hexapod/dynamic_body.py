"""The dynamic robot (``fmus/HexapodRobotDynamic.fmu``): its data for the Modelica template and its interface names.

The model ``HexapodLeg.RobotDynamic`` (rendered by ``make generate`` from
``modelica/templates/RobotDynamic.mo.in``) is the whole hexapod with its own
physics: a free-floating body (position, unit quaternion, twist), the six
dynamic legs of ``LegDynamic`` on their mounts, and compliant foot-ground
contact with regularised Coulomb friction against an inclined plane. Its
forward dynamics is explicit (rumoca 0.9.20 leaves implicit linear systems
unmoved): each leg's 3x3 mass matrix is inverted in closed form and the legs
are eliminated onto the body (a Schur complement), whose 6x6 system is then
solved by 3x3 blocks; see the model's Documentation.

Frames: world z up; the body's pose is ``Trans(x, y, z) R(Q)``; the ground
plane passes through ``(0, 0, z_ground)`` with the normal
``Rot_y(slope_y) Rot_x(slope_x) e_z``. Units: m, rad, kg, N, s.
"""

from __future__ import annotations

from types import SimpleNamespace

#: Inputs: leg i (1..6), joint j (1..3) speed command, rad/s.
COMMAND = "leg{i}_qdot_cmd_{j}"
#: Body outputs: position (m), orientation (rad, quaternion), twist (world frame, m/s and rad/s).
BODY_POSITION = ("body_x", "body_y", "body_z")
BODY_ANGLES = ("body_roll", "body_pitch", "body_yaw")
BODY_QUATERNION = ("body_qw", "body_qx", "body_qy", "body_qz")
BODY_TWIST = ("body_vx", "body_vy", "body_vz", "body_wx", "body_wy", "body_wz")
#: The whole robot's centre of mass, world frame, m.
COM = ("com_x", "com_y", "com_z")
#: Per leg i: joint angles, speeds, torques, saturation flags (j = 1..3).
JOINT_OUTPUTS = ("leg{i}_q_{j}", "leg{i}_qd_{j}", "leg{i}_tau_{j}", "leg{i}_sat_{j}")
#: Per leg i: the foot (world, m) and the ground's force on it (world, N), normal and tangential parts, flag.
FOOT_OUTPUTS = ("leg{i}_foot_x", "leg{i}_foot_y", "leg{i}_foot_z", "leg{i}_f_x", "leg{i}_f_y", "leg{i}_f_z",
                "leg{i}_f_n", "leg{i}_f_t", "leg{i}_contact")
#: The states a run may start elsewhere (set by name before initialisation; rumoca freezes parameter-bound starts).
BODY_STATES = ("x_b", "y_b", "z_b", "vx_b", "vy_b", "vz_b", "qw_b", "qx_b", "qy_b", "qz_b", "wx_b", "wy_b", "wz_b")
JOINT_STATES = ("l{i}_hip.phi", "l{i}_knee.phi", "l{i}_ankle.phi")
SPEED_STATES = ("l{i}_hip.w", "l{i}_knee.w", "l{i}_ankle.w")
SERVO_STATES = ("l{i}_hip_servo.tau_i", "l{i}_knee_servo.tau_i", "l{i}_ankle_servo.tau_i")


def names(pattern, legs=6, joints=3):
    """Every name of ``pattern`` (with ``{i}`` leg 1..legs and optionally ``{j}`` joint 1..joints), leg-major."""
    if "{j}" not in pattern:
        return [pattern.format(i=i) for i in range(1, legs + 1)]
    return [pattern.format(i=i, j=j) for i in range(1, legs + 1) for j in range(1, joints + 1)]


def template_data(robot=None):
    """What ``modelica/templates/RobotDynamic.mo.in`` needs of the robot file: body, mounts, lengths, standing pose.

    Parameters
    ----------
    robot : Robot, optional
        Default: the default robot file.

    Returns
    -------
    SimpleNamespace
        ``body_mass`` (kg), ``body_com`` (3 m), ``body_inertia`` ((3, 3) kg m^2, the URDF's box about
        the centre of mass), ``height`` (m, the body frame above the ground when standing) and
        ``legs``: per leg ``i`` (1..6), ``name``, ``mount`` (x, y, z m, yaw rad), ``lengths`` (3 m),
        ``q0`` (3 rad, the standing angles).
    """
    from cosim.hexapod.robot import load_robot
    from cosim.hexapod.urdf import body_box

    robot = load_robot() if robot is None else robot
    m, com, inertia = body_box(robot)
    # The standing angles to 12 digits: computed (the mounts' rotations through numpy's matrix products, then
    # the inverse kinematics), their last bits differ between CPUs (OpenBLAS picks its kernels by CPU), and
    # the generated file must be the same on every machine. They are the FMU's defaults only: a walk sets
    # its plan's own angles as start values.
    legs = [SimpleNamespace(i=i, name=rl.name, mount=(rl.mount.x, rl.mount.y, rl.mount.z, rl.mount.yaw),
                            lengths=tuple(rl.leg.lengths), q0=tuple(float(f"{q:.12g}") for q in rl.leg.q0))
            for i, rl in enumerate(robot.legs, 1)]
    return SimpleNamespace(body_mass=float(m), body_com=tuple(float(c) for c in com),
                           body_inertia=[[float(x) for x in row] for row in inertia],
                           height=float(robot.stance_height), legs=legs, sum=sum_of)


def sum_of(term, values, sep=" + "):
    """Modelica text: ``term`` once per value, each ``@`` replaced by it, joined by ``sep`` (templates have no comprehensions)."""
    return sep.join(term.replace("@", str(v)) for v in values)
