"""Report section: the closed-loop controller and its gain design (issue 5).

The section shows the gain design on the linearised dynamic leg (Bode plot,
margins, predicted vs co-simulated step of the foot target), the servo
check, and the two cases the open-loop controller fails: drift over many
step cycles and a path into the stretched leg.

The report (``cosim.report.render``) has it as section 10, with the
report's leg: ``controller_section(ideal_fmu, dynamic_fmu, step, leg=leg)``.
"""

from __future__ import annotations

import numpy as np

from cosim import tables
from cosim.control import DEFAULT_GAIN, DEFAULT_SPEED_LIMIT, InverseJacobianController
from cosim.design import gain as design
from cosim.engine import master
from cosim.engine.results import file_sha256
from cosim.errors import UnreachableError
from cosim.figures import gain
from cosim.figures.common import drawn_png
from cosim.fmi import leg_fmu
from cosim.leg import trajectory
from cosim.report.html import esc, figure, p, table


def controller_runs(ideal_fmu, step=tables.STEP, cycles=100, leg=None):
    """The open and the closed controller on the two cases: drift over ``cycles`` step cycles, stretched leg.

    ``leg`` (a Leg: its lengths, m, and initial angles, rad, are set in the
    FMU); default: the FMU's own.

    Returns
    -------
    dict
        ``drift``: name -> Results of the step cycles; ``stretch``: name -> Results.
    """
    leg = leg_fmu.leg_from_fmu(ideal_fmu) if leg is None else leg
    drift = {name: master.simulate(ideal_fmu, lambda p0: trajectory.step_cycle(p0, cycles=cycles), step=step,
                                   leg=leg, controller=name) for name in ("open", "closed")}
    path = lambda p0: trajectory.stretched_path(p0, leg)  # noqa: E731
    try:
        stretch = {"open": master.simulate(ideal_fmu, path, step=step, leg=leg,
                                           controller=InverseJacobianController(leg, singular_tol=0.0)),
                   "closed": master.simulate(ideal_fmu, path, step=step, leg=leg)}
    except UnreachableError as exc:
        # The path is the report's, not the user's: say which lengths to change, not which waypoint.
        mm = ", ".join(f"{1e3 * x:g}" for x in leg.lengths)
        raise UnreachableError(f"the report's path into the stretched leg cannot run at L1, L2, L3 = {mm} mm: "
                               f"{str(exc).split(';')[0]}; choose other link lengths") from exc
    return {"drift": drift, "stretch": stretch, "cycles": cycles}


def controller_section(ideal_fmu, dynamic_fmu, step=tables.STEP, cycles=100, figure_number="10", leg=None):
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
    leg : Leg, optional
        Lengths (m) and initial angles (rad) set in both FMUs (the design's
        operating point and the runs); default: the design FMU's own.
    """
    d = design.design_gain(dynamic_fmu or ideal_fmu, step=step, leg=leg)
    c = design.compare_step(d)
    runs = controller_runs(ideal_fmu, step, cycles, leg=d.leg)
    mm = ", ".join(f"{1e3 * x:g}" for x in d.lengths)
    # Which computation produced the figures: the FMU file and its hash, the step, the lengths.
    made_by = (f"FMU <code>{esc(d.fmu)}</code> SHA-256 <code>{file_sha256(d.fmu)}</code>, communication step "
               f"{1e3 * step:g} ms, L1, L2, L3 = {mm} mm, linearised at q0 = "
               f"({', '.join(f'{x:g}' for x in np.rad2deg(d.q0))})°.")
    rounded = abs(d.gain - DEFAULT_GAIN) <= 0.01 * DEFAULT_GAIN
    pred, sim = c["predicted"], c["cosimulated"]

    out = [p(
        "The study's controller is open loop, q̇ = J<sub>v</sub><sup>−1</sup> ẋ<sub>d</sub>: nothing corrects what "
        "the held commands lose over a step, so the foot drifts, and near a singular configuration it asks for "
        "unbounded joint speeds. The default controller of this workbench closes the loop on the foot position "
        "the FMU outputs, q̇ = J<sub>v</sub><sup>+</sup> (ẋ<sub>d</sub> + K (x<sub>d</sub> − x)), with damped "
        "least squares near singular configurations (damping scheduled on the smallest singular value of "
        "J<sub>v</sub>: exact away from them, bounded near them), the servos' speed limit enforced by scaling the "
        "whole command, and joint angle limits that are never crossed.")]
    lengths_fmu, _ = leg_fmu.fmu_defaults(d.fmu)
    if not np.allclose(d.lengths, lengths_fmu, rtol=0, atol=1e-12):
        # The dynamic FMU takes any link lengths; its bodies follow them by its documented rule.
        out.append(p(
            f"Lengths: the report's L1, L2, L3 = {mm} mm are set in both FMUs (their defaults are "
            f"{', '.join(f'{1e3 * x:g}' for x in lengths_fmu)} mm). The dynamic leg's link bodies follow the "
            "lengths (tubes scale with their link, servos keep their mass), so the plant below is the leg at "
            "these lengths."))

    out.append(p(
        f"<b>Gain design.</b> The plant is <code>{d.fmu}</code> linearised around its initial configuration "
        "through its Model Exchange interface (central finite differences; the servo integrators trimmed to hold "
        "the leg against gravity), sampled with a zero-order hold at the communication step h = "
        f"{1e3 * step:g} ms; a command written at t<sub>k</sub> first shows in the outputs at t<sub>k+1</sub> (the "
        "one-step delay of co-simulation). Spec: crossover "
        f"{d.spec['crossover_hz']:g} Hz, phase margin ≥ {d.spec['phase_margin_deg']:g}°, gain margin ≥ "
        f"{d.spec['gain_margin_db']:g} dB. Result: K = {d.gain:.2f} s<sup>−1</sup> "
        + (f"(the controller's default K = {DEFAULT_GAIN:g} s<sup>−1</sup>, used in the runs below, is this value "
           "rounded)." if rounded else
           f"(the controller's default K = {DEFAULT_GAIN:g} s<sup>−1</sup>, used in the runs below, was designed "
           "for the FMU's default lengths and differs from this design by more than 1 %).")))
    rows = [[f"{'xyz'[i]}", f"{d.crossover_hz[i]:.3f}", f"{d.phase_margin_deg[i]:.1f}",
             "∞" if not np.isfinite(d.gain_margin_db[i]) else f"{d.gain_margin_db[i]:.1f}"] for i in range(3)]
    out.append(table(["foot axis", "crossover [Hz]", "phase margin [°]", "gain margin [dB]"], rows))
    if d.servo:
        out.append(table(["joint servo", "speed-loop crossover [Hz]", "phase margin [°]", "bandwidth [Hz]"],
                         [[s["joint"], f"{s['crossover_hz']:.1f}", f"{s['phase_margin_deg']:.1f}",
                           f"{s['bandwidth_hz']:.1f}"] for s in d.servo]))
    out.append(figure(drawn_png(gain.bode_figure, d), f"<b>Figure {figure_number}.1</b>: Bode plot of the sampled "
                      f"loop K L(e<sup>jωh</sup>), K = {d.gain:.2f} s<sup>−1</sup>, broken at the foot-position "
                      "error, per foot axis (x solid, y dashed, z dotted, in the base frame; x and y nearly coincide); "
                      "the 0 dB and −180° lines are black, the crossovers grey dotted. Computed from the " + made_by,
                      f"fig-{figure_number}-bode"))
    out.append(figure(drawn_png(gain.step_figure, d, c),
                      f"<b>Figure {figure_number}.2</b>: step of the foot target by {1e3 * c['amplitude_m']:g} mm "
                      "along x: the linear sampled loop's "
                      f"prediction against the co-simulated FMU. Rise time (10–90 %) {1e3 * pred['rise_time_s']:.1f} "
                      f"ms predicted, {1e3 * sim['rise_time_s']:.1f} ms co-simulated; overshoot "
                      f"{pred['overshoot_percent']:.2f} % and {sim['overshoot_percent']:.2f} %. Run: scenario "
                      f"<b>target step</b>, controller closed (K = {d.gain:.2f} s<sup>−1</sup>), servos trimmed to "
                      "hold the leg, " + made_by,
                      f"fig-{figure_number}-step"))

    dr = runs["drift"]
    drift = {k: float(np.linalg.norm(r.foot[-1] - r.foot[0])) for k, r in dr.items()}
    st = runs["stretch"]
    closed = st["closed"].summary()
    out.append(p(
        f"<b>Drift and singular configurations.</b> Over {runs['cycles']} step cycles on the kinematic leg "
        f"(<code>{esc(ideal_fmu)}</code> SHA-256 <code>{file_sha256(ideal_fmu)}</code>, h = {1e3 * step:g} ms, "
        f"L1, L2, L3 = {mm} mm), and along a path straight down until the leg is stretched (θ<sub>3</sub> = 0) "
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
