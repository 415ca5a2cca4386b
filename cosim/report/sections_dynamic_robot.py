"""Report section 12: the dynamic robot against the quasi-static model (issue 19).

Everything shown is run when the report is made (:func:`robot_runs`): one tripod walk of three cycles twice,
with the planned body and the dynamic leg FMU (the quasi-static model of section 11: the stance feet share the
weight by least-norm vertical forces) and with the dynamic robot FMU (a free body on compliant feet with
friction); the payload of every gait asked for by both models; the dynamic tripod's payload against slope.
What runs is a :class:`cosim.jobs.specs.ReportSpec`'s: ``--searches off`` leaves the searches out,
``--payload-gaits`` and ``--slopes`` choose them. :func:`section` writes the HTML.

Units: SI inside; mm, deg and ms where the page shows them.
"""

from __future__ import annotations

import io
import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from cosim import tables
from cosim.report.html import esc, figure, p, table

#: Gait cycles of the section's two walks: a start-up cycle, then steady ones (as the dynamic payload walks).
CYCLES = 3.0
JOINTS = ("hip", "knee", "ankle")
#: The joint of the load-swap figure and metrics (the knee carries most of a stance leg's load), 1-based.
SWAP_JOINT = 2
#: After a touch-down, the time in which the load swap's torque overshoot is looked for, s.
SWAP_AFTER_S = 0.2


@dataclass
class RobotRuns:
    """What :func:`robot_runs` ran and found.

    Attributes
    ----------
    quasi, dynamic : WalkResults
        The tripod walk, planned body with the dynamic leg FMU, and the dynamic robot.
    quasi_spec, dynamic_spec : WalkSpec
    payloads : dict of str to dict
        Per gait: ``{"quasi": payload.json content, "dynamic": payload.json content}``.
    slopes : list of dict
        :func:`cosim.jobs.runs.slope_payload_run`'s searches (the tripod).
    seconds : dict of str to float
        Wall times: ``walks``, ``payloads``, ``slopes``.
    spec : ReportSpec
    """

    quasi: object
    dynamic: object
    quasi_spec: object
    dynamic_spec: object
    payloads: dict = field(default_factory=dict)
    slopes: list = field(default_factory=list)
    seconds: dict = field(default_factory=dict)
    spec: object = None


def robot_runs(spec, robot, step=tables.STEP, lengths=None):
    """Run the section's walks and searches.

    Parameters
    ----------
    spec : ReportSpec
        ``dynamic_fmu`` (the quasi-static walks), ``robot_fmu``, ``searches``, ``payload_gaits``, ``slopes``,
        ``slope_directions``.
    robot : Robot
        The robot walked (the report's leg lengths).
    step : float
        Communication step, s.
    lengths : tuple of 3 floats, optional
        The legs' lengths when they are not the robot file's (the searches load the robot file again).

    Returns
    -------
    RobotRuns
    """
    from cosim.hexapod.gait import GAITS
    from cosim.hexapod.payload import slope_of
    from cosim.jobs import parallel, runs, specs

    common = dict(step=step, lengths=lengths)
    quasi_spec = specs.WalkSpec(fmu=spec.dynamic_fmu, cycles=CYCLES, **common)
    dynamic_spec = specs.WalkSpec(body="dynamic", robot_fmu=spec.robot_fmu, cycles=CYCLES, **common)
    t0 = time.perf_counter()
    out = RobotRuns(runs.walk_run(quasi_spec, robot=robot), runs.walk_run(dynamic_spec, robot=robot), quasi_spec,
                    dynamic_spec, spec=spec)
    out.seconds["walks"] = time.perf_counter() - t0
    if spec.searches != "on":
        return out
    # Every search at once, as many as there are cores (spec.workers): the gaits' by both models, then the slopes'
    # (the flat tripod's is the gaits' own); the answers those of one after the other.
    t0 = time.perf_counter()
    gaits = spec.payload_gaits or tuple(GAITS)
    searches = [(g, "quasi", specs.PayloadSpec(fmu=spec.dynamic_fmu, gait=g, **common)) for g in gaits]
    searches += [(g, "dynamic", specs.PayloadSpec(body="dynamic", robot_fmu=spec.robot_fmu, gait=g, **common))
                 for g in gaits]
    slope_spec = specs.PayloadSpec(body="dynamic", robot_fmu=spec.robot_fmu, gait="tripod", slopes=spec.slopes,
                                   slope_directions=spec.slope_directions, **common)
    slopes = [s for s in dict.fromkeys(tuple(x + 0.0 for x in slope_of(d, a)) for d in spec.slope_directions
                                       for a in spec.slopes) if not ("tripod" in gaits and s == (0.0, 0.0))]
    tasks = [p for _, _, p in searches] + [slope_spec.replace(slopes=None, slope=s) for s in slopes]
    answers = parallel.map_runs(runs.payload_json_run, tasks, spec.workers)
    for (g, model, _), data in zip(searches, answers):
        out.payloads.setdefault(g, {})[model] = data
    done = dict(zip(slopes, answers[len(searches):]))
    if "tripod" in out.payloads:
        done[(0.0, 0.0)] = out.payloads["tripod"]["dynamic"]
    out.slopes = runs.slope_payload_run(slope_spec, done=done)
    out.seconds["searches"] = time.perf_counter() - t0  # all of them, at once
    out.seconds["slopes"] = sum(data["seconds"] for data in answers[len(searches):])  # the slopes', each alone
    return out


def peak_torques(quasi, dynamic):
    """Per joint, the peak ``|tau|`` over the steady cycles by both models.

    Returns
    -------
    list of (leg name, joint name, quasi-static N m, dynamic N m)
    """
    from cosim.hexapod.dynamic_results import steady_rows

    q, d = (res.servo_loads(rows=steady_rows(res))["joints"] for res in (quasi, dynamic))
    return [(a["leg"], a["joint"], a["peak_torque_Nm"], b["peak_torque_Nm"]) for a, b in zip(q, d)]


@dataclass(frozen=True)
class Swap:
    """One load swap: a touch-down in the first steady cycle and what each model does around it.

    Attributes
    ----------
    time : float
        The planned touch-down, s.
    landing, lifting : int
        The leg (0-5) that lands (the most loaded of those landing) and the one lifting nearest that time.
    window : tuple of 2 floats, s
    rise_ms : dict of str to float
        Per model, the landing foot's load rising to 90 % of its mid-stance level from the last point below
        10 % of it, ms (one step for a switch).
    overshoot_percent : dict of str to float
        Per model, the landing leg's peak :data:`SWAP_JOINT` torque in :data:`SWAP_AFTER_S` after the
        touch-down above its mid-stance level, %.
    """

    time: float
    landing: int
    lifting: int
    window: tuple
    rise_ms: dict
    overshoot_percent: dict


def load_swap(quasi, dynamic):
    """The first planned touch-down of the steady cycles, measured in both walks (:class:`Swap`)."""
    from cosim.hexapod.dynamic_results import steady_rows

    stance, t = quasi.stance, quasi.time
    first = steady_rows(quasi)[0]
    lands = np.unique(np.nonzero(~stance[:-1] & stance[1:])[0]) + 1  # rows of a touch-down (any leg)
    k = lands[np.searchsorted(lands, first)] if (lands >= first).any() else lands[-1]
    landing_legs = [i for i in range(6) if not stance[k - 1, i] and stance[k, i]]
    end = k + np.argmax(~stance[k:, landing_legs[0]]) if not stance[k:, landing_legs[0]].all() else len(t) - 1
    mid = slice(k + (end - k) // 4, k + 3 * (end - k) // 4)
    load = [np.median(dynamic.forces[i][mid, 2]) for i in landing_legs]
    landing = landing_legs[int(np.argmax(load))]
    lifts = [(abs(r - k), i) for i in range(6) for r in np.flatnonzero(stance[:-1, i] & ~stance[1:, i]) + 1]
    lifting = min(lifts)[1]
    rise, overshoot = {}, {}
    after = (t >= t[k]) & (t <= t[k] + SWAP_AFTER_S)
    for key, res in (("quasi", quasi), ("dynamic", dynamic)):
        f = res.forces[landing][:, 2]
        level = float(np.median(f[mid]))
        near = slice(max(k - int(0.1 / (t[1] - t[0])), 0), mid.start)
        tt, ff = t[near], f[near]
        i90 = int(np.argmax(ff >= 0.9 * level))
        below = np.flatnonzero(ff[:i90] < 0.1 * level)
        rise[key] = 1e3 * float(tt[i90] - tt[below[-1] if len(below) else 0])
        tau = np.abs(res.outputs[landing][f"tau_{SWAP_JOINT}"])
        overshoot[key] = 100.0 * (float(tau[after].max()) / float(np.median(tau[mid])) - 1.0)
    T = quasi.meta["cycle_time_s"]
    return Swap(float(t[k]), landing, lifting, (float(t[k]) - 0.1 * T, float(t[k]) + 0.3 * T), rise, overshoot)


def _png(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=150)
    return buf.getvalue()


def _command_line(walk_spec):
    from cosim.jobs import specs

    defaults = type(walk_spec)()
    given = {f.name: o.to_user(getattr(walk_spec, f.name)) for f, o in specs.options(walk_spec)
             if getattr(walk_spec, f.name) != getattr(defaults, f.name)}
    return "python -m cosim " + " ".join(str(w) for w in specs.command_line(type(walk_spec), given))


def section(data, figure_number="12"):
    """The section's HTML from :func:`robot_runs`' :class:`RobotRuns`."""
    from cosim.figures.dynamic_robot import swap_figure
    from cosim.figures.payload import slope_figure

    quasi, dynamic, spec = data.quasi, data.dynamic, data.spec
    n = [0]

    def fig(png, caption, fid):
        n[0] += 1
        return figure(png, f"<b>Figure {figure_number}.{n[0]}</b>: {caption}", fid)

    s = {"gait": quasi.meta["gait"]["name"], "speed_m_s": quasi.meta["command"]["speed"],
         "cycle_time_s": quasi.meta["cycle_time_s"]}
    out = [p(
        "Section 11's loads are quasi-static: the body moves as planned and, at every step, the stance feet share "
        "its weight by vertical forces of least norm, switched at once when a foot lands or lifts. The dynamic "
        f"robot (<code>{esc(os.path.basename(spec.robot_fmu))}</code>, docs/hexapod.md \"The dynamic robot\") "
        f"(SHA-256 <code>{esc(dynamic.meta['fmu_sha256'])}</code>) is one FMU: a free-floating body on the six "
        "dynamic legs, a compliant contact with Coulomb friction at "
        "every foot, the same leg controllers and a posture loop. Both walk the same plan here, run when the "
        f"report was made: the {esc(s['gait'])} gait for {CYCLES:g} cycles at {1e3 * s['speed_m_s']:g} mm/s "
        f"(cycle {s['cycle_time_s']:.3f} s); the first cycle is the start-up, the steady cycles are from its end "
        "to the end of the last whole cycle. The commands: "
        f"<code>{esc(_command_line(data.quasi_spec))}</code> and <code>{esc(_command_line(data.dynamic_spec))}"
        f"</code> ({data.seconds['walks']:.1f} s for both).")]

    # Peak torques.
    peaks = peak_torques(quasi, dynamic)
    rows = [[esc(leg), joint, f"{q:.3f}", f"{d:.3f}", f"{100 * (d / q - 1):+.1f}"] for leg, joint, q, d in peaks]
    ratio = {j: [d / q for _, joint, q, d in peaks if joint == j] for j in JOINTS}
    most = max(JOINTS, key=lambda j: max(abs(x - 1) for x in ratio[j]))
    out.append(p(
        "<b>Peak torques.</b> Per joint, the peak |τ| over the steady cycles by both models. The quasi-static "
        "model has vertical foot forces only; the dynamic robot's feet also push sideways and along the walk "
        "(friction), which the hips carry most. The "
        f"{most}s differ most ("
        + "; ".join(f"{j}s {100 * (min(r) - 1):+.0f} to {100 * (max(r) - 1):+.0f} %" for j, r in ratio.items())
        + ", dynamic against quasi-static)."))
    out.append('<div id="tab-12-peaks">' + table(["leg", "joint", "quasi-static [N·m]", "dynamic [N·m]",
                                                   "dynamic − quasi-static [%]"], rows, left_columns=(0, 1))
               + "</div>")

    # The load swap.
    sw = load_swap(quasi, dynamic)
    names = quasi.meta["leg_names"]
    joint = JOINTS[SWAP_JOINT - 1]
    out.append(p(
        f"<b>The load swap.</b> At t = {sw.time:.3f} s leg{sw.landing + 1} ({esc(names[sw.landing])}) lands and "
        f"leg{sw.lifting + 1} ({esc(names[sw.lifting])}) lifts. The landing foot's vertical force rises from "
        f"below 10 % to 90 % of its mid-stance level in {sw.rise_ms['quasi']:.0f} ms quasi-statically (a switch "
        f"takes one {1e3 * quasi.meta['step']:g} ms step) and in {sw.rise_ms['dynamic']:.0f} ms in the dynamic robot "
        f"(the contact's compliance and the legs' servos); in the {SWAP_AFTER_S * 1e3:.0f} ms after the "
        f"touch-down its {joint}'s torque peaks {sw.overshoot_percent['quasi']:.0f} % above its mid-stance level "
        f"quasi-statically and {sw.overshoot_percent['dynamic']:.0f} % in the dynamic robot."))
    out.append('<div id="tab-12-swap">' + table(
        ["model", "load rise 10–90 % [ms]", f"{joint} torque peak over mid-stance [%]"],
        [["quasi-static", f"{sw.rise_ms['quasi']:.1f}", f"{sw.overshoot_percent['quasi']:.1f}"],
         ["dynamic", f"{sw.rise_ms['dynamic']:.1f}", f"{sw.overshoot_percent['dynamic']:.1f}"]]) + "</div>")
    out.append(fig(_png(swap_figure(quasi, dynamic, sw.landing, sw.lifting, sw.window, SWAP_JOINT)),
                   f"the load swap at t = {sw.time:.3f} s: the vertical forces on the landing and the lifting foot, "
                   f"and the landing leg's {joint} torque, quasi-static (dashed) and dynamic (solid).",
                   "fig-12-swap"))

    # Sag and tilt.
    d = dynamic.dynamic_summary()
    rows = [["advance per cycle against the plan", f"{d['advance_vs_plan_percent']:.1f} %"],
            ["mean sag over the steady cycles", f"{1e3 * d['mean_sag_m']:.2f} mm"],
            ["largest sag", f"{1e3 * d['max_sag_m']:.2f} mm"],
            ["largest roll against the plan", f"{math.degrees(d['max_roll_rad']):.3f}°"],
            ["largest pitch against the plan", f"{math.degrees(d['max_pitch_rad']):.3f}°"],
            ["yaw drift at the end", f"{math.degrees(d['yaw_drift_rad']):.3f}°"],
            ["largest stance slip", f"{1e3 * d['max_stance_slip_m']:.3f} mm"],
            ["time with fewer than three feet down", f"{d['time_below_three_feet_s']:.3f} s"]]
    out.append(p(
        "<b>Sag and tilt.</b> The quasi-static body is where the plan puts it, by construction; the dynamic "
        f"robot's ({dynamic.meta['mass']['total_kg']:.3f} kg with its legs) sinks into its compliant contacts, "
        "tilts as the load moves between the tripods, and its feet creep (the walk's <code>summary.json</code>, "
        "<code>dynamic</code>):"))
    out.append('<div id="tab-12-body">' + table(["", "dynamic robot"], rows, left_columns=(0,)) + "</div>")

    # Payloads.
    if spec.searches != "on":
        out.append(p("<b>Payload.</b> Not searched in this report (<code>--searches off</code>)."))
        return "".join(out)
    out.append(p(
        "<b>Payload by both models.</b> The largest body mass each model carries, by bisection to 1 % or 10 g "
        "(<code>python -m cosim payload --gait GAIT</code>, and with <code>--body dynamic</code>). The rules "
        "differ as the models do: quasi-statically a mass carries when no servo saturates at any point of a "
        "one-cycle walk (its start and stop included); the dynamic robot walks three cycles and carries when, "
        "over the steady ones, no servo stays saturated longer than 20 ms at a stretch, the body stays within "
        "10 mm of its planned height and 10° of its planned roll and pitch, and no stance foot slips more than "
        "5 mm. Two things move the answers apart. At a swap the quasi-static servos answer the switched load "
        "with the overshoot measured above, while the compliant contact loads a leg gradually; and the dynamic "
        "rule lets a servo saturate briefly and does not judge the start-up: both raise the dynamic payload. "
        "With more than three feet down the "
        "sharing is statically indeterminate: the least-norm forces are the most even sharing there is, while "
        "the compliant feet share by their compression and history, less evenly, which lowers it; in the "
        "tripod the three stance feet's shares are determined by statics in both models."))
    rows = []
    for g, both in data.payloads.items():
        q, dy = both["quasi"], both["dynamic"]
        rows.append([g, f"{q['payload_kg']:.3f}", f"{esc(q['limiting_leg'])} {esc(q['limiting_joint'])}",
                     f"{dy['payload_kg']:.3f}", f"{esc(dy['limiting_leg'])} {esc(dy['limiting_joint'])}",
                     f"{100 * (dy['payload_kg'] / q['payload_kg'] - 1):+.1f}",
                     f"{q['evaluations']} + {dy['evaluations']}", f"{q['seconds']:.0f} + {dy['seconds']:.0f}"])
    more = [g for g, b in data.payloads.items() if b["dynamic"]["payload_kg"] > b["quasi"]["payload_kg"]]
    less = [g for g, b in data.payloads.items() if b["dynamic"]["payload_kg"] < b["quasi"]["payload_kg"]]
    verdict = "; ".join(x for x in (f"more than the quasi-static model in {', '.join(more)}" if more else "",
                                    f"less in {', '.join(less)}" if less else "") if x)
    if verdict:
        out.append(p(f"Here the dynamic robot carries {verdict}:"))
    out.append('<div id="tab-12-payload">' + table(
        ["gait", "quasi-static [kg]", "limiting joint", "dynamic [kg]", "limiting joint", "dynamic − quasi-static [%]",
         "walks", "wall time [s]"], rows, left_columns=(0, 2, 4)) + "</div>")

    # Payload against slope.
    if data.slopes:
        ref = data.payloads.get("tripod", {}).get("quasi")
        rows = [[r["direction"], f"{math.degrees(r['angle_rad']):g}",
                 " ".join(f"{math.degrees(x):g}" for x in r["slope_rad"]), f"{r['payload_kg']:.3f}",
                 f"{r['saturating_kg']:.3f}", f"{esc(r['limiting_leg'])} {esc(r['limiting_joint'])}"]
                for r in data.slopes]
        out.append(p(
            "<b>Payload against slope.</b> The dynamic tripod's payload on an inclined ground plane, walking up "
            "it (<code>--slope 0 -A</code>: the ground rises along the walk) and across it (<code>--slope A 0"
            "</code>: the ground rises to the robot's left); the plan is the flat one turned onto the slope, so "
            "the body stays parallel to the ground and gravity tilts against the robot "
            f"(<code>python -m cosim payload --body dynamic --slopes "
            f"{' '.join(f'{math.degrees(a):g}' for a in spec.slopes)} --slope-directions "
            f"{' '.join(spec.slope_directions)}</code>, searches of {data.seconds['slopes']:.0f} s together; the "
            "flat ground's search is the table's above)."))
        flat = {r["direction"]: r["payload_kg"] for r in data.slopes if r["angle_rad"] == 0.0}
        steepest = max(r["angle_rad"] for r in data.slopes)
        at = [r for r in data.slopes if r["angle_rad"] == steepest and r["direction"] in flat]
        if steepest > 0 and at:
            out.append(p(
                f"At {math.degrees(steepest):g}° the payload is "
                + " and ".join(f"{r['payload_kg']:.3f} kg {r['direction']} the slope "
                               f"({100 * (r['payload_kg'] / flat[r['direction']] - 1):+.0f} % against the flat)"
                               for r in at)
                + ". Tilted gravity puts more of the weight on the downhill legs (up the slope the rear ones, "
                "across it those of the downhill side); the limiting joint column names the first to give."))
        out.append('<div id="tab-12-slopes">' + table(
            ["direction", "angle [°]", "--slope X Y [°]", "payload [kg]", "next walked mass fails [kg]",
             "limiting joint"], rows, left_columns=(0, 5)) + "</div>")
        out.append(fig(_png(slope_figure(data.slopes, reference=None if ref is None else (
            f"quasi-static tripod, flat ground: {ref['payload_kg']:.3f} kg", ref["payload_kg"]))),
            "the dynamic tripod's payload against the slope's angle, up and across the slope.", "fig-12-slopes"))
    return "".join(out)
