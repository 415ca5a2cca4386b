"""A dynamic walk's results: the arrays of :class:`~cosim.hexapod.walk.WalkResults` and the body as it moved, its
contacts and the posture loop's corrections, assembled from the robot plant's outputs after the loop.

Units: SI (m, rad, s, N).
"""

from __future__ import annotations

import math

import numpy as np

from cosim.hexapod import dynamic_body as db
from cosim.hexapod.frames import body_transforms
from cosim.hexapod.robot_plant import JOINTS
from cosim.hexapod.stability import stability_margins
from cosim.hexapod.walk import WalkResults, walk_columns, walk_meta
from cosim.leg.kinematics import leg_frame_origins


class DynamicWalkResults(WalkResults):
    """A walk of the dynamic robot: :class:`~cosim.hexapod.walk.WalkResults` plus the body as it moved and the contacts.

    ``body`` is the planned pose and ``stance`` the planned stance; ``foot``
    the sensed feet (world), ``foot_des`` the foot targets carried by the
    body as it moved (so ``error`` is each leg loop's tracking error);
    ``forces`` the ground's forces on the feet (world, from the contact
    model); ``com`` the robot's centre of mass as it moved.

    Attributes (beside WalkResults')
    --------------------------------
    body_actual : 2D array, shape (N, 6)
        Body pose x, y, z (m), roll, pitch, yaw (rad) as simulated.
    contact : 2D bool array, shape (N, 6)
        Whether each foot presses on the ground.
    posture : 2D array, shape (N, 3)
        The posture loop's corrections: height (m), roll and pitch (rad).
    """

    body_actual: np.ndarray = None
    contact: np.ndarray = None
    posture: np.ndarray = None

    @property
    def columns(self):
        """WalkResults' columns, then the body as it moved, the contact flags and the posture corrections."""
        names = super().columns
        names += ["body_actual_" + a for a in ("x", "y", "z", "roll", "pitch", "yaw")]
        names += [f"leg{i + 1}_contact_flag" for i in range(6)]
        names += ["posture_z", "posture_roll", "posture_pitch"]
        return names

    def table(self):
        """The results as one 2D array in the order of :attr:`columns`, SI units."""
        return np.hstack([super().table(), self.body_actual, self.contact.astype(float), self.posture])

    def steady_rows(self):
        """Rows of the steady cycles: from the end of the first cycle to the end of the last whole one."""
        return steady_rows(self)

    def dynamic_summary(self):
        """The dynamic walk's own figures (SI unless the key says otherwise), for summary.json."""
        h = self.meta["step"]
        T = self.meta["cycle_time_s"]
        rows = self.steady_rows()
        a, b = rows[0], rows[-1]
        cycles = (self.time[b] - self.time[a]) / T
        plan_d = self.body[b, :2] - self.body[a, :2]
        actual_d = self.body_actual[b, :2] - self.body_actual[a, :2]
        planned = float(np.linalg.norm(plan_d))
        # Along the plan's way: a robot that slides back down a slope advances less than nothing.
        actual = float(actual_d @ plan_d) / planned if planned > 0 else float(np.linalg.norm(actual_d))
        sag = self.body[:, 2] - self.body_actual[:, 2]
        in_contact = self.contact.sum(axis=1)
        joints = []
        for i, name in enumerate(self.meta["leg_names"]):
            for j, joint in enumerate(JOINTS):
                tau = self.outputs[i][f"tau_{j + 1}"]
                sat = self.outputs[i][f"sat_{j + 1}"][:-1] > 0.5
                joints.append({"leg": name, "joint": joint, "peak_torque_Nm": float(np.abs(tau).max()),
                               "saturated_fraction": float(sat.mean()), "longest_saturated_s": longest_run(sat) * h})
        return {
            "steady_cycles": cycles,
            "advance_per_cycle_m": actual / cycles if cycles > 0 else 0.0,
            "planned_advance_per_cycle_m": planned / cycles if cycles > 0 else 0.0,
            "advance_vs_plan_percent": 100.0 * actual / planned if planned > 0 else float("nan"),
            "mean_sag_m": float(sag[rows].mean()),
            "max_sag_m": float(sag.max()),
            "max_roll_rad": float(np.abs(self.body_actual[:, 3] - self.body[:, 3]).max()),
            "max_pitch_rad": float(np.abs(self.body_actual[:, 4] - self.body[:, 4]).max()),
            "yaw_drift_rad": float(self.body_actual[-1, 5] - self.body[-1, 5]),
            "max_stance_slip_m": float(self.stance_slip().max()),
            "time_below_three_feet_s": float(np.sum(in_contact[:-1] < 3) * h),
            "joints": joints,
        }

    def travelled_m(self):
        """How far the body went, as simulated: along the plan's way (a body sliding back goes less than none), m."""
        plan_d = self.body[-1, :2] - self.body[0, :2]
        actual_d = self.body_actual[-1, :2] - self.body_actual[0, :2]
        planned = float(np.linalg.norm(plan_d))
        return float(actual_d @ plan_d) / planned if planned > 0 else float(np.linalg.norm(actual_d))

    def summary(self):
        """WalkResults' summary plus ``dynamic`` (:meth:`dynamic_summary`)."""
        out = super().summary()
        out["dynamic"] = self.dynamic_summary()
        return out

    def summary_text(self):
        """The summary as the command line prints it (mm, degrees), the dynamic figures last."""
        d = self.dynamic_summary()
        worst = max(d["joints"], key=lambda j: j["peak_torque_Nm"])
        return "\n".join([
            super().summary_text(),
            f"  body (dynamic)        advance {1e3 * d['advance_per_cycle_m']:.2f} mm per cycle = "
            f"{d['advance_vs_plan_percent']:.1f} % of the plan; sag mean {1e3 * d['mean_sag_m']:.2f} mm, "
            f"largest {1e3 * d['max_sag_m']:.2f} mm",
            f"                        largest roll {math.degrees(d['max_roll_rad']):.3f} deg, pitch "
            f"{math.degrees(d['max_pitch_rad']):.3f} deg, yaw drift {math.degrees(d['yaw_drift_rad']):.3f} deg",
            f"  contact               {d['time_below_three_feet_s']:.3f} s with fewer than three feet down",
            f"  peak torque           {worst['leg']} {worst['joint']} {worst['peak_torque_Nm']:.3f} N m",
        ])



#: Each leg's outputs in the results, beside the walk's standard ones (joint speeds, torques, saturation, foot forces).
LEG_OUTPUTS = tuple(f"{stem}_{j}" for stem in ("qd", "tau", "sat") for j in (1, 2, 3)) + ("f_n", "f_t")


def dynamic_walk_columns(signals):
    """The number of :attr:`DynamicWalkResults.columns`, each leg's controller logging ``signals`` signals."""
    return walk_columns([len(LEG_OUTPUTS) + signals] * 6) + 6 + 6 + 3


def steady_rows(res):
    """Rows of a walk's steady cycles (any :class:`~cosim.hexapod.walk.WalkResults`, planned or dynamic body).

    From the end of the first cycle (the start-up) to the end of the last whole one (before the stop); the
    whole walk when it has fewer than two whole cycles.
    """
    T, t = res.meta["cycle_time_s"], res.time
    walk_end = res.meta["walk_time_s"]
    cycles = math.floor(walk_end / T + 1e-9)
    if cycles < 2:
        return np.flatnonzero(t <= walk_end)
    return np.flatnonzero((t >= T - 1e-9) & (t <= cycles * T + 1e-9))


def longest_run(flags):
    """The longest run of True in a 1D bool array, in samples."""
    flags = np.asarray(flags, dtype=bool)
    if not flags.any():
        return 0
    edges = np.flatnonzero(np.diff(np.concatenate([[0], flags.astype(int), [0]])))
    return int((edges[1::2] - edges[0::2]).max())


def dynamic_results(robot, plan, legs, controllers, Y, col, U, targets, corrections, fmu_path, step, gains, setting):
    """The :class:`DynamicWalkResults` of a dynamic walk's loop (world frame, SI units).

    ``Y`` (the plant's :data:`~cosim.hexapod.robot_plant.READ` outputs per point, columns ``col`` by name),
    ``U`` (6, N, 3) the commands, ``targets`` (6, N, 3) the feet the laws tracked (leg frames),
    ``corrections`` (N, 3) the posture loop's; ``setting`` the walk's ground, payload, posture, settle,
    stall torques, mass, planned fall and engine, for its metadata.
    """
    n1 = len(plan.time)
    body_actual = Y[:, [col[n] for n in db.BODY_POSITION + db.BODY_ANGLES]]
    T_actual = body_transforms(body_actual)
    R, t = T_actual[:, :3, :3], T_actual[:, :3, 3]
    q = np.stack([Y[:, [col[f"leg{i}_q_{j}"] for j in (1, 2, 3)]] for i in range(1, 7)])
    joints = np.empty((6, n1, 4, 3))
    foot_des = np.empty((6, n1, 3))
    for i, rl in enumerate(robot.legs):
        origins = leg_frame_origins(q[i], rl.leg.lengths)  # (N, 4, 3), leg frame
        joints[i] = rl.leg_to_body(origins) @ R.transpose(0, 2, 1) + t[:, None, :]  # matmul: 3x einsum's speed
        foot_des[i] = np.einsum("kij,kj->ki", R, rl.leg_to_body(targets[i])) + t
    foot = np.stack([Y[:, [col[f"leg{i}_foot_{c}"] for c in "xyz"]] for i in range(1, 7)])
    forces = np.stack([Y[:, [col[f"leg{i}_f_{c}"] for c in "xyz"]] for i in range(1, 7)])
    contact = np.stack([Y[:, col[f"leg{i}_contact"]] > 0.5 for i in range(1, 7)], axis=1)
    com = Y[:, [col[n] for n in db.COM]]
    margin = stability_margins(foot, contact, com)
    outputs, reports = [], []
    for i in range(6):
        out = {name: Y[:, col[f"leg{i + 1}_{name}"]] for name in LEG_OUTPUTS}
        err = np.linalg.norm(foot[i] - foot_des[i], axis=1)
        reports.append(controllers[i].report(err, applied=n1 - 1))
        out.update(controllers[i].signals())
        outputs.append(out)
    ground = setting["ground"]
    meta = {
        **walk_meta(robot, plan, controllers[0].name, reports, step, fmu_path, legs),
        "engine": setting["engine"],  # where the law ran (the plant is the FMU either way)
        "body": "dynamic",
        "settle_s": setting["settle"],
        "ground": {"mu": ground.mu, "slope_rad": list(ground.slope), "contact_stiffness_N_m": ground.stiffness},
        "payload": {"mass_kg": setting["payload_kg"], "at_m": list(setting["payload_at"])},
        "posture": {"on": bool(setting["posture"]), **gains.as_dict()},
        "plan_falls": setting["fall"],
        "mass": {"total_kg": setting["mass"], "body_kg": robot.body_mass, "payload_kg": setting["payload_kg"],
                 "legs_kg": setting["mass"] - robot.body_mass - setting["payload_kg"]},
        "stall_torque_Nm": setting["stall"],
    }
    res = DynamicWalkResults(plan.time, plan.body, com, margin, plan.stance.copy(), q, U, foot, foot_des, joints,
                             outputs, meta)
    res.forces = forces
    res.body_actual, res.contact, res.posture = body_actual, contact, corrections
    return res
