"""``make report``: the study regenerated from what the project computes and simulates.

:func:`build` writes ``report.html`` (one self-contained file: figures as
data: URIs, formulas as MathML) and ``report.pdf`` (the same page printed by
headless Chromium), both atomically, with the study's eight sections and
four beyond it: the ideal against the dynamic leg (issue 4), the
closed-loop controller with its gain design (issue 5), the hexapod
walking and carrying its weight (issues 11 and 12, section 11), and the
dynamic robot against that quasi-static model (issue 19, section 12).
"""

from __future__ import annotations

import datetime
import os
import time

from cosim import tables
from cosim.engine.results import atomic_outputs, file_sha256
from cosim.fmi import leg_fmu
from cosim.report import (
    analysis,
    html,
    pdf,
    sections_controller,
    sections_dynamic_robot,
    sections_dynamics,
    sections_hexapod,
    sections_kinematics,
    sections_simulation,
)

#: Section titles, in the study's order.
SECTIONS = (
    "Degrees of freedom and the DH table",
    "Homogeneous transforms",
    "The Jacobian by the direct method",
    "Determinant, singular configurations and the singularity map",
    "A strictly forward step?",
    "The simulation model",
    "The controller and the co-simulation loop",
    "The foot path, co-simulated",
    # Beyond the study: the physics of the leg (issue 4) and the controller a real leg would run (issue 5).
    "The ideal and the dynamic leg",
    "The closed-loop controller and its gain design",
    # The whole robot (issues 11 and 12): six legs walking, and the weight on them.
    "The hexapod: gaits, stability and loads",
    # The robot by its own physics (issue 19): free body, foot contact, against section 11's quasi-static loads.
    "Dynamic vs quasi-static",
)

#: The dynamic leg FMU (issue 4, ``make fmu``) of sections 9 and 10.
DYNAMIC_FMU = tables.fmu("HexapodLegDynamic").path

#: The study's open-loop inverse-Jacobian controller (cosim.control.InverseJacobianController).
CONTROLLER = "open"


def simulate_runs(fmu, leg, step=tables.STEP):
    """The report's two co-simulation runs, ``python -m cosim simulate``'s stroke and step scenarios.

    Each at the command's defaults (:class:`cosim.jobs.specs.SimulateSpec`:
    the study's 40 mm stroke at 20 mm/s), with the study's controller
    (open-loop J_v^-1 xdot_d), which sections 7 and 8 describe.

    Returns
    -------
    list of cosim.engine.results.Results
    """
    from cosim.jobs import runs, specs

    spec = specs.SimulateSpec(fmu=fmu, step=step, lengths=leg.lengths, q0=leg.q0, controller=CONTROLLER,
                              engine="python")
    return [runs.simulate_run(spec.replace(scenario=name)) for name in ("stroke", "step")]


def render(fmu, leg=None, step=tables.STEP, dynamic_fmu=DYNAMIC_FMU, quiet=False, spec=None):
    """The report's HTML text.

    Parameters
    ----------
    fmu : str
        The leg FMU (``make fmu``).
    leg : Leg, optional
        The leg: its link lengths (m) and initial angles (rad), set in both
        FMUs; default: the FMU's (:func:`cosim.fmi.leg_fmu.leg_from_fmu`).
    step : float
        Communication step of the runs, s.
    dynamic_fmu : str
        The dynamic leg FMU (``make fmu``) of sections 9 and 10.
    quiet : bool
        No progress bar (there is one over the sections on a terminal, :mod:`cosim.jobs.progress`).
    spec : ReportSpec, optional
        What section 12 runs (``robot_fmu``, ``searches``, ``payload_gaits``, ``slopes``,
        ``slope_directions``); default :class:`cosim.jobs.specs.ReportSpec`'s defaults, with ``dynamic_fmu``.
    """
    from cosim.jobs import progress, specs

    spec = specs.ReportSpec(dynamic_fmu=dynamic_fmu) if spec is None else spec

    leg = leg_fmu.leg_from_fmu(fmu) if leg is None else leg
    lengths = leg.lengths
    bar = progress.bar(total=len(SECTIONS) + 1, unit="section", desc="report", quiet=quiet)
    try:
        bar.set_postfix_str("analysis and the two runs")
        runs = simulate_runs(fmu, leg, step)
        a = analysis.analyse(leg)
        stroke = runs[0]
        bar.update(1)
        makers = [
            lambda: sections_kinematics.dof_and_dh(a),
            lambda: sections_kinematics.transforms(a),
            lambda: sections_kinematics.jacobian(a),
            lambda: sections_kinematics.singularities(a, joint_path=stroke.q),
            lambda: sections_kinematics.forward_step(a, stroke),
            lambda: sections_simulation.model(a, stroke),
            lambda: sections_simulation.controller(a, step, os.path.basename(fmu)),
            lambda: sections_simulation.foot_path(runs),
            lambda: sections_dynamics.ideal_vs_dynamic(
                sections_dynamics.comparison_runs(fmu, dynamic_fmu, leg, step), figure_number="9"),
            lambda: sections_controller.controller_section(fmu, dynamic_fmu, step, leg=leg, figure_number="10"),
            lambda: hexapod_section(fmu, dynamic_fmu, step, leg),
            lambda: dynamic_robot_section(spec.replace(dynamic_fmu=dynamic_fmu), step, leg),
        ]
        bodies = []
        for k, (title, make) in enumerate(zip(SECTIONS, makers)):
            bar.set_postfix_str(f"{k + 1}. {title}")
            bodies.append(make())
            bar.update(1)
    finally:
        bar.close()
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    subtitle = (f"Regenerated by <code>make report</code> ({html.esc(when)}) from the project's code and the FMU "
                f"<code>{html.esc(fmu)}</code> (SHA-256 <code>{stroke.meta['fmu_sha256']}</code>), and for sections "
                f"9–10 the dynamic leg <code>{html.esc(dynamic_fmu)}</code> "
                f"(SHA-256 <code>{file_sha256(dynamic_fmu)}</code>); "
                f"link lengths L1, L2, L3 = {', '.join(f'{1e3 * x:g}' for x in lengths)} mm. "
                "After: Y. S. Guevara Salamanca, “Robotics – Modeling of kinematics chains: modeling of a hexabot "
                "leg”, 2022. Where the study is wrong or imprecise, a highlighted note says so and why.")
    return html.page("Hexapod leg: kinematic analysis and co-simulation", subtitle, list(zip(SECTIONS, bodies)))


def hexapod_section(fmu, dynamic_fmu, step=tables.STEP, leg=None):
    """Section 11: the default robot's walks (run now) and the payloads ``make payload`` found.

    With a ``leg`` whose lengths are other than the robot file's, all six legs
    get them; the payloads of ``make payload`` (made at the robot file's
    lengths) are then not shown.
    """
    import numpy as np

    from cosim.hexapod.robot import load_robot

    robot = load_robot()
    payloads = sections_hexapod.read_payloads(dynamic_fmu)
    if leg is not None and not np.allclose(leg.lengths, robot.legs[0].leg.lengths, rtol=0, atol=1e-12):
        robot = robot.with_leg_lengths(leg.lengths)
        payloads = {name: None for name in payloads}
    kinematic, dynamic = sections_hexapod.hexapod_walks(fmu, dynamic_fmu, robot, step)
    return sections_hexapod.hexapod_section(kinematic, dynamic, robot, payloads,
                                            sections_hexapod.inertial_share(robot, step=step), figure_number="11")


def dynamic_robot_section(spec, step=tables.STEP, leg=None):
    """Section 12: the dynamic robot against the quasi-static model, everything run now (``spec``'s sets).

    With a ``leg`` whose lengths are other than the robot file's, all six legs get them, in the walks and
    in the searches.
    """
    import numpy as np

    from cosim.hexapod.robot import load_robot

    robot, lengths = load_robot(), None
    if leg is not None and not np.allclose(leg.lengths, robot.legs[0].leg.lengths, rtol=0, atol=1e-12):
        lengths = tuple(leg.lengths)
        robot = robot.with_leg_lengths(lengths)
    return sections_dynamic_robot.section(sections_dynamic_robot.robot_runs(spec, robot, step, lengths),
                                          figure_number="12")


def build(out_dir="reports", fmu=tables.fmu("HexapodLeg").path, leg=None, step=tables.STEP, make_pdf=True,
          dynamic_fmu=DYNAMIC_FMU, quiet=False, spec=None):
    """Write ``out_dir``/report.html and report.pdf; nothing is left half-written on failure.

    ``leg``, ``quiet`` and ``spec`` as :func:`render`.

    Returns
    -------
    paths : list of str
        The files written.
    seconds : float
        Wall time of the whole build.
    """
    t0 = time.perf_counter()
    text = render(fmu, leg, step, dynamic_fmu, quiet=quiet, spec=spec)
    names = ["report.html"] + (["report.pdf"] if make_pdf else [])
    with atomic_outputs(out_dir, run="report") as target:
        html_path = target("report.html")
        with open(html_path, "w", encoding="utf-8") as f:
            f.write(text)
        if make_pdf:
            pdf.html_to_pdf(html_path, target("report.pdf"))
    return [os.path.join(out_dir, n) for n in names], time.perf_counter() - t0
