"""The dynamic robot FMU as a walk's plant: what the walk reads from it, its start values, and the plant itself.

:class:`FMUPlant` opens ``fmus/HexapodRobotDynamic.fmu`` and gives the walk
(:func:`cosim.hexapod.dynamic_walk.walk_dynamic`) ``read``, ``write`` and
``step``; any object with the same methods stands in for it (MuJoCo, in the
tests). :func:`robot_start_values` says where the robot starts.

Units: SI (m, rad, s, kg, N).
"""

from __future__ import annotations

import numpy as np

from cosim.errors import FMUError
from cosim.fmi.fmu import CoSimulationFMU, non_finite_error
from cosim.hexapod import dynamic_body as db
from cosim.hexapod.ground import quaternion

#: The joints of a leg, in order (the FMU's names ``l{i}_<joint>``).
JOINTS = ("hip", "knee", "ankle")

#: What the walk reads from the robot at every point, in this order (the FMU's output names).
READ = (list(db.BODY_POSITION + db.BODY_ANGLES) + list(db.COM) + db.names("leg{i}_q_{j}") + db.names("leg{i}_qd_{j}")
        + db.names("leg{i}_tau_{j}") + db.names("leg{i}_sat_{j}")
        + [f"leg{i}_foot_{c}" for i in range(1, 7) for c in "xyz"]
        + [f"leg{i}_f_{c}" for i in range(1, 7) for c in "xyz"]
        + db.names("leg{i}_f_n") + db.names("leg{i}_f_t") + db.names("leg{i}_contact"))



def robot_start_values(robot, plan, payload_kg=0.0, payload_at=(0.0, 0.0, 0.0)):
    """Start values of the dynamic robot FMU for ``robot`` at the plan's first point: its data, pose and angles."""
    x, y, z, roll, pitch, yaw = plan.body[0]
    qw, qx, qy, qz = quaternion(roll, pitch, yaw)
    out = {"m_body": robot.body_mass, "com_body_x": robot.body_com[0], "com_body_y": robot.body_com[1],
           "com_body_z": robot.body_com[2], "m_payload": payload_kg, "payload_x": payload_at[0],
           "payload_y": payload_at[1], "payload_z": payload_at[2],
           "x_b": x, "y_b": y, "z_b": z, "qw_b": qw, "qx_b": qx, "qy_b": qy, "qz_b": qz}
    for i, rl in enumerate(robot.legs, 1):
        for k in range(3):
            out[f"leg{i}_L{k + 1}"] = rl.leg.lengths[k]
        out.update({f"leg{i}_mount_x": rl.mount.x, f"leg{i}_mount_y": rl.mount.y, f"leg{i}_mount_z": rl.mount.z,
                    f"leg{i}_mount_yaw": rl.mount.yaw})
        for j, name in enumerate(JOINTS):
            out[f"l{i}_{name}.phi"] = float(plan.q0[i - 1][j])
    return out


class FMUPlant:
    """The dynamic robot FMU as the walk's plant: ``read()`` the :data:`READ` values, ``write`` 18 commands, ``step``.

    Any object with these methods, ``stall_torques()`` and ``total_mass()`` and a context manager's
    ``__enter__``/``__exit__`` can stand in for it (an independent engine in the tests).
    """

    def __init__(self, path, start_values):
        self.path = path
        self.fmu = CoSimulationFMU(path, start_values=start_values, instance_name="robot")

    def __enter__(self):
        """Open and initialise the FMU."""
        self.fmu.__enter__()
        self.read = self.fmu.reader(READ)
        self._write = self.fmu.writer(db.names(db.COMMAND))
        self._step = self.fmu.stepper()
        return self

    def __exit__(self, *exc):
        """Close the FMU."""
        return self.fmu.__exit__(*exc)

    def write(self, commands):
        """Set the 18 servo speed commands (rad/s, leg-major)."""
        self._write(commands)

    def step(self, t, h):
        """One communication step from ``t`` of ``h`` s."""
        self._step(t, h)

    def stall_torques(self):
        """The servos' stall torques per joint, N m (3 values)."""
        return self.fmu.get([f"tau_stall_{j}" for j in (1, 2, 3)]).tolist()

    def total_mass(self):
        """The robot's mass with its payload, kg."""
        return float(self.fmu.get(["m_total"])[0])



def non_finite(plant, names, values, t):
    """The one-line FMUError of non-finite outputs read from ``plant`` at its time ``t`` (s)."""
    fmu = getattr(plant, "fmu", None)
    if fmu is not None:
        return non_finite_error(fmu, names, values, t)
    bad = next(n for n, v in zip(names, values) if not np.isfinite(v))
    return FMUError(f"the robot plant returned {bad} = {float(values[names.index(bad)])!r} at t = {t:.6g} s")
