"""The hexapod walking by its own physics: one instance of the dynamic robot FMU, six leg controllers, a posture loop.

:func:`walk_dynamic` plans the walk as :func:`cosim.hexapod.walk.walk` does,
then runs ``fmus/HexapodRobotDynamic.fmu`` (:mod:`cosim.hexapod.dynamic_body`):
the body is free, the ground carries it through the feet. Each leg's
controller (the same closed or open law as the kinematic walk) tracks its
foot target in the leg's base frame, which rides on the body: the plan's
feet relative to the planned body, so a body off its plan carries its feet
with it. The posture loop (:mod:`cosim.hexapod.posture`) shifts the foot
targets to hold the planned height, roll and pitch.

Before the plan's first point the robot stands for ``settle`` seconds on its
first targets (the contact compresses, the servos take the load); that time
is not in the results (``meta["settle_s"]``).

Units: SI inside (m, rad, s, kg, N).
"""

from __future__ import annotations

import ctypes
import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from cosim import tables
from cosim.engine import compiled, limits, master, robot_loop
from cosim.engine.results import file_sha256
from cosim.errors import FMUError
from cosim.fmi.fmu import CoSimulationFMU, non_finite_error
from cosim.hexapod import dynamic_body as db
from cosim.hexapod.frames import body_transforms
from cosim.hexapod.gait import plan_walk
from cosim.hexapod.posture import PostureLoop, design_posture_gains
from cosim.hexapod.stability import refuse_fall, stability_margins, support_fall
from cosim.hexapod.walk import WalkResults, leg_masses, planned_fall, robot_com, walk_columns

#: The standing time before the plan starts, s: the contact and the servos' integrators settle in it.
SETTLE_S = 0.5
JOINTS = ("hip", "knee", "ankle")


@dataclass(frozen=True)
class Ground:
    """The ground and contact of a dynamic walk (see HexapodLeg.RobotDynamic).

    Attributes
    ----------
    mu : float
        Coulomb friction coefficient.
    slope : tuple of 2 floats
        Inclination about the world x and y axes, rad (normal ``Rot_y(slope_y) Rot_x(slope_x) e_z``).
    stiffness : float
        Normal stiffness per foot, N/m.
    """

    mu: float = tables.CONTACT.mu
    slope: tuple = (0.0, 0.0)
    stiffness: float = tables.CONTACT.stiffness

    def start_values(self):
        """The FMU parameters, by name."""
        return {"mu": self.mu, "slope_x": self.slope[0], "slope_y": self.slope[1], "k_contact": self.stiffness}


def quaternion(roll, pitch, yaw):
    """The unit quaternion (w, x, y, z) of ``Rot_z(yaw) Rot_y(pitch) Rot_x(roll)``."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def ground_rotation(slope):
    """The ground's rotation ``Rot_y(slope_y) Rot_x(slope_x)`` (its third column is the ground normal), shape (3, 3)."""
    cx, sx = math.cos(slope[0]), math.sin(slope[0])
    cy, sy = math.cos(slope[1]), math.sin(slope[1])
    return np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]]) @ np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx],
                                                                                  [0.0, sx, cx]])


def on_ground(plan, slope):
    """The plan walked on a ground plane inclined by ``slope`` (rad, about x and y): the flat plan turned onto it.

    The plan is made for flat ground through the world origin; the ground plane passes through the origin
    too (``z_ground`` = 0), so turning the whole plan (body and feet) by :func:`ground_rotation` puts every
    planned stance foot on the inclined plane and the body parallel to it at its planned height above it:
    the robot walks up, down or across the slope as it would walk on the flat, with gravity tilted against
    it. The feet in the legs' frames (what the leg controllers track) do not change; the planned body pose
    (what the posture loop holds and the results compare with) and the world feet do.

    Parameters
    ----------
    plan : WalkPlan
    slope : tuple of 2 floats, rad

    Returns
    -------
    WalkPlan
        ``plan`` itself on flat ground, else a copy with ``body``, ``body_T`` and ``foot_world`` turned.
    """
    if not any(slope):
        return plan
    R = ground_rotation(slope)
    T = np.einsum("ij,kjl->kil", R, plan.body_T[:, :3, :])
    body_T = plan.body_T.copy()
    body_T[:, :3, :] = T
    Rb = body_T[:, :3, :3]
    # Roll, pitch, yaw of Rot_z(yaw) Rot_y(pitch) Rot_x(roll) (|pitch| < 90 deg on any slope the spec allows).
    body = np.column_stack([body_T[:, :3, 3], np.arctan2(Rb[:, 2, 1], Rb[:, 2, 2]),
                            np.arcsin(np.clip(-Rb[:, 2, 0], -1.0, 1.0)), np.arctan2(Rb[:, 1, 0], Rb[:, 0, 0])])
    # Keep the yaw continuous where the flat plan's is (a turning walk goes past +-180 deg).
    body[:, 5] = plan.body[:, 5] + np.angle(np.exp(1j * (body[:, 5] - plan.body[:, 5])))
    foot_world = np.einsum("ij,lkj->lki", R, plan.foot_world)
    return dataclasses.replace(plan, body=body, body_T=body_T, foot_world=foot_world,
                               info={**plan.info, "slope_rad": [float(slope[0]), float(slope[1])]})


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
            f"  contact               {d['time_below_three_feet_s']:.3f} s with fewer than three feet down; "
            f"largest stance slip {1e3 * d['max_stance_slip_m']:.3f} mm",
            f"  peak torque           {worst['leg']} {worst['joint']} {worst['peak_torque_Nm']:.3f} N m",
        ])


#: What the walk reads from the robot at every point, in this order (the FMU's output names).
READ = (list(db.BODY_POSITION + db.BODY_ANGLES) + list(db.COM) + db.names("leg{i}_q_{j}") + db.names("leg{i}_qd_{j}")
        + db.names("leg{i}_tau_{j}") + db.names("leg{i}_sat_{j}")
        + [f"leg{i}_foot_{c}" for i in range(1, 7) for c in "xyz"]
        + [f"leg{i}_f_{c}" for i in range(1, 7) for c in "xyz"]
        + db.names("leg{i}_f_n") + db.names("leg{i}_f_t") + db.names("leg{i}_contact"))


#: Each leg's outputs in the results, beside the walk's standard ones (joint speeds, torques, saturation, foot forces).
LEG_OUTPUTS = tuple(f"{stem}_{j}" for stem in ("qd", "tau", "sat") for j in (1, 2, 3)) + ("f_n", "f_t")


def dynamic_walk_columns(signals):
    """The number of :attr:`DynamicWalkResults.columns`, each leg's controller logging ``signals`` signals."""
    return walk_columns([len(LEG_OUTPUTS) + signals] * 6) + 6 + 6 + 3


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


@dataclass(frozen=True)
class PayloadCriterion:
    """When the dynamic robot carries its load: judged on the steady cycles (:meth:`DynamicWalkResults.steady_rows`).

    The robot carries when, over the steady cycles, no servo stays saturated longer than
    ``max_saturated_s`` at a stretch, the body stays within ``max_sag_m`` of its planned height and
    within ``max_tilt_rad`` of its planned roll and pitch (it does not tip), and no stance foot slips
    more than ``max_slip_m`` (over the whole walk). The start-up transient (the first cycle) and the
    stop are not judged: a payload is what the robot carries walking, not what it survives starting.
    """

    max_saturated_s: float = 0.02
    max_sag_m: float = 0.01
    max_tilt_rad: float = math.radians(10.0)
    max_slip_m: float = 0.005

    def rows(self, res):
        """The rows judged: the steady cycles."""
        return res.steady_rows()

    def __call__(self, res):
        """(carries, the (leg, joint) pairs saturated too long) of a :class:`DynamicWalkResults`."""
        rows = self.rows(res)
        h = res.meta["step"]
        saturated = []
        for i, name in enumerate(res.meta["leg_names"]):
            for j, joint in enumerate(JOINTS):
                if longest_run(res.outputs[i][f"sat_{j + 1}"][rows] > 0.5) * h > self.max_saturated_s:
                    saturated.append((name, joint))
        sag = np.abs(res.body[rows, 2] - res.body_actual[rows, 2]).max()
        tilt = np.abs(res.body[rows][:, [3, 4]] - res.body_actual[rows][:, [3, 4]]).max()
        carries = (not saturated and sag <= self.max_sag_m and tilt <= self.max_tilt_rad
                   and res.stance_slip().max() <= self.max_slip_m)
        return carries, saturated

    def as_dict(self):
        """For payload.json."""
        return dict(self.__dict__)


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


def leg_frame_origins(Q, lengths):
    """Origins of a leg's four DH frames in its base frame, for many legs and configurations at once.

    The leg's DH table (:func:`cosim.leg.kinematics.dh_table`: alpha = -pi/2, 0, 0; no offsets) written
    out: the hip turns the leg's plane by theta_1, knee and ankle fold it, so the origins are
    ``(r c_1, r s_1, z)`` with ``r = L1 + L2 c_2 + L3 c_23`` and ``z = -(L2 s_2 + L3 s_23)``, built up link by
    link. The loop calls it every step for the six feet: one numpy expression instead of six chains of
    4x4 products.

    Parameters
    ----------
    Q : array_like, shape (..., 3)
        Joint angles, rad.
    lengths : array_like, shape (..., 3)
        Link lengths L1, L2, L3, m (broadcast against ``Q``).

    Returns
    -------
    ndarray, shape (..., 4, 3)
        The origins t_0..t_3, m.
    """
    Q = np.asarray(Q, dtype=float)
    L = np.broadcast_to(np.asarray(lengths, dtype=float), Q.shape)
    t1, t2, t23 = Q[..., 0], Q[..., 1], Q[..., 1] + Q[..., 2]
    r = np.stack([np.zeros_like(t1), L[..., 0], L[..., 0] + L[..., 1] * np.cos(t2),
                  L[..., 0] + L[..., 1] * np.cos(t2) + L[..., 2] * np.cos(t23)], axis=-1)
    z = np.stack([np.zeros_like(t1), np.zeros_like(t1), -L[..., 1] * np.sin(t2),
                  -L[..., 1] * np.sin(t2) - L[..., 2] * np.sin(t23)], axis=-1)
    return np.stack([r * np.cos(t1)[..., None], r * np.sin(t1)[..., None], z], axis=-1)


def feet_in_leg_frames(Q, lengths):
    """The feet of :func:`leg_frame_origins` alone (its t_3), shape (n, 3), m, for ``Q`` and ``lengths`` (n, 3).

    The same formula in fewer numpy calls: the loop runs it every step.
    """
    angles = Q.copy()
    angles[:, 2] += Q[:, 1]
    c, s = np.cos(angles), np.sin(angles)
    r = lengths[:, 0] + lengths[:, 1] * c[:, 1] + lengths[:, 2] * c[:, 2]
    return np.column_stack([r * c[:, 0], r * s[:, 0], -(lengths[:, 1] * s[:, 1] + lengths[:, 2] * s[:, 2])])


class NativeClosedLaws:
    """The six legs' closed law in C (:mod:`cosim.engine.compiled`, the same arithmetic as the Python law).

    One ctypes call per leg on preallocated rows, with no per-call conversion: the Python law's scalar
    arithmetic was most of the dynamic walk's loop. Built by :meth:`of`, which says None when the
    controllers are not the plain closed law or no C compiler is at hand (the loop then calls them).
    """

    def __init__(self, params):
        lib = compiled.load()
        self.params = np.ascontiguousarray(params, dtype=float)  # (6, 18)
        n = len(self.params)
        self.q, self.x, self.x_d, self.v_d, self.qdot = (np.zeros((n, 3)) for _ in range(5))
        self.diag = np.zeros((n, compiled.N_DIAG))
        arrays = (self.q, self.x, self.x_d, self.v_d, self.params, self.qdot, self.diag)
        pointers = [[ctypes.cast(a.ctypes.data + i * a.strides[0], ctypes.POINTER(ctypes.c_double))
                     for a in arrays] for i in range(n)]
        fn = lib.cosim_closed_command
        self._calls = [functools.partial(fn, *row) for row in pointers]

    @classmethod
    def of(cls, controllers):
        """The compiled law of ``controllers`` (all closed), or None when they must run in Python."""
        try:
            specs = [compiled.controller_spec(c) for c in controllers]
            if any(kind != "closed" for kind, _ in specs):
                return None
            return cls([p for _, p in specs])
        except compiled.NativeError:
            return None

    def __call__(self, q, x, x_d, v_d):
        """Joint speeds (n, 3) for the legs' angles, feet, targets and target velocities (n, 3 each).

        The diagnostics are left in :attr:`diag` (n, 5), :data:`cosim.tables.CLOSED_DIAGNOSTICS` per leg.
        """
        self.q[:], self.x[:], self.x_d[:], self.v_d[:] = q, x, x_d, v_d
        for call in self._calls:
            call()
        return self.qdot.copy()


def walk_dynamic(robot, g, command, fmu_path, step=1e-3, controller="closed", progress=None, start_values=None,
                 ground=Ground(), payload_kg=0.0, payload_at=(0.0, 0.0, 0.0), posture=True, settle=SETTLE_S,
                 plant=None, engine="compiled", allow_falling=False):
    """Co-simulate the hexapod walking with its own physics (one instance of the dynamic robot FMU).

    Parameters
    ----------
    robot : Robot
    g : Gait
    command : WalkCommand
    fmu_path : str
        ``fmus/HexapodRobotDynamic.fmu``.
    step : float
        Communication step, s.
    controller : {"closed", "open"}
        Each leg's controller.
    progress : callable (n_steps) -> object with update(k) and close(), optional
    start_values : dict of str to float, optional
        Further FMU start values (servo parameters, contact damping, ...).
    ground : Ground
    payload_kg : float
        A point mass on the body, kg.
    payload_at : tuple of 3 floats
        Its position in the body frame, m.
    posture : bool
        Run the posture loop.
    settle : float
        Standing time before the plan starts, s.
    plant : callable (start values) -> plant, optional
        The robot to walk (see :class:`FMUPlant`); default the FMU at ``fmu_path``.
    engine : {"compiled", "python"}
        ``"compiled"``: the closed controllers' law in C (:class:`NativeClosedLaws`, when it can), and on
        the robot FMU itself the whole stepping loop (:mod:`cosim.engine.robot_loop`: outputs, posture
        loop, feet, laws, commands, step); ``"python"``: this function's loop and the Python laws, the
        reference the compiled loop repeats bit for bit.
    allow_falling : bool
        As for :func:`cosim.hexapod.walk.walk`: a gait or plan without static support is refused unless given
        (the planned margin with the robot file's leg masses).

    Returns
    -------
    DynamicWalkResults
    """
    fall = refuse_fall(support_fall(g, robot), allow_falling)
    plan = on_ground(plan_walk(robot, g, command, step), ground.slope)
    legs = [rl.leg.replace(q0=plan.q0[i]) for i, rl in enumerate(robot.legs)]
    if fall is None:
        fall = refuse_fall(planned_fall(robot, plan, robot_com(robot, plan.body_T, plan.q_path,
                                                               leg_masses(robot, None, legs))), allow_falling)
    controllers = [master.make_controller(controller, leg, step) for leg in legs]
    limits.check_output(len(plan.time), dynamic_walk_columns(len(controllers[0].signals())))
    settlers = [master.make_controller(controller, leg, step) for leg in legs]
    gains = design_posture_gains(tables.CLOSED.gain, step)
    loop = PostureLoop(gains, step)
    start = {**robot_start_values(robot, plan, payload_kg, payload_at), **ground.start_values(),
             **dict(start_values or {})}
    names = READ
    col = {n: k for k, n in enumerate(names)}
    iq = np.array([col[n] for n in db.names("leg{i}_q_{j}")]).reshape(6, 3)
    n1 = len(plan.time)
    Y = np.empty((n1, len(names)))
    U = np.zeros((6, n1, 3))
    targets = np.empty((6, n1, 3))
    corrections = np.zeros((n1, 3))
    # The planned feet in the body frame (for the posture loop's lever arms).
    feet_body = np.stack([rl.leg_to_body(plan.foot_leg[i]) for i, rl in enumerate(robot.legs)])
    foot_plan = np.stack([plan.foot_leg[i] for i in range(6)])  # (6, N, 3), leg frames
    foot_plan_velocity = np.stack([plan.foot_leg_velocity[i] for i in range(6)])
    lengths = np.array([leg.lengths for leg in legs])  # (6, 3)
    iz = [col["body_z"], col["body_roll"], col["body_pitch"]]
    zero_shift = np.zeros(6)
    n_settle = int(round(settle / step))
    for c in controllers:
        c.reset(n1)
    for c in settlers:
        c.reset(n_settle + 1)
    native = NativeClosedLaws.of(controllers) if engine == "compiled" else None
    diagnostics = np.empty((n1, 6, compiled.N_DIAG))
    bar = progress(n_settle + n1 - 1) if progress is not None else None
    plant = FMUPlant(fmu_path, start) if plant is None else plant(start)
    with plant:
        read, write, do_step = plant.read, plant.write, plant.step
        t_fmu = 0.0
        # The whole loop in C (cosim.engine.robot_loop) when the law is and the plant is the FMU itself.
        in_c = native is not None and isinstance(plant, FMUPlant) and robot_loop.unsupported(plant.fmu) is None

        def command_at(k, t, y, ctrl):
            if posture:
                loop.update(plan.body[k, 2:5], y[iz])
            shift = loop.foot_shift(feet_body[:, k]) if posture else zero_shift
            q = y[iq]  # (6, 3)
            feet = feet_in_leg_frames(q, lengths)
            target = foot_plan[:, k].copy()
            target[:, 2] += shift
            targets[:, k] = target
            velocity = foot_plan_velocity[:, k]
            if native is not None:
                out = native(q, feet, target, velocity)
                if ctrl is controllers:
                    diagnostics[k] = native.diag
                return out
            return np.array([ctrl[i](t, q[i], feet[i], target[i], velocity[i]) for i in range(6)])

        def checked(y, j):
            # As the compiled loop does (cosim_robot_run): outputs read after a step must be finite.
            if j > 0 and not np.isfinite(y).all():
                raise _non_finite(plant, names, y, t_fmu)
            return y

        if in_c:
            robot_loop.run(robot_loop.RobotWalk(
                fmu=plant.fmu, out_names=names, cmd_names=db.names(db.COMMAND), iq=iq, iz=iz, params=native.params,
                posture=robot_loop.posture_params(gains.kp, gains.ki, posture), n_settle=n_settle, step=step,
                body_plan=plan.body[:, 2:5], feet_body=feet_body, foot_plan=foot_plan,
                foot_velocity=foot_plan_velocity, Y=Y, U=U, targets=targets, corrections=corrections,
                D=diagnostics), update=bar.update if bar is not None else None)
        else:
            for j in range(n_settle):
                y = checked(read(), j)
                write(command_at(0, None, y, settlers).ravel())
                do_step(t_fmu, step)
                t_fmu += step
                if bar is not None:
                    bar.update(j + 1)
            for k in range(n1):
                y = checked(read(), n_settle + k)
                Y[k] = y
                U[:, k] = command_at(k, float(plan.time[k]), y, controllers)
                corrections[k] = loop.correction
                if k == n1 - 1:
                    break
                write(U[:, k].ravel())
                do_step(t_fmu, step)
                t_fmu += step
                if bar is not None:
                    bar.update(n_settle + k + 1)
        if native is not None:
            for i, c in enumerate(controllers):
                c.record(plan.time, diagnostics[:, i])
        stall = plant.stall_torques()
        mass = plant.total_mass()
    if bar is not None:
        bar.close()
    return _results(robot, plan, legs, controllers, Y, col, U, targets, corrections, fmu_path, step, gains,
                    dict(ground=ground, payload_kg=payload_kg, payload_at=payload_at, posture=posture,
                         settle=settle, stall=stall, mass=mass, fall=fall,
                         engine="compiled" if native is not None else "python"))


def _non_finite(plant, names, values, t):
    """The one-line FMUError of non-finite outputs read from ``plant`` at its time ``t`` (s)."""
    fmu = getattr(plant, "fmu", None)
    if fmu is not None:
        return non_finite_error(fmu, names, values, t)
    bad = next(n for n, v in zip(names, values) if not np.isfinite(v))
    return FMUError(f"the robot plant returned {bad} = {float(values[names.index(bad)])!r} at t = {t:.6g} s")


def _results(robot, plan, legs, controllers, Y, col, U, targets, corrections, fmu_path, step, gains, setting):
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
        "robot": robot.as_dict(),
        "leg_names": [rl.name for rl in robot.legs],
        "gait": {"name": plan.gait.name, "duty": plan.gait.duty, "offsets": list(plan.gait.offsets)},
        "command": plan.command.as_dict(),
        "cycle_time_s": plan.cycle_time,
        "walk_time_s": plan.walk_time,
        "plan": plan.info,
        "controller": controllers[0].name,
        "engine": setting["engine"],  # where the closed law ran (the plant is the FMU either way)
        "controller_reports": reports,
        "step": float(step),
        "fmu": str(fmu_path),
        "fmu_sha256": file_sha256(fmu_path),
        "q0_rad": [list(leg.q0) for leg in legs],
        "body": "dynamic",
        "settle_s": setting["settle"],
        "ground": {"mu": ground.mu, "slope_rad": list(ground.slope), "contact_stiffness_N_m": ground.stiffness},
        "payload": {"mass_kg": setting["payload_kg"], "at_m": list(setting["payload_at"])},
        "posture": {"on": bool(setting["posture"]), **gains.as_dict()},
        "falls": setting["fall"],
        "mass": {"total_kg": setting["mass"], "body_kg": robot.body_mass, "payload_kg": setting["payload_kg"],
                 "legs_kg": setting["mass"] - robot.body_mass - setting["payload_kg"]},
        "stall_torque_Nm": setting["stall"],
    }
    res = DynamicWalkResults(plan.time, plan.body, com, margin, plan.stance.copy(), q, U, foot, foot_des, joints,
                             outputs, meta)
    res.forces = forces
    res.body_actual, res.contact, res.posture = body_actual, contact, corrections
    return res
