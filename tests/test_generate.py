"""`make generate`: the committed C header, Modelica sources and FMU list are what cosim/tables.py gives.

tools/generate.py is run as a user runs it, into a temporary directory, and
every output compared with the committed file (as `python -m cosim interfaces
--check` checks fmus/INTERFACES.md). Then the default gain is changed in a
copy of the table, and the C law, the Modelica controller and the SSP are
seen to follow, each checked against an independent computation (numpy's
solve of the Jacobian, the Modelica text, the SSD's XML).
"""

import json
import os
import re
import shutil
import subprocess
import sys
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from conftest import ROOT
from cosim import tables
from cosim.leg import kinematics as kin
from cosim.leg.description import STUDY_LEG

GENERATE = ROOT / "tools" / "generate.py"
sys.path.insert(0, str(GENERATE.parent))
import generate  # noqa: E402  (tools/ is not a package)


def run_generate(*args, env=None):
    proc = subprocess.run([sys.executable, str(GENERATE), *map(str, args)], capture_output=True, text=True,
                          timeout=120, cwd=ROOT, env=env)
    return proc


def test_committed_outputs_are_what_make_generate_writes(tmp_path):
    proc = run_generate("--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    written = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file())
    # The header, the FMU list, the docs pages with the gait table and the module map, one Modelica source per template.
    templates = sorted(p.name[:-3] for p in (ROOT / "modelica" / "templates").glob("*.mo.in"))
    assert written == sorted([generate.HEADER_OUT, generate.LAYOUT_OUT, generate.MAKE_OUT, generate.GAIT_DOC, generate.MODULE_DOC]
                             + [f"{generate.MODELICA_OUT}/{t}" for t in templates])
    stale = [rel for rel in written if (tmp_path / rel).read_bytes() != (ROOT / rel).read_bytes()]
    assert stale == [], f"run 'make generate' and commit: {stale}"
    assert run_generate("--check").returncode == 0


def test_check_names_a_stale_output_and_write_rewrites_only_it(tmp_path):
    texts = generate.outputs()
    generate.write(tmp_path, texts)
    target = tmp_path / generate.MODELICA_OUT / "Leg.mo"
    target.write_text(target.read_text().replace("Kinematic hexapod leg", "Kinematic leg"))
    assert generate.differences(tmp_path, texts) == [f"{generate.MODELICA_OUT}/Leg.mo"]
    proc = run_generate("--check", "--out", tmp_path)
    assert proc.returncode == 1 and "modelica/HexapodLeg/Leg.mo" in proc.stderr
    assert generate.write(tmp_path, texts) == [f"{generate.MODELICA_OUT}/Leg.mo"]
    assert generate.differences(tmp_path, texts) == []


def test_the_c_header_indexes_the_vectors_python_packs():
    """The enum's offsets, read back from the C text, place every field where Layout.pack puts it."""
    text = (ROOT / generate.HEADER_OUT).read_text()
    enum = {m.group(1): int(m.group(2)) for m in re.finditer(r"^    (\w+) = (\d+),?", text, re.M)}
    for layout in (tables.CLOSED_LAYOUT, tables.OPEN_LAYOUT):
        # Each field gets distinct marker values; the C offsets must find them.
        values = {f.name: [100.0 * i + k for k in range(f.size)] for i, f in enumerate(layout.fields)}
        vector = layout.pack(**values)
        assert enum[f"{layout.prefix}_N_PARAMS"] == len(vector) == sum(f.size for f in layout.fields)
        for f in layout.fields:
            at = enum[f"{layout.prefix}_{f.name.upper()}"]
            assert vector[at:at + f.size] == values[f.name], f.name
            for k, element in enumerate(f.elements):
                assert vector[enum[f"{layout.prefix}_{element}"]] == values[f.name][k]
    assert re.search(rf"#define COSIM_N_DIAG {len(tables.CLOSED_DIAGNOSTICS)}\n", text)
    assert '#include "cosim_layout.h"' in (ROOT / "cosim" / "engine" / "native" / "cosim_native.h").read_text()


def test_pack_names_the_field_it_cannot_use():
    layout = tables.OPEN_LAYOUT
    with pytest.raises(ValueError, match="singular_tol .* is missing"):
        layout.pack(lengths=(0.05, 0.1, 0.1))
    with pytest.raises(ValueError, match="lengths needs 3 value"):
        layout.pack(lengths=(0.05, 0.1), singular_tol=1e-3)
    with pytest.raises(ValueError, match="unknown open parameter"):
        layout.pack(lengths=0.1, singular_tol=1e-3, gain=2.0)


def test_table_units_are_those_of_types_mo():
    types = dict(re.findall(r'^  type (\w+) = Real\(.*?final unit = "([^"]+)"', (
        ROOT / "modelica" / "HexapodLeg" / "Types.mo").read_text(), re.M))
    assert {q: types[q] for q in tables.UNITS} == tables.UNITS
    for d in tables.SERVO + tables.BODY:
        assert d.quantity in tables.UNITS and len(d.values) == len(d.descriptions) == 3, d.name


def modelica_defaults(text):
    """Parameter name -> default value of the parameter declarations in a Modelica source."""
    return {m.group(1): float(m.group(2)) for m in re.finditer(
        r'^  parameter [\w.]+ (\w+)(?:\([^)]*\))? = ([-+\d.e]+) "', text, re.M)}


def test_modelica_defaults_are_the_tables_and_the_study_leg():
    src = ROOT / "modelica" / "HexapodLeg"
    closed = modelica_defaults((src / "ClosedController.mo").read_text())
    assert closed == {"L1": STUDY_LEG.lengths[0], "L2": STUDY_LEG.lengths[1], "L3": STUDY_LEG.lengths[2],
                      **{fmu: getattr(tables.CLOSED, name) for name, fmu in tables.CLOSED_FMU_PARAMETERS.items()}}
    dynamic = modelica_defaults((src / "LegDynamic.mo").read_text())
    expected = {tables.parameter_name(d, i): d.values[i - 1] for d in tables.SERVO + tables.BODY for i in (1, 2, 3)}
    assert {k: dynamic[k] for k in expected} == expected
    assert dynamic["g"] == tables.GRAVITY
    # The sensed-angle and foot start values of the controller are the study leg's pose.
    text = (src / "ClosedController.mo").read_text()
    starts = {m.group(1): float(m.group(2)) for m in re.finditer(r"^  input \S+ (\w+)\(start = ([-\d.e]+)", text, re.M)}
    np.testing.assert_array_equal([starts[f"q_{j}"] for j in (1, 2, 3)], STUDY_LEG.q0)
    np.testing.assert_allclose([starts[f"foot_{a}"] for a in "xyz"], kin.foot_position(STUDY_LEG.q0, STUDY_LEG),
                               rtol=0, atol=1e-15)


def test_gait_mo_is_twelve_copies_of_one_block_from_its_template():
    """Six legs at two times each: every per-leg, per-time equation of the template appears 12 times."""
    text = (ROOT / generate.MODELICA_OUT / "Gait.mo").read_text()
    template = (ROOT / "modelica" / "templates" / "Gait.mo.in").read_text()
    assert len(template.splitlines()) < len(text.splitlines()) / 4
    for i in range(1, 7):
        for n in (0, 1):
            assert f"  leg{i}_{n}_mj = leg{i}_{n}_uh * leg{i}_{n}_uh * leg{i}_{n}_uh" in text


# -- the gain changed in the table: C, Modelica and the SSP follow -------------------------------------

PROBE = r"""
import json, sys
import numpy as np
from cosim import tables
from cosim.control import ResolvedRateController
from cosim.engine import compiled
from cosim.exchange import ssp
from cosim.hexapod import gait
from cosim.hexapod.robot import load_robot

q, x, x_d, xdot_d = (np.array(v) for v in json.loads(sys.argv[1]))
kind, params = compiled.controller_spec(ResolvedRateController())
qdot, diag = compiled.closed_command(q, x, x_d, xdot_d, params)
structure, _ = ssp.hexapod_system(load_robot(), gait.GAITS["tripod"], gait.WalkCommand())
print(json.dumps({"table_gain": tables.CLOSED.gain, "qdot": qdot.tolist(), "diag": diag.tolist(),
                  "ssd": ssp.ssd_xml(structure).decode()}))
"""


def changed_table_copy(tmp_path, gain):
    """A copy of the cosim package whose table has ``gain`` as the closed law's default."""
    copy = tmp_path / "src"
    shutil.copytree(ROOT / "cosim", copy / "cosim", ignore=shutil.ignore_patterns("__pycache__"))
    path = copy / "cosim" / "tables.py"
    text = path.read_text()
    old = f"    gain: float = {tables.CLOSED.gain!r}\n"
    assert text.count(old) == 1, "the table's gain line moved: update this test"
    path.write_text(text.replace(old, f"    gain: float = {gain!r}\n"))
    return copy


def test_changing_the_default_gain_in_the_table_moves_c_modelica_and_the_ssp(tmp_path):
    gain = 2.0 * tables.CLOSED.gain + 3.0
    copy = changed_table_copy(tmp_path, gain)
    env = dict(os.environ, PYTHONPATH=str(copy), COSIM_NATIVE_CACHE=str(tmp_path / "native"))
    # Modelica: the generated controller's default K.
    proc = run_generate("--out", tmp_path / "gen", env=env)
    assert proc.returncode == 0, proc.stderr
    mo = modelica_defaults((tmp_path / "gen" / generate.MODELICA_OUT / "ClosedController.mo").read_text())
    assert mo["K"] == gain
    # C: the compiled law run with the default controller's vector, against numpy's J^-1 (v + K e)
    # at a regular pose where neither damping nor a limit acts.
    q = np.array(STUDY_LEG.q0)
    x = kin.foot_position(q, STUDY_LEG)
    x_d, xdot_d = x + [1e-3, -1e-3, 5e-4], np.array([0.005, 0.002, -0.003])
    arg = json.dumps([q.tolist(), x.tolist(), x_d.tolist(), xdot_d.tolist()])
    proc = subprocess.run([sys.executable, "-c", PROBE, arg], capture_output=True, text=True, timeout=300,
                          cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["table_gain"] == gain
    J = kin.linear_jacobian(q, STUDY_LEG)
    expected = np.linalg.solve(J, xdot_d + gain * (x_d - x))
    assert out["diag"][1] == 0.0 and out["diag"][2] == 1.0 and out["diag"][3] == 0.0  # undamped, unscaled, free
    np.testing.assert_allclose(out["qdot"], expected, rtol=1e-10, atol=1e-13)
    unchanged = np.linalg.solve(J, xdot_d + tables.CLOSED.gain * (x_d - x))
    assert np.abs(np.array(out["qdot"]) - unchanged).max() > 1e-3  # the gain did move the command
    # SSP: every controller of the hexapod system carries the new gain.
    root = ET.fromstring(out["ssd"])
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    gains = [float(p.find("ssv:Real", ns).get("value"))
             for c in root.iterfind(".//ssd:Component", ns) if c.get("name").startswith("controller")
             for p in c.iterfind(".//ssv:Parameter", ns) if p.get("name") == "K"]
    assert gains == [gain] * 6


@pytest.mark.fmu
def test_the_ssp_that_make_builds_follows_the_table_gain(tmp_path):
    """fmus/build_ssp.py (what `make ssp` runs), with the gain changed in the table: the file carries it."""
    from conftest import FMU_PATHS, built
    from cosim.exchange import ssp

    gain = 2.0 * tables.CLOSED.gain + 3.0
    copy = changed_table_copy(tmp_path, gain)
    (copy / "fmus").mkdir()
    shutil.copy(ROOT / "fmus" / "build_ssp.py", copy / "fmus")  # it puts the directory above it first on sys.path
    out = tmp_path / "tripod.ssp"
    proc = subprocess.run(
        [sys.executable, str(copy / "fmus" / "build_ssp.py"), "--system", "tripod", "--out", str(out),
         "--gait-fmu", built(FMU_PATHS["HexapodLegGait"]),
         "--closed-controller", built(FMU_PATHS["HexapodLegClosedController"]), "--leg", built(FMU_PATHS["HexapodLeg"])],
        capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    s = ssp.read_ssp(str(out))
    assert [s.component(f"controller{i}").parameters["K"] for i in range(1, 7)] == [gain] * 6


def test_a_gait_added_to_the_registry_is_a_row_of_the_generated_gait_table(monkeypatch):
    from cosim.hexapod import gait

    monkeypatch.setitem(gait.GAITS, "crawl", gait.Gait("crawl", 0.75, (0.0, 0.25, 0.5, 0.5, 0.75, 0.0), "two by two"))
    rows = generate.gait_table().splitlines()
    # Feet down by hand: each leg swings a quarter cycle, at most two at once (the pairs of offset 0 and of 1/2).
    assert rows[-1] == "| `crawl` | 3/4 | 0, 1/4, 1/2, 1/2, 3/4, 0 | two by two | 4 |"
    assert generate.differences(ROOT, generate.docs_outputs()) == [generate.GAIT_DOC]
