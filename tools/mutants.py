"""make mutants: mutation testing (mutmut) of the modules that give the answers, one module at a time.

    python tools/mutants.py                       every module of TARGETS, one after the other
    python tools/mutants.py payload_criterion     one module (make mutants MODULE=payload_criterion)
    python tools/mutants.py --list                the modules, their files and the tests run against them
    python tools/mutants.py --report              score the last run's results again (after EQUIVALENT changed)

Each module runs in a directory of its own, ``mutants/MODULE/``: symbolic links to ``cosim/``, ``tests/``
and what the tests read beside them (:data:`ALSO_COPY`: ``fmus/``, ``docs/``, ...), and a
``pyproject.toml`` that is the project's with a ``[tool.mutmut]`` section for that module alone (mutmut
reads its settings from the working directory's ``pyproject.toml``, one set per directory). mutmut 3
copies the sources there into ``mutants/MODULE/mutants/``, the module's file with every mutant behind a
trampoline, and runs the module's fast tests (``Target.tests``) once to learn which test calls which
function, then, for each mutant, the tests that call its function. The tests find the FMUs beside them
(``tests/conftest.py``: ``ROOT / "fmus"``), so ``fmus/`` is copied with them. All of ``mutants/`` is
git-ignored. A run names its mutants to mutmut (every one of the module, or of the functions of
:attr:`Target.functions`), so that each run tests them all anew.

A mutant is *killed* when a test fails on it (mutmut's ``killed``; its ``timeout`` and ``segfault`` count
as killed too: the tests noticed). ``survived``, ``no tests`` (no selected test calls the function) and
``suspicious`` are not. The score is killed / (mutants - equivalent); the equivalent mutants, which
change nothing a caller can observe, are named in :data:`EQUIVALENT` with the reason, or fall under one
rule (:func:`dtype_only`); docs/verification.md explains them. The table goes to stdout and to
``mutants/scores.md`` and ``mutants/scores.json`` (a run of one module updates its row); each module's
surviving mutants, as diffs, to ``mutants/MODULE/survivors.txt``.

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
from dataclasses import dataclass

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
        """The module's dotted name, as mutmut names its mutants."""
        return self.source[:-3].replace("/", ".")

    def patterns(self):
        """The mutant-name globs of :attr:`functions` for mutmut (``cosim.m.x_f__mutmut_*``, ``cosim.m.xǁCǁf__mutmut_*``)."""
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
    "payload": Target("cosim/hexapod/payload.py", ("tests/test_payload_search.py",),
                      functions=("slope_of", "evaluate", "tolerance", "search", "find_payload"),
                      why="the search and its rule; the text and JSON writers not"),
    "stability": Target("cosim/hexapod/stability.py", ("tests/test_stability.py", "tests/test_speed_paths.py")),
    "loads": Target("cosim/hexapod/loads.py", ("tests/test_weight.py", "tests/test_speed_paths.py")),
    "gait": Target("cosim/hexapod/gait.py", ("tests/test_gait.py",),
                   functions=("Gait.__post_init__", "Gait.support", "Gait.feet_down", "Gait.phase", "gait",
                              "cycle_time", "foot_speed", "ramp_integral", "walking_frame", "_min_jerk"),
                   why="the gaits' rules and the plan's closed forms; plan_walk and check_targets not"),
    "resolved_rate": Target("cosim/control/resolved_rate.py", (
        "tests/test_controller.py::test_closed_form_command_equals_the_svd_formulation_near_singularities_and_limits",
        "tests/test_controller.py::test_feedback_overshoot_does_not_cross_a_joint_limit",
        "tests/test_compiled.py::test_closed_command_equals_the_python_controller_at_random_states",
        "tests/test_compiled.py::test_closed_command_at_the_singular_configurations_and_limits_exactly",
        "tests/test_closed_law.py"),
        functions=("damping", "closed_command", "_stop_on_limits", "_smallest_singular_value_2x2",
                   "_regularised_least_squares", "ClosedParams.__post_init__"),
        why="the law and its parameters' checks; the controller's log and report not"),
    "open_loop": Target("cosim/control/open_loop.py", ("tests/test_open_law.py",),
                        functions=("open_command", "singular_error", "OpenParams.__post_init__",
                                   "InverseJacobianController.__call__"),
                        why="the law and its singular stop"),
    "posture": Target("cosim/hexapod/posture.py", ("tests/test_posture.py",),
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
        "cosim.control.open_loop.xǁInverseJacobianControllerǁ__call____mutmut_11":
            "the sign kept as 2.0 for 1.0: signs are only compared with each other and with 0",
        "cosim.control.open_loop.xǁInverseJacobianControllerǁ__call____mutmut_17":
            "the sign kept as -2.0 for -1.0: as above",
    },
    "payload": {
        **{f"cosim.hexapod.payload.x_evaluate__mutmut_{k}":
           "the peaks' table started at 1 for one joint: every joint of every leg is written over from the walk's "
           "loads (servo_loads lists all eighteen)" for k in (17, 18, 19)},
    },
    "gait": {
        **{f"cosim.hexapod.gait.x_ramp_integral__mutmut_{k}":
           "a branch's boundary moved onto the point itself (< for <= or the reverse): S(t) is continuous there, "
           "both branches give the same value to rounding (1e-17 s)" for k in (29, 37, 49)},
        "cosim.hexapod.gait.x_ramp_integral__mutmut_53":
            "no clip at 0 of T_walk - t: the clipped branch is only taken for t < T_walk, where it is positive",
        "cosim.hexapod.gait.xǁGaitǁsupport__mutmut_28":
            "spans of exactly EVENT_TOLERANCE (1e-9 cycles) kept: the tolerance's own edge, which no gait's events "
            "land on exactly (offsets and duty are decimal fractions of a cycle)",
        "cosim.hexapod.gait.xǁGaitǁsupport__mutmut_39":
            "phase <= duty at the middle of a span: a phase equal to the duty is a gait event, never a span's middle",
    },
    "posture": {
        "cosim.hexapod.posture.x__design__mutmut_26":
            "z = tf([1, 0], [1], None): python-control's unspecified timebase takes the step of the discrete "
            "plant it is combined with, the same z",
        "cosim.hexapod.posture.x__design__mutmut_40":
            "c2d without its method: python-control's default method is zoh, the one named",
        "cosim.hexapod.posture.x__design__mutmut_60":
            "pm <= the margin asked for, for <: a designed margin exactly equal to the one asked is measure zero",
        "cosim.hexapod.posture.x__design__mutmut_84":
            "the finite test of the gain margin made always true: the sampled loop (one step of delay) always has "
            "a phase crossover, gm is finite",
        **{f"cosim.hexapod.posture.x__design__mutmut_{k}": "the value for an infinite gm, which this loop never has"
           for k in (90, 91, 92)},
    },
    "resolved_rate": {
        **{f"cosim.control.resolved_rate.x_closed_command__mutmut_{k}":
           "a step landing exactly on an angle limit counted outside (< for <=): the limit check then finds no "
           "joint crossing, stops none, and the command is the same" for k in (134, 137, 138, 141, 142, 145)},
        **{f"cosim.control.resolved_rate.x__stop_on_limits__mutmut_{k}":
           "a step landing exactly on the limit stopped on it: it is put at (limit - q) / h, its own speed to "
           "rounding, and the others re-solve the same remainder" for k in (18, 24)},
        "cosim.control.resolved_rate.x__stop_on_limits__mutmut_67":
            "the solve's regulariser -1e-30 for +1e-30: undamped (mu = 0) only where sigma_min >= sigma_0, where "
            "every free column is far from 0 and 1e-30 is below rounding",
        "cosim.control.resolved_rate.x__stop_on_limits__mutmut_8":
            "four rounds for three: each round stops at least one more of the three joints or ends the loop",
        "cosim.control.resolved_rate.x_closed_command__mutmut_187":
            "peak < 1 for <= 1: at peak exactly 1 the scale 1 / peak is 1 as well",
        "cosim.control.resolved_rate.x_closed_command__mutmut_192":
            "s_speed != 2 for != 1: s_speed <= 1, so the product by s_speed always runs; by 1 it changes nothing",
        **{f"cosim.control.resolved_rate.x_closed_command__mutmut_{k}":
           "the guard sigma_max_a > 0 changed: A's second column is -L3 (sin, cos) of theta_2 + theta_3, so "
           "sigma_max_a >= L3 / 2 > 0 and the guard always holds" for k in (68, 71, 73)},
        "cosim.control.resolved_rate.x_closed_command__mutmut_79":
            "no damping only above sigma_0 (> for >=): at sigma_min = sigma_0 the schedule gives lambda_max "
            "sqrt(1 - 1) = 0 as well",
        "cosim.control.resolved_rate.x_damping__mutmut_1": "as above, in damping()",
    },
    "stability": {
        **{f"cosim.hexapod.stability.x__distance_to_edges__mutmut_{k}":
           "the open polyline closed, or its segments taken the other way round: for feet on a line V is the "
           "farthest pair, one segment either way" for k in (25, 32, 38, 39)},
        **{f"cosim.hexapod.stability.x__distance_to_edges__mutmut_{k}":
           "einsum's subscripts in capitals: the same contraction" for k in (58, 71)},
        "cosim.hexapod.stability.x__margins_on_hull__mutmut_16":
            "the margins of a hull that failed as None for NaN: never read (ok is False for every row)",
        **{f"cosim.hexapod.stability.x__margins_on_hull__mutmut_{k}":
           "the check that the first row's hull is each row's made stricter (the edge taken backwards or "
           "across, the edge's own feet tested, a cross product changed, > tol for >=): rows it fails go "
           "to stability_margin, the reference, and get the same margin" for k in (33, 34, 39, 40, 41, 44, 45,
                                                                                     46, 48, 49)},
        "cosim.hexapod.stability.x_stability_margins__mutmut_1":
            "the hull check's tolerance 1.000000001 m^2 for 1e-9: stricter, every row goes to the reference",
        "cosim.hexapod.stability.x__margins_on_hull__mutmut_73":
            "a centre of mass exactly on an edge's line counted outside: -signed and -distance are both 0 there",
        "cosim.hexapod.stability.x_stability_margin__mutmut_27": "as above, in stability_margin",
        "cosim.hexapod.stability.x_stability_margin__mutmut_42": "closed=None for closed=False: both false",
        "cosim.hexapod.stability.x_stability_margin__mutmut_46":
            "feet on a line taken as a closed polygon in their order: the loop through them covers the segment "
            "between the two farthest, the same distance",
        **{f"cosim.hexapod.stability.x_stability_margins__mutmut_{k}":
           "fewer feet sent to the reference point by point (all of them, three, none): the reference gives "
           "the same margins" for k in (23, 24, 25)},
        "cosim.hexapod.stability.x_stability_margins__mutmut_64": "done[:] = None for False: numpy stores False",
        **{f"cosim.hexapod.stability.x_stability_margins__mutmut_{k}":
           "the feet's or the centre of mass's z kept ([:3] for [:2]): only columns 0 and 1 are read" for k in (7, 13)},
        "cosim.hexapod.stability.x_stance_groups__mutmut_10":
            "2 << k for 1 << k: every code doubled, the same groups",
        "cosim.hexapod.stability.x_stance_groups__mutmut_7":
            "the codes as floats: 6 bits are exact in a double, the same groups",
        "cosim.hexapod.stability.x_stance_groups__mutmut_31": "kind='STABLE': numpy reads the kind case-blind",
        "cosim.hexapod.stability.x_stance_groups__mutmut_39":
            "one bound more than the groups: the groups are read by index, the last bound never",
        **{f"cosim.hexapod.stability.x_stance_groups__mutmut_{k}":
           "np.arange without dtype=np.int64: numpy's default integer is int64 on Linux" for k in (12, 14)},
    },
    "loads": {
        **{f"cosim.hexapod.loads.x__as_slice__mutmut_{k}":
           "the contiguity test changed so that it fails more often (never passes for rows that are not one "
           "run): the rows are then indexed as an array, the same values" for k in (2, 8)},
        **{f"cosim.hexapod.loads.x_distribute_weight__mutmut_{k}":
           "the feet's or the centre of mass's z kept ([:3] for [:2]): only x and y are read" for k in (6, 12)},
        "cosim.hexapod.loads.x_distribute_weight__mutmut_46":
            "lstsq without rcond=None: numpy 2's default is that machine-precision cut-off",
        "cosim.hexapod.loads.x_distribute_weight_all__mutmut_37":
            "dx from the feet's y: then dx - dy is the same for every foot, the three points are on a line, det "
            "is 0 and every row goes to the reference, distribute_weight",
        **{f"cosim.hexapod.loads.x_distribute_weight_all__mutmut_{k}":
           "the switch between the all-at-once solve and the reference (distribute_weight, row by row) moved: "
           "more rows sent to the reference (a stricter finiteness or degeneracy test), or values written "
           "into rows the reference then writes over, or NaN rows solved to NaN either way: the same forces"
           for k in (121, 122, 123, 125, 127, 132, 134, 139, 151, 152, 165, 167, 169, 171, 182, 186, 91, 92, 86)},
        "cosim.hexapod.loads.x_distribute_weight_all__mutmut_138":
            "len(legs) >= 3 for > 3 where three feet have already been taken (continue) above: the same test",
        **{f"cosim.hexapod.loads.x_distribute_weight_all__mutmut_{k}":
           "the degeneracy threshold scaled otherwise (by 1 / max, or the largest over all rows, or at least 1): "
           "a threshold between two solves that agree except on feet (nearly) on one line, which both send to "
           "the reference" for k in (170, 176, 178)},
        **{f"cosim.hexapod.loads.x_distribute_weight_all__mutmut_{k}":
           "the matrix's scale left at 1 (np.maximum not in place): for feet within 1 m of the centre of mass "
           "the threshold 1e-9 scale^3 is then larger, sending more rows to the reference" for k in (74, 77)},
        **{f"cosim.hexapod.loads.x_distribute_weight_all__mutmut_{k}":
           "the three-feet threshold changed (>= for >, 1e-9 / scale^3, 3e-9 scale, 1e-9 scale^4): Cramer's rule "
           "and the reference solve the same square system; they part only at det = 0, which both send to the "
           "reference" for k in (84, 85, 87, 88)},
    },
    "sweep_worker": {
        "cosim.sweep.worker.x_run_point__mutmut_20":
            "the pool tests swapped: a point given no pool runs on a fresh instance and one given a pool on a pool of "
            "its own; the pool only reuses instances (fmi3Reset), the row is the same",
        "cosim.sweep.worker.x_run_point__mutmut_24":
            "no pool passed to the run: a fresh instance instead of a reused one, the same row",
        "cosim.sweep.worker.x_run_point__mutmut_32": "as above, for the pool the caller gave",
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
        copy = os.path.join(work, "mutants", d)
        if os.path.isdir(copy):
            shutil.rmtree(copy)
        elif os.path.isfile(copy):
            os.remove(copy)
    return work


def environment():
    """The environment of mutmut's runs: the compiled libraries and caches in ``mutants/cache/``."""
    env = dict(os.environ)
    env["COSIM_NATIVE_CACHE"] = os.path.join(OUT, "cache")
    env.setdefault("MPLBACKEND", "Agg")
    return env


def results(work, target):
    """{mutant name: status} of the target's mutants, from mutmut's ``.meta`` file."""
    with open(os.path.join(work, "mutants", target.source + ".meta"), encoding="utf-8") as f:
        codes = json.load(f)["exit_code_by_key"]
    return {k: STATUS_BY_EXIT.get(v, "suspicious") for k, v in codes.items() if target.selected(k)}


def show(work, name, env):
    """The diff of mutant ``name`` (``mutmut show``)."""
    proc = subprocess.run([sys.executable, "-m", "mutmut", "show", name], cwd=work, env=env,
                          capture_output=True, text=True)
    return proc.stdout.strip() or proc.stderr.strip()


#: A dtype given to np.asarray, which a mutant drops or makes None.
_DTYPE = re.compile(r"np\.asarray\((?P<arg>[^()]*), dtype=(?:float|bool)\)")


def dtype_only(diff):
    """Whether a mutant only drops the dtype of an ``np.asarray(x, dtype=float)`` (or ``bool``), or makes it None.

    Equivalent by rule (docs/verification.md): every such call of these modules takes arrays or lists of the
    numbers the dtype names, from the modules' own callers, and what follows is arithmetic or a comparison
    that gives the same values on them.
    """
    removed = [line[1:] for line in diff.splitlines() if line.startswith("-") and not line.startswith("---")]
    added = [line[1:] for line in diff.splitlines() if line.startswith("+") and not line.startswith("+++")]
    if len(removed) != 1 or len(added) != 1 or not _DTYPE.search(removed[0]):
        return False
    line = removed[0]
    variants = {line[:m.start()] + f"np.asarray({m['arg']}, {tail})" + line[m.end():]
                for m in _DTYPE.finditer(line) for tail in ("dtype=None", "")}
    return added[0] in variants


def run(name, target, max_children):
    """Run mutmut on one module; its row of the score table (:func:`score`), or None if mutmut failed."""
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
    return score(name, target, wall, time.strftime("%Y-%m-%d"))


def score(name, target, wall, date):
    """The module's row from mutmut's results in ``mutants/NAME/``: counts, score, survivors (their diffs to
    ``survivors.txt``); ``wall`` (s) and ``date`` those of the run.
    """
    work = os.path.join(OUT, name)
    env = environment()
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
    survivors, by_rule, diffs = [], [], []
    for n in sorted(n for n, s in status.items() if s not in KILLED and n not in equivalent):
        diff = show(work, n, env)
        (by_rule if dtype_only(diff) else survivors).append(n)
        diffs.append(("[equivalent by rule: dtype] " if n in by_rule else "") + diff)
    eq += len(by_rule)
    with open(os.path.join(work, "survivors.txt"), "w", encoding="utf-8") as f:
        f.write("\n\n".join(diffs) + "\n" if diffs else "no survivors\n")
    judged = len(status) - eq
    return {"module": name, "file": target.source, "mutants": len(status), "killed": killed, "equivalent": eq,
            "survived": len(survivors), "score_pct": round(100.0 * killed / judged, 1) if judged else 100.0,
            "wall_s": round(wall, 1), "survivors": survivors, "equivalent_by_dtype_rule": len(by_rule),
            "functions": list(target.functions) or "all", "date": date}


def table(rows):
    """The score table (Markdown) of the rows of :func:`run`."""
    lines = ["| module | file | mutants | killed | equivalent | survived | score | wall time |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['module']} | `{r['file']}` | {r['mutants']} | {r['killed']} | {r['equivalent']} | "
                     f"{r['survived']} | {r['score_pct']:.1f} % | {r['wall_s'] / 60:.1f} min |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    """Run the modules asked for (all by default), one after the other; 0, or 1 if mutmut failed on one."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("modules", nargs="*", help=f"modules to run (default: all): {', '.join(TARGETS)}")
    ap.add_argument("--max-children", type=int, default=1, help="mutmut's processes (default 1)")
    ap.add_argument("--list", action="store_true", help="list the modules and their tests, run nothing")
    ap.add_argument("--report", action="store_true",
                    help="score the results of the last run again (after EQUIVALENT changed), run nothing")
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
        if args.report:
            old = scores.get(n)
            if old is None or not os.path.isdir(os.path.join(OUT, n, "mutants")):
                print(f"mutants: {n} has not run yet: nothing to score", file=sys.stderr)
                failed = True
                continue
            row = score(n, TARGETS[n], old["wall_s"], old["date"])
        else:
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
    """Whether the package ``name`` cannot be imported here."""
    import importlib.util

    return importlib.util.find_spec(name) is None


if __name__ == "__main__":
    sys.exit(main())
