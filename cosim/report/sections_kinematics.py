"""Sections 1-5 of the report: DOF and DH table, transforms, Jacobian, singularities, forward step.

Each function takes an :class:`cosim.report.analysis.Analysis` (and figures
where named) and returns the section's HTML body; every number is formatted
from it.
"""

from __future__ import annotations

import numpy as np

from cosim import tables
from cosim.figures import report as figures
from cosim.leg import kinematics, study, symbolic
from cosim.report import analysis as an
from cosim.report import mathml as mm
from cosim.report.html import esc, figure, note, p, table
from cosim.units import mm_list, mm_T


def _deg(q):
    return ", ".join(f"{x:.0f}" if abs(x - round(x)) < 1e-9 else f"{x:.3f}" for x in np.rad2deg(q))


def _mm_J(J):
    J = np.array(J, dtype=float)
    J[:3] *= 1e3
    return J


def dof_and_dh(a):
    """Section 1: degrees of freedom and the DH table."""
    rows = []
    sym = a.derivation.table
    for i, (row, srow) in enumerate(zip(kinematics.dh_table(a.leg), sym)):
        rows.append([
            f"{i + 1} ({('hip', 'knee', 'ankle')[i]})",
            f'<math>{mm.inner(srow.a)}</math> = {1e3 * row.a:g} mm',
            f'<math>{mm.inner(srow.alpha)}</math> = {np.rad2deg(row.alpha):g}°',
            f'<math>{mm.inner(srow.d)}</math> = {1e3 * row.d:g} mm',
            f'<math>{mm.inner(srow.theta)}</math> (joint variable), initially {np.rad2deg(a.q0[i]):g}°',
        ])
    return (
        p("The leg's mission is to place its foot, a point contact, anywhere in a region below the body: "
          "the <b>desired controlled degrees of freedom of the foot are its 3 position coordinates</b> "
          "(x, y, z in the base frame 0), not its orientation. Three revolute joints provide them: "
          "the hip (θ1 about z0, vertical), the knee (θ2 about z1) and the ankle (θ3 about z2), "
          "the last two parallel and horizontal.")
        + note("The study answers “3: one for the hip, one for the knee, one for the ankle”: the count is "
               "right, but those are the <i>joints</i> (the actuated DOF of the leg); the controlled DOF of the "
               "foot are the three translations they produce, through the Jacobian of section 3.")
        + p("Body still and aligned with the ground frame; frames placed by the DH convention "
            "(study, Figure 1; drawn in section 6). The table below is <code>cosim.leg.kinematics.dh_table</code>, "
            "the one place that defines the geometry; the symbolic column is read from it by "
            "<code>cosim.leg.symbolic.symbolic_dh_table</code>.")
        + table(["link i", "a_i", "α_i", "d_i", "θ_i"], rows, left_columns=range(5))
        + p(f"Link lengths of this report: L1, L2, L3 = {mm_list(a.lengths)} mm"
            + ("" if a.same_geometry_as_study else
               f" (the study's are {', '.join(map(str, study.LENGTHS_MM))} mm)") + ".")
    )


def transforms(a):
    """Section 2: each homogeneous transform, symbolic and at the initial configuration."""
    d = a.derivation
    names = [("T", "1", "0"), ("T", "2", "1"), ("T", "3", "2")]
    factor_names = ("Rot", "Trans", "Trans", "Rot")
    factor_subs = ("z,θ{}", "z,d{}", "x,a{}", "x,α{}")
    out = [p("Each link transform is the product A_i = Rot<sub>z,θi</sub> Trans<sub>z,di</sub> "
             "Trans<sub>x,ai</sub> Rot<sub>x,αi</sub> of four elementary motions, multiplied out by sympy "
             "(<code>cosim.leg.symbolic.derive</code>). Notation: c<sub>i</sub> = cos θ<sub>i</sub>, "
             "s<sub>i</sub> = sin θ<sub>i</sub>, c<sub>23</sub> = cos(θ2+θ3), s<sub>23</sub> = sin(θ2+θ3). "
             f"Numeric values at the initial configuration q0 = ({_deg(a.q0)})° with translations in mm.")]
    for i in range(3):
        lhs = mm.sub_sup("T", names[i][1], names[i][2])
        factors = "".join(
            mm.sub_sup(factor_names[k], factor_subs[k].format(i + 1)) for k in range(4))
        prod = '<mspace width="0.35em"/>'.join(mm.matrix(F) for F in d.factors[i])
        out.append(f"<h3>T<sub>{i + 1}</sub><sup>{i}</sup></h3>")
        out.append(mm.equation(lhs, "=", factors, "=", prod, small=True))
        out.append(mm.equation("=", mm.matrix(d.links[i]), "=", mm.number_matrix(mm_T(a.links_q0[i]))))
    for i, label in ((2, "T<sub>2</sub><sup>0</sup> = T<sub>1</sub><sup>0</sup> T<sub>2</sub><sup>1</sup>"),
                     (3, "T<sub>3</sub><sup>0</sup> = T<sub>2</sub><sup>0</sup> T<sub>3</sub><sup>2</sup> "
                         "(foot: the direct kinematics)")):
        out.append(f"<h3>{label}</h3>")
        out.append(mm.equation(mm.sub_sup("T", str(i), "0"), "=", mm.matrix(d.frames[i])))
        out.append(mm.equation(mm.sub_sup("T", str(i), "0"), "(", "q0", ")", "=",
                               mm.number_matrix(mm_T(a.frames_q0[i]))))
    out.append(_study_check_table(a, ("T_2^0", "T_3^0")))
    return "".join(out)


def _study_check_table(a, which):
    rows, classes = [], {}
    for what, equal, remark in a.study_checks:
        if what in which:
            classes[(len(rows), 1)] = "ok" if equal else "bad"
            rows.append([esc(what), "yes" if equal else "NO", esc(remark)])
    return (p("Against the study's printed expressions (difference simplified by sympy):")
            + table(["expression", "equals the study's?", "remark"], rows, left_columns=(0, 1, 2),
                    cell_classes=classes))


def jacobian(a):
    """Section 3: z_i, t_i, J symbolic, and J at q0 beside the study's table."""
    d = a.derivation
    out = [p("Direct method, revolute joints: column i of J is "
             "[z<sub>i−1</sub> × (t<sub>3</sub> − t<sub>i−1</sub>); z<sub>i−1</sub>], where z<sub>i</sub> "
             "and t<sub>i</sub> are the third and fourth columns of T<sub>i</sub><sup>0</sup> (rows 1–3).")]
    for i in range(4):
        out.append(mm.equation(mm.sub_sup("z", str(i)), "=", mm.matrix(d.z[i]), ",",
                               mm.sub_sup("t", str(i)), "=", mm.matrix(d.t[i])))
    out.append(p("z1 = z2 = z3: the knee and ankle axes are parallel, normal to the leg's vertical plane."))
    out.append("<h3>Symbolic Jacobian (6×3)</h3>")
    out.append(mm.equation("J", "=", mm.matrix(d.J)))
    out.append(_study_check_table(a, ("z_1 = z_2 = z_3", "t_1, t_2, t_3", "J (6×3)")))
    out.append(f"<h3>At q0 = ({_deg(a.q0)})°</h3>")
    out.append(p("Linear rows in mm/rad (mm/s of foot speed per rad/s of joint speed), angular rows dimensionless; "
                 "<code>cosim.leg.kinematics.geometric_jacobian</code>:"))
    out.append(mm.equation("J", "(", "q0", ")", "=", mm.number_matrix(_mm_J(a.J_q0), "{:.3f}")))
    out.append(_beside_study(a))
    return "".join(out)


def _beside_study(a):
    Jmm = _mm_J(a.J_q0)
    rows, classes = [], {}
    checks = {(c.row, c.col): c for c in a.entry_checks}
    names = ("ẋ", "ẏ", "ż", "ω_x", "ω_y", "ω_z")
    for i in range(6):
        for j in range(3):
            c = checks.get((i, j))
            printed = study.J_AT_Q0[i][j]
            v = 0.0 if abs(Jmm[i, j]) < 5e-10 else Jmm[i, j]
            verdict = c.verdict if c else "lengths differ from the study's: not comparable"
            if c and not c.ok:
                classes[(len(rows), 3)] = "bad"
            rows.append([f"{names[i]} / q̇{j + 1}", f"{v:.4f}", f"{printed:g}", esc(verdict)])
    head = ("Beside the study's table (its linear rows in mm/rad):" if a.same_geometry_as_study else
            "Beside the study's table, which is for L = 50, 100, 100 mm (this report's lengths differ, so the "
            "values differ too):")
    out = p(head) + table(["entry", "computed", "study", "check"], rows, left_columns=(0, 3), cell_classes=classes)
    bad = [c for c in a.entry_checks if not c.ok]
    if bad:
        items = "; ".join(f"J<sub>{c.row + 1}{c.col + 1}</sub> = {c.computed:.3f} printed {c.printed:g}"
                          for c in bad)
        out += note(f"The study's table is right to within 0.01 mm/rad, but {len(bad)} entries are truncated "
                    f"rather than rounded: {items}.")
    return out


def singularities(a, joint_path=None):
    """Section 4: determinant, singular configurations, and the singularity map (study, Figure 2)."""
    d, s = a.derivation, a.singularities
    L1, L2, L3 = a.lengths
    out = [p("J is 6×3, so it has no determinant; the study's “det(J)” is the determinant of its 3×3 linear part "
             "J<sub>v</sub> (rows 1–3), the matrix the controller inverts. sympy's factorisation:"),
           mm.equation("det", mm.sub_sup("J", "v"), "=", mm.inner(d.det_Jv, short=False)),
           p("The study prints"),
           mm.equation("det", "J", "=", mm.inner(study.DET, short=False))]
    sign = {1: "which equals det J<sub>v</sub> exactly (same sign): use s2 c3² − s2 = −s2 s3² and "
               "c2 c3 − s2 s3 = c23 and its bracket becomes s3 (L1 + L2 c2 + L3 c23)",
            -1: "which is −det J<sub>v</sub>: the study's sign is opposite",
            0: "which is NOT ±det J<sub>v</sub>"}[a.det_sign_vs_study]
    out.append(p(f"{sign} (checked symbolically by sympy).") if a.det_sign_vs_study == 1 else note(sign + "."))
    out.append(p("Why: J<sub>v</sub>'s hip column is (L1 + L2 c2 + L3 c23) z1, normal to the leg's vertical plane; "
                 "the knee and ankle columns lie in that plane, where they form a 2×2 matrix of determinant "
                 "±L2 L3 s3, and the ankle column never vanishes (its length is L3). Hence"))
    out.append('<p style="text-align:center"><b>rank J<sub>v</sub> = 1 + [L1 + L2 c2 + L3 c23 ≠ 0] + '
               '[sin θ3 ≠ 0]</b>, independent of θ1,</p>')
    out.append(p("and for the 6×3 J the six 3×3 minors from rows (ω<sub>z</sub>, ω<sub>x</sub> or ω<sub>y</sub>, "
                 "one linear row) have squares summing to L2² &gt; 0, so <b>rank J = 3 at every configuration</b>. "
                 "Identities proved by sympy (each difference simplifies to 0):"))
    out.append(table(["identity", "holds"], [[esc(t), "yes"] for t, _ in s.identities], left_columns=(0,),
                     cell_classes={(i, 1): "ok" for i in range(len(s.identities))}))
    rows = []
    for f in a.families:
        if f.example_q is None:
            rows.append([esc(f.name), esc(f.condition), str(f.rank_Jv), "3", "none for these lengths", "–", "–"])
            continue
        q = np.array(f.example_q)
        Jv = kinematics.linear_jacobian(q, a.leg)
        J = kinematics.geometric_jacobian(q, a.leg)
        rows.append([esc(f.name), esc(f.condition), str(f.rank_Jv), "3", f"({_deg(q)})°",
                     f"{kinematics.matrix_rank(Jv, a.leg)} / {kinematics.matrix_rank(J, a.leg)}",
                     f"{1e9 * abs(np.linalg.det(Jv)):.1e}"])
    out.append("<h3>Singular families (θ1 free in each)</h3>")
    out.append(table(["family", "condition", "rank J_v", "rank J", "example q", "numeric rank J_v / J",
                      "|det J_v| [mm³]"], rows, left_columns=(0, 1, 4)))
    rank1 = [f for f in a.families if f.rank_Jv == 1 and f.example_q is not None]
    c = -L1 / (L2 + L3)
    out.append(note(
        f"The study claims “{esc(study.RANK_CLAIM)}”. For J (6×3) the rank is always 3, never 2. For J<sub>v</sub> "
        "the rank is 3 off the singular families, 2 on them, and it drops to <b>1</b> where two families meet"
        + (f": the leg stretched (θ3 = 0) with the foot on the hip axis, cos θ2 = −L1/(L2+L3) = {c:.4f}, "
           f"θ2 = ±{np.rad2deg(np.arccos(c)):.2f}°. There the hip column vanishes and the knee and ankle columns "
           "are parallel: the foot can only move along one direction. So “between 2 and 3” is wrong for J_v "
           "(it is between 1 and 3) and for J (it is always 3)." if rank1 else
           ": for these lengths no such meeting exists, so here the rank of J_v is between 2 and 3, "
           "and that of J is always 3.")))
    out.append(p("The foot reaches the hip axis only for θ2 with |L1 + L2 cos θ2| ≤ L3: "
                 + (", ".join(f"[{np.rad2deg(lo):.2f}°, {np.rad2deg(hi):.2f}°]"
                              for lo, hi in symbolic.hip_axis_theta2_intervals(a.leg)) or "never")
                 + " (mod 360°). On it, θ3 = ±arccos(−(L1 + L2 cos θ2)/L3) − θ2."))
    png = figures.singularity_map(a.leg, joint_path)
    out.append(figure(png, (
        "<b>Figure 2</b> (study's Figure 2, redone): singular configurations of J<sub>v</sub> over θ2, θ3 ∈ "
        f"[−360°, 360°], for L1, L2, L3 = {mm_list(a.lengths)} mm (any θ1). Curves solved analytically "
        "(<code>cosim.leg.symbolic.hip_axis_theta3</code>), not a scatter of near-zero grid points; the "
        "background is det J<sub>v</sub>/(L2 L3 (L1+L2+L3)) on a 361×361 grid, for orientation only"
        + ("; the green line is the simulated stroke of section 8 in joint space." if joint_path is not None
           else ".")), "fig-singularity-map"))
    return "".join(out)


def forward_step(a, stroke=None):
    """Section 5: the forward-step questions (study section 4 and the Simscape part's question 3).

    Parameters
    ----------
    a : Analysis
    stroke : cosim.engine.results.Results, optional
        The simulated stroke, for the joint motion along a finite straight step.
    """
    J = a.J_q0
    qdot, omega = an.forward_translation(J)
    out = [p(f"At q0 = ({_deg(a.q0)})° the computed Jacobian (section 3) says, column by column, what each joint "
             "gives the foot (linear in mm/s per rad/s, angular in rad/s per rad/s):")]
    Jmm = _mm_J(J)
    rows = []
    for j, name in enumerate(("hip q̇1", "knee q̇2", "ankle q̇3")):
        v = ["0" if abs(x) < 5e-10 else f"{x:.3f}" for x in Jmm[:3, j]]
        w = ["0" if abs(x) < 5e-12 else f"{x:.3f}" for x in Jmm[3:, j]]
        rows.append([name, *v, *w])
    out.append(table(["joint", "ẋ", "ẏ", "ż", "ω_x", "ω_y", "ω_z"], rows))
    rows, classes = [], {}
    for letter, text, holds, evidence in an.claims_at_q0(J):
        classes[(len(rows), 2)] = "ok" if holds else "bad"
        rows.append([f"({letter})", esc(text), "holds" if holds else "does NOT hold", esc(evidence)])
    out.append(p("The study's statements at this configuration, checked on the computed J:"))
    out.append(table(["", "study", "check", "evidence (linear entries in mm/rad)"], rows,
                     left_columns=(0, 1, 2, 3), cell_classes=classes))
    v = tables.STROKE.speed  # the study's stroke speed, m/s
    out.append("<h3>What a pure forward foot translation costs</h3>")
    out.append(p("Solving J<sub>v</sub>(q0) q̇ = (1, 0, 0) m/s gives the joint speeds of a purely forward foot "
                 "velocity; the angular rows of J then give the rotation that comes with it:"))
    out.append(table(["per 1 m/s forward", "q̇1 [rad/s]", "q̇2 [rad/s]", "q̇3 [rad/s]", "ω_x", "ω_y", "ω_z [rad/s]"],
                     [["joint speeds, foot rotation", *[f"{x:.4f}" if abs(x) > 1e-12 else "0" for x in qdot],
                       *[f"{x:.4f}" if abs(x) > 1e-12 else "0" for x in omega]],
                      [f"at {1e3 * v:g} mm/s", *[f"{v * x:.4f}" if abs(x) > 1e-12 else "0" for x in qdot],
                       *[f"{v * x:.4f}" if abs(x) > 1e-12 else "0" for x in omega]]]))
    only_hip = abs(qdot[1]) < 1e-9 and abs(qdot[2]) < 1e-9
    text = ("At q0 only the hip moves" if only_hip else "At q0 all three joints must move")
    out.append(p(f"{text}, at {np.rad2deg(abs(qdot[0]) * v):.2f}°/s for {1e3 * v:g} mm/s, and the foot turns "
                 f"about the vertical z0 at ω<sub>z</sub> = q̇1: a forward foot translation always comes with a yaw "
                 "of the foot, because the leg has 3 joints for 6 foot coordinates (rank J = 3 &lt; 6) and cannot "
                 "control the foot's orientation."))
    if stroke is not None:
        dq = np.rad2deg(stroke.q[-1] - stroke.q[0])
        peak = np.rad2deg(np.abs(stroke.qdot_cmd).max(axis=0))
        length = 1e3 * float(np.linalg.norm(stroke.foot_des[-1] - stroke.foot_des[0]))
        out.append(p(f"Instantaneous is not the whole story: along the simulated straight {length:.0f} mm stroke "
                     "(section 8) the foot's distance from the hip axis changes, so the knee and ankle must move "
                     "too: the joints turn by "
                     + ", ".join(f"Δθ{i + 1} = {dq[i]:+.2f}°" for i in range(3))
                     + " with peak speeds " + ", ".join(f"{peak[i]:.2f}" for i in range(3))
                     + f" °/s; the foot yaws by Δθ1 = {dq[0]:+.2f}° over the stroke; |det J<sub>v</sub>| goes from "
                     f"{1e9 * abs(stroke.det_Jv[0]):.0f} to {1e9 * abs(stroke.det_Jv[-1]):.0f} mm³."))
    out.append("<h3>Answers</h3>")
    out.append(p("<b>Can the leg make a strictly forward step (no other motion)?</b> For the foot's position, "
                 "yes: J<sub>v</sub> is invertible away from the singular families of section 4, so any small "
                 "foot velocity, in particular a purely forward one, has a unique joint velocity; along a finite "
                 "straight stroke all three joints move in coordination (section 8 tracks it to micrometres). "
                 "For the foot's orientation, no: it yaws with θ1. The stroke must also stay clear of the singular "
                 "families (foot on the hip axis, leg stretched or folded), which bound its length together "
                 "with the workspace."))
    out.append(p("<b>What does it imply for locomotion?</b> The foot must act as a point (or spherical) contact that "
                 "lets the foot turn about the vertical without slipping or transmitting a moment; then each stance "
                 "leg can push its foot straight backward relative to the body at the body's speed and the body "
                 "moves strictly forward, with every stance leg's J<sub>v</sub> solved at every instant. A leg "
                 "near a singular configuration (small |det J<sub>v</sub>|) needs large joint speeds for small "
                 "foot speeds and must be lifted and repositioned (the swing phase of the step scenario) before "
                 "it gets there."))
    out.append(note("The study concludes that “it is possible, because the linear and angular velocities only depend "
                    "on the variation of θ1 under this particular configuration”. Only at q0, and only for the forward "
                    "component: joint 1 also produces ω<sub>z</sub> (the foot's yaw), and the straight stroke needs "
                    "the knee and ankle as soon as the foot has moved. The answer is yes for the foot's position, "
                    "away from singularities, for the reasons above."))
    return "".join(out)
