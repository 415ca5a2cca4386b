"""The Modelica sources keep the project's habits (after the Modelica Standard Library):
package.order lists every class, one class per file, each class with a description string and
a Documentation annotation, every declaration with a unit and a description, and an
experiment annotation on each model built into an FMU. A static reading of the files; what
the FMUs make of them is tested in test_fmu.py, test_dynamics.py and test_exchange.py."""

import re

import pytest

from conftest import ROOT

PACKAGE = ROOT / "modelica" / "HexapodLeg"
#: The classes `make fmu` builds (Makefile MODEL.*): each needs experiment(StopTime = ...).
SIMULATED = ("Leg", "LegDynamic", "Controller", "StrokeTrajectory")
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


@pytest.mark.parametrize("name", [c for c in CLASSES if c != "Types"])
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
    assert f"HexapodLeg.{name}" in (ROOT / "Makefile").read_text()
