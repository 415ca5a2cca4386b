"""The command line as a user meets it: one clear line on bad input, a
non-zero exit, no traceback, and no results files from a failed run."""

import os
import zipfile

import numpy as np
import pytest

from cosim import kinematics as kin
from conftest import ROOT, run_cli

P0_MM = 1e3 * kin.foot_position(kin.STUDY_Q0)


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
    assert sorted(p.name for p in out.iterdir()) == ["foot_path.png", "foot_path.svg", "results.csv", "summary.json"]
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
    assert_one_line_error(proc, "malformed TOML", str(f))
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
    np.testing.assert_allclose(out["J"], kin.geometric_jacobian(kin.STUDY_Q0), atol=1e-15)
    assert out["rank_Jv"] == 3 and out["rank_J"] == 3
    assert out["det_Jv"] == pytest.approx(kin.det_linear_jacobian(kin.STUDY_Q0))


def test_make_simulate_output_dir_is_reports_simulate():
    from cosim.cli import DEFAULT_OUT

    assert os.path.normpath(DEFAULT_OUT) == os.path.join("reports", "simulate")
    assert (ROOT / "Makefile").read_text().count("reports/simulate") >= 1
