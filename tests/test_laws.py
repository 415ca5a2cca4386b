"""One record per controller law (issue 35): a third law added by the recipe of docs/architecture.md alone.

In a copy of the project, a plain proportional law (the Jacobian transpose, ``qdot = K J_v(q)^T (x_d - x)``)
is added exactly as the recipe says: its module in ``cosim/control/``, its entry in ``CONTROLLERS``, its record
in ``cosim/tables.py``, its C function in ``controllers.c``, then ``make generate``. The files that changed are
the recipe's count; the law then runs in the master's Python loop and in its compiled loop, and on the dynamic
robot in the Python loop and in the robot's compiled loop, the C runs equal to the Python ones within 1e-12.
"""

import filecmp
import json
import os
import re
import shutil
import subprocess
import sys
import textwrap

import pytest

from conftest import ROOT

pytestmark = pytest.mark.fmu

#: What the copy needs to generate and run: the package, the generator, the Modelica templates and package,
#: the pages with generated parts, the build's make list, and the settings the generator reads.
COPIED = ("cosim", "tools", "modelica", "docs", "fmus/fmus.mk", "pyproject.toml")

LAW_MODULE = '''
"""A plain proportional law, the Jacobian transpose: ``qdot = K J_v(q)^T (x_d - x)`` (added by the recipe)."""

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from cosim import tables
from cosim.control.base import Controller
from cosim.leg.description import STUDY_LEG, checked_leg


@dataclass(frozen=True)
class ProportionalParams:
    """Lengths (m) and gain K (1/(s m^2)), checked by the layout."""

    lengths: tuple
    gain: float
    law: ClassVar[str] = "proportional"

    def native_params(self):
        """The vector of cosim.tables.PROPORTIONAL_LAYOUT."""
        return np.array(tables.PROPORTIONAL_LAYOUT.pack(lengths=self.lengths, gain=self.gain))


def proportional_command(q, x, x_d, params):
    """Joint speeds, rad/s: K times J_v(q)^T (x_d - x), the study's leg's J_v written out."""
    L1, L2, L3 = params.lengths
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    c23, s23 = math.cos(q[1] + q[2]), math.sin(q[1] + q[2])
    r = L1 + L2 * c2 + L3 * c23
    h2, h3 = -(L2 * s2 + L3 * s23), -L3 * s23
    ex, ey, ez = x_d[0] - x[0], x_d[1] - x[1], x_d[2] - x[2]
    k = params.gain
    return (k * (-s1 * r * ex + c1 * r * ey),
            k * (c1 * h2 * ex + s1 * h2 * ey - (L2 * c2 + L3 * c23) * ez),
            k * (c1 * h3 * ex + s1 * h3 * ey - L3 * c23 * ez))


class ProportionalController(Controller):
    """The law as the master runs it."""

    name = "proportional"
    law = "proportional"

    def __init__(self, leg=STUDY_LEG, gain=tables.PROPORTIONAL_GAIN):
        self.leg = checked_leg(leg)
        self.params = ProportionalParams(tuple(self.leg.lengths), float(gain))

    def native_params(self):
        """The compiled law's vector."""
        return self.params.native_params()

    def __call__(self, t, q, x, x_d, xdot_d):
        """Joint speeds, rad/s."""
        return np.array(proportional_command(np.asarray(q).tolist(), np.asarray(x).tolist(),
                                             np.asarray(x_d).tolist(), self.params))
'''

REGISTRY = '''

from cosim.control.proportional import ProportionalController  # noqa: E402

CONTROLLERS["proportional"] = Law(lambda leg, step: ProportionalController(leg), "K J_v^T (x_d - x)")
'''

TABLE = '''

#: The proportional law (added by the recipe): the lengths and its gain.
PROPORTIONAL_GAIN = 2000.0
PROPORTIONAL_LAYOUT = Layout("PROPORTIONAL", (
    LENGTHS_FIELD,
    Field("gain", 1, "1/(s m^2)", "gain K of the Jacobian transpose"),
))
LAWS = LAWS + (NativeLaw("proportional", PROPORTIONAL_LAYOUT, (), description="the Jacobian transpose, K J_v^T e"),)
'''

C_LAW = '''

/* The proportional law (added by the recipe): qdot = K J_v(q)^T (x_d - x), as cosim/control/proportional.py. */
int cosim_law_proportional(const double q[3], const double x[3], const double x_d[3], const double xdot_d[3],
                           const double *params, double *state, double qdot[3], double diag[COSIM_N_DIAG])
{
    (void)xdot_d;
    (void)state;
    double L1 = params[PROPORTIONAL_L1], L2 = params[PROPORTIONAL_L2], L3 = params[PROPORTIONAL_L3];
    double c1 = cos(q[0]), s1 = sin(q[0]);
    double c2 = cos(q[1]), s2 = sin(q[1]);
    double c23 = cos(q[1] + q[2]), s23 = sin(q[1] + q[2]);
    double r = L1 + L2 * c2 + L3 * c23;
    double h2 = -(L2 * s2 + L3 * s23), h3 = -L3 * s23;
    double ex = x_d[0] - x[0], ey = x_d[1] - x[1], ez = x_d[2] - x[2];
    double k = params[PROPORTIONAL_GAIN];
    qdot[0] = k * (-s1 * r * ex + c1 * r * ey);
    qdot[1] = k * (c1 * h2 * ex + s1 * h2 * ey - (L2 * c2 + L3 * c23) * ez);
    qdot[2] = k * (c1 * h3 * ex + s1 * h3 * ey - L3 * c23 * ez);
    for (int i = 0; i < COSIM_N_DIAG; i++)
        diag[i] = 0.0;
    return 0;
}
'''

RUN = '''
import json, sys
import numpy as np
from cosim.engine import compiled, master
from cosim.fmi import leg_fmu
from cosim.hexapod import dynamic_walk, gait
from cosim.hexapod.robot import load_robot
from cosim.leg import trajectory

leg, dyn, robot_fmu = sys.argv[1:4]
out = {}
runs = {}
for engine in ("python", "compiled"):
    res = master.simulate(leg, lambda p0: trajectory.step_cycle(p0), controller="proportional",
                          engine=engine, leg=leg_fmu.leg_from_fmu(leg))
    runs[engine] = np.column_stack([res.q, res.qdot_cmd, res.foot])
out["simulate"] = float(np.abs(runs["python"] - runs["compiled"]).max())
out["simulate_tracking_m"] = float(res.error.max())
runs = {}
for engine in ("python", "compiled"):
    res = dynamic_walk.walk_dynamic(load_robot(), gait.GAITS["tripod"], gait.WalkCommand(cycles=1), robot_fmu,
                                    controller="proportional", engine=engine)
    runs[engine] = res
out["walk"] = float(np.abs(runs["python"].table() - runs["compiled"].table()).max())
out["walk_engines"] = [runs[e].meta["engine"] for e in ("python", "compiled")]
out["kinds"] = compiled.KINDS
print(json.dumps(out))
'''


def _recipe(copy):
    """The recipe's four edits by hand, in ``copy``."""
    (copy / "cosim/control/proportional.py").write_text(textwrap.dedent(LAW_MODULE).lstrip())
    with open(copy / "cosim/control/__init__.py", "a") as f:
        f.write(REGISTRY)
    with open(copy / "cosim/tables.py", "a") as f:
        f.write(TABLE)
    with open(copy / "cosim/engine/native/controllers.c", "a") as f:
        f.write(C_LAW)


def _changed(copy):
    """The files of ``copy`` that differ from the project's, or are new."""
    out = []
    for rel in COPIED:
        base = copy / rel
        files = [base] if base.is_file() else [p for p in base.rglob("*") if p.is_file() and "__pycache__" not in p.parts]
        for path in files:
            r = path.relative_to(copy)
            if not (ROOT / r).is_file() or not filecmp.cmp(path, ROOT / r, shallow=False):
                out.append(str(r))
    return sorted(out)


def _recipe_counts():
    text = " ".join((ROOT / "docs/architecture.md").read_text(encoding="utf-8").split())
    words = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7}
    by_hand = re.search(r"\*\*Add a controller law\.\*\* (\w+) files by hand", text).group(1).lower()
    generated = re.search(r"Then `make generate` rewrites (\w+):", text).group(1).lower()
    return words[by_hand], words[generated]


def test_a_third_law_by_the_recipe_alone_runs_in_c_as_in_python(tmp_path):
    copy = tmp_path / "project"
    for rel in COPIED:
        src, dst = ROOT / rel, copy / rel
        if src.is_dir():
            shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__", "vendor"))
        else:
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)
    _recipe(copy)
    env = dict(os.environ, PYTHONPATH=str(copy), COSIM_NATIVE_CACHE=str(tmp_path / "native"))
    gen = subprocess.run([sys.executable, str(copy / "tools/generate.py")], cwd=copy, env=env, capture_output=True,
                         text=True, timeout=300)
    assert gen.returncode == 0, gen.stderr
    changed = _changed(copy)
    by_hand, generated = _recipe_counts()
    assert changed == sorted(["cosim/control/proportional.py", "cosim/control/__init__.py", "cosim/tables.py",
                              "cosim/engine/native/controllers.c", "cosim/engine/native/cosim_layout.h",
                              "cosim/engine/native/cosim_layout.c", "docs/architecture.md"]), changed
    assert len(changed) == by_hand + generated and (by_hand, generated) == (4, 3)
    layout = (copy / "cosim/engine/native/cosim_layout.h").read_text()
    assert "COSIM_LAW_PROPORTIONAL = 2" in layout and "int cosim_law_proportional(" in layout
    proc = subprocess.run([sys.executable, "-c", RUN, str(ROOT / "fmus/HexapodLeg.fmu"),
                           str(ROOT / "fmus/HexapodLegDynamic.fmu"), str(ROOT / "fmus/HexapodRobotDynamic.fmu")],
                          cwd=copy, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "running the Python loop" not in proc.stderr, proc.stderr  # the compiled runs ran in C
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["kinds"] == {"open": 0, "closed": 1, "proportional": 2}
    assert out["simulate"] <= 1e-12 and out["walk"] <= 1e-12, out
    assert out["walk_engines"] == ["python", "compiled"]
    # The law does something: the foot followed the 40 mm step cycle, lagging it (no feedforward) by under half.
    assert out["simulate_tracking_m"] < 0.02, out


def test_the_librarys_structs_are_checked_against_the_table_at_load(monkeypatch):
    """A ctypes mirror laid out otherwise than the library's struct (two members swapped) is refused at load."""
    import ctypes

    from cosim import tables
    from cosim.engine import compiled

    lib = compiled.load()
    compiled.check_layout(lib)  # the real mirrors pass
    members = [(m.name, ctypes.c_int64 if m.ctype == "int" else ctypes.c_double) for m in tables.STRUCTS[0].members]
    members[1], members[2] = members[2], members[1]
    wrong = type("cosim_status", (ctypes.Structure,), {"_fields_": members})
    monkeypatch.setattr(compiled, "_STRUCTURES", (wrong, compiled.CInstance, compiled.CRobot))
    with pytest.raises(compiled.NativeError, match="cosim_status is laid out otherwise"):
        compiled.check_layout(lib)
