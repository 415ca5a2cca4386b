"""The command line as a user meets it: one clear line on bad input, a
non-zero exit, no traceback, and no results files from a failed run."""

import os
import zipfile

import numpy as np
import pytest

from conftest import ROOT, run_cli
from cosim.leg import kinematics as kin

pytestmark = pytest.mark.fmu  # runs the built FMUs (through the command line or by path)

P0_MM = 1e3 * kin.foot_position(kin.STUDY_LEG.q0)


def assert_one_line_error(proc, *fragments):
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: ")
    assert "Traceback" not in proc.stderr + proc.stdout
    for frag in fragments:
        assert frag in lines[0], lines[0]


def assert_no_outputs(out):
    assert not out.exists() or list(out.iterdir()) == []


def test_simulate_writes_results_and_prints_summary(leg_fmu, tmp_path):
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", leg_fmu, "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert "max tracking error" in proc.stdout and "smallest |det J_v|" in proc.stdout
    assert sorted(p.name for p in out.iterdir()) == [".cosim-outputs.json", "foot_path.png", "foot_path.svg",
                                                     "results.csv", "summary.json"]
    header = (out / "results.csv").read_text().splitlines()[0]
    assert header.startswith("time,q_1,q_2,q_3,qdot_cmd_1,qdot_cmd_2,qdot_cmd_3,"
                             "foot_x_des,foot_y_des,foot_z_des,foot_x,foot_y,foot_z")


def test_help_lists_the_options():
    proc = run_cli("simulate", "--help")
    assert proc.returncode == 0
    for opt in ("--fmu", "--scenario", "--trajectory", "--step", "--duration", "--out"):
        assert opt in proc.stdout


def test_missing_fmu(tmp_path):
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", tmp_path / "nope.fmu", "--out", out)
    assert_one_line_error(proc, "FMU not found", "make fmu")
    assert_no_outputs(out)


def test_file_that_is_not_an_fmu(tmp_path):
    bad = tmp_path / "bad.fmu"
    bad.write_bytes(b"this is not a zip archive")
    proc = run_cli("simulate", "--fmu", bad, "--out", tmp_path / "out")
    assert_one_line_error(proc, "not an FMU")


def test_truncated_fmu(leg_fmu, tmp_path):
    bad = tmp_path / "truncated.fmu"
    data = open(leg_fmu, "rb").read()
    bad.write_bytes(data[: len(data) // 2])
    proc = run_cli("simulate", "--fmu", bad, "--out", tmp_path / "out")
    assert_one_line_error(proc)


def test_fmu_without_the_needed_variables(leg_fmu, tmp_path):
    # The real FMU with its model description edited to rename two outputs.
    bad = tmp_path / "renamed.fmu"
    with zipfile.ZipFile(leg_fmu) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'name="foot_x"', b'name="toe_x"').replace(b'name="q_2"', b'name="knee_angle"')
            dst.writestr(item, data)
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", bad, "--out", out)
    assert_one_line_error(proc, "q_2", "foot_x")
    assert_no_outputs(out)


def test_malformed_toml(leg_fmu, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('units = "mm"\npoints = [[0, 1, 2]\n')
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", leg_fmu, "--trajectory", f, "--out", out)
    assert_one_line_error(proc, "not valid TOML", str(f))
    assert_no_outputs(out)


@pytest.mark.parametrize("body,fragment", [
    ('speed = 20\npoints = [[0, 40, -140]]\n', "units"),
    ('units = "mm"\npoints = [[0, 40, -140]]\n', "speed"),
    ('units = "mm"\nspeed = 20\npoints = [[0, 40]]\n', "points"),
    ('units = "mm"\nspeed = 20\npoints = [[0, 40, nan]]\n', "finite"),
    ('units = "mm"\nspeed = -1\npoints = [[0, 40, -140]]\n', "speed must be > 0"),
    ('units = "mm"\ntimes = [1, 0.5]\npoints = [[0, 40, -140], [0, 45, -140]]\n', "increase"),
    ('units = "mm"\nspeed = 20\nspeeed = 3\npoints = [[0, 40, -140]]\n', "unknown key"),
])
def test_invalid_trajectory_contents(leg_fmu, tmp_path, body, fragment):
    f = tmp_path / "t.toml"
    f.write_text(body)
    proc = run_cli("simulate", "--fmu", leg_fmu, "--trajectory", f, "--out", tmp_path / "out")
    assert_one_line_error(proc, fragment)


def test_waypoint_out_of_reach_is_named(leg_fmu, tmp_path):
    f = tmp_path / "far.toml"
    f.write_text('units = "mm"\nspeed = 20\npoints = [[0, 60, -140], [0, 100, -140], [0, 300, -140]]\n')
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", leg_fmu, "--trajectory", f, "--out", out)
    assert_one_line_error(proc, "waypoint 3", "out of the leg's reach")
    assert_no_outputs(out)


def test_stroke_too_long_leaves_the_workspace(leg_fmu, tmp_path):
    proc = run_cli("simulate", "--fmu", leg_fmu, "--stroke", 400, "--out", tmp_path / "out")
    assert_one_line_error(proc, "out of the leg's reach")


def test_path_into_a_singular_configuration(leg_fmu, tmp_path):
    # Straight along -y across the hip axis (x = y = 0), where det J_v = 0: the study's open controller stops.
    f = tmp_path / "across.toml"
    f.write_text(f'units = "mm"\nspeed = 20\npoints = [[{P0_MM[0]}, {P0_MM[1] - 60.0}, {P0_MM[2]}]]\n')
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", leg_fmu, "--trajectory", f, "--out", out, "--controller", "open")
    assert_one_line_error(proc, "singular configuration")
    assert_no_outputs(out)


@pytest.mark.parametrize("args,fragment", [
    (["--step", "nan"], "finite"),
    (["--step", "0"], "step must be a positive"),
    (["--duration", "0.0015"], "whole number"),
    (["--speed", "-5"], "speed must be a positive"),
    (["--scenario", "walk"], "invalid choice"),
])
def test_bad_command_line_values(leg_fmu, tmp_path, args, fragment):
    proc = run_cli("simulate", "--fmu", leg_fmu, "--out", tmp_path / "out", *args)
    assert_one_line_error(proc, fragment)


def test_kinematics_command_json(tmp_path):
    import json

    proc = run_cli("kinematics", "--q", 90, 50, 90, "--deg", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    np.testing.assert_allclose(out["J"], kin.geometric_jacobian(kin.STUDY_LEG.q0), atol=1e-15)
    assert out["rank_Jv"] == 3 and out["rank_J"] == 3
    assert out["det_Jv"] == pytest.approx(kin.det_linear_jacobian(kin.STUDY_LEG.q0))


def test_make_simulate_output_dir_is_reports_simulate():
    from cosim.app.cli import DEFAULT_OUT

    assert os.path.normpath(DEFAULT_OUT) == os.path.join("reports", "simulate")
    assert (ROOT / "Makefile").read_text().count("reports/simulate") >= 1


# -- review of 14 Dec: bad input that used to end in a traceback or a misleading line --------------

def assert_no_partial_files(*dirs):
    for d in dirs:
        assert not list(d.rglob(".partial-*")), list(d.rglob(".partial-*"))


@pytest.mark.parametrize("command", [
    ["simulate", "--quiet"],
    ["design", "--no-plot"],
    ["ssp", ROOT / "fmus" / "HexapodLegStroke.ssp"],
    ["report"],
])
def test_out_that_is_a_file_is_one_line_before_any_work(tmp_path, command):
    # Used to run the whole simulation (or design, or report) and then fail in os.makedirs with a traceback.
    afile = tmp_path / "afile"
    afile.write_text("")
    for out, fragment in ((afile, "is a file, not a directory"), (afile / "sub", "is a file")):
        proc = run_cli(*command, "--out", out)
        assert_one_line_error(proc, fragment, "--out")
    assert afile.read_text() == ""
    assert_no_partial_files(tmp_path)


def test_interfaces_out_that_is_a_directory_or_under_a_file(leg_fmu, tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("")
    assert_one_line_error(run_cli("interfaces", leg_fmu, "--out", tmp_path), "is a directory", "INTERFACES.md")
    assert_one_line_error(run_cli("interfaces", leg_fmu, "--out", afile / "x.md"), "is a file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


@pytest.mark.parametrize("lengths", [("0", "0.1", "0.1"), ("-0.05", "0.1", "0.1")])
def test_zero_or_negative_link_length_in_simulate(leg_fmu, tmp_path, lengths):
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", leg_fmu, "--lengths", *lengths, "--out", out, "--quiet")
    assert_one_line_error(proc, "link lengths must be three positive")
    assert_no_outputs(out)


@pytest.mark.parametrize("args,fragment", [
    (["--speed", "-3"], "--speed must be a positive number of mm/s, got -3"),  # was "got -0.003" (m/s)
    (["--stroke", "-10"], "--stroke must be a positive number of mm, got -10"),  # was "length ... got -0.01"
    (["--step", "1e-9"], "more than --max-steps"),  # was numpy's MemoryError traceback (89 GiB)
    (["--duration", "1e9"], "more than --max-steps"),
    (["--step", "0.1", "--duration", "2"], "unstable (K h = 2.5 >= 2)"),  # ran, silently 22 mm off the path
    (["--q0", "1e300", "0", "0"], "--q0: an angle of 1e+300 deg is beyond a whole turn"),  # printed 300 digits
    (["--q0", "90", "-400", "90"], "--q0: an angle of -400 deg is beyond a whole turn"),
])
def test_bad_numbers_named_in_the_users_units(leg_fmu, tmp_path, args, fragment):
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", leg_fmu, "--out", out, "--quiet", *args)
    assert_one_line_error(proc, fragment)
    assert_no_outputs(out)


def test_a_step_the_closed_gain_tolerates_still_runs_and_open_takes_any(leg_fmu, tmp_path):
    # K h = 25 * 0.04 = 1 (deadbeat) is stable: the foot follows the stroke; the open controller has no K.
    proc = run_cli("simulate", "--fmu", leg_fmu, "--out", tmp_path / "a", "--quiet", "--no-plot",
                   "--step", "0.04", "--duration", "2")
    assert proc.returncode == 0, proc.stderr
    import json

    s = json.loads((tmp_path / "a" / "summary.json").read_text())["summary"]
    assert s["max_error_m"] < 1e-4
    proc = run_cli("simulate", "--fmu", leg_fmu, "--out", tmp_path / "b", "--quiet", "--no-plot",
                   "--step", "0.1", "--duration", "2", "--controller", "open")
    assert proc.returncode == 0, proc.stderr


def test_trajectory_file_that_is_not_text(leg_fmu, tmp_path):
    f = tmp_path / "bin.toml"
    f.write_bytes(b"\xff\xfe\x00 garbage")
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", leg_fmu, "--trajectory", f, "--out", out)
    assert_one_line_error(proc, "not valid TOML", "UTF-8")
    assert_no_outputs(out)


def test_trajectory_too_slow_for_memory(leg_fmu, tmp_path):
    f = tmp_path / "slow.toml"
    f.write_text(f'units = "mm"\nspeed = 1e-9\npoints = [[{P0_MM[0] + 1}, {P0_MM[1]}, {P0_MM[2]}]]\n')
    proc = run_cli("simulate", "--fmu", leg_fmu, "--trajectory", f, "--out", tmp_path / "out")
    assert_one_line_error(proc, "more than --max-steps", "the trajectory file's speed or times")


def test_summary_counts_the_steps_of_the_run_not_its_points(tmp_path):
    # 40 steps, each speed-limited: the summary said "speed 41 steps" (it counted the last point's
    # command, which is never applied) and damped intervals ran one step past the end of the run.
    import json

    dyn = ROOT / "fmus" / "HexapodLegDynamic.fmu"
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", dyn, "--speed", 1000, "--out", out, "--quiet", "--no-plot")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())["summary"]
    scale = np.genfromtxt(out / "results.csv", delimiter=",", names=True)["ctrl_speed_scale"]
    assert s["steps"] == 40 == len(scale) - 1
    assert s["speed_limited_steps"] == int(np.sum(scale[:-1] < 1.0)) == 40
    assert "speed 40 steps" in proc.stdout


def test_damped_interval_ends_with_the_run(leg_fmu, tmp_path):
    # Into the hip axis (det J_v = 0) with the closed controller: damped to the end.
    import json

    f = tmp_path / "axis.toml"
    f.write_text(f'units = "mm"\nspeed = 20\npoints = [[0, 0, {P0_MM[2]}]]\n')
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", leg_fmu, "--trajectory", f, "--out", out, "--quiet", "--no-plot")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())["summary"]
    lam = np.genfromtxt(out / "results.csv", delimiter=",", names=True)["ctrl_damping"]
    assert s["damped_steps"] == int(np.sum(lam[:-1] > 0)) > 0
    assert s["damped_intervals_s"][-1][1] == pytest.approx(s["duration_s"], abs=1e-12)


def test_ctrl_c_during_a_long_run_writes_nothing(leg_fmu, tmp_path):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    # 1.2 million steps (about 20 s); interrupted after 4 s, in the loop or, on a slow machine, still starting.
    proc = subprocess.Popen([sys.executable, "-m", "cosim", "simulate", "--fmu", leg_fmu, "--duration", "1200",
                             "--max-steps", "2000000", "--out", str(out), "--quiet"], cwd=ROOT, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(4.0)
    assert proc.poll() is None
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert stderr.strip().splitlines() == ["error: interrupted; no results were written"], stderr
    assert_no_outputs(out)
    assert_no_partial_files(tmp_path)


def _build_fmu(*args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, str(ROOT / "fmus" / "build_fmu.py"), *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)


def test_build_fmu_out_that_is_a_directory_or_under_a_file(tmp_path):
    # Used to compile, then fail in os.replace with a traceback and leave a .partial-*.fmu beside --out.
    afile = tmp_path / "afile"
    afile.write_text("")
    for out, fragment in ((tmp_path, "is a directory"), (afile / "x.fmu", "is a file")):
        proc = _build_fmu("--model", "HexapodLeg.Controller", "--out", out)
        assert proc.returncode != 0 and "Traceback" not in proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and "error: " in lines[0] and fragment in lines[0], proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


@pytest.mark.parametrize("stop,fragment", [
    ("-1", "the stop time must be after the start time 0 s"),  # was "... is not a whole number of steps"
    ("0", "the stop time must be after the start time 0 s"),
    ("1e9", "more than --max-steps"),  # was a MemoryError traceback (87 TiB)
])
def test_ssp_stop_time_out_of_range(tmp_path, stop, fragment):
    out = tmp_path / "out"
    proc = run_cli("ssp", ROOT / "fmus" / "HexapodLegStroke.ssp", "--stop", stop, "--out", out)
    assert_one_line_error(proc, fragment)
    assert_no_outputs(out)


@pytest.mark.parametrize("command", [["simulate", "--quiet"], ["kinematics", "--q", 90, 50, 90, "--deg"], ["report"]])
def test_link_lengths_given_in_mm_are_refused(tmp_path, command):
    # "--lengths 50 100 100" (the README's mm) used to run a 50 m leg; 1e300 m ended in an OverflowError traceback.
    for lengths in (("50", "100", "100"), ("1e300", "1e300", "1e300")):
        out = tmp_path / "out"
        extra = [] if command[0] == "kinematics" else ["--out", out]
        proc = run_cli(*command, "--lengths", *lengths, *extra)
        assert_one_line_error(proc, "is over 10 m: lengths are in m")
        assert_no_outputs(out)


def test_ssp_with_a_negative_step_size_says_so(tmp_path):
    # Was "no communication step size", though the SSD has one: it is negative.
    src = ROOT / "fmus" / "HexapodLegStroke.ssp"
    bad = tmp_path / "negstep.ssp"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(bad, "w") as zout:
        for name in zin.namelist():
            data = zin.read(name)
            if name == "SystemStructure.ssd":
                assert b'baseStepSize="0.001"' in data
                data = data.replace(b'baseStepSize="0.001"', b'baseStepSize="-0.001"')
            zout.writestr(name, data)
    out = tmp_path / "out"
    proc = run_cli("ssp", bad, "--out", out)
    assert_one_line_error(proc, "baseStepSize = -0.001 s must be a positive number")
    assert_no_outputs(out)


def test_build_ssp_out_that_is_a_directory_or_under_a_file(tmp_path):
    # Used to end in IsADirectoryError / FileExistsError tracebacks.
    import subprocess
    import sys

    afile = tmp_path / "afile"
    afile.write_text("")
    for out, fragment in ((tmp_path, "is a directory"), (afile / "x.ssp", "cannot write")):
        proc = subprocess.run([sys.executable, str(ROOT / "fmus" / "build_ssp.py"), "--out", str(out)], cwd=ROOT,
                              capture_output=True, text=True, timeout=300)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode != 0 and "Traceback" not in proc.stderr, proc.stderr
        assert len(lines) == 1 and "error: " in lines[0] and fragment in lines[0], proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_console_script_is_the_same_command_line():
    import shutil
    import subprocess
    import sys

    script = os.path.join(os.path.dirname(sys.executable), "hexapod-cosim")
    exe = script if os.path.exists(script) else shutil.which("hexapod-cosim")
    assert exe, "make setup installs the console script hexapod-cosim into .venv/bin"
    r = subprocess.run([exe, "kinematics", "--q", "90", "50", "90", "--deg", "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout == run_cli("kinematics", "--q", "90", "50", "90", "--deg", "--json").stdout


@pytest.mark.parametrize("command,fragment", [
    (["walk", "--gait", "gallop"], "--gait: unknown gait 'gallop'; choose one of tripod, ripple, amble, wave"),
    (["payload", "--stride", "10", "--cycle-time", "2"], "give --stride or --cycle-time, not both"),
    (["payload", "--body-mass", "-1"], "--body-mass must be >= 0 kg, got -1"),
    (["walk", "--cycles", "2", "--distance", "100"], "give --cycles or --distance, not both"),
    (["design", "--target-step", "-1"], "--target-step must be a positive number of mm, got -1"),
    (["design", "--phase-margin", "180"], "--phase-margin must be between 0 and 180 deg, got 180"),
])
def test_a_value_the_spec_refuses_is_one_line_naming_the_flag_before_any_work(tmp_path, command, fragment):
    out = tmp_path / "out"
    proc = run_cli(*command, "--out", out)
    assert_one_line_error(proc, fragment, f"see 'python -m cosim {command[0]} --help'")
    assert proc.returncode == 2
    assert_no_outputs(out)
