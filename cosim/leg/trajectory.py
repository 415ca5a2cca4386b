"""Desired foot paths: built-in scenarios and waypoint files.

A :class:`Trajectory` is a sequence of segments in time, each giving the
desired foot position (m, base frame 0) and velocity (m/s) on its interval;
after the last segment the foot holds its final position. Scenarios are
functions that build one from the foot's initial position ``p0``:

* :func:`stroke` -- the study's strictly forward stroke along the base x axis;
* :func:`step_cycle` -- a closed step: straight stance stroke, swing arc back;
* :func:`from_toml` -- a polyline through waypoints given in a TOML file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cosim import tables
from cosim.errors import ConfigError, UnreachableError, read_toml
from cosim.leg import kinematics
from cosim.leg.description import STUDY_LEG

EX = np.array([1.0, 0.0, 0.0])
EZ = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Line:
    """Straight segment from ``p0`` to ``p1`` (m) at constant speed over [t0, t1] (s)."""

    p0: np.ndarray
    p1: np.ndarray
    t0: float
    t1: float
    label: str = "line"

    def position(self, t):
        """Points at times ``t`` (s, shape (n,)): shape (n, 3), m."""
        u = (t - self.t0) / (self.t1 - self.t0)
        return self.p0 + u[:, None] * (self.p1 - self.p0)[None, :]  # np.outer's products, without its overhead

    def velocity(self, t):
        """Velocities at times ``t`` (s, shape (n,)): shape (n, 3), m/s."""
        v = (self.p1 - self.p0) / (self.t1 - self.t0)
        return np.broadcast_to(v, (np.size(t), 3)).copy()


@dataclass(frozen=True)
class SwingArc:
    """Swing from ``p0`` to ``p1`` (m) over [t0, t1] (s), lifting the foot by ``lift`` (m) along +z.

    The path parameter u runs from 0 to 1 as (1 - cos(pi tau)) / 2, so the
    foot leaves and lands with zero speed; the path is
    ``p0 + u (p1 - p0) + lift sin(pi u) e_z``.
    """

    p0: np.ndarray
    p1: np.ndarray
    lift: float
    t0: float
    t1: float
    label: str = "swing"

    def _u(self, t):
        tau = (t - self.t0) / (self.t1 - self.t0)
        u = 0.5 * (1.0 - np.cos(np.pi * tau))
        du = 0.5 * np.pi * np.sin(np.pi * tau) / (self.t1 - self.t0)
        return u, du

    def position(self, t):
        """Points at times ``t`` (s, shape (n,)): shape (n, 3), m."""
        tau = (t - self.t0) / (self.t1 - self.t0)
        u = 0.5 * (1.0 - np.cos(np.pi * tau))  # as _u, without the speed it also computes
        out = self.p0 + u[:, None] * (self.p1 - self.p0)[None, :]
        out[:, 2] += self.lift * np.sin(np.pi * u)  # np.outer(..., EZ): the lift on z, 0 added to x and y
        return out

    def velocity(self, t):
        """Velocities at times ``t`` (s, shape (n,)): shape (n, 3), m/s."""
        u, du = self._u(t)
        dpdu = (self.p1 - self.p0)[None, :] + np.outer(self.lift * np.pi * np.cos(np.pi * u), EZ)
        return du[:, None] * dpdu


class Trajectory:
    """A foot path in time: segments back to back from t = 0, then a hold.

    Parameters
    ----------
    segments : list of Line or SwingArc
        Contiguous in time (each ``t0`` equals the previous ``t1``) and in
        space, the first starting at t = 0.
    name : str
        Scenario name, for reports.
    waypoints : list of (label, 1D array of shape (3,)), optional
        Named points of the path (m), checked for reach before a run.
    """

    def __init__(self, segments, name, waypoints=None):
        if not segments:
            raise ConfigError("a trajectory needs at least one segment")
        self.segments = list(segments)
        self.name = name
        self.waypoints = list(waypoints or [])
        self._t1 = np.array([s.t1 for s in self.segments])

    @property
    def duration(self):
        """Time of the last segment's end, in s."""
        return float(self._t1[-1])

    @property
    def start(self):
        """The first point, shape (3,), m."""
        return np.array(self.segments[0].p0, dtype=float)

    @property
    def end(self):
        """The last point, shape (3,), m."""
        return np.array(self.segments[-1].p1, dtype=float)

    def position(self, t):
        """Desired foot position at times ``t`` (s): shape (len(t), 3), in m."""
        return self._evaluate(t, "position")

    def velocity(self, t):
        """Desired foot velocity at times ``t`` (s): shape (len(t), 3), in m/s; 0 after the end."""
        return self._evaluate(t, "velocity")

    def _evaluate(self, t, what):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((t.size, 3))
        index = np.searchsorted(self._t1, t, side="right")
        if np.all(index[1:] >= index[:-1]):
            # Ascending times (a run's grid): each segment's samples are one run of rows, written as a slice.
            bounds = np.searchsorted(index, np.arange(len(self.segments) + 1), side="left").tolist()
            for i, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
                if b > a:
                    out[a:b] = getattr(self.segments[i], what)(t[a:b])
            out[bounds[-1]:] = self.end if what == "position" else 0.0
            return out
        after = index >= len(self.segments)
        if np.any(after):
            out[after] = self.end if what == "position" else 0.0
        for i in np.unique(index[~after]):
            sel = index == i
            out[sel] = getattr(self.segments[i], what)(t[sel])
        return out

    def samples(self, spacing):
        """Each segment sampled at most ``spacing`` (m) apart along its path (its lift counted twice).

        Returns
        -------
        list of (segment, ts, P)
            ``ts`` shape (n,) in s, ``P`` the points at them, shape (n, 3) in m; n >= 2.
        """
        out = []
        for seg in self.segments:
            length = float(np.linalg.norm(seg.p1 - seg.p0)) + 2 * getattr(seg, "lift", 0.0)
            n = max(2, int(math.ceil(length / spacing)) + 1)
            ts = np.linspace(seg.t0, seg.t1, n)
            out.append((seg, ts, seg.position(ts)))
        return out

    def check_reach(self, leg, spacing=1e-4):
        """Raise UnreachableError at the first waypoint or path point out of the reach of ``leg`` (a Leg).

        The path is sampled at most ``spacing`` (m) apart, so a straight
        segment between two reachable waypoints that leaves the workspace
        is caught too. Every sample is tested at once
        (:func:`cosim.leg.kinematics.reachable_all`, equal to
        :func:`~cosim.leg.kinematics.reachable` point by point).
        """
        for label, p in self.waypoints:
            if not kinematics.reachable(p, leg):
                raise UnreachableError(
                    f"{label} at {_mm(p)} mm is out of the leg's reach "
                    f"(L1, L2, L3 = {_mm(leg.lengths)} mm); move it closer to the hip"
                )
        pieces = self.samples(spacing)
        out = np.flatnonzero(~kinematics.reachable_all(np.concatenate([P for _, _, P in pieces]), leg))
        if len(out):
            seg, t, p = _piece_at(pieces, int(out[0]))
            raise UnreachableError(
                f"the {seg.label} segment leaves the leg's reach at t = {t:.3f} s, "
                f"foot at {_mm(p)} mm (L1, L2, L3 = {_mm(leg.lengths)} mm); shorten or move the path"
            )

    def check_limits(self, leg, spacing=5e-4, kernels=None):
        """Raise UnreachableError at the first waypoint or path point the joint limits of ``leg`` forbid.

        Every waypoint, in order, must have an inverse-kinematics solution
        with each angle (up to whole turns) inside ``leg.qlim``; the error
        names the first that has none. Then the path, sampled at most
        ``spacing`` (m) apart, is followed from ``leg.q0`` on the nearest
        solution at each sample (the branch a velocity controller stays on:
        :func:`nearest_branch_path`), and must stay inside the limits throughout.

        Parameters
        ----------
        leg : Leg
            Its lengths (m), joint limits (rad) and initial angles (rad; must
            be inside the limits).
        spacing : float
            Largest distance between path samples, in m.
        kernels : PathKernels, optional
            The inverse kinematics and the branch path to use (the compiled
            library's: :data:`cosim.engine.compiled.PATH_KERNELS`); default
            numpy's, :data:`NUMPY_KERNELS`.
        """
        kernels = NUMPY_KERNELS if kernels is None else kernels
        limits = np.asarray(leg.qlim, dtype=float)
        q = np.asarray(leg.q0, dtype=float)
        outside = (q < limits[:, 0]) | (q > limits[:, 1])
        if np.any(outside):
            i = int(np.flatnonzero(outside)[0])
            raise UnreachableError(
                f"the initial {_JOINTS[i]} angle {np.rad2deg(q[i]):.2f} deg is outside its limits "
                f"{_deg(limits[i])} deg; start the leg inside its joint limits")
        W = np.array([p for _, p in self.waypoints], dtype=float).reshape(-1, 3)
        pieces = self.samples(spacing)
        # The waypoints' branches and the path's in one call (row by row the same values).
        QW = kernels.inverse_kinematics_all(np.concatenate([W] + [P for _, _, P in pieces]), leg)
        QW, Q = QW[:len(W)], QW[len(W):]
        reach = kinematics.reachable_all(W, leg)
        for (label, p), ok, sols in zip(self.waypoints, reach, QW):
            if not ok:
                continue  # check_reach names it
            sols = sols[np.all(np.isfinite(sols), axis=1)]  # those of kinematics.inverse_kinematics(p)
            if all(_in_limits(s, limits) is None for s in sols):
                best = _least_violation(sols, limits)
                raise UnreachableError(
                    f"{label} at {_mm(p)} mm is out of the leg's joint limits: the nearest solution needs "
                    f"{_JOINTS[best[0]]} = {np.rad2deg(best[1]):.1f} deg, limits {_deg(limits[best[0]])} deg; "
                    "move the waypoint or widen the limits")
        # One path over every segment in order: the branch followed carries over from one to the next.
        path = kernels.nearest_branch_path(q, Q)
        bad = (path < limits[:, 0] - 1e-9) | (path > limits[:, 1] + 1e-9)
        bad &= np.isfinite(Q[:, :, 0]).any(axis=1)[:, None]  # a point out of reach: check_reach names it
        rows = np.flatnonzero(bad.any(axis=1))
        if len(rows):
            k = int(rows[0])
            i = int(np.flatnonzero(bad[k])[0])
            seg, t, p = _piece_at(pieces, k)
            raise UnreachableError(
                f"the {seg.label} segment leaves the {_JOINTS[i]}'s limits {_deg(limits[i])} deg at "
                f"t = {t:.3f} s, foot at {_mm(p)} mm ({_JOINTS[i]} = {np.rad2deg(path[k, i]):.1f} deg); "
                "shorten or move the path")


def _piece_at(pieces, k):
    """(segment, t, p) of row ``k`` of the samples of ``pieces`` (see :meth:`Trajectory.samples`) laid end to end."""
    for seg, ts, P in pieces:
        if k < len(ts):
            return seg, ts[k], P[k]
        k -= len(ts)
    raise IndexError(k)


def nearest_branch_path(q0, Q):
    """The configurations a velocity controller passes through: the reference, one sample at a time.

    From ``q0``, at each sample the inverse-kinematics solution nearest the
    previous configuration (largest joint difference, after whole turns are
    chosen to sit nearest it); a sample with no solution keeps the previous
    configuration. :func:`nearest_branch_path_all` computes the same, faster.

    Parameters
    ----------
    q0 : 1D array, shape (3,), rad
    Q : 3D array, shape (n, 4, 3), rad
        The branches of :func:`cosim.leg.kinematics.inverse_kinematics_all`, NaN where absent.

    Returns
    -------
    2D array, shape (n, 3), rad
    """
    q = np.asarray(q0, dtype=float)
    out = np.empty((len(Q), 3))
    for k, sols in enumerate(Q):
        sols = sols[np.isfinite(sols[:, 0])]
        if len(sols):
            # Whole turns chosen to sit nearest the previous configuration.
            sols = sols + 2 * np.pi * np.round((q - sols) / (2 * np.pi))
            q = sols[np.argmin(np.max(np.abs(sols - q), axis=1))]
        out[k] = q
    return out


def nearest_branch_path_all(q0, Q):
    """:func:`nearest_branch_path`, equal to it bit for bit, on whole blocks of samples at once.

    Each step depends on the one before, so a block is first guessed (the
    branch of its first sample kept throughout, its whole turns summed) and
    then checked with the reference's own step computed on all its samples
    at once, each from the guessed configuration before it; the guess holds
    up to the first sample where the check differs, and the next block
    starts there from the checked value. A path stays on one branch for
    long stretches, so this costs a few array operations per block.
    """
    Q = np.asarray(Q, dtype=float)
    n = len(Q)
    out = np.empty((n, 3))
    q = np.asarray(q0, dtype=float)
    valid = np.flatnonzero(np.isfinite(Q[:, :, 0]).any(axis=1))
    S_all = Q[valid]
    m = len(valid)
    chosen_all = np.empty((m, 3))
    two_pi = 2 * np.pi
    # The whole path first (most stay on one branch); after a correction, short blocks growing again.
    k, window = 0, max(m, 1)
    while k < m:
        S = S_all[k:k + window]
        w = len(S)
        # The reference's step on the first sample fixes the branch to guess.
        U0 = S[0] + two_pi * np.round((q - S[0]) / two_pi)
        b = int(np.argmin(_branch_cost(U0, q)))
        Sb = S[:, b]
        turns = np.cumsum(np.concatenate([np.round((q - Sb[0]) / two_pi)[None],
                                          np.round((Sb[:-1] - Sb[1:]) / two_pi)]), axis=0)
        guess = Sb + two_pi * turns
        prev = np.concatenate([q[None], guess[:-1]])
        U = S + two_pi * np.round((prev[:, None, :] - S) / two_pi)
        cost = np.max(np.abs(U - prev[:, None, :]), axis=2)
        cost[np.isnan(cost)] = np.inf
        checked = U[np.arange(w), np.argmin(cost, axis=1)]
        wrong = np.flatnonzero(np.any(checked != guess, axis=1))
        good = w if len(wrong) == 0 else int(wrong[0]) + 1  # up to and including the first correction
        chosen_all[k:k + good] = checked[:good]
        q = checked[good - 1]
        k += good
        window = min(2 * window, 1 << 16) if len(wrong) == 0 else 64
    # Samples with no solution keep the configuration before them.
    last = np.full(n, -1)
    last[valid] = np.arange(m)
    last = np.maximum.accumulate(last)
    out[:] = np.asarray(q0, dtype=float)
    held = last >= 0
    out[held] = chosen_all[last[held]]
    return out


@dataclass(frozen=True)
class PathKernels:
    """The two functions :meth:`Trajectory.check_limits` runs on every path sample, as one set.

    Attributes
    ----------
    inverse_kinematics_all : callable (P, leg) -> 3D array, shape (n, 4, 3)
        As :func:`cosim.leg.kinematics.inverse_kinematics_all`.
    nearest_branch_path : callable (q0, Q) -> 2D array, shape (n, 3)
        As :func:`nearest_branch_path` (the per-sample reference).
    """

    inverse_kinematics_all: object
    nearest_branch_path: object


#: numpy's: the default.
NUMPY_KERNELS = PathKernels(kinematics.inverse_kinematics_all, nearest_branch_path_all)


def _branch_cost(U, q):
    """Largest joint difference of each branch ``U`` (shape (4, 3)) from ``q``; inf for an absent branch."""
    cost = np.max(np.abs(U - q), axis=1)
    cost[np.isnan(cost)] = np.inf
    return cost


def stroke(p0, length=tables.STROKE.length, speed=tables.STROKE.speed, direction=EX):
    """The study's strictly forward stroke: ``length`` (m) along ``direction`` at ``speed`` (m/s).

    Only the foot's coordinate along ``direction`` changes; the other two
    are held at their initial values.
    """
    _positive(length=length, speed=speed)
    p0 = np.asarray(p0, dtype=float)
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    p1 = p0 + length * d
    T = length / speed
    return Trajectory([Line(p0, p1, 0.0, T, "stroke")], "stroke", [("end of stroke", p1)])


def step_cycle(p0, length=tables.STROKE.length, speed=tables.STROKE.speed, lift=0.02, swing_time=1.0, cycles=1):
    """Closed step cycles from the foot's initial position ``p0`` (m).

    Each cycle is a straight stance stroke of ``length`` (m) along -x at
    ``speed`` (m/s), the foot pushing the body forward, then a swing arc
    that lifts the foot by ``lift`` (m) and brings it back to ``p0`` in
    ``swing_time`` (s).
    """
    _positive(length=length, speed=speed, swing_time=swing_time)
    if lift < 0:
        raise ConfigError(f"lift must be >= 0 mm, got {lift * 1e3:g} mm")
    if int(cycles) != cycles or cycles < 1:
        raise ConfigError(f"cycles must be a whole number >= 1, got {cycles}")
    p0 = np.asarray(p0, dtype=float)
    p1 = p0 - length * EX
    stance = length / speed
    segments, t = [], 0.0
    for _ in range(int(cycles)):
        segments.append(Line(p0, p1, t, t + stance, "stance"))
        segments.append(SwingArc(p1, p0, lift, t + stance, t + stance + swing_time, "swing"))
        t += stance + swing_time
    apex = 0.5 * (p0 + p1) + lift * EZ
    return Trajectory(segments, "step", [("end of stance", p1), ("top of swing", apex)])


def stretched_path(p0, leg=STUDY_LEG):
    """Straight down from ``p0`` until the leg is stretched (theta_3 = 0), then back up: 2 s each way.

    The path the open controller cannot follow: at its low point the foot
    is L2 + L3 from the knee, a singular configuration of J_v.

    Parameters
    ----------
    p0 : 1D array, shape (3,), m
        Start (and end) of the path, the foot at ``leg.q0``.
    leg : Leg
        Its lengths (m) and initial angles (rad; the knee stays where they put it).

    Returns
    -------
    Trajectory
        Lines "down" (0-2 s) and "up" (2-4 s); waypoint "stretched" at the low point.
    """
    L1, L2, L3 = leg.lengths
    knee = kinematics.frame_origins(leg.q0, leg)[1]
    dz = np.sqrt((L2 + L3) ** 2 - (p0[1] - knee[1]) ** 2 - (p0[0] - knee[0]) ** 2) + p0[2] - knee[2]
    low = p0 - np.array([0.0, 0.0, dz])
    return Trajectory([Line(p0, low, 0.0, 2.0, "down"), Line(low, p0, 2.0, 4.0, "up")], "stretch",
                      [("stretched", low)])


#: Farthest a waypoint may lie from the leg's base, m: a kilometre is no foot path, only a typo or wrong units
#: (and the distances between such points would overflow).
MAX_WAYPOINT_M = 1e3


def from_toml(path, p0):
    """A polyline through the waypoints of a TOML file, starting at the foot's position ``p0`` (m).

    The file::

        units = "mm"        # required: "mm" or "m"; speed is in units per second
        speed = 20.0        # constant speed along every segment, or:
        # times = [1.0, 3.0]  # the time (s) at which each point is reached
        points = [[0.0, 37.67, -140.88], [40.0, 37.67, -140.88]]

    The foot moves from ``p0`` to the first point (skipped if it is within
    1 um of ``p0``), then through the points in order.
    """
    doc = read_toml(path, "trajectory")

    known = {"units", "speed", "times", "points", "name"}
    unknown = sorted(set(doc) - known)
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {', '.join(unknown)}; expected {', '.join(sorted(known))}")
    units = doc.get("units")
    if units not in ("mm", "m"):
        raise ConfigError(f'{path}: units must be "mm" or "m", got {units!r}')
    scale = 1e-3 if units == "mm" else 1.0
    pts = doc.get("points")
    try:
        P = np.array(pts, dtype=float) * scale
    except (TypeError, ValueError):
        raise ConfigError(f"{path}: points must be a list of [x, y, z] numbers") from None
    if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 1:
        raise ConfigError(f"{path}: points must be a non-empty list of [x, y, z], got shape {P.shape}")
    if not np.all(np.isfinite(P)):
        raise ConfigError(f"{path}: points must be finite numbers (found NaN or inf)")
    if np.any(np.abs(P) > MAX_WAYPOINT_M):
        raise ConfigError(f"{path}: a point lies more than {MAX_WAYPOINT_M:g} m from the leg's base; "
                          f"check the numbers and units ({units})")
    has_speed, has_times = "speed" in doc, "times" in doc
    if has_speed == has_times:
        raise ConfigError(f"{path}: give exactly one of speed (units/s) or times (s)")

    p0 = np.asarray(p0, dtype=float)
    labels = [f"waypoint {i + 1}" for i in range(len(P))]
    path_pts = [p0] + list(P)
    if np.linalg.norm(P[0] - p0) < 1e-6:
        path_pts = list(P)
    if has_speed:
        speed = _number(doc["speed"], f"{path}: speed") * scale
        if not speed > 0:
            raise ConfigError(f"{path}: speed must be > 0, got {doc['speed']!r}")
        times = [0.0]
        for a, b in zip(path_pts[:-1], path_pts[1:]):
            times.append(times[-1] + float(np.linalg.norm(b - a)) / speed)
    else:
        try:
            given = np.array(doc["times"], dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ConfigError(f"{path}: times must be a list of numbers (s)") from None
        if given.size != len(P):
            raise ConfigError(f"{path}: times has {given.size} entries but points has {len(P)}")
        times = list(given) if len(path_pts) == len(P) else [0.0] + list(given)
        if len(path_pts) == len(P) and abs(times[0]) > 1e-12:
            raise ConfigError(f"{path}: the first point is the foot's start, so its time must be 0")
    times = np.array(times, dtype=float)
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
        raise ConfigError(f"{path}: times must increase strictly (each point reached after the one before)")
    if len(path_pts) < 2:
        raise ConfigError(f"{path}: the path has a single point (the foot's start); add a waypoint")
    segments = [
        Line(np.asarray(a), np.asarray(b), float(ta), float(tb), f"segment {i + 1}")
        for i, (a, b, ta, tb) in enumerate(zip(path_pts[:-1], path_pts[1:], times[:-1], times[1:]))
    ]
    name = str(doc.get("name", "waypoints"))
    return Trajectory(segments, name, list(zip(labels, P)))


def _positive(**values):
    for name, v in values.items():
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ConfigError(f"{name.replace('_', ' ')} must be a positive number, got {v!r}")


def _number(v, what):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(f"{what} must be a finite number, got {v!r}")
    return float(v)


def _mm(p):
    return "(" + ", ".join(f"{1e3 * float(x):.2f}" for x in p) + ")"


_JOINTS = ("hip", "knee", "ankle")


def _deg(pair):
    return "[" + ", ".join(f"{np.rad2deg(float(a)):.1f}" for a in pair) + "]"


def _in_limits(q, limits):
    """``q`` (rad) shifted by whole turns into ``limits`` per joint, or None if some joint cannot be."""
    out = np.empty(3)
    for i in range(3):
        lo, hi = limits[i]
        a = q[i] + 2 * np.pi * math.ceil((lo - 1e-9 - q[i]) / (2 * np.pi))  # smallest shift >= lo
        if a > hi + 1e-9:
            return None
        out[i] = a
    return out


def _least_violation(solutions, limits):
    """(joint index, angle in rad) of the solution whose worst joint is least outside its limits."""
    best = None
    for q in solutions:
        worst = (-1.0, 0, 0.0)
        for i in range(3):
            lo, hi = limits[i]
            # distance outside the interval, over whole-turn shifts of the angle
            a = q[i] + 2 * np.pi * np.round((0.5 * (lo + hi) - q[i]) / (2 * np.pi))
            d = max(lo - a, a - hi, 0.0)
            if d > worst[0]:
                worst = (d, i, a)
        if best is None or worst[0] < best[0]:
            best = worst
    return best[1], best[2]


@dataclass(frozen=True)
class Scenario:
    """A built-in foot path, by name in :data:`SCENARIOS`.

    Attributes
    ----------
    build : callable (p0, length, speed, lift, swing_time, cycles) -> Trajectory
        The path from the foot's initial position ``p0`` (m) and the path
        parameters (m, m/s, m, s, whole cycles), each scenario using those
        it has.
    description : str
        One line for ``--help``.
    """

    build: object
    description: str


#: The built-in scenarios, by the names the command line and sweep files use.
SCENARIOS = {
    "stroke": Scenario(lambda p0, length, speed, **_: stroke(p0, length, speed),
                       "the study's strictly forward stroke along x"),
    "step": Scenario(lambda p0, length, speed, lift, swing_time, cycles, **_:
                     step_cycle(p0, length, speed, lift, swing_time, cycles),
                     "stance stroke + swing arc"),
}
