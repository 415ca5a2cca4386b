"""`make report` as a user runs it: both files, figures in the PDF, no network references in
the HTML, and numbers that follow the link lengths (L2 = 0.12 m against the default), in the
study's eight sections and in sections 9 (ideal vs dynamic leg) and 10 (controller design)."""

import base64
import re
import subprocess
import time

import numpy as np
import pytest

from conftest import DYN_FMU, ROOT, run_cli
from cosim.design import gain as design
from cosim.engine.results import file_sha256
from cosim.fmi.leg_fmu import leg_from_fmu
from cosim.leg import kinematics as kin
from cosim.leg.description import STUDY_LEG, Leg
from cosim.report import SECTIONS, sections_dynamics

pytestmark = pytest.mark.fmu  # runs the built FMUs (through the command line or by path)

FIGURES = ("fig-singularity-map", "fig-leg-initial", "fig-loop", "fig-foot-path-stroke", "fig-time-stroke",
           "fig-foot-path-step", "fig-time-step", "fig-dynamic-1", "fig-dynamic-2", "fig-10-bode", "fig-10-step")
#: Section 11's figures (the hexapod, issues 11 and 12): the robot file's robot with the report's link lengths.
HEXAPOD_FIGURES = (("fig-11-layout",) + tuple(f"fig-11-gait-{g}" for g in ("tripod", "ripple", "amble", "wave"))
                   + tuple(f"fig-11-footprints-{g}" for g in ("tripod", "ripple", "amble", "wave"))
                   + ("fig-11-margins", "fig-11-torques", "fig-11-forces"))
#: Section 12's (the dynamic robot against the quasi-static model, issue 19); the L2 report runs no searches,
#: so it has no slope figure.
ROBOT_FIGURES = ("fig-12-swap", "fig-12-slopes")
FIGURES = FIGURES + HEXAPOD_FIGURES + ROBOT_FIGURES
#: The section (1-based) each of FIGURES is in.
FIGURE_SECTIONS = [4, 6, 7, 8, 8, 8, 8, 9, 9, 10, 10] + [11] * len(HEXAPOD_FIGURES) + [12] * len(ROBOT_FIGURES)
#: What section 12 runs in each report (the full sets are `make report`'s; these keep the fixture within a minute).
ROBOT_ARGS = {"default": ["--payload-gaits", "tripod", "--slopes", 10, "--slope-directions", "up"],
              "L2": ["--searches", "off"]}


def figures(name):
    """The figures of report ``name``, in order."""
    return FIGURES if name == "default" else tuple(f for f in FIGURES if f != "fig-12-slopes")


@pytest.fixture(scope="module")
def reports(leg_fmu, tmp_path_factory):
    """Two reports: the default lengths and L2 = 0.12 m; each made by the command line."""
    out = {}
    for name, extra in (("default", []), ("L2", ["--lengths", 0.05, 0.12, 0.10])):
        d = tmp_path_factory.mktemp(name)
        t0 = time.perf_counter()
        proc = run_cli("report", "--fmu", leg_fmu, "--dynamic-fmu", DYN_FMU, "--out", d, *extra, *ROBOT_ARGS[name])
        print(f"report ({name}) made in {time.perf_counter() - t0:.1f} s")  # benchmarks print, never fail
        assert proc.returncode == 0, proc.stderr
        out[name] = (d, (d / "report.html").read_text(encoding="utf-8"), (d / "report.pdf").read_bytes())
    return out


def jacobian_column(html):
    """The computed column of the 'beside the study' table: {(row, col): value in mm/rad or 1}."""
    names = ("ẋ", "ẏ", "ż", "ω_x", "ω_y", "ω_z")
    found = {}
    for m in re.finditer(r'<td class="l">(ẋ|ẏ|ż|ω_x|ω_y|ω_z) / q̇(\d)</td><td class="">(-?[\d.]+)</td>', html):
        found[(names.index(m.group(1)), int(m.group(2)) - 1)] = float(m.group(3))
    return found


def images(html):
    return dict(re.findall(r'<figure id="([\w-]+)" class="fig"><img alt="[\w-]+" src="data:image/png;base64,([^"]+)"',
                           html))


def test_both_files_with_every_section_in_order(reports):
    for name, (d, html, _pdf) in reports.items():
        assert sorted(p.name for p in d.iterdir()) == [".cosim-outputs.json", "report.html", "report.pdf"]
        heads = re.findall(r"<h2>(\d+)\. ([^<]+)</h2>", html)
        assert [int(n) for n, _ in heads] == list(range(1, 13)) and len(SECTIONS) == 12
        assert [h for _, h in heads] == list(SECTIONS)
        pos = [html.index(f'id="{f}"') for f in figures(name)]
        assert pos == sorted(pos)
        sections_of = [html[: p].count("<h2>") for p in pos]
        assert sections_of == [s for f, s in zip(FIGURES, FIGURE_SECTIONS) if f in figures(name)]


def test_pdf_opens_and_holds_every_figure(reports):
    for name, (_, html, pdf) in reports.items():
        assert pdf.startswith(b"%PDF-") and pdf.rstrip().endswith(b"%%EOF")
        n_images = len(re.findall(rb"/Subtype\s*/Image", pdf))
        n_pages = len(re.findall(rb"/Type\s*/Page\b", pdf))
        assert n_images == len(figures(name)) == html.count("<img ")
        assert n_pages >= 10


def test_html_is_self_contained(reports):
    for _, html, _ in reports.values():
        assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", html, re.I)
        assert "<link" not in html and "@import" not in html
        # Scripts only inline: section 11's 3D viewer (three.js and its data, cosim.figures.viewer), once.
        assert not re.search(r"<script[^>]*\ssrc\s*=", html, re.I)
        assert html.count("var THREE = ") == 1 and 'id="fig-11-viewer"' in html
        assert not re.search(r"url\(\s*['\"]?(https?:|//)", html)
        for data in images(html).values():
            assert base64.b64decode(data).startswith(b"\x89PNG")
        assert html.count("<math") > 20  # formulas as MathML


def test_captions_name_the_run(reports, leg_fmu):
    sha, dyn_sha = file_sha256(leg_fmu), file_sha256(DYN_FMU)
    for name, mm in (("default", "50, 100, 100"), ("L2", "50, 120, 100")):
        _, html, _ = reports[name]
        captions = dict(re.findall(r'<figure id="([\w-]+)" class="fig">.*?<figcaption>(.*?)</figcaption>', html, re.S))
        assert list(captions) == list(figures(name))
        run_captions = [c for c in captions.values() if "Run: scenario" in c]
        assert len(run_captions) == 7  # 4 in section 8, 2 in section 9, the target step in section 10
        for fig in ("fig-foot-path-stroke", "fig-time-stroke", "fig-foot-path-step", "fig-time-step"):
            c = captions[fig]
            assert sha in c and "communication step 1 ms" in c and "HexapodLeg.fmu" in c
        for i in (1, 2):  # both legs' runs, each with its FMU and hash
            c = captions[f"fig-dynamic-{i}"]
            assert c.count("Run: scenario") == 2 and c.count(f"L1, L2, L3 = {mm} mm") == 2
            assert sha in c and dyn_sha in c and "HexapodLeg.fmu" in c and "HexapodLegDynamic.fmu" in c
            assert f"<b>Figure 9.{i}</b>" in c and "communication step 1 ms" in c
        for i, fig in ((1, "fig-10-bode"), (2, "fig-10-step")):
            c = captions[fig]
            assert f"<b>Figure 10.{i}</b>" in c and dyn_sha in c and "HexapodLegDynamic.fmu" in c
            assert "communication step 1 ms" in c and f"L1, L2, L3 = {mm} mm" in c


def test_numbers_follow_the_lengths(reports):
    q0 = STUDY_LEG.q0
    for name, L in (("default", (0.05, 0.10, 0.10)), ("L2", (0.05, 0.12, 0.10))):
        _, html, _ = reports[name]
        table = jacobian_column(html)
        assert len(table) == 18
        J = kin.geometric_jacobian(q0, Leg(L))
        J[:3] *= 1e3
        for (i, j), v in table.items():
            assert v == pytest.approx(J[i, j], abs=5e-5), (name, i, j)
        assert f"L1, L2, L3 = {', '.join(f'{1e3 * x:g}' for x in L)} mm" in html
        # The rank-1 family's knee angle, arccos(-L1 / (L2 + L3)).
        assert f"θ2 = ±{np.rad2deg(np.arccos(-L[0] / (L[1] + L[2]))):.2f}°" in html
    a, b = reports["default"][1], reports["L2"][1]
    assert jacobian_column(a)[(0, 0)] != jacobian_column(b)[(0, 0)]
    # Only the study's lengths are compared entry by entry with its table.
    assert "truncated, not rounded (rounds to -64.28)" in a and "truncated, not rounded" not in b
    ia, ib = images(a), images(b)
    for fig in figures("L2"):
        if fig != "fig-loop" and fig not in HEXAPOD_FIGURES:  # the loop diagram does not depend on the lengths
            assert ia[fig] != ib[fig], fig
    # Only with other lengths than the FMUs' do sections 9 and 10 say how the bodies follow them.
    assert "link bodies follow the" not in a and b.count("link bodies follow the") == 2


def test_sections_9_and_10_follow_the_lengths(reports, leg_fmu):
    # Sections 9 and 10 recomputed here at L2 = 0.12 m, outside the report: their numbers must be in it.
    L = (0.05, 0.12, 0.10)
    _, html, _ = reports["L2"]
    leg = leg_from_fmu(leg_fmu, lengths=L)  # the report's leg: the FMU's with the lengths given
    pairs = sections_dynamics.comparison_runs(leg_fmu, str(DYN_FMU), leg)
    for name, ideal, dyn in pairs:
        assert dyn.meta["lengths_m"] == list(L) and ideal.meta["lengths_m"] == list(L)
        # The dynamic FMU took the lengths: its foot at t = 0 is the DH chain's at these lengths (independent).
        np.testing.assert_allclose(dyn.foot[0], kin.foot_position(dyn.meta["q0_rad"], leg), atol=1e-12)
        for r in (ideal, dyn):
            assert f"<td class=\"\">{1e3 * r.error.max():.4f}</td>" in html, name
    _, html_default, _ = reports["default"]
    default_pairs = sections_dynamics.comparison_runs(leg_fmu, str(DYN_FMU))
    assert f"{1e3 * default_pairs[0][2].error.max():.4f}" in html_default
    assert default_pairs[0][2].error.max() != pairs[0][2].error.max()
    d = design.design_gain(str(DYN_FMU), step=1e-3, leg=leg)
    assert d.lengths == L
    assert f"K = {d.gain:.2f} s<sup>−1</sup>" in html
    for i in range(3):
        assert f"<td class=\"\">{d.phase_margin_deg[i]:.1f}</td>" in html


def test_make_report_passes_the_lengths_through():
    proc = subprocess.run(["make", "-n", "-W", "fmus/HexapodLeg.fmu", "report", "L2=0.12"], cwd=ROOT,
                          capture_output=True, text=True)
    line = [x for x in proc.stdout.splitlines() if "-m cosim report" in x]
    # The lengths not given are the study's (STUDY_L1, STUDY_L3 of fmus/fmus.mk, from cosim.leg.description).
    from cosim.leg.description import STUDY_LEG

    lengths = [float(x) for x in line[0].split("--lengths ")[1].split()[:3]] if line else []
    assert lengths == [STUDY_LEG.lengths[0], 0.12, STUDY_LEG.lengths[2]] and "--out reports" in line[0]
    assert "--dynamic-fmu fmus/HexapodLegDynamic.fmu" in line[0]
    proc = subprocess.run(["make", "-n", "report"], cwd=ROOT, capture_output=True, text=True)
    assert "--lengths" not in proc.stdout


def test_bad_lengths_and_missing_fmu_are_one_line_errors(tmp_path, leg_fmu):
    for args, fragment in ((["--fmu", leg_fmu, "--lengths", 0.05, -0.1, 0.1], "three positive"),
                           (["--fmu", tmp_path / "nope.fmu"], "FMU not found"),
                           (["--fmu", leg_fmu, "--dynamic-fmu", tmp_path / "nope.fmu"], "dynamic leg FMU not found")):
        out = tmp_path / "out"
        proc = run_cli("report", "--out", out, *args)
        assert proc.returncode == 2
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], proc.stderr
        assert not out.exists() or list(out.iterdir()) == []


def test_section_11_numbers_are_those_of_walks_run_here(reports, leg_fmu):
    # The hexapod's walks rerun outside the report (same robot, gaits and commands): their numbers must be in it.
    from cosim.hexapod.gait import GAITS
    from cosim.hexapod.robot import load_robot
    from cosim.hexapod.walk import walk
    from cosim.report.sections_hexapod import COMMAND

    robot = load_robot()
    _, html, _ = reports["default"]
    section = html[html.index('<section id="s11">'):]
    for name in ("tripod", "wave"):
        s = walk(robot, GAITS[name], COMMAND, leg_fmu).summary()
        row = (f'<td class="l">{name}</td><td class="">{s["duty_factor"]:.3f}</td><td class="">'
               f'{s["cycle_time_s"]:.3f}</td><td class="">{1e3 * s["distance_m"]:.1f}</td><td class="">'
               f'{s["min_stability_margin_mm"]:.2f}</td><td class="">{1e3 * s["max_stance_slip_mm"]:.4f}</td>')
        assert row in section, name
    dyn = walk(robot, GAITS["tripod"], COMMAND, str(DYN_FMU)).summary()
    w = dyn["weakest_joint"]
    assert f"at {w['peak_torque_Nm']:.3f} N·m, {100 * w['peak_share_of_stall']:.1f} % of its stall torque" in section
    assert f"largest foot force is {dyn['max_foot_force_N']:.2f} N" in section
    # With L2 = 0.12 m all six legs get the report's lengths: section 11 is that robot's walks.
    _, html_l2, _ = reports["L2"]
    section_l2 = html_l2[html_l2.index('<section id="s11">'):]
    assert "L1, L2, L3 = 50, 120, 100 mm" in section_l2
    dyn_l2 = walk(robot.with_leg_lengths((0.05, 0.12, 0.10)), GAITS["tripod"], COMMAND, str(DYN_FMU)).summary()
    w2 = dyn_l2["weakest_joint"]
    assert f"at {w2['peak_torque_Nm']:.3f} N·m, {100 * w2['peak_share_of_stall']:.1f} % of its stall torque" in section_l2
    assert w2["peak_torque_Nm"] != w["peak_torque_Nm"]


def _cells(html, table_id):
    """The body rows of the section's table ``table_id``: list of lists of cell texts."""
    block = re.search(rf'<div id="{table_id}">(.*?)</div>', html, re.S).group(1)
    body = block[block.index("<tbody>"):]
    return [[re.sub(r"<[^>]+>", "", c) for c in re.findall(r"<td[^>]*>(.*?)</td>", row)]
            for row in re.findall(r"<tr>(.*?)</tr>", body, re.S)]


def _steady(res):
    """Rows from the end of the first cycle to the end of the last whole one, by the walk's own times."""
    T, end = res.meta["cycle_time_s"], res.meta["walk_time_s"]
    return (res.time >= T - 1e-9) & (res.time <= np.floor(end / T + 1e-9) * T + 1e-9)


def _quasi_carries(res):
    """No saturation flag at any point, every peak below stall (the quasi-static rule, from the arrays)."""
    stall = res.meta["stall_torque_Nm"]
    return not any(res.outputs[i][f"sat_{j}"].any() or np.abs(res.outputs[i][f"tau_{j}"]).max() >= stall[j - 1]
                   for i in range(6) for j in (1, 2, 3))


def _dynamic_carries(res):
    """The stated dynamic rule, from the arrays: over the steady cycles no saturated run over 20 ms, the body
    within 10 mm and 10 deg of its plan; no stance slip over 5 mm."""
    rows = _steady(res)
    h = res.meta["step"]
    for i in range(6):
        for j in (1, 2, 3):
            run = 0
            for flag in res.outputs[i][f"sat_{j}"][rows] > 0.5:
                run = run + 1 if flag else 0
                if run * h > 0.02 + 1e-12:
                    return False
    sag = np.abs(res.body[rows, 2] - res.body_actual[rows, 2]).max()
    tilt = np.abs(res.body[rows][:, 3:5] - res.body_actual[rows][:, 3:5]).max()
    return sag <= 0.01 and tilt <= np.radians(10) and res.summary()["max_stance_slip_mm"] <= 5.0


def test_section_12_numbers_are_those_of_walks_run_here(reports):
    # Section 12 (issue 19): its tables against walks run here, outside the report.
    from cosim.jobs import runs, specs

    _, html, _ = reports["default"]
    quasi = runs.walk_run(specs.WalkSpec(fmu=str(DYN_FMU), cycles=3))
    dynamic = runs.walk_run(specs.WalkSpec(body="dynamic", cycles=3))
    peaks = _cells(html, "tab-12-peaks")
    assert len(peaks) == 18
    for k, (leg, joint, q, d, _) in enumerate(peaks):
        i, j = divmod(k, 3)
        assert leg == quasi.meta["leg_names"][i] and joint == ("hip", "knee", "ankle")[j]
        for value, res in ((q, quasi), (d, dynamic)):
            assert float(value) == pytest.approx(np.abs(res.outputs[i][f"tau_{j + 1}"][_steady(res)]).max(),
                                                 abs=5e-4), (leg, joint)
    # Sag and tilt: the dynamic walk's own arrays.
    body = dict((r[0], r[1]) for r in _cells(html, "tab-12-body"))
    sag = dynamic.body[:, 2] - dynamic.body_actual[:, 2]
    assert body["largest sag"] == f"{1e3 * sag.max():.2f} mm"
    assert body["largest pitch against the plan"] == (
        f"{np.degrees(np.abs(dynamic.body_actual[:, 4] - dynamic.body[:, 4]).max()):.3f}°")
    # The payloads: the mass in the table carries, 1 % more does not, by each model's rule (walked here).
    (gait, q_kg, _, d_kg, *_), = _cells(html, "tab-12-payload")
    assert gait == "tripod"
    for mass, spec, carries in ((float(q_kg), specs.WalkSpec(fmu=str(DYN_FMU), cycles=1), _quasi_carries),
                                (float(d_kg), specs.WalkSpec(body="dynamic", cycles=3), _dynamic_carries)):
        assert carries(runs.walk_run(spec.replace(body_mass=mass))), (spec.body, mass)
        assert not carries(runs.walk_run(spec.replace(body_mass=1.01 * mass))), (spec.body, mass)
    # Payload against slope: up 10 deg is --slope 0 -10.
    (direction, angle, slope, s_kg, *_), = _cells(html, "tab-12-slopes")
    assert (direction, angle, slope) == ("up", "10", "0 -10")
    on_slope = specs.WalkSpec(body="dynamic", cycles=3, slope=(0.0, -np.radians(10)))
    assert _dynamic_carries(runs.walk_run(on_slope.replace(body_mass=float(s_kg))))
    assert not _dynamic_carries(runs.walk_run(on_slope.replace(body_mass=1.01 * float(s_kg))))
    # Without searches (--searches off) the section says so.
    assert "Not searched in this report" in reports["L2"][1] and 'id="tab-12-payload"' not in reports["L2"][1]
