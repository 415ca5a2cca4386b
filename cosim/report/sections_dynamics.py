"""Report section: the ideal (kinematic) leg against the dynamic leg on the same scenarios (issue 4).

Both FMUs run under the same controller and desired path; the section
compares the foot tracking error of each, the dynamic leg's joint torques
against the servos' stall torque, where the torque saturates, and the servo
lag (the delay between commanded and sensed joint speed).

The report (``cosim.report.render``) has it as section 9: it runs
:func:`comparison_runs` with the report's leg and adds
``ideal_vs_dynamic(pairs, figure_number="9")``.
"""

from __future__ import annotations

import numpy as np

from cosim import tables
from cosim.engine import master
from cosim.figures.report import comparison_figure
from cosim.fmi import leg_fmu
from cosim.fmi.params import stall_torques
from cosim.leg import trajectory
from cosim.report.html import esc, figure, p, table

JOINTS = ("hip", "knee", "ankle")

#: The scenarios compared: name -> (stroke m, stance speed m/s, lift m, swing time s). The first is the
#: report's step cycle; the second swings ten times faster, beyond what the servos can follow.
SCENARIOS = {
    "step cycle": (tables.STROKE.length, tables.STROKE.speed, 0.02, 1.0),
    "fast swing": (tables.STROKE.length, tables.STROKE.speed, 0.02, 0.1),
}


def holding_start_values(dynamic_fmu, leg=None):
    """Start values of the servo integrators that hold the leg still at its initial angles.

    The integrators start at 0 by default (servos switched on unloaded), so the
    leg first sags under gravity; started at the gravity torques g(q0), read
    from the FMU's ``tau_grav_i`` outputs, the servos hold it from t = 0.
    ``leg`` (a Leg, optional) sets the lengths and initial angles; default the FMU's own.

    Returns
    -------
    dict of str to float
        ``hip_servo.tau_i``, ``knee_servo.tau_i``, ``ankle_servo.tau_i`` (N·m).
    """
    from cosim.fmi.fmu import CoSimulationFMU

    start = {} if leg is None else leg_fmu.start_values(leg)
    with CoSimulationFMU(dynamic_fmu, start_values=start) as fmu:
        g = fmu.get(["tau_grav_1", "tau_grav_2", "tau_grav_3"])
    return {f"{name}_servo.tau_i": float(x) for name, x in zip(JOINTS, g)}


def comparison_runs(ideal_fmu, dynamic_fmu, leg=None, step=tables.STEP, controller="open", hold=True):
    """Each scenario of :data:`SCENARIOS` on both FMUs.

    ``leg`` (a Leg, optional): the lengths (m) and initial angles (rad) of
    both; default each FMU's own.

    With ``hold``, the dynamic leg's servos start holding it against gravity
    (:func:`holding_start_values`), so the comparison shows the servo lag and
    the torque limit rather than the sag at switch-on.

    Returns
    -------
    list of (name, ideal Results, dynamic Results)
    """
    held = holding_start_values(dynamic_fmu, leg) if hold else None
    out = []
    for name, (stroke, speed, lift, swing) in SCENARIOS.items():
        def make(p0, a=stroke, v=speed, h=lift, s=swing):
            return trajectory.step_cycle(p0, a, v, h, s, 1)

        ideal = master.simulate(ideal_fmu, make, step=step, leg=leg, controller=controller)
        dyn = master.simulate(dynamic_fmu, make, step=step, leg=leg, controller=controller,
                              start_values=held)
        dyn.meta["servo_start"] = "holding g(q0)" if hold else "unloaded"
        out.append((name, ideal, dyn))
    return out


def servo_lag(res, max_lag=0.2):
    """Delay (s) per joint that best aligns the sensed speed with the commanded one, shape (3,).

    The command held over [t_k, t_k+1] is compared with the speed qd(t + d)
    for d on a grid of communication steps up to ``max_lag``; the lag is the
    d of least mean squared difference (0 for an ideal joint).
    """
    t = res.time
    h = float(t[1] - t[0])
    lags = np.arange(0, int(round(max_lag / h)) + 1)
    out = np.empty(3)
    for j in range(3):
        qd = res.outputs[f"qd_{j + 1}"]
        cmd = res.qdot_cmd[:, j]
        n = len(t) - lags[-1] - 1
        cost = [np.mean((qd[1 + k:1 + k + n] - cmd[:n]) ** 2) for k in lags]
        out[j] = lags[int(np.argmin(cost))] * h
    return out


def saturation_intervals(res, j):
    """Time intervals (s) during which servo j (0-based) is at its torque limit: list of (start, end)."""
    sat = np.asarray(res.outputs[f"sat_{j + 1}"]) > 0.5
    t = res.time
    edges = np.flatnonzero(np.diff(np.concatenate([[0], sat.astype(int), [0]])))
    return [(float(t[a]), float(t[min(b, len(t) - 1)])) for a, b in zip(edges[::2], edges[1::2])]


def ideal_vs_dynamic(pairs, figure_number="9"):
    """The section's HTML: a table per scenario and leg, and one figure per scenario.

    Parameters
    ----------
    pairs : list of (name, ideal Results, dynamic Results), from :func:`comparison_runs`
    figure_number : str
        Prefix of the figure numbers (the section's number).
    """
    from cosim.report.sections_simulation import run_caption

    dyn0 = pairs[0][2]
    stall = stall_torques(dyn0.meta.get("fmu"))
    out = [p(
        "The ideal leg of the previous sections follows every joint speed command at once. The dynamic leg "
        "(<code>HexapodLeg.LegDynamic</code>) has the same frames and links with mass and inertia (hobby servos of "
        "the MG996R class at the joints, their masses included), gravity along −z<sub>0</sub>, and at each joint a "
        "speed-controlled servo whose torque is limited to its stall torque"
        + (f" ({', '.join(f'{x:.2f}' for x in stall)} N·m)" if stall is not None else "")
        + ", with viscous friction and the rotor inertia through the gearbox. Both run the same controller and "
        "desired foot path; the dynamic leg's accelerations were checked against Pinocchio (tests/test_dynamics.py). "
        + ("Its servos start holding the leg against gravity (integrators at g(q<sub>0</sub>)); started unloaded, "
           "the leg would first sag under its weight. " if dyn0.meta.get("servo_start") == "holding g(q0)" else "")
        + "The controller is the report's open-loop one, so whatever the servos lose is not made up later. "
        "Servo lag: the delay that best aligns each sensed joint speed with its command. A servo also lags in "
        "angle: its integral gain K<sub>i</sub> acts as a position stiffness, so a joint carrying a torque τ "
        "(friction, gravity, inertia) trails its commanded angle by about τ / K<sub>i</sub>.")]
    lengths = dyn0.meta.get("lengths_m")
    lengths_fmu, _ = leg_fmu.fmu_defaults(dyn0.meta["fmu"])
    if lengths is not None and not np.allclose(lengths, lengths_fmu, rtol=0, atol=1e-12):
        # Both FMUs take any link lengths; the dynamic leg's bodies follow them by its documented rule.
        out.append(p(
            f"Lengths: both legs run with L1, L2, L3 = {', '.join(f'{1e3 * x:g}' for x in lengths)} mm (the "
            f"FMUs' defaults are {', '.join(f'{1e3 * x:g}' for x in lengths_fmu)} mm). The dynamic leg's link "
            "bodies follow the lengths: each link's tube scales with its length (mass per length, a uniform "
            "rod), the servo or foot at its end keeps its mass and moves with the joint (see the model's "
            "Documentation)."))
    n_intro = len(out)  # the table goes after the introduction
    rows = []
    for name, ideal, dyn in pairs:
        s = dyn.summary()
        lag = servo_lag(dyn)
        sat = [saturation_intervals(dyn, j) for j in range(3)]
        for leg, r in (("ideal", ideal), ("dynamic", dyn)):
            e = 1e3 * r.error
            row = [esc(name), leg, f"{e.max():.4f}", f"{np.sqrt(np.mean(e ** 2)):.4f}", f"{e[-1]:.4f}"]
            if leg == "dynamic":
                row += [" / ".join(f"{x:.3f}" for x in s["peak_torque_N_m"]),
                        " / ".join(f"{100 * x:.1f}" for x in s["time_at_torque_limit"]),
                        " / ".join(f"{1e3 * x:.0f}" for x in lag)]
            else:
                row += ["–", "–", "0 / 0 / 0"]
            rows.append(row)
        where = "; ".join(f"{JOINTS[j]}: " + ", ".join(f"{a:.3f}–{b:.3f} s" for a, b in sat[j][:3])
                          + (f" (+{len(sat[j]) - 3} more)" if len(sat[j]) > 3 else "")
                          for j in range(3) if sat[j])
        rows_note = f"<b>{esc(name)}</b>: " + (f"the torque saturates at {where}." if where else
                                               "no servo reaches its stall torque.")
        out.append(p(rows_note))
    out.insert(n_intro, table(["scenario", "leg", "max error [mm]", "RMS error [mm]", "final error [mm]",
                         "peak |τ| hip/knee/ankle [N·m]", "time at limit [%]", "servo lag [ms]"], rows,
                        left_columns=(0, 1)))
    for i, (name, ideal, dyn) in enumerate(pairs, 1):
        out.append(figure(comparison_figure(name, ideal, dyn, stall), (
            f"<b>Figure {figure_number}.{i}</b>: {esc(name)}: foot tracking error of the ideal and the dynamic leg "
            "(left) and the dynamic leg's actuator torques against the stall torque (right). Ideal: "
            + run_caption(ideal) + " Dynamic: " + run_caption(dyn)), f"fig-dynamic-{i}"))
    return "".join(out)
