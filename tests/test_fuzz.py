"""Inputs no one thought of (issue 22): Hypothesis over the robot file, the sweep file, trajectory files and options.

Each input starts from a valid one and is then broken in one to three
places: a value replaced by NaN, an infinity, a huge, negative or zero
number, a value of the wrong type; a key dropped or one added; or bytes that
are not UTF-8. ``python -m cosim`` runs in this process
(:func:`cosim.app.cli.main`) with the real leg FMU, so the checks that come
before a run are what is exercised; the run itself is replaced by raising
:class:`Accepted`. The property: an input is either accepted, or refused
with exit status 2, one line on stderr and nothing written. Never a
traceback (any other exception fails the test).
"""

import math
import os
import shutil
import tempfile
import tomllib

import pytest
import toml_text
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from conftest import LEG_FMU, ROOT
from cosim.app.cli import main

EXAMPLES = 500
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

# A warning would be a second line on a user's terminal: each one fails the test.
pytestmark = [pytest.mark.fmu, pytest.mark.filterwarnings("error")]


class Accepted(Exception):
    """Raised where the run would start: every check before it passed."""


def _accept(*args, **kwargs):
    raise Accepted


#: Values that break a number, a string, a list or a table where they land.
BAD_VALUES = st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 2 ** 63 - 1, -(2 ** 63), -1.0, -1,
                              0, 0.0, 1e-320, "", "x", "nan", True, False, [], [1.0], [[]], {}, {"x": 1.0},
                              [math.nan, 1.0, 2.0], ["a", "b", "c"]])
EXTRA_KEYS = st.sampled_from(["extra", "Mass", "legs2", "", " ", "é", "start.", "name "])


@st.composite
def broken(draw, doc):
    """``doc`` (nested dicts and lists) broken in one to three places."""
    doc = _copy(doc)
    # Every value drawn is copied: a later change to it must not reach the shared one in BAD_VALUES.
    for _ in range(draw(st.integers(1, 3))):
        parent, key = _place(draw, doc)
        action = draw(st.sampled_from(["replace", "replace", "drop", "add"]))
        if action == "replace" or (action == "drop" and isinstance(parent, list)):
            parent[key] = _copy(draw(BAD_VALUES))
        elif action == "drop":
            del parent[key]
        else:
            target = parent[key] if isinstance(parent[key], dict) else parent
            if isinstance(target, dict):
                target[draw(EXTRA_KEYS)] = _copy(draw(BAD_VALUES))
            else:
                parent[key] = _copy(draw(BAD_VALUES))
    return doc


def _copy(doc):
    if isinstance(doc, dict):
        return {k: _copy(v) for k, v in doc.items()}
    if isinstance(doc, list):
        return [_copy(v) for v in doc]
    return doc


def _place(draw, doc):
    """A (container, key) somewhere in ``doc``: a walk down from the top that stops at random."""
    parent, key = None, None
    node = doc
    while isinstance(node, (dict, list)) and node:
        keys = list(node) if isinstance(node, dict) else list(range(len(node)))
        parent, key = node, draw(st.sampled_from(keys))
        node = parent[key]
        if not draw(st.booleans()):
            break
    if parent is None:  # an empty document: add to it
        doc["extra"] = 1.0
        return doc, "extra"
    return parent, key


@st.composite
def file_bytes(draw, doc):
    """A broken ``doc`` as TOML, sometimes with bytes that are not UTF-8 in it (or TOML that is not valid)."""
    text = toml_text.dumps(draw(broken(doc))).encode()
    kind = draw(st.sampled_from(["toml", "toml", "toml", "latin-1", "cut"]))
    if kind == "latin-1":
        at = draw(st.integers(0, len(text)))
        return text[:at] + draw(st.sampled_from([b"\xff", b"\xe9", b"\xc3\x28", b"\x80\x80"])) + text[at:]
    if kind == "cut":
        return text[: draw(st.integers(0, len(text)))]
    return text


class Case:
    """A scratch directory for one example: the input file and the --out directory."""

    def __init__(self):
        self.dir = tempfile.mkdtemp(prefix="cosim-fuzz-")
        self.out = os.path.join(self.dir, "out")

    def file(self, name, data):
        path = os.path.join(self.dir, name)
        with open(path, "wb") as f:
            f.write(data)
        return path

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)


def run_checked(argv, capsys, case):
    """:func:`check`, its outcome counted (``pytest --hypothesis-show-statistics`` shows the split)."""
    event(check(argv, capsys, case))


def check(argv, capsys, case):
    """Run ``argv``: accepted, or exit 2 with one line and nothing in --out."""
    capsys.readouterr()
    try:
        status = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse refuses a value by exiting (one line: cosim.jobs.commandline)
        status = exc.code
    except Accepted:
        return "accepted"
    finally:
        out, err = capsys.readouterr()
    assert status == 2, (argv, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), (argv, err)
    assert "Traceback" not in err + out
    assert not os.path.exists(case.out) or os.listdir(case.out) == [], (argv, os.listdir(case.out))
    return "refused"


@pytest.fixture(scope="module")
def pool():
    from cosim.fmi.fmu import FMUPool

    with FMUPool() as p:
        yield p


@pytest.fixture
def no_runs(monkeypatch, pool):
    """Every command stops where its run would begin: after its checks, before any stepping.

    The leg FMU a simulate opens comes from one pool (reset, not loaded
    again), so an example costs its checks, not an FMU load.
    """
    from cosim.engine import master
    from cosim.hexapod import walk
    from cosim.sweep import cli as sweep_cli

    opened = master.opened

    def pooled(fmu_path, start_values, instance_name="leg", pool_=None):
        return opened(fmu_path, start_values, instance_name, pool)

    monkeypatch.setattr(master, "opened", pooled)
    monkeypatch.setattr(master, "run_loop", _accept)
    monkeypatch.setattr(walk, "walk", _accept)
    monkeypatch.setattr(sweep_cli, "connect", _accept)


def _default_robot():
    with open(ROOT / "cosim" / "hexapod" / "robots" / "default.toml", "rb") as f:
        return tomllib.load(f)


ROBOT = _default_robot()
SWEEP = {
    "command": "simulate",
    "timeout_s": 60.0,
    "options": {"fmu": str(LEG_FMU), "scenario": "stroke", "stroke": 40.0, "lengths": [0.05, 0.10, 0.10]},
    "start_values": {},
    "grid": {"speed": [10.0, 20.0], "L2": [0.09, 0.10]},
    "samples": {"n": 2, "seed": 1, "ranges": {"stroke": [20.0, 40.0]}},
    "metrics": {"keep": ["max_error_m"], "objective": "max_error_m", "goal": "min", "best": 2},
}
#: Waypoints (mm) near the kinematic leg's initial foot position.
TRAJECTORY = {"units": "mm", "speed": 20.0, "points": [[0.0, 37.67, -140.88], [20.0, 37.67, -140.88]]}


@FUZZ
@given(data=file_bytes(ROBOT))
def test_fuzzed_robot_files_are_accepted_or_refused_in_one_line(data, no_runs, capsys):
    case = Case()
    try:
        run_checked(["walk", "--robot", case.file("robot.toml", data), "--fmu", LEG_FMU, "--out", case.out, "--quiet"],
              capsys, case)
    finally:
        case.close()


@FUZZ
@given(data=file_bytes(SWEEP))
def test_fuzzed_sweep_files_are_accepted_or_refused_in_one_line(data, no_runs, capsys):
    case = Case()
    try:
        run_checked(["sweep", case.file("sweep.toml", data), "--out", case.out, "--quiet"], capsys, case)
    finally:
        case.close()


@FUZZ
@given(data=file_bytes(TRAJECTORY))
def test_fuzzed_trajectory_files_are_accepted_or_refused_in_one_line(data, no_runs, capsys):
    case = Case()
    try:
        run_checked(["simulate", "--trajectory", case.file("path.toml", data), "--fmu", LEG_FMU, "--out", case.out,
               "--quiet"], capsys, case)
    finally:
        case.close()


#: Option values as typed: NaN, infinities, huge, negative, zero, not numbers, not UTF-8 (surrogate escapes).
BAD_TEXT = st.one_of(
    st.sampled_from(["nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e999", "9" * 400, "-1", "0", "-0", "0.0",
                     "1e-320", "abc", "", " ", "1,5", "0x10", "1_000", "\u0661", "\udcff", "--", "-", "1e"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10 ** 30), 10 ** 30).map(str),
)
SIMULATE_OPTIONS = {"--step": 1, "--duration": 1, "--speed": 1, "--stroke": 1, "--lift": 1, "--swing-time": 1,
                    "--cycles": 1, "--q0": 3, "--lengths": 3}
WALK_OPTIONS = {"--speed": 1, "--heading": 1, "--yaw-rate": 1, "--step-height": 1, "--stride": 1,
                "--cycle-time": 1, "--body-height": 1, "--roll": 1, "--pitch": 1, "--shift": 3, "--distance": 1,
                "--step": 1, "--body-mass": 1, "--cycles": 1, "--lengths": 3}


@st.composite
def options(draw, table):
    """One to three options of ``table`` (name -> number of values), each with values from :data:`BAD_TEXT`."""
    names = draw(st.lists(st.sampled_from(sorted(table)), min_size=1, max_size=3, unique=True))
    argv = []
    for name in names:
        argv.append(name)
        argv += [draw(BAD_TEXT) for _ in range(table[name])]
    return argv


@FUZZ
@given(argv=options(SIMULATE_OPTIONS))
def test_fuzzed_simulate_options_are_accepted_or_refused_in_one_line(argv, no_runs, capsys):
    case = Case()
    try:
        run_checked(["simulate", "--fmu", LEG_FMU, *argv, "--out", case.out, "--quiet"], capsys, case)
    finally:
        case.close()


@FUZZ
@given(argv=options(WALK_OPTIONS))
def test_fuzzed_walk_options_are_accepted_or_refused_in_one_line(argv, no_runs, capsys):
    case = Case()
    try:
        run_checked(["walk", "--fmu", LEG_FMU, *argv, "--out", case.out, "--quiet"], capsys, case)
    finally:
        case.close()


@FUZZ
@given(argv=options({"--workers": 1, "--connect-timeout": 1}))
def test_fuzzed_sweep_options_are_accepted_or_refused_in_one_line(argv, no_runs, capsys):
    case = Case()
    try:
        sweep = case.file("sweep.toml", toml_text.dumps(SWEEP).encode())
        run_checked(["sweep", sweep, *argv, "--out", case.out, "--quiet"], capsys, case)
    finally:
        case.close()
