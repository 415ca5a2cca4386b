"""The README and docs/: their size, pages and links, and every figure they quote from a run.

A figure in docs/ that comes from a run (drift, margins, torques, ...) is
read out of its sentence with a regular expression and compared with the
same figure recomputed here from the real FMU, at the precision the page
shows: a page that drifts from the code fails. Timings are not quoted in
docs/ at all (`make bench` prints and writes its own).
"""

import math
import re

import numpy as np
import pytest
from fmpy import read_model_description

from conftest import ROOT
from cosim.control import (
    DEFAULT_GAIN,
    DEFAULT_JOINT_LIMITS,
    DEFAULT_SPEED_LIMIT,
    InverseJacobianController,
    ResolvedRateController,
)
from cosim.design import gain as design
from cosim.engine import master
from cosim.leg import kinematics as kin
from cosim.leg import trajectory

DOCS = ROOT / "docs"
PAGES = ("README.md", "usage.md", "models.md", "controllers.md", "exchange.md", "verification.md",
         "performance.md", "conventions.md", "report.md")
NUMBER = r"([−-]?\d+(?:\.\d+)?)"  # a typographic minus too


def page_text(name):
    """The text of docs/NAME with every run of whitespace one space (sentences wrap across lines)."""
    return " ".join((DOCS / name).read_text(encoding="utf-8").split())


def shown(name, pattern):
    """The groups of the one match of ``pattern`` in docs/NAME, as strings (``{N}`` stands for a number)."""
    found = re.findall(pattern.replace("{N}", NUMBER), page_text(name))
    assert len(found) == 1, f"docs/{name}: expected one sentence matching {pattern!r}, found {len(found)}"
    return found[0] if isinstance(found[0], tuple) else (found[0],)


def assert_shown(text, value, what):
    """``value`` rounded to as many decimals as ``text`` shows is ``text`` (either minus sign)."""
    text = text.replace("−", "-")
    decimals = len(text.split(".")[1]) if "." in text else 0
    assert f"{value:.{decimals}f}" == text, f"{what}: the docs say {text}, the code gives {value:.{decimals + 3}f}"


# -- size, pages, links ------------------------------------------------------------------------

def test_readme_is_at_most_150_lines():
    n = len((ROOT / "README.md").read_text(encoding="utf-8").splitlines())
    assert n <= 150, f"README.md has {n} lines; move narrative to docs/"


@pytest.mark.parametrize("name", PAGES)
def test_every_docs_page_exists(name):
    path = DOCS / name
    assert path.is_file(), f"docs/{name} is missing"
    assert path.read_text(encoding="utf-8").startswith("# "), f"docs/{name} has no title"


def markdown_files():
    return [ROOT / "README.md"] + sorted(DOCS.glob("*.md"))


@pytest.mark.parametrize("path", markdown_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_points_to_a_file_in_the_repository(path):
    links = re.findall(r"\]\(([^)\s]+)\)", path.read_text(encoding="utf-8"))
    relative = [t for t in links if not re.match(r"[a-z]+:", t) and not t.startswith("#")]
    for target in relative:
        resolved = (path.parent / target.split("#")[0]).resolve()
        assert resolved.is_relative_to(ROOT), f"{path.name}: {target} leaves the repository"
        assert resolved.exists(), f"{path.name}: {target} does not exist"
        anchor = target.partition("#")[2]
        if anchor and resolved.suffix == ".md":
            assert anchor in anchors(resolved), f"{path.name}: {target}: no such heading"


def anchors(path):
    """GitHub's anchors of a markdown file's headings: lower case, punctuation dropped, spaces as hyphens."""
    headings = re.findall(r"^#+ (.+)$", path.read_text(encoding="utf-8"), re.M)
    return {re.sub(r"[^\w\- ]", "", h.strip().lower()).replace(" ", "-") for h in headings}


def test_links_are_checked_for_real():
    # The link test above could pass on a page whose links the regex never saw.
    assert "docs/usage.md" in re.findall(r"\]\(([^)\s]+)\)", (ROOT / "README.md").read_text(encoding="utf-8"))


def test_tests_named_in_verification_exist():
    text = (DOCS / "verification.md").read_text(encoding="utf-8")
    defined = {m for f in (ROOT / "tests").glob("test_*.py")
               for m in re.findall(r"^\s*def (test_\w+)", f.read_text(encoding="utf-8"), re.M)}
    named = set(re.findall(r"\b(test_\w+)\b(?!\.py)", text))
    assert len(named) > 50
    assert named <= defined, f"docs/verification.md names tests that do not exist: {sorted(named - defined)}"
    for f in set(re.findall(r"\b(test_\w+\.py)\b", text)):
        assert (ROOT / "tests" / f).is_file(), f"docs/verification.md names tests/{f}, which does not exist"


def test_readme_says_the_default_controller_is_the_closed_one():
    text = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    assert "default controller is a closed-loop resolved-rate one" in text and "`--controller open`" in text


# -- the controller's parameters (docs/controllers.md, docs/usage.md) ---------------------------

def test_controller_parameters():
    c = ResolvedRateController()
    (k,) = shown("controllers.md", r"with the default gain K = {N} s⁻¹")
    assert_shown(k, DEFAULT_GAIN, "default gain")
    np.testing.assert_array_equal(c.gain, DEFAULT_GAIN)
    s0, lmax = shown("controllers.md", r"for σ_min ≥ σ₀ = {N} mm/rad, rising to λ_max = {N} mm/rad")
    assert_shown(s0, 1e3 * c.sigma_0, "sigma_0")
    assert_shown(lmax, 1e3 * c.lambda_max, "lambda_max")
    # The largest joint speed per foot speed, max over sigma of sigma / (sigma^2 + lambda(sigma)^2),
    # on a grid of sigma (the undamped part, 1/sigma for sigma >= sigma_0, is at most 1/sigma_0).
    (bound,) = shown("controllers.md", r"the joint speed per foot speed stays at most {N} rad/m")
    sig = np.linspace(1e-6, c.sigma_0, 20001)
    worst = max(1.0 / c.sigma_0, max(s / (s * s + c.damping(s) ** 2) for s in sig))
    assert_shown(bound, worst, "joint speed per foot speed")
    (limit,) = shown("controllers.md", r"the servos' speed limit \({N} rad/s per joint")
    assert_shown(limit, DEFAULT_SPEED_LIMIT, "speed limit")
    np.testing.assert_array_equal(c.speed_limit, DEFAULT_SPEED_LIMIT)
    lims = shown("controllers.md", r"joint angle limits \(hip {N}\.\.{N}°, knee {N}\.\.{N}°, ankle {N}\.\.{N}°\)")
    got = np.rad2deg(np.array(DEFAULT_JOINT_LIMITS)).ravel()
    for text, value in zip(lims, got):
        assert_shown(text, value, "joint limit")
    # K h >= 2 makes the sampled loop unstable: the smallest such step at the default gain.
    (h_ms,) = shown("usage.md", r"unstable \(K h ≥ 2: a step of {N} ms or more at K = 25 s⁻¹\)")
    assert_shown(h_ms, 1e3 * 2 / DEFAULT_GAIN, "unstable step")
    (tol,) = shown("usage.md", r"\(L1\+L2\+L3\)\) < (\d+e-\d+), or det J_v changing sign")
    assert float(tol) == InverseJacobianController().singular_tol
    (steps,) = shown("usage.md", r"a run is at most {N} million steps")
    assert_shown(steps, master.MAX_STEPS / 1e6, "steps per run")


# -- open against closed on the kinematic FMU (docs/controllers.md) ----------------------------

@pytest.mark.fmu
@pytest.mark.slow
def test_drift_figures(leg_fmu):
    # 100 step cycles of 3 s at 1 ms: 300 000 steps per controller (about a minute for both).
    runs = {name: master.simulate(leg_fmu, lambda p: trajectory.step_cycle(p, cycles=100), step=1e-3,
                                  controller=name) for name in ("open", "closed")}
    drift_open, drift_closed = shown(
        "controllers.md",
        r"at h = 1 ms, the foot drifts by {N} mm with the open controller and by {N} mm with the closed one")
    assert_shown(drift_open, 1e3 * np.linalg.norm(runs["open"].foot[-1] - runs["open"].foot[0]), "open drift")
    assert_shown(drift_closed, 1e3 * np.linalg.norm(runs["closed"].foot[-1] - runs["closed"].foot[0]), "closed drift")
    err_open, err_closed = shown("controllers.md", r"the largest tracking error is {N} mm open and {N} mm closed")
    assert_shown(err_open, 1e3 * runs["open"].error.max(), "open largest error")
    assert_shown(err_closed, 1e3 * runs["closed"].error.max(), "closed largest error")


@pytest.mark.fmu
def test_stretched_path_figures(leg_fmu):
    from cosim.leg.trajectory import stretched_path

    def path(p0):
        return stretched_path(p0, kin.STUDY_Q0, kin.STUDY_LENGTHS)

    # The study's controller with its guard off, as the study ran it.
    open_run = master.simulate(leg_fmu, path, controller=InverseJacobianController(singular_tol=0.0))
    closed_run = master.simulate(leg_fmu, path)
    peak_open, peak_closed, damped = shown(
        "controllers.md", r"peaks at {N} rad/s, the closed one at {N} rad/s, with damping active for {N} s")
    assert_shown(peak_open, np.abs(open_run.qdot_cmd).max(), "open peak joint speed")
    assert_shown(peak_closed, np.abs(closed_run.qdot_cmd).max(), "closed peak joint speed")
    s = closed_run.summary()
    assert_shown(damped, s["damped_steps"] * 1e-3, "time with damping active")


# -- the gain design (docs/controllers.md) ------------------------------------------------------

def design_row(label):
    """The two cells (kinematic, dynamic) of the design table's row ``label``."""
    rows = [line for line in (DOCS / "controllers.md").read_text(encoding="utf-8").splitlines()
            if line.startswith(f"| {label} |")]
    assert len(rows) == 1, f"docs/controllers.md: one table row '{label}' expected, found {len(rows)}"
    cells = [c.strip() for c in rows[0].strip("|").split("|")]
    return [re.findall(r"\d+(?:\.\d+)?", c) for c in cells[1:3]]


@pytest.mark.fmu
def test_design_table(leg_fmu, dyn_fmu):
    designs = [design.design_gain(leg_fmu, step=1e-3), design.design_gain(dyn_fmu, step=1e-3)]
    gains = design_row("K (1/s)")
    pms = design_row("phase margin, x / y / z (deg)")
    gms = design_row("gain margin, x / y / z (dB)")
    rises = design_row("step along x, rise time 10–90 %, predicted / co-simulated (ms)")
    for d, k, pm, gm, rise in zip(designs, gains, pms, gms, rises):
        assert_shown(k[0], d.gain, f"K of {d.fmu}")
        assert len(pm) == len(gm) == 3
        for i in range(3):
            assert_shown(pm[i], d.phase_margin_deg[i], f"phase margin {i} of {d.fmu}")
            assert_shown(gm[i], d.gain_margin_db[i], f"gain margin {i} of {d.fmu}")
        c = design.compare_step(d, axis=0, amplitude=1e-3, duration=0.5)
        assert_shown(rise[0], 1e3 * c["predicted"]["rise_time_s"], f"predicted rise time of {d.fmu}")
        assert_shown(rise[1], 1e3 * c["cosimulated"]["rise_time_s"], f"co-simulated rise time of {d.fmu}")
        (pct,) = shown("controllers.md", r"Neither step overshoots by more than {N} % of the step")
        assert max(c["predicted"]["overshoot_percent"], c["cosimulated"]["overshoot_percent"]) < float(pct)
    f_lo, f_hi, pm_lo, pm_hi = shown("controllers.md",
                                     r"loops\) cross over at {N}–{N} Hz with {N}–{N}° of phase margin")
    servo = designs[1].servo
    assert len(servo) == 3
    assert_shown(f_lo, min(sv["crossover_hz"] for sv in servo), "lowest servo crossover")
    assert_shown(f_hi, max(sv["crossover_hz"] for sv in servo), "highest servo crossover")
    assert_shown(pm_lo, min(sv["phase_margin_deg"] for sv in servo), "lowest servo phase margin")
    assert_shown(pm_hi, max(sv["phase_margin_deg"] for sv in servo), "highest servo phase margin")
    # the default gain the table names beside the dynamic leg's design
    assert gains[1][1] == f"{DEFAULT_GAIN:g}"


# -- the one-step delay of a Jacobi engine (docs/exchange.md) ------------------------------------

@pytest.mark.fmu
def test_delay_figures(leg_fmu):
    from cosim.exchange.ecos import OneStepDelay

    def run(controller):
        return master.simulate(leg_fmu, lambda p0: trajectory.stroke(p0, 0.04, 0.02), step=1e-3,
                               controller=controller)

    plain = run(InverseJacobianController(kin.STUDY_LENGTHS))
    delayed = run(OneStepDelay(InverseJacobianController(kin.STUDY_LENGTHS)))
    e_plain, e_delayed, gap = shown(
        "exchange.md", r"the largest tracking error grows from {N} mm undelayed to {N} mm delayed, "
                       r"and the two foot paths differ by up to {N} mm")
    assert_shown(e_plain, 1e3 * plain.error.max(), "undelayed tracking error")
    assert_shown(e_delayed, 1e3 * delayed.error.max(), "delayed tracking error")
    assert_shown(gap, 1e3 * np.abs(delayed.foot - plain.foot).max(), "gap between the foot paths")


# -- the dynamic leg (docs/models.md) -----------------------------------------------------------

@pytest.mark.fmu
def test_dynamic_leg_figures(dyn_fmu):
    starts = {v.name: v.start for v in read_model_description(dyn_fmu).modelVariables}
    (stall,) = shown("models.md", r"read from the FMU by `tests/test_docs.py`: tau_stall = {N} N·m")
    for j in (1, 2, 3):
        assert_shown(stall, float(starts[f"tau_stall_{j}"]), f"tau_stall_{j}")
    r = master.simulate(dyn_fmu, lambda p: trajectory.step_cycle(p))
    assert r.meta["controller"] == "closed"
    peaks = shown("models.md", r"on the default step cycle with the closed controller "
                               r"\(checked by `tests/test_docs.py`\): hip {N}, knee {N}, ankle {N} N·m")
    for j, text in enumerate(peaks, start=1):
        assert_shown(text, np.abs(r.outputs[f"tau_{j}"]).max(), f"peak torque of joint {j}")
        assert np.abs(r.outputs[f"tau_{j}"]).max() == pytest.approx(r.summary()["peak_torque_N_m"][j - 1])


# -- the study's corrections (docs/report.md) ---------------------------------------------------

def test_study_corrections():
    (theta2,) = shown("report.md", r"the foot on the hip axis, at θ2 = ±{N}°")
    L1, L2, L3 = kin.STUDY_LENGTHS
    q = np.array([0.0, math.acos(-L1 / (L2 + L3)), 0.0])  # stretched (theta_3 = 0), foot on the hip axis
    assert_shown(theta2, math.degrees(q[1]), "theta_2 of rank 1")
    assert np.linalg.matrix_rank(kin.linear_jacobian(q), tol=1e-12) == 1
    a, b = shown("report.md", r"the Jacobian entries are {N} and {N} mm/rad")
    J = 1e3 * kin.linear_jacobian(kin.STUDY_Q0)
    assert_shown(a, J[1, 2], "J_v[1, 2] at q0")
    assert_shown(b, J[2, 1], "J_v[2, 1] at q0")
