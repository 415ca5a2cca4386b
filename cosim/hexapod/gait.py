"""Gaits and the walk plan: where the body goes and where every foot is, at every communication point.

A gait is a duty factor beta (the fraction of a cycle a foot is on the
ground) and a phase offset per leg. Leg i's phase is
``phi_i(t) = frac(t / T + offset_i)``: it is in stance for ``phi < beta`` and
in swing for the rest of the cycle of period T. The four patterns
(:data:`GAITS`) are the standard ones for hexapods (Song and Waldron,
*Machines That Walk*, MIT Press 1989, ch. 2; the same four as CSIRO's OpenSHC
``gait.yaml``); legs are numbered as in the robot file, whose default order is
left front, left middle, left rear, right front, right middle, right rear.

The plan (:func:`plan_walk`) is kinematic and made before the run:

* the walking frame G(t) moves on the ground with the commanded body
  velocity (speed and heading in the body frame) and turning rate, scaled by
  a ramp that rises over the first half cycle and falls over the last
  (``sin^2``: zero acceleration at start and stop), in closed form
  (:func:`walking_frame`); the body frame is G(t)
  raised to the body height and posed by the held offsets (shift, yaw,
  pitch, roll);
* a stance foot stays where it touched down, fixed in the world;
* a swing foot leaves from where it stood and lands on its next foothold:
  the neutral position, carried by G to the middle of the coming stance
  (so it is half a stride ahead of neutral at touch-down, and turned with
  the body when turning). Horizontally it follows a minimum-jerk profile
  over the middle of the swing, from ``f`` to ``1 - f`` of it (``f`` the
  command's ``lift_fraction``: the foot lifts straight off and sets straight
  down, so a foot that lands early, as on the dynamic robot's compliant
  ground, does not drag), vertically ``H 64 u^3 (1 - u)^3`` for u in [0, 1]
  over the whole swing: it lifts and sets down with zero velocity and
  acceleration;
* the walk starts and ends standing: every foot starts at its neutral
  position; after the commanded walk no foot lifts off again, and the run
  lasts until the swings under way have landed.

Units: m, rad, s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cosim import tables
from cosim.errors import ConfigError, UnreachableError, did_you_mean
from cosim.hexapod.frames import body_transforms
from cosim.leg import kinematics

#: Gait events (a phase crossing 0 or the duty factor) closer than this, in cycles, are the same event.
EVENT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Gait:
    """A periodic gait: duty factor and one phase offset per leg.

    Attributes
    ----------
    name : str
    duty : float
        Fraction of the cycle each foot is on the ground, in (0, 1).
    offsets : tuple of 6 floats
        Phase offset of each leg (robot-file order), in cycles, in [0, 1).
    pattern : str
        The pattern in words, for people (docs/hexapod.md's gait table is generated from it).
    """

    name: str
    duty: float
    offsets: tuple
    pattern: str = ""

    def __post_init__(self):
        if not (isinstance(self.duty, (int, float)) and 0.0 < self.duty < 1.0):
            raise ConfigError(f"gait {self.name!r}: the duty factor must be in (0, 1), got {self.duty!r}")
        if len(self.offsets) != 6 or not all(0.0 <= float(o) < 1.0 for o in self.offsets):
            raise ConfigError(f"gait {self.name!r}: needs six phase offsets in [0, 1), got {list(self.offsets)}")

    def support(self):
        """The legs on the ground over a cycle, interval by interval.

        Leg i is in stance while its phase is below the duty factor; the set
        changes only where a phase crosses 0 or the duty factor, so it is
        evaluated once between each pair of such events (exact).

        Returns
        -------
        list of (float, float, tuple of int)
            (start, end, legs down): each interval of the cycle's time (in
            cycles, [0, 1)) and the indices of the legs in stance in it.
        """
        events = sorted({float(np.mod(-o, 1.0)) for o in self.offsets} |
                        {float(np.mod(self.duty - o, 1.0)) for o in self.offsets} | {0.0, 1.0})
        # Events within rounding of each other are one (1/3 + 1/3 is not 2/3 in floating point): no sliver between.
        spans = [(a, b) for a, b in zip(events, events[1:]) if b - a > EVENT_TOLERANCE]
        down = self.phase(np.array([(a + b) / 2 for a, b in spans]), 1.0) < self.duty
        return [(a, b, tuple(int(i) for i in np.flatnonzero(d))) for (a, b), d in zip(spans, down)]

    def feet_down(self):
        """The fewest feet on the ground over a cycle (exact: see :meth:`support`)."""
        return min(len(legs) for _, _, legs in self.support())

    def phase(self, t, T):
        """Phase of every leg at times ``t`` (s, shape (n,)) for a cycle ``T`` (s): shape (n, 6), in [0, 1)."""
        return np.mod(np.asarray(t, dtype=float)[:, None] / T + np.asarray(self.offsets)[None, :], 1.0)


#: The standard gaits, by name; offsets in robot-file order (L1, L2, L3, R1, R2, R3: left/right, front to rear).
#: One entry here is a new gait for --gait, the sweeps and the report; `make generate` writes docs/hexapod.md's table.
GAITS = {
    "tripod": Gait("tripod", 1.0 / 2.0, (0.0, 0.5, 0.0, 0.5, 0.0, 0.5),
                   "{L1, L3, R2} and {R1, R3, L2} alternate"),
    "ripple": Gait("ripple", 2.0 / 3.0, (2.0 / 3.0, 1.0 / 3.0, 0.0, 1.0 / 6.0, 5.0 / 6.0, 1.0 / 2.0),
                   "each side a back-to-front wave a third of a cycle apart, the sides half a cycle apart"),
    "amble": Gait("amble", 2.0 / 3.0, (0.0, 2.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0, 0.0, 2.0 / 3.0),
                  "the diagonal pairs {L1, R2}, {R1, L3}, {L2, R3} swing in turn"),
    "wave": Gait("wave", 5.0 / 6.0, (0.0, 1.0 / 6.0, 2.0 / 6.0, 3.0 / 6.0, 4.0 / 6.0, 5.0 / 6.0),
                 "one leg at a time, rear to front, right side then left"),
}


def gait(name, robot=None):
    """The gait called ``name``: one of :data:`GAITS` or of the robot file's ``[gaits.NAME]`` tables.

    Raises
    ------
    ConfigError
        Naming the choices, for an unknown name.
    """
    known = {**GAITS, **((robot.gaits or {}) if robot is not None else {})}
    try:
        return known[name]
    except KeyError:
        raise ConfigError(f"unknown gait {name!r}; {did_you_mean(name, known)}choose one of {', '.join(known)}") from None


@dataclass(frozen=True)
class WalkCommand:
    """What the robot is asked to do, SI units.

    Attributes
    ----------
    speed : float
        Body speed over the ground, m/s (>= 0).
    heading : float
        Direction of travel in the body frame, rad (0 forward, pi/2 to the left).
    yaw_rate : float
        Turning rate, rad/s.
    step_height : float
        Swing foot lift, m.
    lift_fraction : float
        Fraction of the swing, at each end, in which the foot moves only
        vertically (lifts straight off, sets straight down), in [0, 0.5).
    stride : float or None
        Foot travel relative to the body during a stance, m; the cycle time
        follows: ``T = stride / (speed * duty)``.
    cycle_time : float or None
        Instead of ``stride``: the gait cycle T, s.
    body_height : float or None
        Body frame above the ground, m; None: the robot's standing height.
    roll, pitch, yaw : float
        Body pose offsets held during the walk, rad.
    shift : tuple of 3 floats
        Body shift held during the walk, m, walking frame (x forward, y left, z up).
    cycles : float or None
        Gait cycles of walking (not counting the final landing).
    distance : float or None
        Instead of ``cycles``: the distance to walk, m.
    """

    speed: float = tables.WALK.speed
    heading: float = 0.0
    yaw_rate: float = 0.0
    step_height: float = tables.WALK.step_height
    lift_fraction: float = tables.WALK.lift_fraction
    stride: float = tables.WALK.stride
    cycle_time: float = None
    body_height: float = None
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    shift: tuple = (0.0, 0.0, 0.0)
    cycles: float = tables.WALK.cycles
    distance: float = None

    def as_dict(self):
        """For summary.json."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


@dataclass
class WalkPlan:
    """The planned walk, sampled at the communication points.

    Attributes
    ----------
    time : 1D array, shape (n+1,), s
    cycle_time : float, s
    walk_time : float
        When the commanded walking ends (then the last swings land), s.
    body : 2D array, shape (n+1, 6)
        Body pose x, y, z (m), roll, pitch, yaw (rad), world.
    body_T : 3D array, shape (n+1, 4, 4)
        The same as transforms.
    stance : 2D bool array, shape (n+1, 6)
        Whether each foot is on the ground.
    foot_world : 3D array, shape (6, n+1, 3)
        Desired foot positions, m, world.
    foot_leg : 3D array, shape (6, n+1, 3)
        The same in each leg's base frame.
    foot_leg_velocity : 3D array, shape (6, n+1, 3)
        Desired foot velocity over each step, m/s, leg base frame (the
        chord to the next point, as for one leg).
    q0 : 2D array, shape (6, 3)
        Initial joint angles of each leg (its foot target at t = 0), rad.
    q_path : 3D array, shape (6, n+1, 3)
        The joint angles that put each foot on its target (inverse
        kinematics on the standing pose's branch), rad: the planned configuration.
    """

    time: np.ndarray
    cycle_time: float
    walk_time: float
    body: np.ndarray
    body_T: np.ndarray
    stance: np.ndarray
    foot_world: np.ndarray
    foot_leg: np.ndarray
    foot_leg_velocity: np.ndarray
    q0: np.ndarray
    q_path: np.ndarray = None
    gait: Gait = None
    command: WalkCommand = None
    info: dict = field(default_factory=dict)


def cycle_time(g, command, robot):
    """The gait cycle T (s) for gait ``g`` under ``command``.

    With ``stride``, T is the time in which the fastest-moving neutral foot
    point (body speed plus turning, relative to the body) covers the stride
    in one stance: ``T = stride / (v_max duty)``.
    """
    if command.cycle_time is not None:
        T = float(command.cycle_time)
        if not (math.isfinite(T) and T > 0):
            raise ConfigError(f"--cycle-time must be a positive number of s, got {command.cycle_time!r}")
        return T
    stride = float(command.stride)
    if not (math.isfinite(stride) and stride > 0):
        raise ConfigError(f"--stride must be a positive number of mm, got {1e3 * stride:g}")
    speed = foot_speed(command, robot)
    if speed <= 0:
        raise ConfigError("with no body motion (--speed 0 and --yaw-rate 0) the cycle follows from "
                          "--cycle-time, not --stride; give --cycle-time S")
    return stride / (speed * g.duty)


def foot_speed(command, robot):
    """Fastest speed of a stance foot at its neutral position relative to the body, m/s.

    ``|v + omega z x n_i|`` over the legs' neutral points n_i (body frame),
    v the commanded body velocity and omega the turning rate.
    """
    vx = command.speed * math.cos(command.heading)
    vy = command.speed * math.sin(command.heading)
    w = command.yaw_rate
    return max(math.hypot(vx - w * ny, vy + w * nx) for nx, ny in (rl.neutral for rl in robot.legs))


def ramp_integral(t, T_walk, T):
    """``S(t)``, the integral of the speed scale s from 0 to ``t`` (s), in closed form.

    ``s`` rises as ``sin^2(pi t / T)`` over the first half cycle, is 1, falls
    as ``sin^2(pi (T_walk - t) / T)`` over the last half cycle and is 0 after
    ``T_walk``; ``int sin^2(pi u / T) du = u/2 - T sin(2 pi u / T) / (4 pi)``.

    Parameters
    ----------
    t : 1D array_like, s
    T_walk : float
        End of the walk, s (>= T, so the ramps do not overlap).
    T : float
        Gait cycle, s.

    Returns
    -------
    1D array, s
    """
    t = np.asarray(t, dtype=float)
    half = 0.5 * T

    def rise(u):
        return 0.5 * u - T / (4.0 * np.pi) * np.sin(2.0 * np.pi * u / T)

    total = T_walk - half
    return np.where(t < half, rise(t),
                    np.where(t <= T_walk - half, 0.25 * T + (t - half),
                             np.where(t < T_walk, total - rise(np.clip(T_walk - t, 0.0, None)), total)))


def walking_frame(t, command, T_walk, T):
    """Planar pose (x, y, psi) of the walking frame at times ``t``, in closed form.

    The frame moves with the body velocity (speed along ``heading``) and the
    turning rate, both scaled by the ramp s(t): with ``S = int s dt``,
    ``psi = omega S`` and the position is ``speed (sin(psi + h) - sin h, cos h - cos(psi + h)) / omega``
    (``speed S (cos h, sin h)`` for omega = 0), h the heading.

    Returns
    -------
    x, y, psi : 1D arrays, m, m, rad
    """
    S = ramp_integral(t, T_walk, T)
    v, h, w = command.speed, command.heading, command.yaw_rate
    psi = w * S
    if w == 0.0:
        return v * S * math.cos(h), v * S * math.sin(h), psi
    return v * (np.sin(psi + h) - math.sin(h)) / w, v * (math.cos(h) - np.cos(psi + h)) / w, psi


def _min_jerk(u):
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


def plan_walk(robot, g, command, step, native=False, columns=None):
    """Plan a walk of ``robot`` in gait ``g`` under ``command``, sampled every ``step`` s.

    Parameters
    ----------
    robot : Robot
    g : Gait
    command : WalkCommand
    step : float
        Communication step, s.
    native : bool
        The targets' inverse kinematics in the compiled library
        (:func:`cosim.engine.compiled.inverse_kinematics_branch`, the same values)
        when it can be used, else numpy.
    columns : int, optional
        The columns of the walk's results table, when it writes one: its size is checked against the limits
        in force (:mod:`cosim.engine.limits`) before the plan is made, as its steps are.

    Returns
    -------
    WalkPlan

    Raises
    ------
    ConfigError
        On a malformed command.
    UnreachableError
        If a foot target of any leg leaves its reach or joint limits (the
        first failure names the leg, the time and the limit).
    """
    from cosim.engine import limits
    from cosim.engine.master import check_step, check_step_count

    check_step(step)
    for name, v in (("speed", command.speed), ("heading", command.heading), ("yaw rate", command.yaw_rate),
                    ("step height", command.step_height), ("lift fraction", command.lift_fraction),
                    ("roll", command.roll), ("pitch", command.pitch),
                    ("yaw", command.yaw)):
        if not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise ConfigError(f"{name} must be a finite number, got {v!r}")
    if command.speed < 0:
        raise ConfigError(f"--speed must be >= 0 mm/s (use --heading 180 to walk backwards), got {1e3 * command.speed:g}")
    if command.step_height <= 0:
        raise ConfigError(f"--step-height must be > 0 mm, got {1e3 * command.step_height:g}")
    if not 0 <= command.lift_fraction < 0.5:
        raise ConfigError(f"--lift-fraction must be in [0, 0.5) (of the swing at each end), got {command.lift_fraction:g}")
    height = robot.stance_height if command.body_height is None else float(command.body_height)
    if not (math.isfinite(height) and height > 0):
        raise ConfigError(f"--body-height must be a positive number of mm, got {1e3 * height:g}")
    T = cycle_time(g, command, robot)
    if command.distance is not None:
        d = float(command.distance)
        if not (math.isfinite(d) and d > 0):
            raise ConfigError(f"--distance must be a positive number of mm, got {1e3 * d:g}")
        if command.speed <= 0:
            raise ConfigError("--distance needs a --speed above 0")
        # The two sin^2 ramps together lose half a cycle of full-speed travel.
        T_walk = d / command.speed + 0.5 * T
        if T_walk < T:
            raise ConfigError(f"--distance {1e3 * d:g} mm is shorter than the start and stop ramps take "
                              f"({1e3 * 0.5 * command.speed * T:.1f} mm at this speed and cycle); walk farther")
    else:
        cycles = float(command.cycles)
        if not (math.isfinite(cycles) and cycles >= 1):
            raise ConfigError(f"--cycles must be at least 1, got {command.cycles!r}")
        T_walk = cycles * T
    swing_time = (1.0 - g.duty) * T
    if swing_time < 10 * step:
        raise ConfigError(f"a swing of {swing_time:.3g} s is under ten {step:g} s steps; use a longer cycle "
                          "(--stride or --cycle-time) or a smaller --step")
    # The walk lasts at least T_walk (then its last swings land): refused here if longer than allowed, before
    # the swings are listed and the samples allocated (10^7 cycles would take seconds and gigabytes to list).
    what = f"the walk (gait cycles of {T:,.6g} s)"
    limits.check_steps(T_walk / step, step, what, at_least=True)
    if columns is not None:
        limits.check_output(int(T_walk / step) + 1, columns)

    # Lift-off and touch-down times per leg; no lift-off after the walk, swings under way land.
    swings = []  # per leg: list of (t_lift, t_touch)
    for off in g.offsets:
        legs = []
        k = -1
        while True:
            t_lift = (k + g.duty - off) * T
            t_touch = (k + 1 - off) * T
            k += 1
            if t_touch <= 0:
                continue
            if t_lift >= T_walk - 1e-12:
                break
            if t_lift < 0:
                # In swing at t = 0: all feet start down, so the leg stands until its next lift-off
                # unless most of the swing is still ahead (then it starts it at once).
                if t_touch < 0.5 * swing_time:
                    continue
                t_lift = 0.0
            legs.append((t_lift, t_touch))
        swings.append(legs)
    t_end = max([T_walk] + [s[-1][1] for s in swings if s])
    n = max(1, int(math.ceil(t_end / step * (1.0 - 1e-12))))
    check_step_count(n, step, what)
    time = np.arange(n + 1) * step

    def frame_at(t):
        return walking_frame(np.asarray(t, dtype=float), command, T_walk, T)

    gx, gy, gpsi = frame_at(time)
    sx, sy, sz = (float(v) for v in command.shift)
    c, s = np.cos(gpsi), np.sin(gpsi)
    body = np.column_stack([gx + c * sx - s * sy, gy + s * sx + c * sy, np.full_like(gx, height + sz),
                            np.full_like(gx, command.roll), np.full_like(gx, command.pitch), gpsi + command.yaw])
    body_T = body_transforms(body)

    # Every foothold at once: leg i starts on its neutral point at t = 0, and each swing lands on the
    # neutral point carried to the middle of the coming stance (or to the walk's end).
    flat_t = np.array([t for legs in swings
                       for t in [0.0] + [min(t_touch + 0.5 * g.duty * T, T_walk) for _, t_touch in legs]])
    hx, hy, hpsi = (np.broadcast_to(v, flat_t.shape) for v in frame_at(flat_t))
    hc, hs = np.cos(hpsi), np.sin(hpsi)
    holds, k = [], 0
    for i, legs in enumerate(swings):
        nx, ny = robot.legs[i].neutral
        r = slice(k, k + len(legs) + 1)
        pts = np.zeros((len(legs) + 1, 3))
        pts[:, 0] = hx[r] + hc[r] * nx - hs[r] * ny
        pts[:, 1] = hy[r] + hs[r] * nx + hc[r] * ny
        holds.append(pts)
        k = r.stop

    eps = 1e-9 * step
    stance = np.ones((n + 1, 6), dtype=bool)
    foot_world = np.empty((6, n + 1, 3))
    for i, legs in enumerate(swings):
        # Stance is [touch-down, lift-off); an event within rounding of a sample is on it (cycle
        # times are products of T and offsets: 1.9999999999999998 is meant to be 2). As index ranges
        # (the time samples ascend), so that each swing writes only its own samples.
        bounds = np.searchsorted(time, np.array(legs, dtype=float).reshape(-1, 2) - eps, side="left")
        starts = [0] + [int(b) for _, b in bounds]
        ends = [int(a) for a, _ in bounds] + [n + 1]
        for j, (a, b) in enumerate(bounds):
            t_lift, t_touch = legs[j]
            p, target = holds[i][j], holds[i][j + 1]
            u = (time[a:b] - t_lift) / (t_touch - t_lift)
            f = command.lift_fraction
            m = _min_jerk(np.clip((u - f) / (1.0 - 2.0 * f), 0.0, 1.0))
            foot_world[i, a:b, 0:2] = p[0:2] + np.outer(m, target[0:2] - p[0:2])
            foot_world[i, a:b, 2] = command.step_height * 64.0 * u ** 3 * (1.0 - u) ** 3
            stance[a:b, i] = False
        for j, (a, b) in enumerate(zip(starts, ends)):  # each stance stands on its foothold
            foot_world[i, a:b] = holds[i][j]

    # Targets in each leg's base frame: (T_wb M_i)^-1 p = M_R^T (R_wb^T (p - t_wb) - M_t), written on
    # components laid out first (numpy runs along the points; half the time of einsum on 3x3 blocks).
    foot_leg = np.empty_like(foot_world)
    R = np.ascontiguousarray(body_T[:, :3, :3].transpose(1, 2, 0))  # (3, 3, n+1)
    t_wb = np.ascontiguousarray(body_T[:, :3, 3].T)
    for i, rl in enumerate(robot.legs):
        d = foot_world[i].T - t_wb
        M = rl.mount.transform()
        p_body = [R[0, a] * d[0] + R[1, a] * d[1] + R[2, a] * d[2] - M[a, 3] for a in range(3)]
        for b in range(3):
            foot_leg[i, :, b] = M[0, b] * p_body[0] + M[1, b] * p_body[1] + M[2, b] * p_body[2]
    v = np.empty_like(foot_leg)
    np.subtract(foot_leg[:, 1:], foot_leg[:, :-1], out=v[:, :-1])  # np.diff, written in place
    v[:, :-1] /= step
    v[:, -1] = 0.0

    q_path = check_targets(robot, foot_leg, time, native=native)
    return WalkPlan(time, T, T_walk, body, body_T, stance, foot_world, foot_leg, v, q_path[:, 0].copy(), q_path,
                    g, command,
                    {"body_height_m": height, "swing_time_s": swing_time,
                     "stride_m": foot_speed(command, robot) * g.duty * T})


def check_targets(robot, foot_leg, time, native=False):
    """Check every foot target against its leg's reach and joint limits; the initial angles.

    The path of each leg is followed on the inverse-kinematics branch of
    its standing pose (hip towards the foot, the ankle's bend as at rest);
    the first target off that branch's reach or limits is named.

    Parameters
    ----------
    robot : Robot
    foot_leg : 3D array, shape (6, n+1, 3)
        Targets, m, each leg's base frame.
    time : 1D array, shape (n+1,), s
    native : bool
        See :func:`plan_walk`.

    Returns
    -------
    q_path : 3D array, shape (6, n+1, 3)
        Each leg's joint angles along its targets, rad.

    Raises
    ------
    UnreachableError
    """
    joint_names = ("hip", "knee", "ankle")
    q_path = np.empty((len(robot.legs),) + foot_leg.shape[1:])
    failures = []  # (time index, message) of each leg's first failure: the earliest is reported
    ik_all, ik_branch = kinematics.inverse_kinematics_all, kinematics.inverse_kinematics_branch
    if native:
        from cosim.engine import compiled

        if compiled.available()[0]:
            ik_all, ik_branch = compiled.inverse_kinematics_all, compiled.inverse_kinematics_branch
    for i, rl in enumerate(robot.legs):
        leg = rl.leg
        # The branch of the standing pose: the one nearest the robot's q0 at the first target;
        # then that branch alone along the path (a quarter of the work of all four).
        first = ik_all(foot_leg[i, :1], leg)[0]
        d = np.where(np.all(np.isfinite(first), axis=1), np.sum((first - np.asarray(leg.q0)) ** 2, axis=1), np.inf)
        path = ik_branch(foot_leg[i], leg, int(np.argmin(d)))
        lo, hi = np.array(leg.lower), np.array(leg.upper)
        if np.all((path >= lo - 1e-9) & (path <= hi + 1e-9)):  # reached (not NaN) and inside: the usual case
            q_path[i] = path
            continue
        bad = ~np.all(np.isfinite(path), axis=1)
        below, above = path < lo - 1e-9, path > hi + 1e-9
        beyond = np.any(below | above, axis=1)
        if bad.any() or beyond.any():
            k_bad = int(np.argmax(bad)) if bad.any() else len(time)
            k_lim = int(np.argmax(beyond)) if beyond.any() else len(time)
            if k_bad <= k_lim:
                k = k_bad
                r = float(np.hypot(*foot_leg[i, k, :2]))
                msg = (f"leg {leg.name!r} cannot reach its foot target at t = {time[k]:.3f} s "
                       f"({', '.join(f'{1e3 * x:.1f}' for x in foot_leg[i, k])} mm in its base frame, "
                       f"{1e3 * r:.1f} mm from the hip axis); use a shorter --stride, a lower --step-height, "
                       "smaller pose offsets (--shift, --roll, --pitch, --yaw) or another --body-height")
            else:
                k = k_lim
                j = int(np.argmax(below[k] | above[k]))
                side, limit = ("lower", lo[j]) if below[k, j] else ("upper", hi[j])
                # As many digits as it takes to tell the angle needed from the limit.
                need, lim = np.rad2deg(path[k, j]), np.rad2deg(limit)
                digits = next((d for d in range(1, 7) if round(need, d) != round(lim, d)), 6)
                msg = (f"leg {leg.name!r} would cross its {joint_names[j]} {side} limit {lim:.{digits}f} deg "
                       f"at t = {time[k]:.3f} s (it would need {need:.{digits}f} deg); use a shorter "
                       "--stride, a lower --step-height, smaller pose offsets (--shift, --roll, --pitch, --yaw) or "
                       "another --body-height")
            failures.append((k, msg))
            continue
        q_path[i] = path
    if failures:
        raise UnreachableError(min(failures)[1])
    return q_path
