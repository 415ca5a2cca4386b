"""The Modelica sources keep the project's habits (after the Modelica Standard Library):
package.order lists every class, one class per file, each class with a description string and
a Documentation annotation, every declaration with a unit and a description, and an
experiment annotation on each model built into an FMU. A static reading of the files; what
the FMUs make of them is tested in test_fmu.py, test_dynamics.py and test_exchange.py."""

import re

import pytest

from conftest import ROOT
from cosim import tables

PACKAGE = ROOT / "modelica" / "HexapodLeg"
#: The classes `make fmu` builds (cosim.tables.FMUS, fmus/fmus.mk): each needs experiment(StopTime = ...).
SIMULATED = tuple(f.model.removeprefix("HexapodLeg.") for f in tables.FMUS)
#: Component types that are classes of the package (their units are their members').
CLASSES = tuple(p.stem for p in PACKAGE.glob("*.mo") if p.stem != "package")
HEADER = re.compile(r'^(?:partial\s+)?(model|block|connector|package|record|function|type)\s+(\w+)\s+"([^"]+)"', re.M)
DECLARATION = re.compile(r"^  (?:(?:parameter|input|output|constant)\s+)?(Types\.\w+|Real|\w+)\b(.*);\s*$")


def classes_in_order():
    return [line.strip() for line in (PACKAGE / "package.order").read_text().splitlines() if line.strip()]


def declarations(text):
    """The declaration lines of a class: between its header and its first equation or annotation."""
    body = text.split("\n", 2)[2]
    head = re.split(r"^(?:equation|algorithm|  annotation)\b", body, maxsplit=1, flags=re.M)[0]
    return [line for line in head.splitlines() if line.strip() and line.strip() not in ("protected", "public")]


def test_package_order_lists_every_class_once():
    order = classes_in_order()
    assert len(order) == len(set(order))
    assert sorted(order) == sorted(CLASSES)


@pytest.mark.parametrize("name", ["package"] + list(CLASSES))
def test_one_class_per_file_with_description_and_documentation(name):
    text = (PACKAGE / f"{name}.mo").read_text()
    cls = "HexapodLeg" if name == "package" else name
    assert text.startswith("within;" if name == "package" else "within HexapodLeg;"), name
    headers = [m for m in HEADER.finditer(text) if m.group(2) == cls]
    assert len(headers) == 1 and headers[0].start() == text.index("\n") + 1, f"{name}.mo: no header with a description"
    assert text.rstrip().endswith(f"end {cls};"), name
    assert "Documentation(info = \"<html>" in text, f"{name}.mo: no Documentation annotation"


@pytest.mark.parametrize("name", [c for c in CLASSES if c not in ("Types", "UsersGuide")])
def test_every_declaration_has_a_unit_and_a_description(name):
    lines = declarations((PACKAGE / f"{name}.mo").read_text())
    assert lines, name
    for line in lines:
        m = DECLARATION.match(line)
        assert m, f"{name}.mo: not a one-line declaration: {line!r}"
        kind, rest = m.groups()
        assert re.search(r'"[^"]{8,}"$', rest), f"{name}.mo: no description: {line.strip()}"
        if kind == "Real":
            assert "unit = " in rest, f"{name}.mo: a Real without a unit: {line.strip()}"
        else:
            assert kind.startswith("Types.") or kind in CLASSES, f"{name}.mo: unknown type {kind}"


def test_types_carry_final_units():
    text = (PACKAGE / "Types.mo").read_text()
    types = re.findall(r"^  type (\w+) = Real\((.*)\) \"[^\"]+\";$", text, re.M)
    assert len(types) == text.count("\n  type ") and types
    for name, mods in types:
        assert 'final unit = "' in mods, name


@pytest.mark.parametrize("name", SIMULATED)
def test_simulated_models_have_an_experiment(name):
    text = (PACKAGE / f"{name}.mo").read_text()
    assert re.search(r"experiment\(StartTime = 0, StopTime = [\d.]+, Interval = [\d.e-]+\)", text), name
    assert f":= HexapodLeg.{name}\n" in (ROOT / "fmus" / "fmus.mk").read_text()


def test_every_class_with_an_experiment_is_an_fmu_of_the_table():
    """The other direction: a model meant to be simulated is in cosim.tables.FMUS, so `make fmu` builds it."""
    simulated = {c for c in CLASSES if "experiment(StartTime" in (PACKAGE / f"{c}.mo").read_text()}
    assert simulated == set(SIMULATED)
    assert all(f.model.startswith("HexapodLeg.") for f in tables.FMUS)


def guide():
    return (PACKAGE / "UsersGuide.mo").read_text()


def test_users_guide_is_documentation_only_and_listed_first():
    text = guide()
    assert classes_in_order()[0] == "UsersGuide"
    body = text.split("\n", 2)[2]
    assert body.startswith('  annotation (Documentation(info = "<html>'), "UsersGuide holds nothing but its Documentation"
    # The html is one Modelica string: every quote inside it is escaped.
    html = body[body.index('"<html>') + 1:body.rindex('</html>"')]
    assert '"' not in html.replace('\\"', "")


def test_users_guide_names_every_class_with_a_rumoca_workaround():
    """A class whose source says it works around rumoca (comment or Documentation) is in the guide's table."""
    text = guide()
    flagged = [c for c in CLASSES if c != "UsersGuide" and "rumoca" in (PACKAGE / f"{c}.mo").read_text()]
    assert len(flagged) >= 8, flagged  # the grep finds the workarounds at all
    missing = [c for c in flagged if f"<code>{c}</code>" not in text]
    assert missing == [], f"these classes work around rumoca but UsersGuide does not name them: {missing}"
    # The package's own note (frames not connected) is the connect() row.
    assert "rumoca" in (PACKAGE / "package.mo").read_text() and "connect(base.frame_b, hip.frame_a)" in text


def test_users_guide_names_only_existing_classes_and_every_workaround():
    text = guide()
    named = set(re.findall(r"<code>([A-Z][A-Za-z0-9]*[a-z][A-Za-z0-9]*)</code>", text))
    assert named <= set(CLASSES) | {"HexapodLeg"}, named - set(CLASSES)
    # Every class with a workaround is in the table (the parametrised test above), and at least these
    # (the ones that use one without saying "rumoca" are named explicitly).
    assert {"Leg", "LegDynamic", "Base", "Revolute", "DHLink", "Body", "ServoJoint", "LinearSolve3",
            "Controller", "StrokeTrajectory"} <= named
    # The problem and the standard construct of each workaround (notes/rumoca-0.9.20.md).
    for construct in ("connect(", "M * der(w)", "initial equation", "fixed = true", "DHLink link1(a = L1)",
                      "final parameter", "noEvent(", "if abs(tau_demand) &gt; tau_stall", r'causality=\"local\"',
                      "identity(3)", "output Real R[3, 3]", "(a, b) = f(x)", "f_foot[3]",
                      "output Real y; equation y = time;", "der(clock) = 1"):
        assert construct in text, construct
    assert text.count("<tr><td>") == 11  # one row per workaround


def test_package_has_a_version_annotation_equal_to_the_project_version():
    text = (PACKAGE / "package.mo").read_text()
    m = re.search(r'annotation \(version = "(\d+\.\d+\.\d+)"', text)
    assert m, "package.mo: no version annotation"
    project = re.search(r'^version = "([^"]+)"', (ROOT / "pyproject.toml").read_text(), re.M).group(1)
    assert m.group(1) == project
