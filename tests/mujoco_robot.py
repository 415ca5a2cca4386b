"""The hexapod in MuJoCo, an independent engine, built from our URDF: a plant for cosim.hexapod.dynamic_walk.

MuJoCo reads the URDF of ``python -m cosim urdf`` (links' bodies from the dynamic leg FMU); here it gets a
free joint on the body, a ground plane, a small sphere at each foot, the servos' rotor inertia (joint
armature) and friction (joint damping), and the servos' PI speed loops with their torque limit, computed at
every MuJoCo step. Contact is MuJoCo's own soft contact with a direct stiffness and damping (``solref``
negative), not our contact law. Test helper, not part of the package.
"""

import math

import mujoco
import numpy as np

from cosim import tables
from cosim.hexapod.robot_plant import READ
from cosim.hexapod.urdf import link_inertials, urdf_text

SERVO = {d.name: d.values for d in tables.SERVO}
JOINTS = ("hip", "knee", "ankle")
#: Radius of the foot spheres, m: the ground plane sits this much lower, so that a foot point at z = 0 touches.
FOOT_RADIUS = 1e-3


def build_model(robot, dyn_fmu, mu=tables.CONTACT.mu, stiffness=tables.CONTACT.stiffness,
                damping=tables.CONTACT.damping, impedance=0.999, timestep=2.5e-4):
    spec = mujoco.MjSpec.from_string(urdf_text(robot, link_inertials(dyn_fmu, robot)))
    spec.option.timestep = timestep
    spec.option.gravity = [0.0, 0.0, -tables.GRAVITY]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    # Friction as hard as the normal contact is soft (MuJoCo's impratio, recommended with elliptic cones to keep
    # feet from slipping): our stance feet stick, and MuJoCo's default (1) lets a loaded foot creep.
    spec.option.impratio = 10.0
    spec.body("body").add_freejoint()
    # Direct stiffness and damping (negative solref) at a constant impedance: MuJoCo's static compliance
    # depends on both (see calibrated_impedance).
    solref, solimp = [-stiffness, -damping], [impedance, impedance, 0.001, 0.5, 2.0]
    spec.worldbody.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1],
                            pos=[0, 0, -FOOT_RADIUS], friction=[mu, 0.0, 0.0], solref=solref, solimp=solimp,
                            condim=3)
    for i, rl in enumerate(robot.legs, 1):
        spec.body(f"leg{i}_tibia").add_geom(name=f"foot{i}", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                                            size=[FOOT_RADIUS, 0, 0], pos=[rl.leg.lengths[2], 0, 0], mass=0.0,
                                            friction=[mu, 0.0, 0.0], solref=solref, solimp=solimp, condim=3)
        for j, name in enumerate(JOINTS):
            joint = spec.joint(f"leg{i}_{name}")
            joint.armature = SERVO["J_rotor"][j] * SERVO["N"][j] ** 2
            joint.damping = [SERVO["b"][j], 0.0, 0.0]
            joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    # Every geom of the URDF's visuals/collisions but the feet and the ground stays out of contact.
    for g in spec.geoms:
        if g.name not in {"ground"} | {f"foot{i}" for i in range(1, 7)}:
            g.contype = g.conaffinity = 0
    return spec.compile()


def calibrated_impedance(robot, dyn_fmu, start_values, stiffness=tables.CONTACT.stiffness, probe=0.9):
    """The contact impedance at which MuJoCo's standing robot sinks as our contact law says: f_n / k per foot.

    MuJoCo's soft contact gives a static stiffness proportional to d / (1 - d) at impedance d (its
    constraint regulariser); measured once at ``probe``, then scaled to ``stiffness``.
    """
    plant = MujocoPlant(build_model(robot, dyn_fmu, impedance=probe), start_values)
    for _ in range(1500):
        plant.step(0.0, 1e-3)
    v = dict(zip(READ, plant.read()))
    k_probe = np.mean([v[f"leg{i}_f_z"] / -v[f"leg{i}_foot_z"] for i in range(1, 7)])
    ratio = probe / (1 - probe) * stiffness / k_probe
    return ratio / (1 + ratio)


class MujocoPlant:
    """The plant interface of :class:`cosim.hexapod.robot_plant.FMUPlant`, on MuJoCo."""

    def __init__(self, model, start_values):
        self.m, self.d = model, mujoco.MjData(model)
        sv = start_values
        m, d = self.m, self.d
        self.root = m.body("body").id
        self.qadr = np.array([m.jnt_qposadr[m.joint(f"leg{i}_{n}").id] for i in range(1, 7) for n in JOINTS])
        self.vadr = np.array([m.jnt_dofadr[m.joint(f"leg{i}_{n}").id] for i in range(1, 7) for n in JOINTS])
        self.feet = [m.geom(f"foot{i}").id for i in range(1, 7)]
        self.ground = m.geom("ground").id
        d.qpos[:3] = [sv["x_b"], sv["y_b"], sv["z_b"]]
        d.qpos[3:7] = [sv["qw_b"], sv["qx_b"], sv["qy_b"], sv["qz_b"]]
        d.qpos[self.qadr] = [sv[f"l{i}_{n}.phi"] for i in range(1, 7) for n in JOINTS]
        self.kp, self.ki, self.taw, self.stall = (np.array(list(SERVO[k]) * 6) for k in ("Kp", "Ki", "Taw", "tau_stall"))
        self.tau_i = np.zeros(18)
        self.tau = np.zeros(18)
        self.cmd = np.zeros(18)
        self.act = np.array([m.actuator(f"a{k}").id for k in range(18)]) if m.nu else None
        mujoco.mj_forward(m, d)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def write(self, commands):
        self.cmd = np.asarray(commands, dtype=float)

    def step(self, t, h):
        m, d = self.m, self.d
        for _ in range(max(1, round(h / m.opt.timestep))):
            w = d.qvel[self.vadr]
            demand = self.kp * (self.cmd - w) + self.tau_i
            self.tau = np.clip(demand, -self.stall, self.stall)
            self.tau_i += m.opt.timestep * (self.ki * (self.cmd - w) + (self.tau - demand) / self.taw)
            self.demand = demand
            d.qfrc_applied[:] = 0.0
            d.qfrc_applied[self.vadr] = self.tau
            mujoco.mj_step(m, d)

    def foot_forces(self):
        """The ground's force on each foot, world frame, (6, 3) N."""
        out = np.zeros((6, 3))
        f6 = np.zeros(6)
        for k in range(self.d.ncon):
            c = self.d.contact[k]
            pair = {c.geom1, c.geom2}
            if self.ground not in pair:
                continue
            foot = self.feet.index((pair - {self.ground}).pop())
            mujoco.mj_contactForce(self.m, self.d, k, f6)
            f = c.frame.reshape(3, 3).T @ f6[:3]  # on geom2 along the normal from geom1 to geom2
            out[foot] += f if c.geom2 == self.feet[foot] else -f
        return out

    def read(self):
        d = self.d
        w, x, y, z = d.qpos[3:7]
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        forces = self.foot_forces()
        normal = forces[:, 2]
        values = {"body_x": d.qpos[0], "body_y": d.qpos[1], "body_z": d.qpos[2], "body_roll": roll,
                  "body_pitch": pitch, "body_yaw": yaw}
        com = d.subtree_com[self.root]
        values.update(com_x=com[0], com_y=com[1], com_z=com[2])
        q, qd = d.qpos[self.qadr], d.qvel[self.vadr]
        sat = (np.abs(getattr(self, "demand", np.zeros(18))) > self.stall).astype(float)
        for i in range(6):
            for j in range(3):
                k = 3 * i + j
                values[f"leg{i + 1}_q_{j + 1}"], values[f"leg{i + 1}_qd_{j + 1}"] = q[k], qd[k]
                values[f"leg{i + 1}_tau_{j + 1}"], values[f"leg{i + 1}_sat_{j + 1}"] = self.tau[k], sat[k]
            for c, a in enumerate("xyz"):
                values[f"leg{i + 1}_foot_{a}"] = d.geom_xpos[self.feet[i]][c]
                values[f"leg{i + 1}_f_{a}"] = forces[i, c]
            values[f"leg{i + 1}_f_n"] = normal[i]
            values[f"leg{i + 1}_f_t"] = float(np.hypot(forces[i, 0], forces[i, 1]))
            values[f"leg{i + 1}_contact"] = float(normal[i] > 0)
        return np.array([values[n] for n in READ])

    def stall_torques(self):
        return list(SERVO["tau_stall"])

    def total_mass(self):
        return float(self.m.body_subtreemass[self.root])
