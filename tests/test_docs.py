"""The README and docs/: their size, pages and links, and every figure they quote from a run.

A figure in docs/ that comes from a run (drift, margins, torques, ...) is
read out of its sentence with a regular expression and compared with the
same figure recomputed here from the real FMU, at the precision the page
shows: a page that drifts from the code fails. Timings quoted in docs/ are
one machine's, dated where they stand, and recomputed by nothing here
(`make bench` prints and writes its own). Every page has at
least one test here (:func:`checks` records which), every module path and
dotted name a page mentions must exist, and the tables of things the code
keeps in a registry (gaits, FMUs, layers, sweep files) are read back
against that registry.
"""

import importlib
import math
import pathlib
import re
import tomllib
from fractions import Fraction

import numpy as np
import pytest
from fmpy import read_model_description

from conftest import ROOT
from cosim.control import (
    DEFAULT_GAIN,
    DEFAULT_SPEED_LIMIT,
    InverseJacobianController,
    ResolvedRateController,
)
from cosim.design import gain as design
from cosim.engine import limits, master
from cosim.leg import DEFAULT_JOINT_LIMITS, STUDY_LEG, trajectory
from cosim.leg import kinematics as kin

DOCS = ROOT / "docs"
PAGES = ("README.md", "architecture.md", "usage.md", "models.md", "controllers.md", "exchange.md",
         "verification.md", "performance.md", "conventions.md", "report.md", "hexapod.md", "sweeps.md")
NUMBER = r"([−-]?\d+(?:\.\d+)?)"  # a typographic minus too

#: docs page -> the tests here that check what it says (filled by :func:`checks`).
CHECKS = {}


def checks(*pages):
    """Record that the decorated test checks ``pages`` (names in docs/), for the coverage test."""
    def mark(test):
        for page in pages:
            CHECKS.setdefault(page, []).append(test.__name__)
        return test
    return mark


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


#: A path that climbs out of the directory it is read from (``../shared/...``), written anywhere on a page.
CLIMBING = re.compile(r"(?<![\w.])(\.\./[\w./-]+)")


@pytest.mark.parametrize("path", markdown_files() + sorted((ROOT / "modelica").rglob("*.mo")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_no_page_names_a_path_outside_the_repository(path):
    """A clone has only the repository: no page (nor the Modelica package's documentation) may send a reader
    to a file beside it, as a link or as text."""
    text = path.read_text(encoding="utf-8")
    outside = [t for t in CLIMBING.findall(text) if not (path.parent / t).resolve().is_relative_to(ROOT)]
    assert not outside, f"{path.relative_to(ROOT)} names paths outside the repository: {outside}"
    assert "shared/notes" not in text and ".library" not in text, path


def test_the_outside_check_can_fail():
    assert CLIMBING.findall("see `../shared/notes/rumoca-0.9.20.md` and ../docs") == ["../shared/notes/rumoca-0.9.20.md",
                                                                                       "../docs"]
    assert not (DOCS / "../../shared/notes").resolve().is_relative_to(ROOT)


def test_links_are_checked_for_real():
    # The link test above could pass on a page whose links the regex never saw.
    assert "docs/usage.md" in re.findall(r"\]\(([^)\s]+)\)", (ROOT / "README.md").read_text(encoding="utf-8"))


@checks("verification.md")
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

@checks("controllers.md", "usage.md")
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
    (steps,) = shown("usage.md", r"by default a run is at most {N} million steps")
    assert_shown(steps, limits.DEFAULT_MAX_STEPS / 1e6, "steps per run")
    size, per_value = shown("usage.md", r"writes at most {N} MB \(`--max-output MB`; about {N} bytes per value")
    assert_shown(size, limits.DEFAULT_MAX_OUTPUT_BYTES / 1e6, "output size")
    assert_shown(per_value, limits.BYTES_PER_VALUE, "bytes per value")


# -- open against closed on the kinematic FMU (docs/controllers.md) ----------------------------

@checks("controllers.md")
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


@checks("controllers.md")
@pytest.mark.fmu
def test_stretched_path_figures(leg_fmu):
    from cosim.leg.trajectory import stretched_path

    def path(p0):
        return stretched_path(p0, STUDY_LEG)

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


@checks("controllers.md")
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

@checks("exchange.md")
@pytest.mark.fmu
def test_delay_figures(leg_fmu):
    from cosim.exchange.ecos import OneStepDelay

    def run(controller):
        return master.simulate(leg_fmu, lambda p0: trajectory.stroke(p0, 0.04, 0.02), step=1e-3,
                               controller=controller)

    plain = run(InverseJacobianController(STUDY_LEG))
    delayed = run(OneStepDelay(InverseJacobianController(STUDY_LEG)))
    e_plain, e_delayed, gap = shown(
        "exchange.md", r"the largest tracking error grows from {N} mm undelayed to {N} mm delayed, "
                       r"and the two foot paths differ by up to {N} mm")
    assert_shown(e_plain, 1e3 * plain.error.max(), "undelayed tracking error")
    assert_shown(e_delayed, 1e3 * delayed.error.max(), "delayed tracking error")
    assert_shown(gap, 1e3 * np.abs(delayed.foot - plain.foot).max(), "gap between the foot paths")


# -- FMI 2.0 and libcosim (docs/exchange.md) -----------------------------------------------------

@checks("exchange.md")
def test_the_fmi_matrix_names_a_test_that_runs_every_cell():
    from cosim.tables import FMUS

    text = (DOCS / "exchange.md").read_text(encoding="utf-8")
    table = text[text.index("<!-- matrix:"):].split("\n\n")[0].splitlines()[3:]
    defined = {m for f in (ROOT / "tests").glob("test_*.py")
               for m in re.findall(r"^\s*def (test_\w+)", f.read_text(encoding="utf-8"), re.M)}
    rows = {}
    for line in table:
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert len(cells) == 7, line
        names = [re.findall(r"`(test_\w+)`", c) for c in cells[1:]]
        assert all(len(n) == 1 for n in names), f"a cell without its test: {line}"
        missing = [n[0] for n in names if n[0] not in defined]
        assert not missing, f"docs/exchange.md names tests that do not exist: {missing}"
        rows[cells[0].strip("`")] = names
    assert set(rows) >= {f.model for f in FMUS if f.fmi2}, "every FMI 2 build has its row"


@checks("exchange.md")
@pytest.mark.fmu
def test_rumoca_fmi2_figures(tmp_path):
    import subprocess
    import xml.etree.ElementTree as ET

    from fmpy.validation import validate_fmu

    rumoca = pytest.importorskip("rumoca")
    compiled = rumoca.Session().load(str(ROOT / "modelica" / "HexapodLeg" / "package.mo"), model="HexapodLeg.Leg")
    compiled.codegen("fmi2").save_all(str(tmp_path))
    subprocess.run(["sh", "build.sh"], cwd=tmp_path, check=True, capture_output=True)
    (problems,) = shown("exchange.md", r"fmpy's validation reports {N} problems for the leg")
    assert int(problems) == len(validate_fmu(str(next(tmp_path.glob("*.fmu")))))
    (starts,) = shown("exchange.md", r"\| {N} such variables with a start on the leg")
    root = ET.parse(tmp_path / "modelDescription.xml").getroot()
    assert int(starts) == sum(1 for v in root.iter("ScalarVariable")
                              if v.get("initial") == "calculated" and any("start" in t.attrib for t in v))


# -- the dynamic leg (docs/models.md) -----------------------------------------------------------

@checks("models.md")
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

@checks("report.md")
def test_study_corrections():
    (theta2,) = shown("report.md", r"the foot on the hip axis, at θ2 = ±{N}°")
    L1, L2, L3 = STUDY_LEG.lengths
    q = np.array([0.0, math.acos(-L1 / (L2 + L3)), 0.0])  # stretched (theta_3 = 0), foot on the hip axis
    assert_shown(theta2, math.degrees(q[1]), "theta_2 of rank 1")
    assert np.linalg.matrix_rank(kin.linear_jacobian(q), tol=1e-12) == 1
    a, b = shown("report.md", r"the Jacobian entries are {N} and {N} mm/rad")
    J = 1e3 * kin.linear_jacobian(STUDY_LEG.q0)
    assert_shown(a, J[1, 2], "J_v[1, 2] at q0")
    assert_shown(b, J[2, 1], "J_v[2, 1] at q0")


# -- every page checked; every path and name it mentions exists ------------------------------------

def test_every_page_is_checked_by_a_test_here():
    pages = {p.name for p in DOCS.glob("*.md")}
    unchecked = sorted(pages - CHECKS.keys())
    assert not unchecked, f"docs/ pages no test in tests/test_docs.py checks: {unchecked} (decorate one with @checks)"
    assert CHECKS.keys() <= pages, f"@checks names pages that do not exist: {sorted(CHECKS.keys() - pages)}"


@checks("README.md")
def test_the_docs_index_links_every_page():
    linked = set(re.findall(r"\]\(([\w-]+\.md)\)", (DOCS / "README.md").read_text(encoding="utf-8")))
    assert {p.name for p in DOCS.glob("*.md")} - {"README.md"} <= linked, "docs/README.md: a page is not in its table"
    assert set(PAGES) == {p.name for p in DOCS.glob("*.md")}, "PAGES above lists every page of docs/"


# A path in the tree (cosim/..., tests/..., ...) and a dotted name under cosim (cosim.x.y).
TREE_PATH = re.compile(r"(?<![\w./-])(?:\.\./)?((?:cosim|tests|bench|tools|sweeps|modelica)/[\w/.-]*[\w/])")
DOTTED = re.compile(r"(?<![\w./-])(cosim(?:\.\w+)+)")


def resolve(name):
    """The object ``name`` (``cosim.x.y...``) names, imported as far as modules go, then attributes; else None."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ModuleNotFoundError:
            continue
        for attr in parts[i:]:
            obj = getattr(obj, attr, None)
            if obj is None:
                return None
        return obj
    return None


@pytest.mark.parametrize("path", markdown_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_path_and_dotted_name_a_page_mentions_exists(path):
    text = path.read_text(encoding="utf-8")
    paths = set(TREE_PATH.findall(text))
    missing = sorted(p for p in paths if not (ROOT / p).exists())
    assert not missing, f"{path.relative_to(ROOT)} names files that do not exist: {missing}"
    names = set(DOTTED.findall(text))
    unresolved = sorted(n for n in names if resolve(n) is None)
    assert not unresolved, f"{path.relative_to(ROOT)} names what cosim does not have: {unresolved}"


def test_every_module_of_cosim_is_in_the_architecture_map():
    """docs/architecture.md's module map names every module under cosim/, and no other (make generate writes it)."""
    text = (DOCS / "architecture.md").read_text(encoding="utf-8")
    mapped = re.findall(r"^\| `(cosim/[\w/]+\.py)` \|", text, re.M)
    present = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "cosim").rglob("*.py") if "__pycache__" not in p.parts)
    assert sorted(mapped) == present, (sorted(set(present) - set(mapped)), sorted(set(mapped) - set(present)))


def test_every_dotted_name_in_a_template_resolves():
    """The Modelica templates and sources name Python objects in their descriptions (cosim.x.y): each must exist."""
    files = sorted((ROOT / "modelica").rglob("*.mo")) + sorted((ROOT / "modelica").rglob("*.mo.in"))
    assert files
    for path in files:
        names = set(DOTTED.findall(path.read_text(encoding="utf-8")))
        unresolved = sorted(n for n in names if resolve(n.rstrip(".")) is None)
        assert not unresolved, f"{path.relative_to(ROOT)} names what cosim does not have: {unresolved}"


def test_the_name_check_can_fail():
    # The two checks above pass on a page whose names the patterns never saw.
    text = (DOCS / "usage.md").read_text(encoding="utf-8")
    assert "cosim/figures/leg.py" in TREE_PATH.findall(text)
    assert {"cosim.figures.leg.draw_leg", "cosim.fmi.params.body_coms"} <= set(DOTTED.findall(text))
    assert resolve("cosim.figures.leg.draw_leg") is not None
    assert resolve("cosim.figures.draw.body_coms") is None and resolve("cosim.nowhere") is None


# -- the FMUs (docs/models.md) ------------------------------------------------------------------

@checks("models.md")
def test_the_fmu_table_lists_every_fmu_the_build_makes():
    rows = re.findall(r"^\| `(fmus/\w+\.fmu)` \| `([\w.]+)` \| .+ \|$", (DOCS / "models.md").read_text(encoding="utf-8"),
                      re.M)
    from cosim.tables import FMUS  # the one list the Makefile, the tests and this page read

    assert len(FMUS) >= 6
    assert dict(rows) == {f.path: f.model for f in FMUS}, "docs/models.md: the FMU table is not cosim.tables.FMUS"
    assert len(rows) == len(FMUS)


@checks("models.md")
def test_the_modelica_class_table_names_every_class_of_the_package():
    order = (ROOT / "modelica" / "HexapodLeg" / "package.order").read_text(encoding="utf-8").split()
    text = (DOCS / "models.md").read_text(encoding="utf-8")
    section = text.split("## The Modelica package", 1)[1].split("\n## ", 1)[0]
    named = set(re.findall(r"`(\w+)`", "\n".join(line.split("|")[1] for line in section.splitlines()
                                                  if line.startswith("| `"))))
    assert named == set(order), f"docs/models.md: classes missing {sorted(set(order) - named)}, " \
                                f"not in the package {sorted(named - set(order))}"


# -- the packages' layers (docs/architecture.md) ------------------------------------------------

def contract_layers():
    """The import-linter contract's layers, highest first, each a tuple of package names."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    (contract,) = [c for c in config["tool"]["importlinter"]["contracts"] if c["type"] == "layers"]
    return [tuple(p.strip() for p in layer.split("|")) for layer in contract["layers"]]


@checks("architecture.md")
def test_the_architecture_picture_is_the_contract():
    text = (DOCS / "architecture.md").read_text(encoding="utf-8")
    picture = text.split("```text\n", 1)[1].split("```", 1)[0]
    drawn = [tuple(re.findall(r"\b(cosim\.\w+)", line)) for line in picture.splitlines()]
    drawn = [layer for layer in drawn if layer]
    assert drawn == contract_layers(), "docs/architecture.md: the picture is not pyproject.toml's layers, in order"
    # One paragraph per package, and every package of cosim/ in the contract.
    packages = {f"cosim.{p.stem}" for p in (ROOT / "cosim").iterdir()
                if (p / "__init__.py").is_file() or (p.suffix == ".py" and not p.name.startswith("__"))}
    layered = {name for layer in contract_layers() for name in layer}
    assert packages <= layered, f"pyproject.toml's layers leave out {sorted(packages - layered)}"
    described = set(re.findall(r"\*\*`(cosim\.\w+)`\*\*", text))  # each paragraph opens with its package in bold
    assert described == layered, f"docs/architecture.md: no paragraph for {sorted(layered - described)}"


# -- units in the files a run writes (docs/conventions.md) --------------------------------------

@checks("conventions.md")
def test_dh_table():
    rows = re.findall(r"^\| (\d) \w+ \| theta_\d \| 0 \| L\d = ([\d.]+) m \| (−?\d+)°? \|$",
                      (DOCS / "conventions.md").read_text(encoding="utf-8"), re.M)
    table = kin.dh_table()
    assert [int(r[0]) for r in rows] == [1, 2, 3]
    for (_, a, alpha), row in zip(rows, table):
        assert_shown(a, row.a, "DH a")
        assert_shown(alpha, math.degrees(row.alpha), "DH alpha")


NON_SI_SUFFIXES = ("_mm", "_deg", "_db", "_percent")


def keys(tree, prefix=""):
    """Every key of a JSON tree, dotted."""
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield f"{prefix}{k}"
            yield from keys(v, f"{prefix}{k}.")
    elif isinstance(tree, list):
        for v in tree:
            yield from keys(v, prefix)


@checks("conventions.md")
@pytest.mark.fmu
def test_the_keys_in_another_unit_than_si_are_the_ones_the_page_names(leg_fmu, tmp_path):
    import json

    from conftest import run_cli

    text = page_text("conventions.md")
    named = set(re.findall(r"`(\w+?(?:_mm|_deg|_db|_percent))`", text))
    found = set()
    for command, args in (("walk", ["--cycles", "1"]), ("simulate", ["--scenario", "stroke", "--stroke", "5"])):
        out = tmp_path / command
        proc = run_cli(command, "--fmu", leg_fmu, *args, "--out", out, "--no-plot", "--quiet")
        assert proc.returncode == 0, proc.stderr
        summary = json.loads((out / "summary.json").read_text())["summary"]
        found |= {k.rsplit(".", 1)[-1] for k in keys(summary) if k.endswith(NON_SI_SUFFIXES)}
    assert found, "a walk summary has keys in mm"
    assert found <= named, f"docs/conventions.md: summary.json has non-SI keys it does not name: {sorted(found - named)}"


# -- the hexapod (docs/hexapod.md) ---------------------------------------------------------------

def gait_table():
    """{name: (duty, offsets, feet down)} of docs/hexapod.md's gait table, as exact fractions."""
    section = (DOCS / "hexapod.md").read_text(encoding="utf-8").split("\n## Gaits\n", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.splitlines():
        m = re.match(r"^\| `(\w+)` \| ([\d/]+) \| ([\d/, ]+) \| .+ \| (\d) \|$", line)
        if m:
            rows[m[1]] = (Fraction(m[2]), tuple(Fraction(o.strip()) for o in m[3].split(",")), int(m[4]))
    return rows


def feet_down(g):
    """The fewest feet on the ground over a cycle, from the page's rule (leg i in stance while its phase < duty)."""
    t = (np.arange(720) + 0.5) / 720  # sample mid-way between the multiples of 1/720 a gait's events fall on
    return int((g.phase(t, 1.0) < g.duty).sum(axis=1).min())


def gait_table_problems(registry):
    """What docs/hexapod.md's gait table says that the gaits of ``registry`` (name -> Gait) do not."""
    rows = gait_table()
    problems = [f"{name} is not in the table" for name in registry if name not in rows]
    problems += [f"{name} is not a gait" for name in rows if name not in registry]
    for name, g in registry.items():
        if name not in rows:
            continue
        duty, offsets, down = rows[name]
        if abs(float(duty) - g.duty) > 1e-12:
            problems.append(f"{name}: duty {duty}, the gait's is {g.duty}")
        if len(offsets) != 6 or np.abs(np.array(offsets, dtype=float) - g.offsets).max() > 1e-12:
            problems.append(f"{name}: offsets {[str(o) for o in offsets]}, the gait's are {list(g.offsets)}")
        if down != feet_down(g):
            problems.append(f"{name}: {down} feet down, the gait keeps at least {feet_down(g)}")
    return problems


@checks("hexapod.md")
def test_the_gait_table_is_the_gait_registry():
    from cosim.hexapod.gait import GAITS

    assert len(gait_table()) == len(GAITS) >= 4
    assert gait_table_problems(GAITS) == []


def test_a_gait_added_to_the_registry_shows_up_in_the_table_check(monkeypatch):
    from cosim.hexapod import gait

    monkeypatch.setitem(gait.GAITS, "crawl", gait.Gait("crawl", 0.75, (0.0, 0.25, 0.5, 0.5, 0.75, 0.0)))
    assert gait_table_problems(gait.GAITS) == ["crawl is not in the table"]
    monkeypatch.setitem(gait.GAITS, "tripod", gait.Gait("tripod", 0.6, gait.GAITS["tripod"].offsets))
    assert "tripod: duty 1/2, the gait's is 0.6" in gait_table_problems(gait.GAITS)


@checks("hexapod.md")
def test_walk_and_payload_defaults():
    from cosim.hexapod import payload
    from cosim.hexapod.gait import WalkCommand
    from cosim.report.sections_hexapod import COMMAND

    command = WalkCommand()
    (stride,) = shown("hexapod.md", r"`--stride` \(mm; default {N}\)")
    assert_shown(stride, 1e3 * command.stride, "default stride")
    (cycles,) = shown("hexapod.md", r"`--cycles` \(default {N}\)")
    assert_shown(cycles, command.cycles, "default cycles")
    (lift,) = shown("hexapod.md", r"`--lift-fraction` f, {N} by default")
    assert_shown(lift, command.lift_fraction, "default lift fraction")
    speed, stride, cycles = shown("hexapod.md", r"at the default commands \({N} mm/s, stride {N} mm, (one) cycle\)")
    assert_shown(speed, 1e3 * COMMAND.speed, "speed of the inertial-force table")
    assert_shown(stride, 1e3 * COMMAND.stride, "stride of the inertial-force table")
    assert cycles == "one" and COMMAND.cycles == 1
    (start,) = shown("hexapod.md", r"`--body-mass`; {N} kg if it is 0\)")
    assert_shown(start, payload.MIN_START_KG, "first mass of the payload search")
    grams, percent = shown("hexapod.md", r"\(default {N} g or {N} %\)")
    assert_shown(grams, 1e3 * payload.tolerance(0.0), "payload tolerance, absolute")
    assert_shown(percent, 100 * payload.tolerance(1e6) / 1e6, "payload tolerance, relative")


@checks("hexapod.md")
def test_the_robot_file_defaults(tmp_path):
    from cosim.hexapod.robot import DEFAULT_ROBOT, load_robot

    default = load_robot()
    # The same six mounts with nothing else: what is left out takes the page's defaults.
    mounts = tomllib.loads(pathlib.Path(DEFAULT_ROBOT).read_text(encoding="utf-8"))["legs"]
    bare = tmp_path / "bare.toml"
    bare.write_text("[body]\nmass = 1.0\n" + "".join(
        "[[legs]]\nmount = {{ x = {x!r}, y = {y!r}, z = {z!r}, yaw = {yaw!r} }}\n".format(**leg["mount"])
        for leg in mounts), encoding="utf-8")
    robot = load_robot(bare)
    rows = {m[0]: m[1] for m in re.findall(r"^\| `(?:\[\w+\] )?(\w+)` \| .* \| (.*) \|$",
                                           (DOCS / "hexapod.md").read_text(encoding="utf-8"), re.M)}
    assert_shown(rows["height"], robot.stance_height, "[stance] height")
    for rl in robot.legs:
        hip = rl.mount.transform()[:2, 3]
        assert_shown(rows["foot_radius"], float(np.hypot(*(np.array(rl.neutral) - hip))), "[stance] foot_radius")
        assert rows["lengths"] == "the study's `[{:.2f}, {:.2f}, {:.2f}]`".format(*rl.leg.lengths)
    assert [rl.name for rl in robot.legs] == [f"leg{i}" for i in range(1, 7)] and rows["name"] == "`leg{i}`"
    # "six copies of the study's 50/100/100 mm leg ... front and rear legs angled 45°"
    (mm,) = shown("hexapod.md", r"six copies of the study's (\d+/\d+/\d+) mm leg")
    assert all(mm == "/".join(f"{1e3 * x:.0f}" for x in rl.leg.lengths) for rl in default.legs)
    (angle,) = shown("hexapod.md", r"with their legs angled {N}°")
    corners = [rl for rl in default.legs if abs(rl.mount.x) > 1e-9]
    assert len(corners) == 4
    for rl in corners:  # off the sideways direction (yaw 0 left, pi right) by the angle the page gives
        off = math.degrees(abs(math.remainder(rl.mount.yaw, math.pi)))
        assert_shown(angle, off, f"{rl.name}'s angle")


# -- design sweeps (docs/sweeps.md) -----------------------------------------------------------------

def sweep_rows(section=None):
    """{file: (what, points)} of docs/sweeps.md's table of shipped sweep files (``section``: the table of the
    section of that title, the shipped optimisation files of "Design optimisation").
    """
    text = (DOCS / "sweeps.md").read_text(encoding="utf-8")
    text = text.split("## The sweep file")[0] if section is None else text.split(f"## {section}\n", 1)[1]
    text = text.split("\n## ")[0].split("\n### ")[0]
    rows = re.findall(r"^\| `(\w+\.toml)` \| (.+) \| (\d+) \|$", text, re.M)
    return {name: (what, int(n)) for name, what, n in rows}


def points_of(data):
    """The number of points of a sweep file's table, counted from the file: grid product times samples."""
    n = math.prod(len(v) for v in data.get("grid", {}).values())
    return n * data.get("samples", {}).get("n", 1)


@checks("sweeps.md")
def test_the_sweep_table_lists_every_shipped_sweep_and_its_points():
    rows = sweep_rows()
    files = {p.name: tomllib.loads(p.read_text(encoding="utf-8")) for p in (ROOT / "sweeps").glob("*.toml")}
    assert rows.keys() == files.keys(), "docs/sweeps.md: the table is not the list of sweeps/*.toml"
    for name, (what, n) in rows.items():
        data = files[name]
        assert n == points_of(data), f"docs/sweeps.md: {name} has {points_of(data)} points, not {n}"
        grid = data.get("grid", {})
        span = re.search(r"over (\d+)-(\d+) mm", what)
        if span:  # every swept length over that span, in mm
            lengths = [1e3 * np.array(v) for k, v in grid.items() if re.fullmatch(r"L\d", k)]
            assert lengths, name
            for v in lengths:
                assert (f"{v.min():.0f}", f"{v.max():.0f}") == span.groups(), name
        steps = re.search(r"in {N} mm steps".replace("{N}", NUMBER), what)
        if steps:
            for v in (1e3 * np.array(v) for k, v in grid.items() if re.fullmatch(r"L\d", k)):
                assert_shown(steps[1], float(np.diff(v).max()), f"{name} step")
                assert np.ptp(np.diff(v)) < 1e-9
        seed = re.search(r"seed (\d+)", what)
        if seed:
            assert int(seed[1]) == data["samples"]["seed"], name


@checks("sweeps.md")
@pytest.mark.fmu
def test_the_shipped_sweeps_and_the_pages_example_load(leg_fmu, dyn_fmu, monkeypatch):
    from cosim.sweep import spec

    monkeypatch.chdir(ROOT)  # the files' FMU paths are relative to where a sweep runs
    for name, (_, n) in sweep_rows().items():
        assert len(spec.load(f"sweeps/{name}").points) == n, name
    text = (DOCS / "sweeps.md").read_text(encoding="utf-8")
    example = tomllib.loads(text.split("## The sweep file", 1)[1].split("```toml\n", 1)[1].split("```", 1)[0])
    assert len(spec.from_dict(example).points) == points_of(example)


@checks("sweeps.md")
def test_the_optimisation_table_lists_every_shipped_file_its_budget_and_span():
    from cosim.optimise import spec

    rows = sweep_rows("Design optimisation")
    folder = ROOT / "sweeps" / "optimise"
    assert rows.keys() == {p.name for p in folder.glob("*.toml")}, "docs/sweeps.md: not the list of sweeps/optimise/"
    for name, (what, n) in rows.items():
        opt = spec.load(str(folder / name))
        assert n == opt.budget, f"docs/sweeps.md: {name} has a budget of {opt.budget}, not {n}"
        named = {v.name for v in opt.variables}
        for words, variable in (("L1", "L1"), ("L2", "L2"), ("L3", "L3"), ("stance height", "body_height"),
                                ("stance radius", "foot_radius")):
            assert (words in what) == (variable in named), (name, words)
        span = re.search(r"over (\d+)-(\d+) mm", what)
        if span:
            for v in opt.variables:
                if re.fullmatch(r"L\d", v.name):
                    assert (f"{1e3 * v.low:.0f}", f"{1e3 * v.high:.0f}") == span.groups(), name
        assert ("--robust" in what) == bool(opt.perturbations), name
        assert ("NSGA-II" in what) == (opt.sampler == "nsga2"), name


@checks("sweeps.md")
def test_the_pages_optimisation_and_robust_examples_load():
    from cosim.optimise import spec

    text = (DOCS / "sweeps.md").read_text(encoding="utf-8").split("## Design optimisation", 1)[1]
    blocks = re.findall(r"```toml\n(.*?)```", text, re.S)
    example, robust = (tomllib.loads(b) for b in blocks[:2])
    opt = spec.from_dict({**example, **robust}, "<docs/sweeps.md>")
    assert [v.name for v in opt.variables] == list(example["variables"])
    assert opt.robust_n == robust["robust"]["n"] and len(opt.perturbations) == 4


@checks("sweeps.md")
def test_the_connect_timeout_default():
    from cosim.app import cli

    (timeout,) = shown("sweeps.md", r"`--connect-timeout` seconds \(default {N}\)")
    args = cli.build_parser().parse_args(["sweep", "sweeps/leg_lhs.toml", "--out", "x"])
    assert_shown(timeout, args.connect_timeout, "--connect-timeout")


@checks("sweeps.md", "verification.md")
def test_the_point_timeout_default():
    from cosim.sweep.spec import DEFAULT_TIMEOUT_S

    for page, pattern in (("sweeps.md", r"longer than `timeout_s` \(default {N} s"),
                          ("verification.md", r"`timeout_s` \(default {N} s\)")):
        (timeout,) = shown(page, pattern)
        assert_shown(timeout, DEFAULT_TIMEOUT_S, f"docs/{page}: timeout_s")
    import dask
    import distributed  # noqa: F401  (its defaults join dask's configuration on import)

    (tries,) = shown("sweeps.md", r"allowed-failures` \+ 1 times \(Dask's setting, default {N}\)")
    assert_shown(tries, dask.config.get("distributed.scheduler.allowed-failures"), "allowed-failures")


@checks("sweeps.md")
def test_the_task_sizes():
    from cosim.sweep.cli import GUIDED_SHARE, MAX_BATCH

    share, most = shown("sweeps.md", r"each takes\s+1/\({N} × workers\) of the points not yet given out, at most {N}")
    assert_shown(share, GUIDED_SHARE, "docs/sweeps.md: the guided share")
    assert_shown(most, MAX_BATCH, "docs/sweeps.md: the largest task")


# -- make bench (docs/performance.md) -----------------------------------------------------------------

@checks("performance.md")
def test_what_the_bench_runs_and_its_goals():
    import ast

    source = (ROOT / "bench" / "run_bench.py").read_text(encoding="utf-8")
    (full,) = [ast.literal_eval(node.value) for node in ast.walk(ast.parse(source))
               if isinstance(node, ast.Assign) and [getattr(t, "id", None) for t in node.targets] == ["FULL"]]
    step_ms, duration = shown("performance.md", r"on the kinematic leg FMU with a {N} ms step over {N} s")
    assert_shown(step_ms, 1e3 * float(re.search(r'"--step", type=float, default=([\d.e-]+)', source)[1]), "step")
    assert_shown(duration, full["duration"], "timed duration")
    (memory,) = shown("performance.md", r"the peak memory of a {N} s run")
    assert_shown(memory, full["memory_duration"], "memory run")
    # The goals the bench prints beside its ratios, and the page's.
    targets = dict(re.findall(r"ratio (\S+) \(.*?target <= ([\d.]+)", source))
    assert targets.keys() == {"1/2", "6/1", "1c/3", "1c/4"}
    (r12,) = shown("performance.md", r"below 1: both masters should beat fmpy's own loop; ≤ {N}")
    (r1c3,) = shown("performance.md", r"compiled/C limit \(ratio 1c/3\) ≤ {N}")
    (r61,) = shown("performance.md", r"six legs / one leg \(ratio 6/1\) ≤ {N}")
    assert (r12, r61, r1c3) == (targets["1/2"], targets["6/1"], targets["1c/3"])
    assert targets["1c/4"] == "1"
    assert "compiled (closed loop, damping and limits included) ≤ Ecos (open loop)" in page_text("performance.md")
    # The sweep's goals, as bench/sweep_bench.py prints them.
    sweep = (ROOT / "bench" / "sweep_bench.py").read_text(encoding="utf-8")
    (point_goal,) = shown("performance.md", r"a sweep point over its loop ≤ {N}, for `simulate` and for `walk`")
    assert_shown(point_goal, float(re.search(r"^POINT_GOAL = ([\d.]+)$", sweep, re.M)[1]), "point/loop goal")
    (workers_goal,) = shown("performance.md", r"the sweep with 2 workers ≥ {N} × with 1")
    assert f"2 workers / 1 worker = {{ratio:.2f}} (goal >= {workers_goal};" in sweep


# -- the 3D viewer (docs/usage.md, docs/performance.md) ----------------------------------------------

@checks("usage.md", "performance.md")
def test_the_viewers_figures_are_the_codes():
    import sys

    from cosim.figures import viewer

    sys.path.insert(0, str(ROOT / "bench"))
    import viewer_bench

    dt_ms, frames = shown("usage.md", r"at least {N} ms apart and at most {N} in a page")
    assert_shown(dt_ms, 1e3 * viewer.FRAME_DT, "frame spacing")
    assert_shown(frames, viewer.MAX_FRAMES, "most frames")
    (version,) = re.findall(r"\[three\.js\]\(https://threejs\.org\) (\S+) \(MIT\)", page_text("usage.md"))
    script = (ROOT / "tools" / "vendor_three.sh").read_text(encoding="utf-8")
    assert version == viewer.THREE_VERSION and f'THREE_VERSION="${{THREE_VERSION:-{version}}}"' in script
    (lib_mb,) = shown("usage.md", r"while three\.js is about {N} MB")
    assert_shown(lib_mb, len(viewer.three_source().encode()) / 1e6, "three.js inlined")
    (lib_mb2,) = shown("performance.md", r"three\.js inlined is about {N} MB")
    assert lib_mb2 == lib_mb
    goal_mb, goal_s = shown("performance.md", r"`walk\.html` at most {N} MB .*? first frame drawn under {N} s")
    assert_shown(goal_mb, viewer_bench.GOAL_MB, "page size goal")
    assert_shown(goal_s, viewer_bench.GOAL_FIRST_FRAME_S, "first frame goal")
    (per_frame_ms,) = shown("performance.md", r"as float64 at one frame per {N} ms")
    assert_shown(per_frame_ms, 1e3 * viewer.FRAME_DT, "frame spacing")
