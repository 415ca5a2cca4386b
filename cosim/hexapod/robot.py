"""The hexapod description: a body and six legs, each a :class:`~cosim.leg.description.Leg` on its mount.

Read from a TOML robot file (:func:`load_robot`; the default is
``cosim/hexapod/robots/default.toml``). Frames (see ``docs/conventions.md``):

* world: z up, the ground is z = 0;
* body: x forward, y left, z up; its pose in the world is
  ``Trans(x, y, z) Rot_z(yaw) Rot_y(pitch) Rot_x(roll)`` (:func:`body_transform`);
* leg base frame 0 (the study's DH frame 0): the body frame moved by the
  mount's ``(x, y, z)``, then turned by its ``yaw`` about z (:meth:`Mount.transform`).

Units: m, rad, kg.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from cosim.errors import ConfigError, UnreachableError, read_toml
from cosim.fmi.fmu import FileCache
from cosim.hexapod.frames import body_transform  # noqa: F401  (re-exported: part of the robot's API)
from cosim.leg import kinematics
from cosim.leg.description import STUDY_LEG, Leg

#: The robot file used when none is given.
DEFAULT_ROBOT = os.path.join(os.path.dirname(__file__), "robots", "default.toml")


@dataclass(frozen=True)
class Mount:
    """Where a leg's base frame 0 sits on the body: ``Trans(x, y, z) Rot_z(yaw)`` of the body frame.

    Attributes
    ----------
    x, y, z : float
        Hip position in the body frame, m.
    yaw : float
        Turn of the leg's base frame about the body's z, rad.
    """

    x: float
    y: float
    z: float
    yaw: float

    def transform(self):
        """The leg base frame in the body frame, shape (4, 4)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s, 0.0, self.x], [s, c, 0.0, self.y], [0.0, 0.0, 1.0, self.z], [0.0, 0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class RobotLeg:
    """One leg of the robot: its description, its mount and its neutral foot position.

    Attributes
    ----------
    leg : Leg
        Lengths, joint limits and (the standing pose's) initial angles.
    mount : Mount
    neutral : tuple of 2 floats
        The foot's neutral stance position (x, y) in the body frame, m.
    """

    leg: Leg
    mount: Mount
    neutral: tuple

    @property
    def name(self):
        """The leg's name in the robot file."""
        return self.leg.name

    def body_to_leg(self, p_body):
        """Points in the body frame (shape (..., 3), m) expressed in this leg's base frame."""
        M = self.mount.transform()
        p = np.asarray(p_body, dtype=float)
        # As one (n, 3) x (3, 3) product: on a stack of points, matmul would multiply each small block alone.
        return ((p.reshape(-1, 3) - M[:3, 3]) @ M[:3, :3]).reshape(p.shape)

    def leg_to_body(self, p_leg):
        """Points in this leg's base frame (shape (..., 3), m) expressed in the body frame."""
        M = self.mount.transform()
        p = np.asarray(p_leg, dtype=float)
        return (p.reshape(-1, 3) @ M[:3, :3].T + M[:3, 3]).reshape(p.shape)


@dataclass(frozen=True)
class Robot:
    """A hexapod: body, legs and standing pose.

    Attributes
    ----------
    name : str
    body_mass : float
        kg, without the legs.
    body_com : tuple of 3 floats
        The body's centre of mass in the body frame, m.
    stance_height : float
        Height of the body frame above the ground when standing, m.
    legs : tuple of RobotLeg
        In the order of the robot file; results name them leg1..leg6 in this order.
    leg_link_masses : tuple of 3 floats
        Mass of links 1..3 of every leg, kg, at mid-link: the legs' share of
        the centre of mass with a kinematic leg FMU.
    source : str
        The file it was read from.
    """

    name: str
    body_mass: float
    body_com: tuple
    stance_height: float
    legs: tuple
    leg_link_masses: tuple
    source: str = ""
    gaits: dict = None

    def with_body_mass(self, mass):
        """A copy with another body mass (kg, >= 0; the legs' masses unchanged)."""
        import dataclasses

        if isinstance(mass, bool) or not isinstance(mass, (int, float)) or not (math.isfinite(mass) and mass >= 0):
            raise ConfigError(f"the body mass must be a finite number of kg >= 0, got {mass!r}")
        return dataclasses.replace(self, body_mass=float(mass))

    def with_leg_lengths(self, lengths):
        """A copy whose six legs all have the link lengths ``lengths`` (m), mounts and neutral feet kept.

        Each leg's standing pose is solved again for the new lengths.

        Raises
        ------
        UnreachableError
            If a neutral foot is out of the new legs' reach or joint limits.
        """
        import dataclasses

        if not self.legs:
            return self
        new = [rl.leg.replace(lengths=lengths) for rl in self.legs]
        feet = np.array([rl.body_to_leg([rl.neutral[0], rl.neutral[1], -self.stance_height]) for rl in self.legs])
        # The six share the lengths: every foot's branches in one call (row by row the values of one each).
        Q = kinematics.inverse_kinematics_all(feet, new[0])
        legs = [RobotLeg(leg.replace(q0=standing_angles(leg, foot, Q[i])), rl.mount, rl.neutral)
                for i, (rl, leg, foot) in enumerate(zip(self.legs, new, feet))]
        return dataclasses.replace(self, legs=tuple(legs))

    def with_stance(self, height=None, foot_radius=None):
        """A copy standing at another ``height`` (m, the body frame above the ground) and/or with every neutral
        foot ``foot_radius`` (m) from its hip axis along the leg's rest direction (base +y, theta_1 = 90 deg),
        as a robot file's ``[stance]`` places the feet it names no ``neutral`` for; standing poses solved again.

        Raises
        ------
        ConfigError
            For a height or radius that is not a positive number of m.
        UnreachableError
            If a neutral foot is out of the legs' reach or joint limits.
        """
        import dataclasses

        for name, v in (("stance height", height), ("foot radius", foot_radius)):
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v > 0)):
                raise ConfigError(f"the {name} must be a positive number of m, got {v!r}")
        h = self.stance_height if height is None else float(height)
        legs = []
        for rl in self.legs:
            neutral = rl.neutral
            if foot_radius is not None:
                c, s = math.cos(rl.mount.yaw), math.sin(rl.mount.yaw)
                neutral = (rl.mount.x - s * foot_radius, rl.mount.y + c * foot_radius)
            foot = rl.body_to_leg([neutral[0], neutral[1], -h])
            legs.append(RobotLeg(rl.leg.replace(q0=standing_angles(rl.leg, foot)), rl.mount, tuple(neutral)))
        return dataclasses.replace(self, stance_height=h, legs=tuple(legs))

    @property
    def mass(self):
        """Total mass, kg: body and legs."""
        return self.body_mass + len(self.legs) * sum(self.leg_link_masses)

    def as_dict(self):
        """The robot as run, for summary.json (SI units)."""
        return {
            "name": self.name,
            "source": self.source,
            "body_mass_kg": self.body_mass,
            "body_com_m": list(self.body_com),
            "stance_height_m": self.stance_height,
            "leg_link_masses_kg": list(self.leg_link_masses),
            "total_mass_kg": self.mass,
            "legs": [{
                "name": rl.name,
                "mount": {"x": rl.mount.x, "y": rl.mount.y, "z": rl.mount.z, "yaw": rl.mount.yaw},
                "lengths_m": list(rl.leg.lengths),
                "joint_limits_rad": [list(p) for p in rl.leg.qlim],
                "neutral_m": list(rl.neutral),
                "q0_rad": list(rl.leg.q0),
            } for rl in self.legs],
        }


def robot_toml(robot):
    """The robot as a robot file (TOML text) that :func:`load_robot` reads back as the same robot.

    Every leg's mount, lengths, limits and neutral foot are written out (no defaults left to the reader),
    with the body, the standing height, the legs' link masses and the robot's own gaits.
    """
    def num(x):
        return repr(float(x))

    def vec(v):
        return "[" + ", ".join(num(x) for x in v) + "]"

    lines = [f"name = {_quoted(robot.name)}", "", "[body]", f"mass = {num(robot.body_mass)}",
             f"com = {vec(robot.body_com)}", "", "[stance]", f"height = {num(robot.stance_height)}", "",
             "[leg_mass]", f"links = {vec(robot.leg_link_masses)}"]
    for rl in robot.legs:
        m = rl.mount
        lines += ["", "[[legs]]", f"name = {_quoted(rl.name)}",
                  f"mount = {{ x = {num(m.x)}, y = {num(m.y)}, z = {num(m.z)}, yaw = {num(m.yaw)} }}",
                  f"lengths = {vec(rl.leg.lengths)}",
                  "limits = [" + ", ".join(vec(pair) for pair in rl.leg.qlim) + "]",
                  f"neutral = {vec(rl.neutral)}"]
    for name, g in (robot.gaits or {}).items():
        lines += ["", f"[gaits.{_quoted(name)}]", f"duty = {num(g.duty)}", f"offsets = {vec(g.offsets)}"]
    return "\n".join(lines) + "\n"


def _quoted(text):
    """A TOML basic string."""
    return '"' + str(text).replace("\\", "\\\\").replace('"', '\\"') + '"'


def standing_angles(leg, foot, branches=None):
    """Joint angles (rad, shape (3,)) that put the foot at ``foot`` (m, leg base frame), inside the limits.

    Of the inverse-kinematics branches inside the joint limits, the one
    nearest the leg's default initial angles. ``branches``: the four of
    :func:`cosim.leg.kinematics.inverse_kinematics_all` at ``foot``
    (shape (4, 3), NaN where absent) if already computed.

    Raises
    ------
    UnreachableError
        If no branch reaches ``foot`` inside the limits (a design that cannot stand: a sweep's infeasible point).
    """
    if branches is None:
        Q = kinematics.inverse_kinematics(foot, leg)
    else:
        Q = branches[np.all(np.isfinite(branches), axis=1)]  # as inverse_kinematics keeps them
    ok = [q for q in Q if leg.within_limits(q)]
    if not ok:
        where = ", ".join(f"{1e3 * v:.1f}" for v in foot)
        why = "out of reach" if len(Q) == 0 else "reachable only outside the joint limits"
        raise UnreachableError(f"leg {leg.name!r}: its neutral foot position ({where}) mm in its base frame is {why}; "
                          "move the neutral position or change the standing height")
    return min(ok, key=lambda q: float(np.sum((np.asarray(q) - np.asarray(leg.q0)) ** 2)))


def load_robot(path=None):
    """Read and check a robot file (TOML; see ``cosim/hexapod/robots/default.toml``).

    Parameters
    ----------
    path : str, optional
        Default :data:`DEFAULT_ROBOT`.

    Returns
    -------
    Robot
        Every leg's ``q0`` is its standing pose: the neutral foot on the
        ground at the standing height.

    Raises
    ------
    ConfigError
        One line naming the file, the entry and what is wrong.
    """
    # Read once per process and file (a sweep's walks load the same robot at every point); the
    # Robot is frozen, and a changed file has another identity.
    return _ROBOTS(DEFAULT_ROBOT if path is None else os.fspath(path))


def _load_robot(path):
    """:func:`load_robot` without the cache."""
    return robot_from_dict(read_toml(path, "robot", f"pass --robot FILE, e.g. {DEFAULT_ROBOT}"), path)


_ROBOTS = FileCache(_load_robot, kept=16)


def robot_from_dict(data, source="<dict>"):
    """A :class:`Robot` from the parsed contents of a robot file (see :func:`load_robot`)."""
    where = os.path.basename(source)

    def fail(msg):
        raise ConfigError(f"robot file {where}: {msg}")

    def number(v, what, positive=False):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            fail(f"{what} must be a finite number, got {v!r}")
        if positive and not v > 0:
            fail(f"{what} must be > 0, got {v!r}")
        return float(v)

    def vector(v, n, what):
        if not isinstance(v, list) or len(v) != n:
            fail(f"{what} must be a list of {n} numbers, got {v!r}")
        return tuple(number(x, what) for x in v)

    def table(v, what):
        if not isinstance(v, dict):
            fail(f"[{what}] must be a table, got {v!r}")
        return v

    known = {"name", "body", "stance", "leg_mass", "legs", "gaits"}
    unknown = sorted(set(data) - known)
    if unknown:
        fail(f"unknown entry {unknown[0]!r} (known: {', '.join(sorted(known))})")
    body = table(data.get("body", {}), "body")
    if "mass" not in body:
        fail("[body] needs mass (kg)")
    body_mass = number(body["mass"], "[body] mass (kg)")
    if body_mass < 0:
        fail(f"[body] mass must be >= 0 kg, got {body_mass:g}")
    body_com = vector(body.get("com", [0.0, 0.0, 0.0]), 3, "[body] com (m)")
    stance = table(data.get("stance", {}), "stance")
    height = number(stance.get("height", 0.10), "[stance] height (m)", positive=True)
    radius = number(stance.get("foot_radius", 0.11), "[stance] foot_radius (m)", positive=True)
    link_masses = vector(table(data.get("leg_mass", {}), "leg_mass").get("links", [0.0, 0.0, 0.0]), 3,
                         "[leg_mass] links (kg)")
    if any(m < 0 for m in link_masses):
        fail(f"[leg_mass] links must be >= 0 kg, got {list(link_masses)}")
    legs_data = data.get("legs")
    if not isinstance(legs_data, list) or len(legs_data) != 6:
        n = len(legs_data) if isinstance(legs_data, list) else 0
        fail(f"needs six [[legs]] entries, got {n}")
    legs, names = [], set()
    for i, entry in enumerate(legs_data, 1):
        entry = table(entry, f"legs {i}")
        name = entry.get("name", f"leg{i}")
        if not isinstance(name, str) or not name or name in names:
            fail(f"leg {i} needs a unique name, got {name!r}")
        names.add(name)
        extra = sorted(set(entry) - {"name", "mount", "lengths", "limits", "neutral"})
        if extra:
            fail(f"leg {name!r}: unknown entry {extra[0]!r} (known: name, mount, lengths, limits, neutral)")
        if "mount" not in entry:
            fail(f"leg {name!r} has no mount (x, y, z in m, yaw in rad)")
        m = table(entry["mount"], f"leg {name!r} mount")
        missing = [k for k in ("x", "y", "z", "yaw") if k not in m]
        if missing:
            fail(f"leg {name!r} mount lacks {', '.join(missing)} (x, y, z in m, yaw in rad)")
        mount = Mount(*(number(m[k], f"leg {name!r} mount {k}") for k in ("x", "y", "z", "yaw")))
        lengths = vector(entry.get("lengths", list(STUDY_LEG.lengths)), 3, f"leg {name!r} lengths (m)")
        limits = entry.get("limits", [list(p) for p in STUDY_LEG.qlim])
        if not isinstance(limits, list) or len(limits) != 3:
            fail(f"leg {name!r} limits must be three [lower, upper] pairs in rad, got {limits!r}")
        limits = [vector(p, 2, f"leg {name!r} limits (rad)") for p in limits]
        try:
            leg = Leg(lengths, limits, name=name)
        except ConfigError as exc:
            fail(f"leg {name!r}: {exc}")
        if "neutral" in entry:
            neutral = vector(entry["neutral"], 2, f"leg {name!r} neutral (m)")
        else:
            # Along the leg's rest direction (base +y, theta_1 = 90 deg), foot_radius from the hip axis.
            c, s = math.cos(mount.yaw), math.sin(mount.yaw)
            neutral = (mount.x - s * radius, mount.y + c * radius)
        rl = RobotLeg(leg, mount, neutral)
        foot = rl.body_to_leg([neutral[0], neutral[1], -height])
        rl = RobotLeg(leg.replace(q0=standing_angles(leg, foot)), mount, neutral)
        legs.append(rl)
    gaits = {}
    from cosim.hexapod.gait import Gait

    for gname, g in table(data.get("gaits", {}), "gaits").items():
        g = table(g, f"gaits.{gname}")
        if "duty" not in g or "offsets" not in g:
            fail(f"[gaits.{gname}] needs duty (in (0, 1)) and offsets (six phases in [0, 1), one per leg)")
        duty, offsets = number(g["duty"], f"[gaits.{gname}] duty"), vector(g["offsets"], 6, f"[gaits.{gname}] offsets")
        try:
            gaits[gname] = Gait(gname, duty, offsets)
        except ConfigError as exc:  # the Gait's own check, which does not name the file
            fail(str(exc))
    name = data.get("name", os.path.splitext(where)[0])
    return Robot(str(name), body_mass, body_com, height, tuple(legs), link_masses, source, gaits)
