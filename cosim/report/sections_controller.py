"""Report section: the closed-loop controller and its gain design (issue 5).

The section shows the gain design on the linearised dynamic leg (Bode plot,
margins, predicted vs co-simulated step of the foot target), the servo
check, and the two cases the open-loop controller fails: drift over many
step cycles and a path into the stretched leg.

Wiring it into the report (``cosim.report.render``): add
``("The closed-loop controller", controller_section(ideal_fmu, dynamic_fmu, step))``
to the sections.
"""

from __future__ import annotations

import io

import numpy as np

from cosim import design, master, trajectory
from cosim.controller import DEFAULT_SPEED_LIMIT, InverseJacobianController
from cosim.report.html import figure, p, table


def _png(draw, *args):
    buf = io.BytesIO()
    draw(*args, buf)
    return buf.getvalue()


def stretched_path(p0, q0, lengths):
    """Straight down from ``p0`` until the leg is stretched (theta_3 = 0), then back: 2 s each way."""
    from cosim import kinematics as kin

    L1, L2, L3 = lengths
    knee = kin.frame_origins(q0, lengths)[1]
    dz = np.sqrt((L2 + L3) ** 2 - (p0[1] - knee[1]) ** 2 - (p0[0] - knee[0]) ** 2) + p0[2] - knee[2]
    low = p0 - np.array([0.0, 0.0, dz])
    return trajectory.Trajectory([trajectory.Line(p0, low, 0.0, 2.0, "down"), trajectory.Line(low, p0, 2.0, 4.0, "up")],
                                 "stretch", [("stretched", low)])


def controller_runs(ideal_fmu, step=1e-3, cycles=100):
    """The open and the closed controller on the two cases: drift over ``cycles`` step cycles, stretched leg.

    Returns
    -------
    dict
        ``drift``: name -> Results of the step cycles; ``stretch``: name -> Results.
    """
    lengths, q0 = master.fmu_defaults(ideal_fmu)
    drift = {name: master.simulate(ideal_fmu, lambda p0: trajectory.step_cycle(p0, cycles=cycles), step=step,
                                   controller=name) for name in ("open", "closed")}
    path = lambda p0: stretched_path(p0, q0, lengths)  # noqa: E731
    stretch = {"open": master.simulate(ideal_fmu, path, step=step,
                                       controller=InverseJacobianController(lengths, singular_tol=0.0)),
               "closed": master.simulate(ideal_fmu, path, step=step)}
    return {"drift": drift, "stretch": stretch, "cycles": cycles}


def controller_section(ideal_fmu, dynamic_fmu, step=1e-3, cycles=100, figure_number="10"):
    """The section's HTML.

    Parameters
    ----------
    ideal_fmu, dynamic_fmu : str
        The kinematic and the dynamic leg FMU; the gain is designed on the
        dynamic one (the kinematic one if ``dynamic_fmu`` is None).
    step : float
        Communication step, s.
    cycles : int
        Step cycles of the drift comparison.
    figure_number : str
        Prefix of the figure numbers.
    """
    d = design.design_gain(dynamic_fmu or ideal_fmu, step=step)
    c = design.compare_step(d)
    runs = controller_runs(ideal_fmu, step, cycles)
    pred, sim = c["predicted"], c["cosimulated"]

    out = [p(
        "The study's controller is open loop, q̇ = J<sub>v</sub><sup>−1</sup> ẋ<sub>d</sub>: nothing corrects what "
        "the held commands lose over a step, so the foot drifts, and near a singular configuration it asks for "
        "unbounded joint speeds. The default controller of this workbench closes the loop on the foot position "
        "the FMU outputs, q̇ = J<sub>v</sub><sup>+</sup> (ẋ<sub>d</sub> + K (x<sub>d</sub> − x)), with damped "
        "least squares near singular configurations (damping scheduled on the smallest singular value of "
        "J<sub>v</sub>: exact away from them, bounded near them), the servos' speed limit enforced by scaling the "
        "whole command, and joint angle limits that are never crossed.")]

    out.append(p(
        f"<b>Gain design.</b> The plant is <code>{d.fmu}</code> linearised around its initial configuration "
        "through its Model Exchange interface (central finite differences; the servo integrators trimmed to hold "
        "the leg against gravity), sampled with a zero-order hold at the communication step h = "
        f"{1e3 * step:g} ms; a command written at t<sub>k</sub> first shows in the outputs at t<sub>k+1</sub> (the "
        "one-step delay of co-simulation). Spec: crossover "
        f"{d.spec['crossover_hz']:g} Hz, phase margin ≥ {d.spec['phase_margin_deg']:g}°, gain margin ≥ "
        f"{d.spec['gain_margin_db']:g} dB. Result: K = {d.gain:.2f} s<sup>−1</sup> (the controller's default is "
        "this value rounded)."))
    rows = [[f"{'xyz'[i]}", f"{d.crossover_hz[i]:.3f}", f"{d.phase_margin_deg[i]:.1f}",
             "∞" if not np.isfinite(d.gain_margin_db[i]) else f"{d.gain_margin_db[i]:.1f}"] for i in range(3)]
    out.append(table(["foot axis", "crossover [Hz]", "phase margin [°]", "gain margin [dB]"], rows))
    if d.servo:
        out.append(table(["joint servo", "speed-loop crossover [Hz]", "phase margin [°]", "bandwidth [Hz]"],
                         [[s["joint"], f"{s['crossover_hz']:.1f}", f"{s['phase_margin_deg']:.1f}",
                           f"{s['bandwidth_hz']:.1f}"] for s in d.servo]))
    out.append(figure(_png(design.bode_figure, d), f"Bode plot of the sampled loop K L(e<sup>jωh</sup>), broken at "
                      f"the foot-position error, per foot axis ({d.fmu}, h = {1e3 * step:g} ms).",
                      f"fig-{figure_number}-bode"))
    out.append(figure(_png(design.step_figure, d, c),
                      f"Step of the foot target by {1e3 * c['amplitude_m']:g} mm along x: the linear sampled loop's "
                      f"prediction against the co-simulated FMU. Rise time (10–90 %) {1e3 * pred['rise_time_s']:.1f} "
                      f"ms predicted, {1e3 * sim['rise_time_s']:.1f} ms co-simulated; overshoot "
                      f"{pred['overshoot_percent']:.2f} % and {sim['overshoot_percent']:.2f} %.",
                      f"fig-{figure_number}-step"))

    dr = runs["drift"]
    drift = {k: float(np.linalg.norm(r.foot[-1] - r.foot[0])) for k, r in dr.items()}
    st = runs["stretch"]
    closed = st["closed"].summary()
    out.append(p(
        f"<b>Drift and singular configurations.</b> Over {runs['cycles']} step cycles on the kinematic leg "
        f"(h = {1e3 * step:g} ms), and along a path straight down until the leg is stretched (θ<sub>3</sub> = 0) "
        "and back, with the study's controller (its singularity guard off, as the study ran it) and the default:"))
    out.append(table(
        ["controller", f"foot drift after {runs['cycles']} cycles [mm]", "max error, step cycles [mm]",
         "peak joint speed, stretched path [rad/s]"],
        [[name, f"{1e3 * drift[name]:.6f}", f"{1e3 * dr[name].error.max():.6f}",
          f"{np.abs(st[name].qdot_cmd).max():.2f}"] for name in ("open", "closed")]))
    where = ", ".join(f"{a:.3f}–{b:.3f} s" for a, b in closed["damped_intervals_s"]) or "nowhere"
    out.append(p(
        f"The servos' speed limit is {DEFAULT_SPEED_LIMIT:g} rad/s. On the stretched path the closed controller's "
        f"damping was active at {where}, {closed['damped_steps']} steps; it gave up "
        f"{1e3 * closed['velocity_deficit_integral_m']:.3f} mm of commanded foot motion there, and the foot was at most "
        f"{1e3 * closed['max_error_while_damped_m']:.3f} mm off its path while damped."))
    return "".join(out)
