"""The largest payload: bisection over co-simulated walks for the heaviest body no servo fails to carry.

Each evaluation is one whole six-leg walk with the dynamic leg FMU
(:func:`cosim.hexapod.walk.walk`): the stance feet carry the robot's weight
(:mod:`cosim.hexapod.loads`) and every servo's torque is limited to its stall
torque. A body mass *carries* when no servo saturates at any communication
point of the walk (no ``sat_j`` output of any leg is set) and every joint's
peak ``|tau|`` stays below its stall torque.

The search (:func:`search`):

1. walk at the starting body mass m0 (the robot file's, or ``--body-mass``;
   0.1 kg if that is 0);
2. if it carries, double the mass until a walk saturates; if it does not,
   walk at body mass 0 (legs only): if even that saturates there is no
   payload and the search stops with a :class:`PayloadError`, else the
   bracket is [0, m0];
3. bisect the bracket [carries, saturates] until its width is at most
   ``max(tolerance_kg, tolerance_rel * lower end)`` (10 g or 1 %).

The answer is the bracket's lower end: a mass that was walked and carried.
Saturation is taken to grow with the mass (the stance torques grow with
the weight on the feet; the swing torques do not depend on it), which is
what bisection needs; every walk is recorded, so a step that broke the
rule would show in ``payload.json``.

Units: kg, N m, s.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from cosim import tables
from cosim.errors import ConfigError

JOINTS = ("hip", "knee", "ankle")

#: Starting mass when the robot's body mass is 0 (doubling from 0 goes nowhere), kg.
MIN_START_KG = 0.1

#: Doublings before the search gives up looking for a saturating mass (0.1 kg * 2^20 is 100 t).
MAX_DOUBLINGS = 20


#: The ways a robot meets a slope of angle A: its walk forward up the hill, or along it with the hill on its left.
#: As ``--slope X Y`` (normal ``Rot_y(Y) Rot_x(X) e_z``): up is (0, -A), the ground rising along +x, the walk's
#: forward; across is (A, 0), the ground rising along +y, to the robot's left.
SLOPE_DIRECTIONS = {"up": "walking forward up the hill (--slope 0 -A)",
                    "across": "walking along the hill, the ground rising to the left (--slope A 0)"}


def slope_of(direction, angle):
    """The ground inclination (about x, about y), rad, of a hill of ``angle`` rad met in ``direction``.

    See :data:`SLOPE_DIRECTIONS`.
    """
    if direction == "up":
        return (0.0, -float(angle))
    if direction == "across":
        return (float(angle), 0.0)
    raise ConfigError(f"unknown slope direction {direction!r}: choose one of {', '.join(SLOPE_DIRECTIONS)}")


class PayloadError(ConfigError):
    """No payload: the lightest robot (body mass 0) already saturates a servo, or nothing ever does."""


@dataclass
class Evaluation:
    """One walk of the search.

    Attributes
    ----------
    body_mass_kg, total_mass_kg : float
        The body's mass, and with the legs' (what the feet carry).
    carries : bool
        No servo saturated and every peak ``|tau|`` stayed below stall.
    peak_torque_Nm : dict of str to list of 3 floats
        Per leg (by name): the peak ``|tau|`` of hip, knee, ankle over the walk.
    saturated : list of (leg, joint)
        The joints whose servo saturated at some point.
    worst : dict
        The joint nearest its stall torque: ``leg``, ``joint``,
        ``peak_torque_Nm``, ``peak_share_of_stall``, ``peak_time_s``.
    seconds : float
        Wall time of the walk.
    energy_J, cost_of_transport : float or None
        The servos' mechanical work over the walk, J, and the walk's mechanical cost of transport
        (:meth:`cosim.hexapod.walk.WalkResults.cost_of_transport`); None where the walk went nowhere.
    """

    body_mass_kg: float
    total_mass_kg: float
    carries: bool
    peak_torque_Nm: dict
    saturated: list
    worst: dict
    seconds: float
    energy_J: float | None = None
    cost_of_transport: float | None = None

    def as_dict(self):
        """For payload.json."""
        return {"body_mass_kg": self.body_mass_kg, "total_mass_kg": self.total_mass_kg, "carries": self.carries,
                "peak_torque_Nm": self.peak_torque_Nm, "saturated": [list(x) for x in self.saturated],
                "worst": self.worst, "seconds": self.seconds, "energy_J": self.energy_J,
                "cost_of_transport": self.cost_of_transport}

    def line(self, k):
        """The progress line of evaluation ``k`` (1-based)."""
        w = self.worst
        # A walk may carry with a servo briefly at stall: the dynamic robot's rule lets it (under 20 ms at a stretch).
        at_stall = self.carries and w["peak_share_of_stall"] >= 1.0 - 1e-9
        verdict = ("carries (at stall only briefly, as the rule allows)" if at_stall else "carries") if self.carries else (
            "SATURATES " + ", ".join(f"{leg} {joint}" for leg, joint in self.saturated[:3])
            + (f" (+{len(self.saturated) - 3})" if len(self.saturated) > 3 else "") if self.saturated
            else "peak at stall")
        return (f"  [{k:2d}] body {self.body_mass_kg:8.4f} kg (robot {self.total_mass_kg:7.3f} kg): peak "
                f"{w['peak_torque_Nm']:.3f} N m = {100 * w['peak_share_of_stall']:6.2f} % of stall at "
                f"{w['leg']} {w['joint']}; {verdict} ({self.seconds:.1f} s)")


def evaluate(walk_at, mass, judge=None):
    """Walk at body mass ``mass`` (kg) and judge it.

    Parameters
    ----------
    walk_at : callable (mass kg) -> WalkResults
        One walk with the dynamic leg at that body mass.
    mass : float
    judge : callable (results) -> (carries bool, saturated list of (leg, joint)), optional
        Another rule than the module's (the dynamic robot's, :class:`cosim.hexapod.payload_criterion.PayloadCriterion`),
        with a method ``rows(results)``: the rows it judges, of which the peaks and the limiting joint are.

    Returns
    -------
    Evaluation

    Raises
    ------
    ConfigError
        If the walk has no servo torques (a kinematic leg FMU).
    """
    t0 = time.perf_counter()
    res = walk_at(mass)
    seconds = time.perf_counter() - t0
    loads = res.servo_loads(rows=None if judge is None else judge.rows(res))
    if loads is None:
        raise ConfigError(f"the payload search needs the dynamic leg's torques (tau_1..3, sat_1..3, tau_stall_1..3), "
                          f"which {res.meta['fmu']} lacks: pass --fmu fmus/HexapodLegDynamic.fmu")
    peaks = {name: [0.0, 0.0, 0.0] for name in res.meta["leg_names"]}
    saturated = []
    below_stall = True
    for j in loads["joints"]:
        k = JOINTS.index(j["joint"])
        peaks[j["leg"]][k] = j["peak_torque_Nm"]
        if j["saturated_fraction"] > 0:
            saturated.append((j["leg"], j["joint"]))
        # The servo clamps at stall: a peak at (or numerically over) it is a saturation the flag may miss.
        below_stall &= j["peak_torque_Nm"] < j["stall_torque_Nm"]
    worst = max(loads["joints"], key=lambda j: (j["peak_share_of_stall"], j["saturated_fraction"]))
    carries = not saturated and below_stall
    if judge is not None:
        carries, saturated = judge(res)
    return Evaluation(float(mass), float(res.meta["mass"]["total_kg"]), carries, peaks,
                      saturated, {k: worst[k] for k in ("leg", "joint", "peak_torque_Nm", "peak_share_of_stall",
                                                         "peak_time_s", "stall_torque_Nm")}, seconds,
                      res.mechanical_energy(), res.cost_of_transport())


@dataclass
class Payload:
    """The search's answer.

    Attributes
    ----------
    payload_kg : float
        The largest body mass found that carries (a walked mass), kg.
    upper_kg : float
        The smallest body mass found that saturates, kg (``upper_kg - payload_kg`` is within the tolerance).
    limiting : dict
        The joint nearest its stall torque at ``payload_kg`` (``leg``, ``joint``, ...): the first to give.
    steps : list of Evaluation
        Every walk, in the order run.
    tolerance_kg : float
        The bracket width reached, kg.
    """

    payload_kg: float
    upper_kg: float
    limiting: dict
    steps: list = field(default_factory=list)
    tolerance_kg: float = 0.0

    @property
    def at_payload(self):
        """The evaluation at ``payload_kg``."""
        return next(e for e in self.steps if e.body_mass_kg == self.payload_kg and e.carries)


def tolerance(lower, tolerance_kg=0.01, tolerance_rel=0.01):
    """Bracket width at which the search stops: ``max(tolerance_kg, tolerance_rel * lower)``, kg."""
    return max(tolerance_kg, tolerance_rel * lower)


def search(walk_at, start_kg, tolerance_kg=0.01, tolerance_rel=0.01, report=None, judge=None):
    """Bisect for the largest body mass at which no servo saturates (see the module docstring).

    Parameters
    ----------
    walk_at : callable (mass kg) -> WalkResults
    start_kg : float
        The first mass walked (the robot's body mass), kg, >= 0.
    tolerance_kg, tolerance_rel : float
        The answer is within ``max(tolerance_kg, tolerance_rel * payload)`` of the
        saturating mass above it (defaults: 10 g, 1 %).
    report : callable (str) -> None, optional
        Called with a progress line after every walk.

    Returns
    -------
    Payload

    Raises
    ------
    PayloadError
        If the robot with body mass 0 already saturates, or no mass up to
        ``start * 2**MAX_DOUBLINGS`` does.
    ConfigError
        On a negative start mass or non-positive tolerances.
    """
    for name, v in (("--tolerance-kg", tolerance_kg), ("--tolerance-rel", tolerance_rel)):
        if not v > 0:
            raise ConfigError(f"{name} must be a positive number, got {v:g}")
    if not start_kg >= 0:
        raise ConfigError(f"the body mass must be >= 0 kg, got {start_kg:g}: pass a mass of 0 or more with "
                          "--body-mass KG")
    steps = []

    def run(mass):
        e = evaluate(walk_at, mass, judge)
        steps.append(e)
        if report is not None:
            report(e.line(len(steps)))
        return e

    start = max(float(start_kg), MIN_START_KG)
    first = run(start)
    if first.carries:
        lo = first
        for _ in range(MAX_DOUBLINGS):
            hi = run(2.0 * lo.body_mass_kg)
            if not hi.carries:
                break
            lo = hi
        else:
            raise PayloadError(f"no servo saturated up to a body mass of {lo.body_mass_kg:g} kg; check the FMU's "
                               "stall torques (tau_stall_1..3)")
    else:
        hi = first
        lo = run(0.0)
        if not lo.carries:
            w = lo.worst
            raise PayloadError(
                f"even with body mass 0 (the legs alone, {lo.total_mass_kg:.3f} kg) the {w['leg']} {w['joint']} servo "
                f"saturates ({w['peak_torque_Nm']:.3f} N m of {w['stall_torque_Nm']:.3f} N m stall at t = "
                f"{w['peak_time_s']:.3f} s): no payload at these commands; walk slower (--speed), with a longer "
                "--stride or --cycle-time, or a lower --step-height")
    while hi.body_mass_kg - lo.body_mass_kg > tolerance(lo.body_mass_kg, tolerance_kg, tolerance_rel):
        mid = run(0.5 * (lo.body_mass_kg + hi.body_mass_kg))
        if mid.carries:
            lo = mid
        else:
            hi = mid
    return Payload(lo.body_mass_kg, hi.body_mass_kg, lo.worst, steps, hi.body_mass_kg - lo.body_mass_kg)


def find_payload(robot, g, command, walk_at, start_kg=None, tolerance_kg=0.01, tolerance_rel=0.01, report=None,
                 settings=None, judge=None):
    """The search (:func:`search`) for ``robot`` in gait ``g``, and what payload.json says of it.

    Parameters
    ----------
    robot : Robot
        The robot walked (its body mass is where the search starts, unless ``start_kg``).
    g : Gait
    command : WalkCommand
        What every walk is asked to do.
    walk_at : callable (mass kg) -> WalkResults
        One walk of ``robot`` in ``g`` at ``command``, with that body mass.
    start_kg : float, optional
        The first body mass walked, kg; default ``robot.body_mass``.
    tolerance_kg, tolerance_rel, report, judge
        As for :func:`search` (``judge``: :func:`evaluate`).
    settings : dict, optional
        More of how the walks run, for payload.json (e.g. ``step_s``, ``controller``).

    Returns
    -------
    payload : Payload
    meta : dict
        The gait, commands, settings, robot, FMU (and its SHA-256) and stall torques, for payload.json.
    """
    start = robot.body_mass if start_kg is None else start_kg
    if not start >= 0:
        raise ConfigError(f"the first body mass must be >= 0 kg, got {start:g}")
    last = {}

    def walk_and_keep(mass):
        res = walk_at(mass)
        last["meta"] = res.meta
        return res

    found = search(walk_and_keep, start, tolerance_kg, tolerance_rel, report, judge)
    m = last["meta"]
    meta = {"gait": {"name": g.name, "duty": g.duty, "offsets": list(g.offsets)},
            "command": command.as_dict(), **(settings or {}),
            "robot": {"name": robot.name, "source": robot.source, "body_mass_kg": robot.body_mass},
            "legs_kg": m["mass"]["legs_kg"], "fmu": m["fmu"], "fmu_sha256": m["fmu_sha256"],
            "stall_torque_Nm": m["stall_torque_Nm"], "leg_names": m["leg_names"],
            "tolerance": {"kg": tolerance_kg, "rel": tolerance_rel}}
    return found, meta


def payload_json(found, meta, seconds):
    """The content of payload.json (SI units)."""
    return {
        "payload_kg": found.payload_kg,
        "payload_total_kg": found.at_payload.total_mass_kg,
        "payload_over_robot_body_kg": found.payload_kg - meta["robot"]["body_mass_kg"],
        "saturating_kg": found.upper_kg,
        "bracket_width_kg": found.tolerance_kg,
        # The walk at the payload: what carrying it costs (mechanical, E / m g d with m the robot and payload).
        "payload_energy_J": found.at_payload.energy_J,
        "payload_cost_of_transport": found.at_payload.cost_of_transport,
        "limiting_leg": found.limiting["leg"],
        "limiting_joint": found.limiting["joint"],
        "limiting": found.limiting,
        **meta,
        "evaluations": len(found.steps),
        "seconds": seconds,
        "steps": [e.as_dict() for e in found.steps],
    }


def summary_text(found, meta):
    """The printed answer."""
    w = found.limiting
    at = found.at_payload
    cost = ("" if at.cost_of_transport is None else
            f"\n  carrying it           servo work {at.energy_J:.3f} J over "
            f"{1e3 * at.energy_J / (at.total_mass_kg * tables.GRAVITY * at.cost_of_transport):.0f} mm: cost of "
            f"transport {at.cost_of_transport:.3f} (mechanical, E / m g d, m = {at.total_mass_kg:.3f} kg)")
    return (f"payload: {meta['gait']['name']} gait at {1e3 * meta['command']['speed']:g} mm/s: largest body mass "
            f"{found.payload_kg:.3f} kg (robot {found.at_payload.total_mass_kg:.3f} kg with the legs; "
            f"{found.upper_kg:.3f} kg saturates), {len(found.steps)} walks\n"
            f"  limiting joint        {w['leg']} {w['joint']}: {w['peak_torque_Nm']:.3f} N m = "
            f"{100 * w['peak_share_of_stall']:.2f} % of its {w['stall_torque_Nm']:.3f} N m stall at t = "
            f"{w['peak_time_s']:.3f} s" + cost)


def slope_table_text(rows):
    """The payload against slope as printed: a line per search (angle in deg, masses in kg)."""
    r0 = rows[0]
    lines = [f"payload against slope: {r0['gait']['name']} gait at {1e3 * r0['command']['speed']:g} mm/s, "
             "dynamic robot (body mass, kg)",
             f"  {'direction':<10}{'angle [deg]':>12}{'payload [kg]':>14}{'fails at [kg]':>15}  limiting joint"]
    for r in rows:
        lines.append(f"  {r['direction']:<10}{math.degrees(r['angle_rad']):>12g}{r['payload_kg']:>14.3f}"
                     f"{r['saturating_kg']:>15.3f}  {r['limiting_leg']} {r['limiting_joint']}")
    return "\n".join(lines)
