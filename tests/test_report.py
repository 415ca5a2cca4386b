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
FIGURES = FIGURES + HEXAPOD_FIGURES
#: The section (1-based) each of FIGURES is in.
FIGURE_SECTIONS = [4, 6, 7, 8, 8, 8, 8, 9, 9, 10, 10] + [11] * len(HEXAPOD_FIGURES)


@pytest.fixture(scope="module")
def reports(leg_fmu, tmp_path_factory):
    """Two reports: the default lengths and L2 = 0.12 m; each made by the command line."""
    out = {}
    for name, extra in (("default", []), ("L2", ["--lengths", 0.05, 0.12, 0.10])):
        d = tmp_path_factory.mktemp(name)
        t0 = time.perf_counter()
        proc = run_cli("report", "--fmu", leg_fmu, "--dynamic-fmu", DYN_FMU, "--out", d, *extra)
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
    for d, html, _pdf in reports.values():
        assert sorted(p.name for p in d.iterdir()) == ["report.html", "report.pdf"]
        heads = re.findall(r"<h2>(\d+)\. ([^<]+)</h2>", html)
        assert [int(n) for n, _ in heads] == list(range(1, 12)) and len(SECTIONS) == 11
        assert [h for _, h in heads] == list(SECTIONS)
        pos = [html.index(f'id="{f}"') for f in FIGURES]
        assert pos == sorted(pos)
        sections_of = [html[: p].count("<h2>") for p in pos]
        assert sections_of == FIGURE_SECTIONS


def test_pdf_opens_and_holds_every_figure(reports):
    for _, html, pdf in reports.values():
        assert pdf.startswith(b"%PDF-") and pdf.rstrip().endswith(b"%%EOF")
        n_images = len(re.findall(rb"/Subtype\s*/Image", pdf))
        n_pages = len(re.findall(rb"/Type\s*/Page\b", pdf))
        assert n_images == len(FIGURES) == html.count("<img ")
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
        assert list(captions) == list(FIGURES)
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
    for fig in FIGURES:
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
    assert line and "--lengths 0.05 0.12 0.10" in line[0] and "--out reports" in line[0]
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
