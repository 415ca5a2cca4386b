"""Wrong answers never pass silently (issue 29): runaway runs, angles beyond a turn, gaits that fall, stale
outputs, and the smaller slips a new user meets. Each bad input is one line, exit status 2, no traceback and
nothing written; each limit is checked against what the runs really write.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, run_cli
from cosim.engine import limits
from cosim.hexapod import gait as gaits
from cosim.hexapod import stability
from cosim.hexapod.robot import load_robot

LEG = str(ROOT / "fmus/HexapodLeg.fmu")
DYN = str(ROOT / "fmus/HexapodLegDynamic.fmu")
ROBOT_FMU = str(ROOT / "fmus/HexapodRobotDynamic.fmu")


def one_line(proc, *fragments):
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    assert "Traceback" not in proc.stdout + proc.stderr
    for f in fragments:
        assert f in lines[0], lines[0]
    return lines[0]


def nothing_in(out):
    assert not out.exists() or list(out.iterdir()) == []


# -- runaway runs -------------------------------------------------------------------------------------------

@pytest.mark.fmu
def test_a_speed_in_m_s_is_refused_before_the_walk_naming_the_cause(tmp_path):
    out = tmp_path / "w"
    line = one_line(run_cli("walk", "--fmu", LEG, "--speed", "0.03", "--out", out),
                    "8,000,000 steps", "--max-steps 1,000,000", "--speed 0.03 mm/s", "a speed in m/s?")
    # The steps as the plan makes them: the gait cycle stride / (speed duty), three cycles and the last landing.
    T = 0.040 / (0.03e-3 * 0.5)
    assert f"cycles of {T:,.6g} s" in line
    nothing_in(out)


@pytest.mark.fmu
def test_the_estimate_comes_before_the_plan(tmp_path):
    """10^15 steps: a plan of that size could never be made, so the refusal comes before it."""
    out = tmp_path / "w"
    one_line(run_cli("walk", "--fmu", LEG, "--speed", "1e-9", "--out", out), "--max-steps", "a speed in m/s?")
    one_line(run_cli("walk", "--body", "dynamic", "--robot-fmu", ROBOT_FMU, "--speed", "1e-9", "--out", out),
             "--max-steps")
    nothing_in(out)


@pytest.mark.fmu
@pytest.mark.parametrize("args, fragments", [
    (["simulate", "--fmu", LEG, "--speed", "0.001"], ["--max-steps", "--speed 0.001 mm/s", "a speed in m/s?"]),
    (["simulate", "--fmu", LEG, "--step", "1e-7"], ["--max-steps", "--step 1e-07 s: a step that small? (1e-07 s is "
                                                   "0.1 us; the default is 1 ms)"]),
    (["simulate", "--fmu", LEG, "--scenario", "step", "--swing-time", "1e9"], ["--swing-time 1e+09 s: a swing time"]),
    (["simulate", "--fmu", LEG, "--duration", "5000"], ["5,000,000 steps", "--duration 5000 s"]),
    (["walk", "--fmu", LEG, "--cycles", "1000"], ["--max-steps", "--cycles 1000: that many cycles"]),
    (["walk", "--fmu", LEG, "--cycles", "1e7"], ["at least 26,666,666,667 steps", "--cycles 1e+07: that many"]),
    (["walk", "--fmu", LEG, "--distance", "1e12"], ["at least", "--distance 1e+12 mm"]),
    (["walk", "--fmu", LEG, "--speed", "0.1", "--max-steps", "3000000"], ["5.66 GB", "--max-output 1000 MB"]),
    (["payload", "--fmu", DYN, "--speed", "0.01"], ["--max-steps", "--speed 0.01 mm/s"]),
    (["walk", "--fmu", LEG, "--max-output", "1"], ["--max-output 1 MB", "results.csv", "MB"]),
    (["simulate", "--fmu", LEG, "--max-steps", "1000"], ["2,000 steps", "--max-steps 1,000"]),
])
def test_runaway_runs_are_one_line(tmp_path, args, fragments):
    out = tmp_path / "o"
    one_line(run_cli(*args, "--out", out), *fragments)
    nothing_in(out)


@pytest.mark.fmu
def test_the_limits_let_a_run_through_when_raised(tmp_path):
    refused = run_cli("walk", "--fmu", LEG, "--cycles", "1", "--max-steps", "2000", "--out", tmp_path / "a", "--no-plot")
    one_line(refused, "2,667 steps", "--max-steps 2,000")
    nothing_in(tmp_path / "a")
    ok = run_cli("walk", "--fmu", LEG, "--cycles", "1", "--max-steps", "3000", "--out", tmp_path / "b", "--no-plot",
                 "--quiet")
    assert ok.returncode == 0, ok.stderr
    # One cycle of 0.04 m / (0.03 m/s x 0.5) = 2.667 s, its swings landed by then: 2667 steps.
    assert json.loads((tmp_path / "b/summary.json").read_text())["summary"]["steps"] == round(0.04 / 0.015 / 1e-3)


@pytest.mark.fmu
@pytest.mark.parametrize("args", [
    ["simulate", "--fmu", LEG],
    ["simulate", "--fmu", DYN],
    ["walk", "--fmu", LEG, "--cycles", "1"],
    ["walk", "--fmu", DYN, "--cycles", "1"],
    ["walk", "--body", "dynamic", "--robot-fmu", ROBOT_FMU, "--cycles", "1"],
])
def test_the_output_estimate_is_the_table_written(tmp_path, args, monkeypatch):
    """The columns the estimate counts are the CSV's; its bytes within 30 % of the file's."""
    from cosim.app.cli import main

    seen = []
    real = limits.check_output
    monkeypatch.setattr(limits, "check_output", lambda rows, columns, name="results.csv":
                        (seen.append((rows, columns)), real(rows, columns, name))[1])
    out = tmp_path / "o"
    assert main([*args, "--out", str(out), "--no-plot", "--quiet"]) == 0
    lines = (out / "results.csv").read_text().splitlines()
    # Checked once the plan's length is known (a walk's, before the plan: its commanded time; the last swings'
    # landing may add rows), and again where the run's own table is known.
    assert seen and all(columns == len(lines[0].split(",")) for _, columns in seen)
    assert all(rows <= len(lines) - 1 for rows, _ in seen)
    rows, columns = seen[-1]
    assert rows >= 0.9 * (len(lines) - 1)
    size = (out / "results.csv").stat().st_size
    assert 0.7 < limits.output_bytes(rows, columns) / size < 1.3


@pytest.mark.fmu
@pytest.mark.ecos
def test_the_ssp_estimate_is_the_table_written(tmp_path, monkeypatch):
    from cosim.app.cli import main

    seen = []
    real = limits.check_output
    monkeypatch.setattr(limits, "check_output", lambda rows, columns, name="results.csv":
                        (seen.append((rows, columns)), real(rows, columns, name))[1])
    out = tmp_path / "o"
    assert main(["ssp", str(ROOT / "fmus/HexapodLegStroke.ssp"), "--out", str(out), "--no-plot"]) == 0
    lines = (out / "ssp_results.csv").read_text().splitlines()
    assert seen == [(len(lines) - 1, len(lines[0].split(",")))]
    assert 0.7 < limits.output_bytes(*seen[0]) / (out / "ssp_results.csv").stat().st_size < 1.3
    one_line(run_cli("ssp", ROOT / "fmus/HexapodLegStroke.ssp", "--out", tmp_path / "x", "--stop", "2000"),
             "--max-steps")


def test_a_sweep_point_beyond_the_limits_is_an_error_row_not_a_long_run():
    from cosim.jobs import specs
    from cosim.sweep.worker import run_point

    spec = specs.from_user(specs.WalkSpec, {"fmu": LEG, "speed": 0.03})
    row = run_point("walk", spec, {}, {})
    assert row["status"] == "error" and "--max-steps" in row["error"] and row["wall_s"] < 60


# -- angles ---------------------------------------------------------------------------------------------------

def test_angles_beyond_a_turn_without_deg_are_one_line():
    one_line(run_cli("kinematics", "--q", "90", "50", "90"), "90 rad", "beyond a whole turn", "--deg")
    one_line(run_cli("kinematics", "--q", "400", "50", "90", "--deg"), "400 deg", "beyond a whole turn")
    for args in (["--q", "1.5708", "0.8727", "1.5708"], ["--q", "90", "50", "90", "--deg"]):
        proc = run_cli("kinematics", *args, "--json")
        assert proc.returncode == 0, proc.stderr
        assert json.loads(proc.stdout)["q_rad"] == pytest.approx(np.deg2rad([90, 50, 90]), abs=1e-4)


# -- gaits that fall ----------------------------------------------------------------------------------------------

def test_support_intervals_are_the_feet_down_at_every_phase():
    """Gait.support against the phases sampled densely (a foot is down while its phase is below the duty)."""
    cases = [*gaits.GAITS.values(), gaits.Gait("all", 0.5, (0,) * 6), gaits.Gait("short", 0.3, (0, .5, 0, .5, 0, .5)),
             gaits.Gait("odd", 0.55, (0.1, 0.7, 0.35, 0.9, 0.2, 0.6))]
    t = (np.arange(100_000) + 0.5) / 100_000
    for g in cases:
        down = (np.mod(t[:, None] + np.array(g.offsets)[None, :], 1.0) < g.duty)
        for a, b, legs in g.support():
            inside = (t > a) & (t < b)
            assert inside.any()
            assert np.all(down[inside] == np.isin(np.arange(6), legs)), (g.name, a, b)
        assert g.feet_down() == int(down.sum(axis=1).min())


def test_the_standard_gaits_stand():
    robot = load_robot(None)
    for g in gaits.GAITS.values():
        assert stability.support_fall(g, robot) is None


def _robot_with_gaits(tmp_path):
    text = (ROOT / "cosim/hexapod/robots/default.toml").read_text() + """
[gaits.jump]
duty = 0.5
offsets = [0, 0, 0, 0, 0, 0]

[gaits.short]
duty = 0.3
offsets = [0.0, 0.5, 0.0, 0.5, 0.0, 0.5]

[gaits.sides]
duty = 0.5
offsets = [0.0, 0.0, 0.0, 0.5, 0.5, 0.5]
"""
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


@pytest.mark.fmu
@pytest.mark.parametrize("gait, fragments", [
    ("jump", ["gait 'jump' leaves no foot down from phase 0.500 to 1.000", "--allow-falling"]),
    ("short", ["gait 'short' leaves no foot down from phase 0.300 to 0.500"]),
    # Three feet down, all on the left: the centre of mass is outside their line from the start.
    ("sides", ["leaves the support polygon at t = 0.000 s", "left_front, left_middle, left_rear down"]),
])
def test_a_gait_that_falls_is_one_line_naming_phase_and_legs(tmp_path, gait, fragments):
    robot = _robot_with_gaits(tmp_path)
    out = tmp_path / "w"
    one_line(run_cli("walk", "--fmu", LEG, "--robot", robot, "--gait", gait, "--out", out), *fragments)
    one_line(run_cli("walk", "--body", "dynamic", "--robot-fmu", ROBOT_FMU, "--robot", robot, "--gait", gait,
                     "--out", out), *fragments)
    nothing_in(out)


@pytest.mark.fmu
def _not_json(constant):
    raise ValueError(f"{constant} is not JSON")


def test_a_falling_gait_walked_for_study_says_it_falls(tmp_path):
    robot = _robot_with_gaits(tmp_path)
    out = tmp_path / "w"
    proc = run_cli("walk", "--fmu", LEG, "--robot", robot, "--gait", "short", "--allow-falling", "--out", out,
                   "--no-plot", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert "the plan falls" in proc.stdout and "weight carried" not in proc.stdout
    # Strict JSON (no NaN or -Infinity, which other readers refuse): the margin with no foot down is null.
    summary = json.loads((out / "summary.json").read_text(), parse_constant=_not_json)["summary"]
    assert summary["min_stability_margin_mm"] is None
    falls = summary["plan_falls"]
    assert falls["phase"] == [0.3, 0.5] and falls["legs_down"] == []
    ok = run_cli("walk", "--fmu", LEG, "--cycles", "1", "--out", tmp_path / "ok", "--no-plot", "--quiet")
    assert "weight carried" in ok.stdout
    assert json.loads((tmp_path / "ok/summary.json").read_text())["summary"]["plan_falls"] is None


def test_a_planned_margin_below_zero_is_found_where_it_is():
    """margin_fall against the margins given: the first sample below 0, its phase and legs."""
    robot = load_robot(None)
    time = np.arange(11) * 0.1
    stance = np.ones((11, 6), dtype=bool)
    stance[4:, 3:] = False
    margin = np.array([0.02] * 4 + [-0.001, -0.003, 0.01] + [0.02] * 4)
    fall = stability.margin_fall(robot, time, stance, margin, cycle_time=0.3)
    assert fall["time_s"] == pytest.approx(0.4) and fall["phase"] == pytest.approx(0.4 / 0.3 - 1)
    assert fall["legs_down"] == ["left_front", "left_middle", "left_rear"] and fall["margin_m"] == -0.003
    assert stability.margin_fall(robot, time, stance, np.abs(margin), 0.3) is None


# -- clean outputs ------------------------------------------------------------------------------------------------

@pytest.mark.fmu
def test_a_run_leaves_no_file_of_an_earlier_run_it_did_not_write(tmp_path):
    out = tmp_path / "o"
    assert run_cli("simulate", "--fmu", LEG, "--out", out, "--draw-leg", "--quiet").returncode == 0
    assert {"leg.gif", "leg.html", "leg_stills.png", "foot_path.png"} <= {p.name for p in out.iterdir()}
    (out / "notes.txt").write_text("mine")  # a file no run of ours wrote
    again = run_cli("simulate", "--fmu", LEG, "--out", out, "--no-plot", "--quiet")
    assert again.returncode == 0 and "removed" not in again.stderr  # the same command replaces its own quietly
    assert sorted(p.name for p in out.iterdir()) == [".cosim-outputs.json", "notes.txt", "results.csv", "summary.json"]
    assert json.loads((out / ".cosim-outputs.json").read_text()) == {"command": "simulate",
                                                                    "files": ["results.csv", "summary.json"]}
    # Another command into the same directory: the directory is its run's.
    assert run_cli("walk", "--fmu", LEG, "--cycles", "1", "--out", out, "--no-plot", "--quiet").returncode == 0
    assert json.loads((out / "summary.json").read_text())["summary"]["gait"] == "tripod"
    # Whose files another command removes, it names.
    assert run_cli("simulate", "--fmu", LEG, "--out", out, "--quiet").returncode == 0
    plotted = sorted(json.loads((out / ".cosim-outputs.json").read_text())["files"])
    walk = run_cli("walk", "--fmu", LEG, "--cycles", "1", "--out", out, "--no-plot", "--quiet")
    gone = [n for n in plotted if n not in ("results.csv", "summary.json")]
    assert walk.returncode == 0 and gone and not any((out / n).exists() for n in gone)
    assert f"note: removed {len(gone)} files of the earlier simulate run in {out}" in walk.stderr
    assert len(walk.stderr.strip().splitlines()) == 1


def test_a_manifest_never_reaches_outside_its_directory(tmp_path):
    from cosim.engine.results import MANIFEST, atomic_outputs

    out = tmp_path / "o"
    out.mkdir()
    (tmp_path / "outside.txt").write_text("keep")
    (out / MANIFEST).write_text(json.dumps({"files": ["../outside.txt", "/etc/hostname", "a.txt"]}))
    (out / "a.txt").write_text("stale")
    with atomic_outputs(out, run="test") as target:
        with open(target("b.txt"), "w") as f:
            f.write("new")
    assert (tmp_path / "outside.txt").read_text() == "keep" and not (out / "a.txt").exists()
    assert (out / "b.txt").read_text() == "new"


# -- the smaller points -------------------------------------------------------------------------------------------

def test_a_robot_file_error_names_the_file_once(tmp_path):
    bad = tmp_path / "r.toml"
    bad.write_text((ROOT / "cosim/hexapod/robots/default.toml").read_text() + '\n[gaits.x]\nduty = "half"\n'
                   "offsets = [0, 0.5, 0, 0.5, 0, 0.5]\n")
    line = one_line(run_cli("walk", "--robot", bad, "--gait", "x"), "robot file r.toml: [gaits.x] duty")
    assert line.count("robot file") == 1


@pytest.mark.parametrize("args, fragments", [
    (["walk", "--sped", "30"], ["unrecognized arguments: --sped 30", "did you mean --speed?", "'python -m cosim walk --help'"]),
    (["sweep", "x.toml", "--wokers", "2"], ["did you mean --workers?", "'python -m cosim sweep --help'"]),
    (["wlak"], ["invalid choice: 'wlak'", "did you mean 'walk'?"]),
    (["walk", "--controller", "clsed"], ["did you mean 'closed'?"]),
])
def test_a_mistyped_option_is_named_with_the_closest_one(args, fragments):
    one_line(run_cli(*args), *fragments)


def test_cosim_in_a_python_without_the_packages_says_what_to_do():
    code = "import sys, runpy; sys.modules['numpy'] = None; runpy.run_module('cosim', run_name='__main__')"
    proc = subprocess.run([sys.executable, "-c", code, "walk"], cwd=ROOT, capture_output=True, text=True,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    one_line(proc, "'numpy' is not installed in this Python", "make setup", ".venv/bin/python")


def test_the_dynamic_robot_stills_name_one_fmu():
    from cosim.figures.hexapod import stills_source

    assert stills_source({"body": "dynamic"}) == "the dynamic robot FMU's outputs"
    assert "six leg FMU instances" in stills_source({})


@pytest.mark.fmu
def test_a_sweep_prints_every_best_design_numbered_as_its_csv(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f"""
command = "simulate"
[options]
fmu = "{LEG}"
scenario = "stroke"
[grid]
speed = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
[metrics]
objective = "max_error_m"
goal = "min"
best = 5
""")
    out = tmp_path / "o"
    proc = subprocess.run([sys.executable, "-m", "cosim", "sweep", str(sweep), "--out", str(out), "--workers", "1",
                           "--quiet", "--no-plot"], cwd=ROOT, capture_output=True, text=True,
                          env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    printed = [line.split(":")[0].split()[1] for line in proc.stdout.splitlines() if line.startswith("    point ")]
    best = (out / "best.csv").read_text().splitlines()[1:]
    assert len(printed) == 5 and printed == [row.split(",")[0] for row in best]
    assert "6 ok, 0 infeasible, 0 error" in proc.stdout
    assert math.isfinite(float(best[0].split(",")[-1]))
