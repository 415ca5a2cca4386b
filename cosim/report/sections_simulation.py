"""Sections 6-8 of the report: the Modelica model, the controller loop, and the co-simulated foot path."""

from __future__ import annotations

import os

import numpy as np

from cosim.figures import report as figures
from cosim.leg import kinematics
from cosim.report import mathml as mm
from cosim.report import modelica_structure
from cosim.report.html import esc, figure, p, table

MODELICA_DIR = os.path.join(os.path.dirname(__file__), "..", "..", "modelica", "HexapodLeg")


def run_caption(res):
    """Which run produced a figure: scenario, step, lengths, FMU file and its SHA-256."""
    m = res.meta
    return (f"Run: scenario <b>{esc(m['scenario'])}</b>, controller {esc(m['controller'])}, communication step "
            f"{1e3 * m['step']:g} ms, {len(res.time) - 1} steps, L1, L2, L3 = "
            f"{', '.join(f'{1e3 * x:g}' for x in m['lengths_m'])} mm, FMU <code>{esc(m['fmu'])}</code> "
            f"SHA-256 <code>{esc(m['fmu_sha256'])}</code>.")


def model(a, stroke, model_path=None):
    """Section 6: the Modelica structure (classes, components, frame chain) and a drawing of the leg at q0."""
    pkg = os.path.normpath(MODELICA_DIR)
    model_path = model_path or os.path.join(pkg, "Leg.mo")
    classes = modelica_structure.read_package(pkg)
    comps, joins = modelica_structure.read_model(model_path)
    out = [p("The study's Simscape model is rebuilt as the Modelica package <code>HexapodLeg</code> "
             "(<code>modelica/HexapodLeg/</code>), compiled by rumoca into the FMI 3.0 FMU driven in sections 7–8. "
             "Its classes (from <code>package.order</code> and their description strings):"),
           table(["class", "kind", "description"], [[f"<code>{esc(c.name)}</code>", esc(c.kind), esc(c.description)]
                                                    for c in classes], left_columns=(0, 1, 2)),
           p(f"The simulated model <code>HexapodLeg.{esc(os.path.splitext(os.path.basename(model_path))[0])}</code>: "
             "frames joined in a chain, one revolute joint (Rot<sub>z</sub>(θ<sub>i</sub>)) and one link "
             "(Trans<sub>x</sub>(a<sub>i</sub>) Rot<sub>x</sub>(α<sub>i</sub>)) per DH row, as in the table of "
             "section 1. Components:"),
           table(["component", "class", "modifiers", "description"],
                 [[f"<code>{esc(c.name)}</code>", esc(c.cls), f"<code>{esc(c.modifiers)}</code>", esc(c.description)]
                  for c in comps], left_columns=(0, 1, 2, 3))]
    if joins:
        out.append(p("Frame chain (equations <code>r_0</code> and <code>R</code> of one frame set equal to the next): "
                     + " → ".join(f"<code>{esc(x)}</code>" for x in [joins[0][0]] + [j[1] for j in joins])
                     + "; <code>link3.frame_b</code> is the foot frame 3."))
    frames = kinematics.frame_transforms(a.q0, a.leg)
    check = ""
    if stroke is not None:
        sim = np.array([stroke.knee[0], stroke.ankle[0], stroke.foot[0]])
        ref = np.array([T[:3, 3] for T in frames[1:]])
        check = (f" The FMU's knee, ankle and foot outputs at t = 0 of the stroke run agree with these frame "
                 f"origins to {np.abs(sim - ref).max():.1e} m.")
    png = figures.leg_drawing(a.q0, a.leg)
    out.append(figure(png, (
        f"<b>Figure 6</b>: the leg in its initial configuration q0 = "
        f"({', '.join(f'{x:g}' for x in np.rad2deg(a.q0))})°, L1, L2, L3 = "
        f"{', '.join(f'{1e3 * x:g}' for x in a.lengths)} mm, with the DH frames 0–3 as triads (x red, y green, "
        "z blue); computed by <code>cosim.leg.kinematics.frame_transforms</code> from the DH table "
        "(the study's Figures 1, 3 and 4)." + check), "fig-leg-initial"))
    return "".join(out)


def controller(a, step, fmu_name):
    """Section 7: the co-simulation loop as a diagram, and the equations it solves."""
    L1, L2, L3 = a.lengths
    eq = [
        mm.equation(mm.sub_sup("t", "k"), "=", "k", "·", "h", ",", "k", "=", "<mn>0</mn>", ",", "…", ",", "N"),
        mm.equation(mm.sub_sup("ẋ", "d,k"), "=",
                    "<mfrac><mrow><msub><mi>x</mi><mi>d</mi></msub><mo>(</mo><msub><mi>t</mi><mrow><mi>k</mi>"
                    "<mo>+</mo><mn>1</mn></mrow></msub><mo>)</mo><mo>−</mo><msub><mi>x</mi><mi>d</mi></msub>"
                    "<mo>(</mo><msub><mi>t</mi><mi>k</mi></msub><mo>)</mo></mrow><mi>h</mi></mfrac>"),
        mm.equation(mm.sub_sup("J", "v"), "(", mm.sub_sup("q", "k"), ")", mm.sub_sup("q̇", "k"), "=",
                    mm.sub_sup("ẋ", "d,k"), ",", mm.sub_sup("J", "v"), "=", mm.matrix(a.derivation.Jv)),
        mm.equation(mm.sub_sup("q", "k+1"), "=", mm.sub_sup("q", "k"), "+", "h", mm.sub_sup("q̇", "k"),
                    ",", mm.sub_sup("x", "k+1"), "=", "f", "(", mm.sub_sup("q", "k+1"), ")"),
    ]
    out = [p("The study's Simulink loop (its Figures 5–7: a MATLAB function computing inv(J)·dX from the sensed "
             "joint angles) becomes a fixed-step co-simulation: the Python master calls the controller and the "
             "FMU once per communication step. The report runs the study's open-loop controller "
             "(<code>cosim.control.InverseJacobianController</code>, <code>controller=\"open\"</code>); the "
             "project's default closed-loop controller is not what the study did."),
           figure(figures.loop_diagram(step, fmu_name), (
               f"<b>Figure 7</b>: one communication step (h = {1e3 * step:g} ms, FMU <code>{esc(fmu_name)}</code>). "
               "Signals with units; the master holds the FMU inputs constant over each step."), "fig-loop"),
           p("Equations, per step k (SI units; q in rad, x in m):"), *eq,
           p("1. communication points are computed as k·h, never accumulated; 2. the desired velocity over a step "
             "is the chord of the desired path, so a held command lands on the next desired point to first "
             "order; 3. the controller solves J<sub>v</sub> q̇ = ẋ<sub>d</sub> by LU factorisation "
             "(<code>numpy.linalg.solve</code>, not inv(J)); 4. the FMU's joints integrate the held speeds "
             "(θ̇<sub>i</sub> = q̇<sub>cmd,i</sub>) exactly, and its outputs give the foot by forward "
             "kinematics f(q) = t<sub>3</sub>."),
           p(f"Singularity guard: the controller stops with an error if |det J<sub>v</sub>| / (L2 L3 (L1+L2+L3)) "
             f"&lt; 10⁻³, i.e. |det J<sub>v</sub>| &lt; {1e9 * 1e-3 * L2 * L3 * (L1 + L2 + L3):.1f} mm³ for these "
             "lengths, or if det J<sub>v</sub> changes sign between two steps (the path crossed a singular "
             "family of section 4).")]
    return "".join(out)


def foot_path(runs):
    """Section 8: each co-simulation run: foot path, error, joints, |det J_v| (the study's Figure 8)."""
    out = [p("Co-simulation of the FMU with the controller of section 7 (<code>cosim.engine.master.simulate</code>), "
             "run when the report is made, with the report's link lengths.")]
    rows = []
    for res in runs:
        s = res.summary()
        rows.append([esc(s["scenario"]), f"{s['steps']}", f"{1e3 * s['step_s']:g}", f"{1e3 * s['max_error_m']:.4f}",
                     f"{1e3 * s['final_error_m']:.4f}", f"{1e9 * s['min_abs_det_Jv_m3']:.0f}",
                     f"{np.rad2deg(s['max_abs_qdot_rad_s']):.2f}"])
    out.append(table(["scenario", "steps", "h [ms]", "max error [mm]", "final error [mm]", "min |det J_v| [mm³]",
                      "max |q̇| [°/s]"], rows))
    n = 0
    for res in runs:
        m = res.meta
        what = ("the study's strictly forward stroke along +x0" if m["scenario"] == "stroke" else
                "a closed step: straight stance stroke along −x0, then a swing arc back" if m["scenario"] == "step"
                else f"scenario {m['scenario']}")
        out.append(f"<h3>Scenario {esc(m['scenario'])}: {esc(what)}</h3>")
        n += 1
        out.append(figure(figures.foot_path(res), (
            f"<b>Figure 8.{n}</b> (study's Figure 8): desired (dashed) vs simulated (FMU) foot path in the base "
            "frame, mm: 3D, top and side views. " + run_caption(res)), f"fig-foot-path-{m['scenario']}"))
        n += 1
        out.append(figure(figures.time_histories(res), (
            f"<b>Figure 8.{n}</b>: tracking error |x − x<sub>d</sub>| over time (µm), joint angles read from the FMU "
            "(°), joint speed commands (°/s) and |det J<sub>v</sub>| along the path (mm³). " + run_caption(res)),
            f"fig-time-{m['scenario']}"))
    return "".join(out)
