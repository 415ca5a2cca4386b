"""The leg description: link lengths, joint limits and initial angles, checked once.

A :class:`Leg` is what the kinematics, trajectories, controllers and the
report take instead of bare tuples (as a robotics toolbox keeps ``qlim`` on
the link): made once, validated when made, immutable after; the functions
that take one do not check it again. :data:`STUDY_LEG`, the study's leg, is
the default where a leg may be left out, and :class:`Leg`'s field defaults
are the one place its numbers are written. The hexapod
holds six of them, each with its mount on the body (:mod:`cosim.hexapod.robot`).

Units: m and rad. Joint order: hip, knee, ankle (theta_1..theta_3 of the
study's DH table, :func:`cosim.leg.kinematics.dh_table`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim.errors import ConfigError


def _radians(degrees):
    """Nested tuples of degrees as the same nesting of floats in rad (for the field defaults below)."""
    return tuple(_radians(x) if isinstance(x, tuple) else float(np.deg2rad(x)) for x in degrees)


def _floats(value, n):
    """Whether ``value`` is a tuple of ``n`` Python floats (exactly float: what a Leg keeps)."""
    return type(value) is tuple and len(value) == n and all(type(x) is float for x in value)


def lengths_of(value):
    """``value`` (three numbers, m) as a checked tuple of three floats, as a :class:`Leg` keeps them.

    Raises
    ------
    ConfigError
        Unless three positive finite numbers.
    """
    if _floats(value, 3) and all(math.isfinite(x) and x > 0 for x in value):
        return value  # a Leg's own (a copy made by replace): checked in Python, a tenth of numpy's cost
    try:
        L = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        L = np.array([np.nan])
    if L.shape != (3,) or not np.all(np.isfinite(L)) or np.any(L <= 0):
        raise ConfigError(f"link lengths must be three positive finite numbers in m, got {value!r}")
    return float(L[0]), float(L[1]), float(L[2])


def joint_limits(value):
    """``value`` (shape (3, 2), rad) as a checked tuple of three (lower, upper) pairs.

    Raises
    ------
    ConfigError
        Unless finite, with lower < upper for every joint.
    """
    if (type(value) is tuple and len(value) == 3 and all(_floats(p, 2) for p in value)
            and all(math.isfinite(lo) and math.isfinite(hi) and lo < hi for lo, hi in value)):
        return value  # a Leg's own, as for lengths_of
    try:
        lim = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        lim = np.full((1,), np.nan)
    if lim.shape != (3, 2) or not np.all(np.isfinite(lim)) or np.any(lim[:, 0] >= lim[:, 1]):
        raise ConfigError("joint limits must be three (lower, upper) pairs of finite angles in rad, "
                          f"lower < upper; got {np.asarray(value, dtype=object).tolist()}")
    return tuple((float(lo), float(hi)) for lo, hi in lim)


@dataclass(frozen=True)
class Leg:
    """One three-joint leg: geometry, joint limits and default initial angles.

    Parameters
    ----------
    lengths : sequence of 3 floats
        Link lengths (L1, L2, L3) in m: DH ``a_1..a_3``.
    qlim : 2D array_like, shape (3, 2)
        (lower, upper) angle of each joint in rad; the closed controller
        never crosses them and paths are checked against them.
    q0 : sequence of 3 floats
        Default initial joint angles in rad.
    name : str
        A label (the hexapod's legs are named in the robot file).

    All fields are checked and turned into tuples of floats when the leg is
    made; a bad value raises :class:`~cosim.errors.ConfigError` (a
    ``ValueError``).
    """

    # The study's leg, the one place its numbers are written: L1 = 50, L2 = 100,
    # L3 = 100 mm; hip 0..180 deg (the leg swings +-90 deg about its sideways
    # rest direction), knee -90..120 deg, ankle 0..160 deg (it bends one way
    # only; 0 is the leg stretched); initial angles 90, 50, 90 deg.
    lengths: tuple = (0.05, 0.10, 0.10)
    qlim: tuple = _radians(((0.0, 180.0), (-90.0, 120.0), (0.0, 160.0)))
    q0: tuple = _radians((90.0, 50.0, 90.0))
    name: str = "leg"

    def __post_init__(self):
        set_ = object.__setattr__  # frozen: normalise once, here
        set_(self, "lengths", lengths_of(self.lengths))
        set_(self, "qlim", joint_limits(self.qlim))
        if not (_floats(self.q0, 3) and all(math.isfinite(x) for x in self.q0)):
            q0 = np.asarray(self.q0, dtype=float).reshape(-1)
            if q0.shape != (3,) or not np.all(np.isfinite(q0)):
                raise ConfigError(f"initial joint angles must be three finite numbers in rad, got {self.q0!r}")
            set_(self, "q0", tuple(float(x) for x in q0))
        set_(self, "name", str(self.name))

    @property
    def reach(self):
        """L1 + L2 + L3, m: the farthest the foot gets from the hip axis."""
        return sum(self.lengths)

    @property
    def lower(self):
        """Lower joint limits, tuple of 3 floats, rad."""
        return tuple(lo for lo, _ in self.qlim)

    @property
    def upper(self):
        """Upper joint limits, tuple of 3 floats, rad."""
        return tuple(hi for _, hi in self.qlim)

    def replace(self, **changes):
        """A copy with some fields changed (checked again)."""
        fields = {"lengths": self.lengths, "qlim": self.qlim, "q0": self.q0, "name": self.name}
        fields.update(changes)
        return Leg(**fields)

    def within_limits(self, q, tol=1e-9):
        """Whether the joint angles ``q`` (rad, shape (3,)) are inside the limits, ``tol`` rad of slack."""
        return all(lo - tol <= float(x) <= hi + tol for x, (lo, hi) in zip(q, self.qlim))


def checked_leg(leg):
    """``leg`` if it is a :class:`Leg`, else TypeError naming the fix.

    For constructors that keep a leg and read its fields every step without
    checking them again (the controllers); a function called per step does
    not call this.
    """
    if not isinstance(leg, Leg):
        raise TypeError(f"expected a cosim.leg.Leg, got {type(leg).__name__} {leg!r}; "
                        "build one with Leg(lengths=...)")
    return leg


#: The study's leg (:class:`Leg`'s defaults): what a function taking a leg uses when given none.
STUDY_LEG = Leg()

#: The study's leg's fields by name: link lengths (m), initial angles (rad), joint limits (rad).
STUDY_LENGTHS, STUDY_Q0, DEFAULT_JOINT_LIMITS = STUDY_LEG.lengths, STUDY_LEG.q0, STUDY_LEG.qlim
