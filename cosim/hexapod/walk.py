"""The hexapod walk: six leg FMU instances in the master's loop, one body, one gait plan.

:func:`walk` plans the walk (:func:`cosim.hexapod.gait.plan_walk`), opens one
instance of the leg FMU per leg with that leg's lengths and initial angles,
gives each its own closed controller following its foot targets in its own
base frame, steps all six in lockstep with :func:`cosim.engine.master.run_loop`,
and assembles :class:`WalkResults` in the world frame.

Units: SI inside (m, rad, s, kg); mm and degrees only in printed text.
"""

from __future__ import annotations

import contextlib
import math
import os
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from cosim import tables
from cosim.engine import limits, master
from cosim.engine.results import file_sha256
from cosim.errors import ConfigError
from cosim.fmi.fmu import read_model_description
from cosim.fmi.leg_fmu import STANDARD_OUTPUTS, fmu_defaults
from cosim.fmi.leg_fmu import start_values as leg_start_values
from cosim.fmi.params import instance_stall_torques, link_bodies
from cosim.hexapod.gait import plan_walk
from cosim.hexapod.stability import margin_fall, refuse_fall, stability_margins, support_fall
from cosim.leg.kinematics import row_norms

#: The dynamic leg's foot-force inputs (N, leg base frame): with them the stance legs carry the robot's weight.
FOOT_FORCE = ("f_foot_x", "f_foot_y", "f_foot_z")


class BuiltOnFirstUse:
    """A dataclass field that may be given as a function of no arguments: called on first read, its value kept.

    For what costs a run's time but few runs read (a sweep's points never
    read the joints drawn by the figures).
    """

    def __set_name__(self, owner, name):
        self.key = "_" + name

    def __get__(self, obj, owner=None):
        if obj is None:
            return None  # the dataclass's default
        value = obj.__dict__[self.key]
        if callable(value):
            value = obj.__dict__[self.key] = value()
        return value

    def __set__(self, obj, value):
        obj.__dict__[self.key] = value


@dataclass
class WalkResults:
    """One walk, one row per communication point; world frame unless said otherwise.

    Attributes
    ----------
    time : 1D array, shape (N,), s
    body : 2D array, shape (N, 6)
        Body pose x, y, z (m), roll, pitch, yaw (rad), as planned.
    com : 2D array, shape (N, 3), m
        The robot's centre of mass (body and legs, the legs as sensed).
    margin : 1D array, shape (N,), m
        Static stability margin (:func:`cosim.hexapod.stability.stability_margin`) of
        the sensed stance feet.
    stance : 2D bool array, shape (N, 6)
    q, qdot_cmd : 3D arrays, shape (6, N, 3)
        Joint angles read from each FMU instance (rad) and the commands (rad/s).
    foot, foot_des : 3D arrays, shape (6, N, 3), m
        Sensed feet (each FMU's foot output carried into the world) and targets.
    joints : 3D array, shape (6, N, 4, 3), m
        Hip, knee, ankle and foot of every leg in the world: for drawing.
        It and ``q`` may be given as functions of no arguments that return
        them: called on first use (a sweep's summary reads neither).
    outputs : list of 6 dicts of str to 1D array, shape (N,)
        Every other output of each FMU instance (a dynamic leg's torques
        ``tau_1..3`` and saturation flags ``sat_1..3`` among them), then its
        controller's signals.
    forces : 3D array, shape (6, N, 3), N
        The ground's force on each foot, world frame (:mod:`cosim.hexapod.loads`);
        the dynamic leg's ``f_foot_*`` inputs are these, in its base frame.
    meta : dict
        Robot as run, gait, command, step, FMU and its SHA-256, controller reports.
    """

    time: np.ndarray
    body: np.ndarray
    com: np.ndarray
    margin: np.ndarray
    stance: np.ndarray
    q: np.ndarray = BuiltOnFirstUse()
    qdot_cmd: np.ndarray = None
    foot: np.ndarray = None
    foot_des: np.ndarray = None
    joints: np.ndarray = BuiltOnFirstUse()
    outputs: list = field(default_factory=list)
    meta: dict = field(default_factory=dict)
    forces: np.ndarray = None

    @property
    def error(self):
        """Foot tracking error |foot - foot_des| per leg and point, shape (6, N), m."""
        return row_norms(self.foot - self.foot_des)

    def stance_intervals(self, i):
        """(first, last) sample index of each stance of leg ``i`` (touch-down to lift-off)."""
        s = self.stance[:, i].astype(int)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], s, [0]])))
        return list(zip(edges[0::2], edges[1::2] - 1))

    def stance_slip(self):
        """Largest distance each leg's sensed foot moves in the world during one stance, shape (6,), m."""
        slip = np.zeros(self.stance.shape[1])
        index = np.arange(len(self.stance))
        for i, s in enumerate(self.stance.T):
            if not s.any():
                continue
            # Every stance sample against its stance's first (the touch-down of stance_intervals), at once.
            first = np.maximum.accumulate(np.where(s & ~np.concatenate([[False], s[:-1]]), index, 0))
            d = row_norms(self.foot[i] - np.take(self.foot[i], first, axis=0))
            slip[i] = max(0.0, float(d[s].max()))
        return slip

    def summary(self):
        """Headline figures of the walk (SI units unless the key says mm), as a dict."""
        err = self.error
        slip = self.stance_slip()
        start, end = self.body[0, :2], self.body[-1, :2]
        distance = float(np.linalg.norm(end - start))
        duration = float(self.time[-1])
        per_leg = []
        for i, name in enumerate(self.meta["leg_names"]):
            rep = self.meta["controller_reports"][i] or {}
            per_leg.append({
                "leg": name,
                "max_tracking_error_mm": 1e3 * float(err[i].max()),
                "max_stance_slip_mm": 1e3 * float(slip[i]),
                "max_joint_speed_rad_s": float(np.abs(self.qdot_cmd[i][:-1]).max()),
                "speed_limited_steps": rep.get("speed_limited_steps", 0),
                "angle_limited_steps": rep.get("angle_limited_steps", 0),
                "damped_steps": rep.get("damped_steps", 0),
            })
        out = {
            "gait": self.meta["gait"]["name"],
            "duty_factor": self.meta["gait"]["duty"],
            "cycle_time_s": self.meta["cycle_time_s"],
            "steps": int(len(self.time) - 1),
            "step_s": self.meta["step"],
            "duration_s": duration,
            "walk_time_s": self.meta["walk_time_s"],
            "distance_m": distance,
            "average_speed_m_s": distance / duration,
            "yaw_change_rad": float(self.body[-1, 5] - self.body[0, 5]),
            "min_stability_margin_mm": 1e3 * float(self.margin.min()),
            "min_stability_margin_time_s": float(self.time[int(np.argmin(self.margin))]),
            "max_stance_slip_mm": 1e3 * float(slip.max()),
            "max_tracking_error_mm": 1e3 * float(err.max()),
            "max_joint_speed_rad_s": float(max(p["max_joint_speed_rad_s"] for p in per_leg)),
            "speed_limited_steps": int(sum(p["speed_limited_steps"] for p in per_leg)),
            "angle_limited_steps": int(sum(p["angle_limited_steps"] for p in per_leg)),
            "limits_acted": [p["leg"] for p in per_leg if p["speed_limited_steps"] or p["angle_limited_steps"]],
            "legs": per_leg,
            "total_mass_kg": self.meta.get("mass", {}).get("total_kg"),
            "max_foot_force_N": float(self.forces[:, :, 2].max()),
            "min_stance_foot_force_N": float(self.forces[:, :, 2][self.stance.T].min()),
        }
        # A walk that cannot stand (walked with --allow-falling): says so, and where, instead of what it carries.
        out["plan_falls"] = self.meta.get("plan_falls")
        loads = self.servo_loads()
        if loads is not None:
            out["servo_loads"] = loads
            worst = max(loads["joints"], key=lambda j: j["peak_share_of_stall"])
            out["weakest_joint"] = {k: worst[k] for k in ("leg", "joint", "peak_torque_Nm", "peak_share_of_stall")}
            out["saturated"] = any(j["saturated_fraction"] > 0 for j in loads["joints"])
            out["mechanical_energy_J"] = self.mechanical_energy()
            out["cost_of_transport"] = self.cost_of_transport()
        return out

    def mechanical_energy(self):
        """The servos' mechanical work over the walk, every joint's ``sum |tau * qdot| h``, J; None without torques.

        Absolute: a hobby servo spends current braking a joint as it does driving it and gives none back. Each
        product is held over the step after its communication point, as the co-simulation holds the inputs.
        """
        if not all(f"{stem}_{j}" in self.outputs[0] for stem in ("tau", "qd") for j in (1, 2, 3)):
            return None
        h = self.meta["step"]
        return float(sum(np.abs(leg[f"tau_{j}"][:-1] * leg[f"qd_{j}"][:-1]).sum() for leg in self.outputs
                         for j in (1, 2, 3)) * h)

    def travelled_m(self):
        """How far the body went, start to end in the ground plane, m (the planned body's: a kinematic walk)."""
        return float(np.linalg.norm(self.body[-1, :2] - self.body[0, :2]))

    def cost_of_transport(self):
        """The mechanical cost of transport ``E / (m g d)`` (dimensionless): :meth:`mechanical_energy` over the
        weight carried times :meth:`travelled_m`; None without torques or without a way travelled.
        """
        energy = self.mechanical_energy()
        distance = self.travelled_m()
        mass = self.meta.get("mass", {})
        if energy is None or not distance > 0 or not mass.get("total_kg"):
            return None
        return energy / (mass["total_kg"] * mass.get("g_m_s2", tables.GRAVITY) * distance)

    def servo_loads(self, rows=None):
        """Per leg and joint: peak torque, its share of the stall torque, time saturated; None without torques.

        ``rows`` (indices, ascending) limits it to those rows, as a rule that judges only part of the walk does.
        """
        stall = self.meta.get("stall_torque_Nm")
        if stall is None or not all(f"tau_{j}" in self.outputs[0] for j in (1, 2, 3)):
            return None
        joints = []
        h = self.meta["step"]
        for i, name in enumerate(self.meta["leg_names"]):
            for j, joint in enumerate(("hip", "knee", "ankle")):
                tau = self.outputs[i][f"tau_{j + 1}"]
                sat = self.outputs[i].get(f"sat_{j + 1}", np.zeros_like(tau))
                time = self.time
                if rows is not None:
                    # Every judged row's flag counts (the appended one is the [:-1] below drops).
                    tau, time, sat = tau[rows], time[rows], np.append(sat[rows], 0.0)
                k = int(np.argmax(np.abs(tau)))
                joints.append({
                    "leg": name, "joint": joint, "peak_torque_Nm": float(abs(tau[k])),
                    "peak_time_s": float(time[k]), "stall_torque_Nm": float(stall[j]),
                    "peak_share_of_stall": float(abs(tau[k]) / stall[j]),
                    "saturated_fraction": float(np.mean(sat[:-1] > 0.5)),
                    "saturated_s": float(np.sum(sat[:-1] > 0.5) * h),
                })
        return {"joints": joints}

    def summary_text(self):
        """The summary as the command line prints it (mm, degrees)."""
        s = self.summary()
        lines = [
            f"walk: {s['gait']} gait (duty {s['duty_factor']:.3f}, cycle {s['cycle_time_s']:.3f} s), "
            f"{s['steps']} steps of {1e3 * s['step_s']:g} ms, {s['duration_s']:.3f} s",
            f"  distance              {1e3 * s['distance_m']:.1f} mm at {1e3 * s['average_speed_m_s']:.1f} mm/s "
            f"on average, turned {math.degrees(s['yaw_change_rad']):.1f} deg",
            f"  min stability margin  {s['min_stability_margin_mm']:.1f} mm (t = {s['min_stability_margin_time_s']:.3f} s)",
            f"  max stance slip       {s['max_stance_slip_mm']:.6f} mm",
            f"  max tracking error    {s['max_tracking_error_mm']:.6f} mm",
            f"  largest joint speed   {s['max_joint_speed_rad_s']:.3f} rad/s",
            "  limits acted          " + (", ".join(
                f"{p['leg']} (speed {p['speed_limited_steps']}, angle {p['angle_limited_steps']} steps)"
                for p in s["legs"] if p["speed_limited_steps"] or p["angle_limited_steps"]) or "none"),
            (f"  the plan falls        {s['plan_falls']['reason']}" if s.get("plan_falls") else
             f"  weight carried        {s['total_mass_kg']:.3f} kg, largest foot force {s['max_foot_force_N']:.2f} N"),
        ]
        if "servo_loads" in s:
            w = s["weakest_joint"]
            lines.append(f"  weakest joint         {w['leg']} {w['joint']}: peak {w['peak_torque_Nm']:.3f} N m = "
                         f"{100 * w['peak_share_of_stall']:.1f} % of stall"
                         + ("; SERVOS SATURATED" if s["saturated"] else "; no servo saturated"))
            if s["cost_of_transport"] is not None:
                lines.append(f"  servo work            {s['mechanical_energy_J']:.3f} J: cost of transport "
                             f"{s['cost_of_transport']:.3f} (mechanical, E / m g d)")
        return "\n".join(lines)

    @property
    def columns(self):
        """Column names of results.csv, in order (see :meth:`table`); :func:`walk_columns` of them counts them."""
        names = ["time", "body_x", "body_y", "body_z", "body_roll", "body_pitch", "body_yaw",
                 "com_x", "com_y", "com_z", "stability_margin"]
        for i in range(6):
            p = f"leg{i + 1}_"
            names += [p + f"q_{j}" for j in (1, 2, 3)] + [p + f"qdot_cmd_{j}" for j in (1, 2, 3)]
            names += [p + f"foot_{a}" for a in "xyz"] + [p + f"foot_des_{a}" for a in "xyz"] + [p + "stance"]
            names += [p + f"f_{a}" for a in "xyz"]
            names += [p + name for name in self.outputs[i]]
        return names

    def table(self):
        """The results as one 2D array (rows: points; columns: :meth:`columns`), SI units."""
        cols = [self.time[:, None], self.body, self.com, self.margin[:, None]]
        for i in range(6):
            cols += [self.q[i], self.qdot_cmd[i], self.foot[i], self.foot_des[i],
                     self.stance[:, i:i + 1].astype(float), self.forces[i]]
            cols += [v[:, None] for v in self.outputs[i].values()]
        return np.hstack(cols)


def walk_columns(extra):
    """The number of :attr:`WalkResults.columns`: body, centre of mass and margin, then per leg 16 and its
    ``extra[i]`` outputs (its FMU's non-standard outputs and controller signals), before a run has any.
    """
    return 11 + sum(16 + n for n in extra)


def walk(robot, g, command, fmu_path, step=tables.STEP, controller="closed", progress=None, start_values=None,
         pool=None, engine="python", allow_falling=False):
    """Co-simulate the hexapod walking: six instances of the leg FMU in one loop.

    Parameters
    ----------
    robot : Robot
    g : Gait
    command : WalkCommand
    fmu_path : str
        The leg FMU (kinematic or dynamic), one instance per leg.
    step : float
        Communication step, s.
    controller : {"closed", "open"} or callable (leg, step) -> Controller
        Each leg's controller, made for that leg (its lengths and limits):
        by name, or by a factory called once per leg.
    progress : callable (n_steps) -> object with update(k) and close(), optional
    start_values : dict of str to float, optional
        Further start values set in every instance (e.g. servo parameters).
    pool : FMUPool, optional
        Reuse open instances (reset) instead of loading the FMU six times.
    engine : {"python", "compiled"}
    allow_falling : bool
        Walk a gait or plan that cannot hold the robot up (fewer than three feet down, or the planned
        margin below 0) for study: its summary then says that it falls. Otherwise that is a
        :class:`~cosim.hexapod.stability.FallingError`, before any step.

    Returns
    -------
    WalkResults
    """
    if not (isinstance(controller, str) or callable(controller)):
        raise ConfigError("walk takes a controller by name ('closed' or 'open') or a factory (leg, step) -> "
                          "Controller: one is made per leg")
    fmu_defaults(fmu_path)  # a wrong or incomplete FMU fails here, before the plan
    native = engine == "compiled"  # the kinematics around the loop in the compiled library too
    fall = refuse_fall(support_fall(g, robot), allow_falling)
    make = controller if callable(controller) else (lambda leg, h: master.make_controller(controller, leg, h))
    # The table's columns before the plan (its size is checked with its steps): the FMU's other outputs and a
    # controller's signals, per leg.
    extra = len(master.extra_outputs(SimpleNamespace(model_description=read_model_description(fmu_path))))
    signals = len(make(robot.legs[0].leg, step).signals())
    plan = plan_walk(robot, g, command, step, native=native, columns=walk_columns([extra + signals] * len(robot.legs)))
    legs = [rl.leg.replace(q0=plan.q0[i]) for i, rl in enumerate(robot.legs)]
    controllers = [make(leg, step) for leg in legs]
    with contextlib.ExitStack() as stack:
        fmus = []
        for i, leg in enumerate(legs):
            start = {**leg_start_values(leg), **dict(start_values or {})}
            fmus.append(stack.enter_context(master.opened(fmu_path, start, f"leg{i + 1}", pool)))
        mass = leg_masses(robot, fmus[0] if has_inputs(fmus[0], FOOT_FORCE) else None, legs, start_values)
        com_plan = robot_com(robot, plan.body_T, plan.q_path, mass, native=native)
        fall = fall or refuse_fall(planned_fall(robot, plan, com_plan), allow_falling)
        forces = stance_forces(plan.foot_world, plan.stance, com_plan, mass.total * mass.g)
        channels = []
        for i, (leg, fmu) in enumerate(zip(legs, fmus)):
            outputs = STANDARD_OUTPUTS + master.extra_outputs(fmu)
            schedule, values = (), None
            if has_inputs(fmu, FOOT_FORCE):
                schedule, values = FOOT_FORCE, to_leg_frame(robot.legs[i], plan.body_T, forces[i])
                if not np.all(np.isfinite(values)):
                    raise ConfigError(f"leg {leg.name!r}: its foot force is not finite; check the robot's masses")
                # Servos start holding the leg at its first load (g(q0) - J_v^T f0), not switched on unloaded.
                fmu.restart({**leg_start_values(leg), **dict(start_values or {}),
                             **holding_start_values(fmu, leg, values[0])})
            channels.append(master.Channel(fmu, outputs, controllers[i], plan.foot_leg[i], plan.foot_leg_velocity[i],
                                           schedule, values))
        limits.check_output(len(plan.time), walk_columns([len(ch.outputs) - len(STANDARD_OUTPUTS) + len(ch.controller.signals())
                                                          for ch in channels]))
        master.run_loop(plan.time, step, channels, progress, engine)
        stall = instance_stall_torques(fmus[0])
    res = walk_results(robot, plan, channels, legs, fmu_path, step, mass, native=native)
    res.forces = forces
    res.meta["mass"] = mass.as_dict()
    res.meta["stall_torque_Nm"] = None if stall is None else stall.tolist()
    res.meta["plan_falls"] = fall
    return res


def planned_fall(robot, plan, com):
    """Where the plan's stability margin (planned feet, centre of mass ``com``, shape (N, 3), m) falls below 0, or None.

    See :func:`cosim.hexapod.stability.margin_fall`.
    """
    margin = stability_margins(plan.foot_world, plan.stance, com)
    return margin_fall(robot, plan.time, plan.stance, margin, plan.cycle_time)


@dataclass(frozen=True)
class LegMasses:
    """The masses the walk carries: body and legs, and each link's centre of mass.

    Attributes
    ----------
    body : float
        kg.
    links : 2D array, shape (6, 3)
        Mass of each leg's links, kg.
    coms : 3D array, shape (6, 3, 3)
        Each link's centre of mass in its joint frame, m.
    g : float
        Gravity, m/s^2.
    source : str
        Where the legs' masses come from: the dynamic FMU or the robot file.
    """

    body: float
    links: np.ndarray
    coms: np.ndarray
    g: float
    source: str

    @property
    def total(self):
        """Body and legs, kg."""
        return self.body + float(self.links.sum())

    def as_dict(self):
        """For summary.json."""
        return {"body_kg": self.body, "legs_kg": float(self.links.sum()), "total_kg": self.total,
                "links_kg": self.links.tolist(), "g_m_s2": self.g, "legs_from": self.source}


def has_inputs(fmu, names):
    """Whether the FMU has every one of the input variables ``names``."""
    inputs = {v.name for v in fmu.model_description.modelVariables if v.causality == "input"}
    return all(n in inputs for n in names)


def leg_masses(robot, dynamic_fmu, legs, start_values=None):
    """The legs' link masses and centres of mass: from the dynamic FMU's bodies, else the robot file.

    Parameters
    ----------
    robot : Robot
    dynamic_fmu : CoSimulationFMU or None
        An initialised instance of the dynamic leg: its computed bodies
        (``m_i``, ``rc_i_x/y/z``) for each leg's lengths.
    legs : list of Leg
    start_values : dict of str to float, optional
        The run's further start values (a sweep's body parameters): the
        bodies are read with them, as the run will simulate them.

    Returns
    -------
    LegMasses
    """
    from cosim.hexapod.loads import G

    if dynamic_fmu is None:
        links = np.tile(np.asarray(robot.leg_link_masses, dtype=float), (len(legs), 1))
        coms = np.array([[[0.5 * L, 0.0, 0.0] for L in leg.lengths] for leg in legs])
        return LegMasses(robot.body_mass, links, coms, G, "robot file (links at mid-length)")
    bodies = {}
    for leg in legs:
        if leg.lengths not in bodies:
            dynamic_fmu.restart({**leg_start_values(leg), **dict(start_values or {})})
            bodies[leg.lengths] = link_bodies(dynamic_fmu)[:2]
    g = float(dynamic_fmu.get(["g"])[0])
    links = np.array([bodies[leg.lengths][0] for leg in legs])
    coms = np.array([bodies[leg.lengths][1] for leg in legs])
    return LegMasses(robot.body_mass, links, coms, g,
                     f"dynamic leg FMU ({os.path.basename(dynamic_fmu.path)})")


def compiled_available():
    """Whether the compiled library can be used here (:func:`cosim.engine.compiled.available`)."""
    from cosim.engine import compiled

    return compiled.available()[0]


def robot_com(robot, body_T, Q, mass, native=False):
    """The robot's centre of mass in the world at every point (shape (N, 3), m), from each leg's joint angles.

    ``Q``: shape (6, N, 3), or six arrays of shape (N, 3) (rows a stride apart allowed), rad.

    ``native``: the legs' sums in the compiled library (:func:`cosim.engine.compiled.leg_mass_moment`, the
    same values to rounding) when it can be used, else numpy.
    """
    from cosim.leg.kinematics import link_mass_moment

    # The mass-weighted sums first, each carried once into the next frame:
    # sum m (R p + t) = R (sum m p) + (sum m) t, from each leg's base frame to the body, then to the world;
    # on components (numpy runs along the points; (N, 3) x (3, 3) products are several times slower).
    moment = [mass.body * float(c) for c in robot.body_com]  # kg m, body frame
    if native and compiled_available():
        from cosim.engine import compiled

        acc = np.empty((len(body_T), 3))
        acc[:] = moment
        for i, rl in enumerate(robot.legs):
            compiled.leg_mass_moment(Q[i], rl.leg, mass.coms[i], mass.links[i], rl.mount.transform(), acc)
        moment = [acc[:, 0], acc[:, 1], acc[:, 2]]
    else:
        for i, rl in enumerate(robot.legs):
            M = rl.mount.transform()
            leg = link_mass_moment(Q[i], rl.leg, mass.coms[i], mass.links[i])  # (N, 3), leg base frame
            m_leg = float(np.sum(mass.links[i]))
            for c in range(3):
                moment[c] = moment[c] + (leg[:, 0] * M[c, 0] + leg[:, 1] * M[c, 1] + leg[:, 2] * M[c, 2]
                                         + m_leg * M[c, 3])
    T = np.ascontiguousarray(body_T[:, :3, :].transpose(1, 2, 0))  # (3, 4, N): rows of R, then t
    com = np.empty((len(body_T), 3))
    for a in range(3):
        com[:, a] = (T[a, 0] * moment[0] + T[a, 1] * moment[1] + T[a, 2] * moment[2] + mass.total * T[a, 3]) / mass.total
    return com


def _rotate(R, p):
    """``R @ p`` over stacks: rotations ``R`` (shape (..., 3, 3)) applied to points ``p`` (shape (..., 3)).

    Written out on the three components: einsum and stacked matmul are many
    times slower on 3x3 blocks.
    """
    return R[..., 0] * p[..., 0:1] + R[..., 1] * p[..., 1:2] + R[..., 2] * p[..., 2:3]


def stance_forces(foot_world, stance, com, weight):
    """The ground's force on each foot at every point, world frame: shape (6, N, 3), N.

    The weight shared out over the stance feet by :func:`cosim.hexapod.loads.distribute_weight`
    (vertical, least norm, no moment about the centre of mass; every point at once by
    :func:`~cosim.hexapod.loads.distribute_weight_all`); swing feet carry nothing.
    """
    from cosim.hexapod.loads import distribute_weight_all

    F = np.zeros((foot_world.shape[0], stance.shape[0], 3))
    F[:, :, 2] = distribute_weight_all(foot_world, stance, com, weight)
    return F


def to_leg_frame(robot_leg, body_T, f_world):
    """Forces (shape (N, 3), world) resolved in the leg's base frame: ``(R_wb R_mount)^T f``.

    As ``R_mount^T (R_wb^T f)``: the body's rotation on components, the mount's as one (N, 3) x (3, 3)
    product (a stacked product of 3x3 blocks is many times slower).
    """
    f_body = _rotate(np.swapaxes(body_T[:, :3, :3], 1, 2), np.asarray(f_world, dtype=float))
    return f_body @ robot_leg.mount.transform()[:3, :3]


def holding_start_values(fmu, leg, f_leg):
    """Servo integrator starts that hold the leg still at its initial angles under the foot force ``f_leg``.

    The servos must give ``g(q0) - J_v(q0)^T f`` (gravity from the FMU's
    ``tau_grav_i`` outputs, the Jacobian from :mod:`cosim.leg.kinematics`).

    Returns
    -------
    dict of str to float
    """
    from cosim.leg import kinematics

    g = fmu.get(["tau_grav_1", "tau_grav_2", "tau_grav_3"])
    tau = g - kinematics.linear_jacobian(np.array(leg.q0), leg).T @ np.asarray(f_leg, dtype=float)
    return {f"{j}_servo.tau_i": float(x) for j, x in zip(("hip", "knee", "ankle"), tau)}




#: Columns of a leg channel's outputs Y (leg base frame) of the points :attr:`WalkResults.joints` draws:
#: the hip (None: the frame's origin), knee, ankle and foot (cosim.fmi.leg_fmu.STANDARD_OUTPUTS).
JOINT_COLUMNS = (None, slice(6, 9), slice(9, 12), slice(3, 6))
FOOT_COLUMNS = JOINT_COLUMNS[3]


def world_points(robot, body_T, channels, columns):
    """One point of every leg carried from its base frame into the world at every sample: shape (6, N, 3), m.

    Parameters
    ----------
    robot : Robot
    body_T : 3D array, shape (N, 4, 4)
        The body's pose in the world at each sample.
    channels : list of 6 cosim.engine.master.Channel
        After the loop: the point is ``Y[:, columns]`` of each (m, leg base frame).
    columns : slice of 3 columns, or None
        None: the leg frame's origin (the hip).

    ``T_wb (M p)`` on components (numpy runs along the samples; stacked 3x3 and (N, 3) x (3, 3)
    products are several times slower).
    """
    T = np.ascontiguousarray(body_T[:, :3, :].transpose(1, 2, 0))  # (3, 4, N): rows of R, then t
    out = np.empty((len(channels), len(body_T), 3))
    # Leg by leg (arrays of one leg's samples stay in cache; all six at once is slower).
    for i, ch in enumerate(channels):
        M = robot.legs[i].mount.transform()
        if columns is None:
            p = [float(M[a, 3]) for a in range(3)]
        else:
            y = [ch.Y[:, columns][:, c] for c in range(3)]
            p = [M[a, 0] * y[0] + M[a, 1] * y[1] + M[a, 2] * y[2] + M[a, 3] for a in range(3)]
        for a in range(3):
            out[i, :, a] = T[a, 0] * p[0] + T[a, 1] * p[1] + T[a, 2] * p[2] + T[a, 3]
    return out


def walk_meta(robot, plan, controller, reports, step, fmu_path, legs):
    """What a walk's summary.json says of how it was run: robot, gait, command, plan, controller and its reports,
    step (s), FMU and its SHA-256, the legs' initial angles (rad).
    """
    return {
        "robot": robot.as_dict(),
        "leg_names": [rl.name for rl in robot.legs],
        "gait": {"name": plan.gait.name, "duty": plan.gait.duty, "offsets": list(plan.gait.offsets)},
        "command": plan.command.as_dict(),
        "cycle_time_s": plan.cycle_time,
        "walk_time_s": plan.walk_time,
        "plan": plan.info,
        "controller": controller,
        "controller_reports": reports,
        "step": float(step),
        "fmu": str(fmu_path),
        "fmu_sha256": file_sha256(fmu_path),
        "q0_rad": [list(leg.q0) for leg in legs],
    }


def walk_results(robot, plan, channels, legs, fmu_path, step, mass, native=False):
    """Assemble :class:`WalkResults` (world frame) from the six channels after the loop (``native``: see :func:`robot_com`)."""
    n1 = len(plan.time)
    q = [ch.Y[:, 0:3] for ch in channels]  # each leg's rows (stacked when WalkResults.q is first read)
    # The feet now; hip, knee, ankle and foot (for drawing) when first read, by the same arithmetic.
    foot = world_points(robot, plan.body_T, channels, FOOT_COLUMNS)

    def joints():
        return np.stack([world_points(robot, plan.body_T, channels, c) for c in JOINT_COLUMNS], axis=2)

    com = robot_com(robot, plan.body_T, q, mass, native=native)  # of the legs as sensed
    # Every point at once; stability_margin is the per-point reference (tests/test_speed_paths.py).
    margin = stability_margins(foot, plan.stance, com)
    width = len(STANDARD_OUTPUTS)
    outputs, reports = [], []
    for ch in channels:
        out = {name: ch.Y[:, width + j] for j, name in enumerate(ch.outputs[width:])}
        reports.append(ch.controller.report(row_norms(ch.Y[:, 3:6] - ch.p_des), applied=n1 - 1))
        out.update(ch.controller.signals())
        outputs.append(out)
    meta = walk_meta(robot, plan, channels[0].controller.name, reports, step, fmu_path, legs)
    return WalkResults(plan.time, plan.body, com, margin, plan.stance.copy(), lambda: np.stack(q),
                       np.stack([ch.U for ch in channels]), foot, plan.foot_world.copy(), joints, outputs, meta)
