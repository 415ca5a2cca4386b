"""make mutants: mutation testing (mutmut) of the modules that give the answers, one module at a time.

    python tools/mutants.py                       every module of TARGETS, one after the other
    python tools/mutants.py payload_criterion     one module (make mutants MODULE=payload_criterion)
    python tools/mutants.py --list                the modules, their files and the tests run against them

Each module runs in a directory of its own, ``mutants/MODULE/``: symbolic links to ``cosim/``, ``tests/``
and ``fmus/`` and a ``pyproject.toml`` that is the project's with a ``[tool.mutmut]`` section for that
module alone (mutmut reads its settings from the working directory's ``pyproject.toml``, one set per
directory). mutmut 3 copies the sources there into ``mutants/MODULE/mutants/``, the module's file with
every mutant behind a trampoline, and runs the module's fast tests (``Target.tests``) once to learn which
test calls which function, then, for each mutant, the tests that call its function. The tests find the
FMUs beside them (``tests/conftest.py``: ``ROOT / "fmus"``), so ``fmus/`` is copied with them. All of
``mutants/`` is git-ignored.

A mutant is *killed* when a test fails on it (mutmut's ``killed``; its ``timeout`` and ``segfault`` count
as killed too: the tests noticed). ``survived``, ``no tests`` (no selected test calls the function) and
``suspicious`` are not. The score is killed / (mutants - equivalent); the equivalent mutants, which
change nothing a caller can observe, are named in :data:`EQUIVALENT` with the reason (docs/verification.md
lists them). The table goes to stdout and to ``mutants/scores.md`` and ``mutants/scores.json`` (a run of
one module updates its row); each module's surviving mutants, as diffs, to ``mutants/MODULE/survivors.txt``.

mutmut's children: ``--max-children`` (default 1: one process; the machine is shared). The compiled
libraries and the posture design's cache go to ``mutants/cache/`` ($COSIM_NATIVE_CACHE), never the
project's.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "mutants")

#: What the tests read beside the sources (FMUs, docs, Modelica, sweep files), copied beside them by mutmut.
ALSO_COPY = ("fmus", "docs", "modelica", "sweeps", "tools", "README.md", "Makefile")
#: mutmut's statuses that count as killed: the tests noticed the change.
KILLED = {"killed", "timeout", "segfault"}
#: mutmut 3's exit codes of a mutant's test run, by status (mutmut.stats.status_by_exit_code).
STATUS_BY_EXIT = {1: "killed", 3: "killed", 0: "survived", 5: "no tests", 33: "no tests", 34: "skipped",
                  35: "suspicious", 36: "timeout", 37: "caught by type check", -24: "timeout", 24: "timeout",
                  152: "timeout", 255: "timeout", -11: "segfault", -9: "segfault", None: "not checked", 2: "interrupted"}


@dataclass(frozen=True)
class Target:
    """One module under mutation: its file, the fast tests run against it, the functions mutated.

    ``functions`` restricts the mutants to those functions (``"name"`` of a module-level function,
    ``"Class.method"`` of a method); empty: every function of the file.
    """

    source: str
    tests: tuple[str, ...]
    functions: tuple[str, ...] = ()
    why: str = ""
    marks: str = "not slow"

    @property
    def module(self):
        return self.source[:-3].replace("/", ".")

    def patterns(self):
        """mutmut's mutant-name globs of :attr:`functions` (``cosim.m.x_f__mutmut_*``, ``cosim.m.xǁCǁf__mutmut_*``)."""
        # Always named: mutmut reruns named mutants (a new test counts) and keeps earlier results of the others.
        out = [] if self.functions else [f"{self.module}.*"]
        for f in self.functions:
            cls, _, name = f.rpartition(".")
            out.append(f"{self.module}.x{'ǁ' + cls + 'ǁ' if cls else '_'}{name}__mutmut_*")
        return out

    def selected(self, name):
        """Whether mutant ``name`` is one this target judges."""
        if not self.functions:
            return True
        return any(re.fullmatch(re.escape(p).replace(r"\*", ".*"), name) for p in self.patterns())


#: The modules that give the answers, each with the fast tests (seconds) that cover it.
TARGETS = {
    "payload_criterion": Target("cosim/hexapod/payload_criterion.py", ("tests/test_criteria.py",)),
    "payload": Target("cosim/hexapod/payload.py", ("tests/test_criteria.py", "tests/test_payload_search.py",
                                                   "tests/test_dynamic_payload.py", "tests/test_loads.py"),
                      functions=("slope_of", "evaluate", "tolerance", "search", "find_payload"),
                      why="the search and its rule; the text and JSON writers not"),
    "stability": Target("cosim/hexapod/stability.py", ("tests/test_stability.py", "tests/test_speed_paths.py",
                                                       "tests/test_refusals.py", "tests/test_walk.py")),
    "loads": Target("cosim/hexapod/loads.py", ("tests/test_loads.py", "tests/test_speed_paths.py")),
    "gait": Target("cosim/hexapod/gait.py", ("tests/test_gait.py", "tests/test_walk.py", "tests/test_speed_paths.py",
                                             "tests/test_refusals.py")),
    "resolved_rate": Target("cosim/control/resolved_rate.py", ("tests/test_controller.py",),
                            functions=("damping", "closed_command", "_stop_on_limits", "_smallest_singular_value_2x2",
                                       "_regularised_least_squares", "ClosedParams.__post_init__"),
                            why="the law and its parameters' checks; the controller's log and report not"),
    "open_loop": Target("cosim/control/open_loop.py", ("tests/test_open_law.py",),
                        functions=("open_command", "singular_error", "OpenParams.__post_init__",
                                   "InverseJacobianController.__call__"),
                        why="the law and its singular stop"),
    "posture": Target("cosim/hexapod/posture.py", ("tests/test_posture.py", "tests/test_robot_dynamic.py"),
                      functions=("_design", "PostureLoop.__init__", "PostureLoop.update", "PostureLoop.foot_shift"),
                      why="the loop and its design; the disk cache's file name not"),
    "sweep_cli": Target("cosim/sweep/cli.py", ("tests/test_sweep_status.py",),
                        functions=("best_rows", "status_counts", "counts_text"),
                        why="the best designs and the counts; the Dask and file plumbing not"),
    "sweep_worker": Target("cosim/sweep/worker.py", ("tests/test_sweep_status.py",),
                           functions=("run_point", "error_row"), why="a row's status; the Dask plumbing not"),
    "limits": Target("cosim/engine/limits.py", ("tests/test_limits.py",)),
}

#: Mutants that change nothing observable, by module: mutant name -> why (docs/verification.md lists them).
EQUIVALENT: dict[str, dict[str, str]] = {
    "payload_criterion": {
        "cosim.hexapod.payload_criterion.xǁPayloadCriterionǁ__call____mutmut_15":
            "sat > 0.5 made >= 0.5: the FMUs' saturation flags sat_i are 0 or 1 (LegDynamic.mo, RobotDynamic.mo)",
    },
    "open_loop": {
        "cosim.control.open_loop.x_singular_error__mutmut_11":
            "np.asarray(q, dtype=None) for dtype=float: np.rad2deg returns floats for any numbers, the text is the same",
        "cosim.control.open_loop.x_singular_error__mutmut_13":
            "np.asarray(q) for np.asarray(q, dtype=float): the same, as above",
        "cosim.control.open_loop.xǁInverseJacobianControllerǁ__call____mutmut_11":
            "the sign kept as 2.0 for 1.0: signs are only compared with each other and with 0",
        "cosim.control.open_loop.xǁInverseJacobianControllerǁ__call____mutmut_17":
            "the sign kept as -2.0 for -1.0: as above",
    },
}


def pyproject(target):
    """The project's pyproject.toml with a [tool.mutmut] section for ``target`` alone."""
    with open(os.path.join(ROOT, "pyproject.toml"), encoding="utf-8") as f:
        text = f.read()
    selection = [*target.tests, *(["-m", target.marks] if target.marks else [])]
    section = {
        "source_paths": ["cosim"],
        "only_mutate": [target.source],
        "also_copy": list(ALSO_COPY),
        "pytest_add_cli_args_test_selection": selection,
        "pytest_add_cli_args": ["-p", "no:cacheprovider"],
        # The work directory is no git checkout of its own: no change detection by git.
        "use_git_change_detection": False,
    }
    lines = ["", "# Written by tools/mutants.py for this module's run.", "[tool.mutmut]"]
    lines += [f"{k} = {json.dumps(v)}" for k, v in section.items()]
    return text + "\n".join(lines) + "\n"


def prepare(name, target):
    """The module's work directory, ``mutants/NAME/``: links to the sources and its pyproject.toml."""
    work = os.path.join(OUT, name)
    os.makedirs(work, exist_ok=True)
    for d in ("cosim", "tests", *ALSO_COPY):
        link = os.path.join(work, d)
        if not os.path.islink(link):
            os.symlink(os.path.join(ROOT, d), link)
    text = pyproject(target)
    path = os.path.join(work, "pyproject.toml")
    old = open(path, encoding="utf-8").read() if os.path.isfile(path) else None
    if old != text:
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
    # mutmut copies tests/ and the rest over what it copied before: start them anew, so a test removed is gone.
    for d in ("tests", *ALSO_COPY):
        p = os.path.join(work, "mutants", d)
        shutil.rmtree(p, ignore_errors=True) if os.path.isdir(p) else None
    return work


def environment():
    env = dict(os.environ)
    env["COSIM_NATIVE_CACHE"] = os.path.join(OUT, "cache")
    env.setdefault("MPLBACKEND", "Agg")
    return env


def results(work, target):
    """{mutant name: status} of the target's mutants, from mutmut's ``.meta`` file."""
    with open(os.path.join(work, "mutants", target.source + ".meta"), encoding="utf-8") as f:
        codes = json.load(f)["exit_code_by_key"]
    return {k: STATUS_BY_EXIT.get(v, "suspicious") for k, v in codes.items() if target.selected(k)}


def show(work, names, env):
    """The diff of each mutant (``mutmut show``), one after the other."""
    out = []
    for n in names:
        proc = subprocess.run([sys.executable, "-m", "mutmut", "show", n], cwd=work, env=env,
                              capture_output=True, text=True)
        out.append(proc.stdout.strip() or proc.stderr.strip())
    return "\n\n".join(out) + "\n"


def run(name, target, max_children):
    """Run mutmut on one module; its row of the score table."""
    work = prepare(name, target)
    env = environment()
    log = os.path.join(work, "mutmut.log")
    t0 = time.monotonic()
    with open(log, "w") as fh:
        proc = subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children", str(max_children),
                               *target.patterns()], cwd=work, env=env, stdout=fh, stderr=subprocess.STDOUT)
    wall = time.monotonic() - t0
    if proc.returncode != 0:
        print(f"mutants: mutmut failed on {name} (exit {proc.returncode}); see {os.path.relpath(log, ROOT)}",
              file=sys.stderr)
        return None
    status = results(work, target)
    equivalent = EQUIVALENT.get(name, {})
    unknown = sorted(set(equivalent) - set(status))
    if unknown:
        print(f"mutants: {name}: equivalent mutants not generated (renumbered?): {', '.join(unknown)}", file=sys.stderr)
    killed_eq = sorted(n for n in equivalent if status.get(n) in KILLED)
    if killed_eq:
        print(f"mutants: {name}: listed as equivalent but killed: {', '.join(killed_eq)}", file=sys.stderr)
    killed = sum(s in KILLED for s in status.values())
    eq = sum(1 for n in equivalent if n in status and status[n] not in KILLED)
    survivors = sorted(n for n, s in status.items() if s not in KILLED and n not in equivalent)
    with open(os.path.join(work, "survivors.txt"), "w", encoding="utf-8") as f:
        f.write(show(work, survivors, env) if survivors else "no survivors\n")
    judged = len(status) - eq
    return {"module": name, "file": target.source, "mutants": len(status), "killed": killed, "equivalent": eq,
            "survived": len(survivors), "score_pct": round(100.0 * killed / judged, 1) if judged else 100.0,
            "wall_s": round(wall, 1), "survivors": survivors,
            "functions": list(target.functions) or "all", "date": time.strftime("%Y-%m-%d")}


def table(rows):
    lines = ["| module | file | mutants | killed | equivalent | survived | score | wall time |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['module']} | `{r['file']}` | {r['mutants']} | {r['killed']} | {r['equivalent']} | "
                     f"{r['survived']} | {r['score_pct']:.1f} % | {r['wall_s'] / 60:.1f} min |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("modules", nargs="*", help=f"modules to run (default: all): {', '.join(TARGETS)}")
    ap.add_argument("--max-children", type=int, default=1, help="mutmut's processes (default 1)")
    ap.add_argument("--list", action="store_true", help="list the modules and their tests, run nothing")
    args = ap.parse_args(argv)
    unknown = [m for m in args.modules if m not in TARGETS]
    if unknown:
        ap.error(f"unknown module {', '.join(unknown)}; the modules: {', '.join(TARGETS)}")
    names = args.modules or list(TARGETS)
    if args.list:
        for n in names:
            t = TARGETS[n]
            print(f"{n}: {t.source} ({', '.join(t.functions) or 'every function'}) <- {' '.join(t.tests)}")
        return 0
    if importlib_missing("mutmut"):
        print("mutants: mutmut is not installed: run 'make setup' (requirements.txt pins it)", file=sys.stderr)
        return 2
    os.makedirs(OUT, exist_ok=True)
    scores_path = os.path.join(OUT, "scores.json")
    scores = {}
    if os.path.isfile(scores_path):
        with open(scores_path, encoding="utf-8") as f:
            scores = {r["module"]: r for r in json.load(f)}
    failed = False
    for n in names:
        print(f"mutants: {n} ({TARGETS[n].source}) ...", flush=True)
        row = run(n, TARGETS[n], args.max_children)
        if row is None:
            failed = True
            continue
        scores[n] = row
        print(f"  {row['killed']} of {row['mutants']} killed, {row['equivalent']} equivalent, "
              f"{row['survived']} survived: {row['score_pct']:.1f} % in {row['wall_s']:.0f} s", flush=True)
        for s in row["survivors"]:
            print(f"    survived: {s}")
    rows = [scores[n] for n in TARGETS if n in scores]
    with open(scores_path, "w", encoding="utf-8") as f:
        json.dump(rows, f, indent=1)
    with open(os.path.join(OUT, "scores.md"), "w", encoding="utf-8") as f:
        f.write(table(rows))
    print(table(rows), end="")
    return 1 if failed else 0


def importlib_missing(name):
    import importlib.util

    return importlib.util.find_spec(name) is None


if __name__ == "__main__":
    sys.exit(main())
