"""Wall time of whole ``make`` commands, run in a scratch copy of the tree.

The copy (modelica/, cosim/, fmus/ with the built FMUs, the Makefile and the
rest of the sources, modification times kept; .venv linked, not copied) lets
the bench touch a Modelica file and rebuild without disturbing the working
tree or anyone using its FMU and reports. ``make`` runs with ``-o
.venv/.setup-done`` so that a requirements file newer than the set-up stamp
never turns the timing of a build into a package install.

Sequence per repeat: touch ``modelica/HexapodLeg/Leg.mo`` and time ``make
fmu`` (rumoca, the C build and fmpy's validation of every FMU); time ``make
simulate``; time ``make report`` (after the simulate) if the Makefile has a
``report`` rule.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: Names never copied into the scratch tree (generated, or the environment itself).
SKIP = {".git", ".venv", "reports", "build", "__pycache__", ".pytest_cache"}
STAMP = ".venv/.setup-done"
COMMANDS = ("fmu", "simulate", "report")


def has_rule(makefile, target):
    """Whether ``makefile`` defines a rule (a recipe) for ``target``, not just a .PHONY entry."""
    with open(makefile) as f:
        text = f.read()
    return re.search(rf"^{re.escape(target)}\s*:(?!=)", text, flags=re.M) is not None


def scratch_tree(root=ROOT):
    """Copy the project into a new temporary directory; return its path."""
    dst = tempfile.mkdtemp(prefix="bench-tree-")
    for name in os.listdir(root):
        if name in SKIP or name.startswith(".partial-"):
            continue
        src = os.path.join(root, name)
        if os.path.isdir(src):
            shutil.copytree(src, os.path.join(dst, name), symlinks=True,
                            ignore=lambda d, names: [n for n in names if n in SKIP or n.startswith(".partial-")])
        else:
            shutil.copy2(src, os.path.join(dst, name))
    os.symlink(os.path.join(root, ".venv"), os.path.join(dst, ".venv"))
    return dst


def run_make(tree, target, timeout=1800):
    """Run ``make TARGET`` in ``tree``; return (seconds, returncode, last line of output)."""
    t0 = time.perf_counter()
    proc = subprocess.run(["make", "-o", STAMP, target], cwd=tree, capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"))
    dt = time.perf_counter() - t0
    lines = (proc.stdout + proc.stderr).strip().splitlines()
    return dt, proc.returncode, (lines[-1] if lines else "")


def time_commands(repeats, commands=COMMANDS, root=ROOT, log=print):
    """Time the whole commands ``repeats`` times each.

    Returns
    -------
    dict of command name to dict
        ``samples_s`` (list of s) or ``skipped`` (why), and ``failed`` (last line) if a run failed.
    """
    out = {}
    tree = scratch_tree(root)
    try:
        makefile = os.path.join(tree, "Makefile")
        mo = os.path.join(tree, "modelica", "HexapodLeg", "Leg.mo")
        for name in commands:
            if not has_rule(makefile, name):
                out[name] = {"samples_s": [], "skipped": f"the Makefile has no '{name}' rule yet"}
            else:
                out[name] = {"samples_s": []}
        for _ in range(repeats):
            for name in commands:
                entry = out[name]
                if "skipped" in entry or "failed" in entry:
                    continue
                if name == "fmu":
                    os.utime(mo)  # a change to the Modelica, as far as make can tell
                dt, rc, last = run_make(tree, name)
                if rc != 0:
                    entry["failed"] = f"make {name} exited with {rc}: {last}"
                    log(f"bench: make {name} failed in the scratch tree: {last}")
                    continue
                entry["samples_s"].append(dt)
                log(f"bench: make {name}: {dt:.2f} s")
    finally:
        shutil.rmtree(tree, ignore_errors=True)
    return out
