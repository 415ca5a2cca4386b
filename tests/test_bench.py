"""`make bench` runs and writes a well-formed bench.json (the figures themselves are never judged)."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

pytestmark = pytest.mark.fmu  # runs the built FMUs (through the command line or by path)

REQUIRED = ("master_us_per_step", "fmpy_us_per_step", "c_limit_us_per_step", "ratio_master_fmpy",
            "ratio_master_c", "make_fmu_s", "make_simulate_s", "make_report_s", "peak_rss_mib")


@pytest.fixture(scope="module")
def bench(leg_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    proc = subprocess.run(["make", "-s", "bench", "BENCH_ARGS=--quick", f"BENCH_OUT={out}"], cwd=ROOT,
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-2000:]
    with open(out / "bench.json") as f:
        return json.load(f), proc.stdout, out


def _positive(x):
    return isinstance(x, (int, float)) and math.isfinite(x) and x > 0


def test_bench_json_has_every_entry(bench):
    data, _, out = bench
    for key in REQUIRED:
        assert key in data, key
    for key in ("master_us_per_step", "fmpy_us_per_step", "c_limit_us_per_step", "peak_rss_mib"):
        assert _positive(data[key]), (key, data[key])
    # The ratios are the quotients of the medians.
    assert data["ratio_master_fmpy"] == pytest.approx(data["master_us_per_step"] / data["fmpy_us_per_step"], rel=1e-12)
    assert data["ratio_master_c"] == pytest.approx(data["master_us_per_step"] / data["c_limit_us_per_step"], rel=1e-12)
    # Every whole command was timed, or says why not.
    for name in ("fmu", "simulate", "report"):
        entry = data["commands"][name]
        value = data[f"make_{name}_s"]
        if entry["samples_s"]:
            assert _positive(value) and min(entry["samples_s"]) <= value <= max(entry["samples_s"])
        else:
            assert value is None and (entry.get("skipped") or entry.get("failed"))
    # The compiled engine, Ecos and the six-leg loop, measured in the same run; their ratios are the medians'.
    for key in ("master_compiled_us_per_step", "ecos_us_per_step", "six_legs_us_per_step",
                "six_legs_compiled_us_per_step"):
        assert _positive(data[key]), (key, data[key])
    assert data["ratio_compiled_c"] == pytest.approx(
        data["master_compiled_us_per_step"] / data["c_limit_us_per_step"], rel=1e-12)
    assert data["ratio_compiled_ecos"] == pytest.approx(
        data["master_compiled_us_per_step"] / data["ecos_us_per_step"], rel=1e-12)
    assert data["ratio_six_legs_one_leg"] == pytest.approx(
        data["six_legs_us_per_step"] / data["master_us_per_step"], rel=1e-12)
    assert data["loops"]["compiled_equals_python"] is True
    # The tripod walk's real-time factors: kinematic and dynamic body in the same run, each the median of its
    # repeats' simulated over wall seconds.
    for body in ("kinematic", "dynamic"):
        entry = data["realtime"][body]
        assert entry["realtime"] == pytest.approx([s / w for s, w in zip(entry["simulated_s"], entry["wall_s"])])
        assert data[f"walk_{body}_realtime"] == pytest.approx(float(np.median(entry["realtime"])))
        assert _positive(data[f"walk_{body}_realtime"])
    # Nothing half-written: the loops' table and figures, and the sweep throughput.
    assert sorted(p.name for p in out.iterdir()) == ["bench.json", "bench.txt", "sweep_bench.json"]
    sweep = json.loads((out / "sweep_bench.json").read_text())
    for key in ("sweep_points_per_s_1", "sweep_points_per_s_2", "sweep_ratio_2_1", "plain_ratio_2_1"):
        assert _positive(sweep[key]), (key, sweep)
    # The plain processes ran every point, each point once.
    assert [r["points"] for r in sweep["plain_runs"]] == [sweep["runs"][0]["points"]] * 2
    # Each repeat's quotients are of its own runs; the figures are the medians over the repeats.
    for rep in sweep["repeats"]:
        assert rep["sweep_ratio"] == pytest.approx(rep["dask_2"]["points_per_s"] / rep["dask_1"]["points_per_s"])
        assert rep["plain_ratio"] == pytest.approx(rep["plain_2"]["points_per_s"] / rep["plain_1"]["points_per_s"])
    # A point's time over its loop's: the median of the points' own quotients, one per point.
    for p in sweep["points"]:
        assert len(p["ratios"]) == p["points"] and all(_positive(r) for r in p["ratios"]), p
        assert sweep[f"{p['command']}_point_over_loop"] == pytest.approx(float(np.median(p["ratios"])))
    # The optimisation ran its whole budget on 1 and 2 workers, its ratio the median of the repeats' own.
    for rep in sweep["optimise_repeats"]:
        assert rep["optimise_1"]["trials"] == rep["optimise_2"]["trials"] == 4, rep
        assert rep["ratio"] == pytest.approx(rep["optimise_2"]["trials_per_s"] / rep["optimise_1"]["trials_per_s"])
    assert sweep["optimise_ratio_2_1"] == pytest.approx(float(np.median([r["ratio"] for r in sweep["optimise_repeats"]])))
    for key, per_repeat in (("sweep_ratio_2_1", "sweep_ratio"), ("plain_ratio_2_1", "plain_ratio"),
                            ("share_of_ceiling", "share_of_ceiling")):
        assert sweep[key] == pytest.approx(float(np.median([r[per_repeat] for r in sweep["repeats"]]))), key


def test_bench_medians_come_from_the_repeats(bench):
    data, _, _ = bench
    loops = data["loops"]
    repeats = data["config"]["repeats"]
    for key, head in (("master", "master_us_per_step"), ("fmpy", "fmpy_us_per_step"), ("c_limit", "c_limit_us_per_step")):
        s = loops[key]
        assert len(s["samples"]) == repeats
        assert s["min"] <= s["median"] <= s["max"]
        assert s["median"] == data[head]
        assert all(_positive(x) for x in s["samples"])


def test_c_loop_and_fmpy_ran_the_loop_the_bench_says(bench):
    # The C program reproduces the open master's run (same FMU, same path, the 3x3 solve in C),
    # and fmpy's constant-input run integrates q = q0 + u t on the kinematic leg.
    checks = bench[0]["loops"]["checks"]
    assert checks["desired_path_matches_master"]
    assert checks["c_loop_vs_master_open_final_outputs_max_abs_diff"] < 1e-9
    assert checks["c_loop_vs_master_open_last_command_max_abs_diff"] < 1e-9
    assert checks["fmpy_final_angles_vs_q0_plus_u_T_max_abs_diff"] < 1e-9


def test_memory_run_keeps_arrays(bench):
    m = bench[0]["memory"]
    assert m["results_all_numpy_arrays"], m["results_not_arrays"]
    assert m["rows"] == int(round(m["duration_s"] / m["step_s"])) + 1
    assert m["peak_rss_mib"] >= m["rss_before_run_mib"] > 0


def test_bench_prints_the_table_and_ratios(bench):
    _, stdout, _ = bench
    assert "ratio 1/2 (master / fmpy)" in stdout and "ratio 1/3 (master / C loop)" in stdout
    assert "(3) C loop via the FMI 3 C API" in stdout


@pytest.mark.parametrize("args,fragment", [
    (["--duration", "nan"], "--duration nan s must be at least two whole"),  # was a ValueError traceback
    (["--duration", "inf"], "--duration inf s must be at least two whole"),  # was an OverflowError traceback
    (["--repeats", "0"], "--repeats must be at least 1, got 0"),  # was silently the default
    (["--duration", "0"], "--duration 0 s must be at least two whole"),  # was silently the default
    (["--c-loop", "bench/run_bench.py"], "is not executable"),  # was a PermissionError traceback
])
def test_bench_bad_arguments_get_one_line(leg_fmu, tmp_path, args, fragment):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "bench/run_bench.py", "--quick",
                           "--no-commands", "--fmu", leg_fmu, "--out", str(out), *args],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], proc.stderr
    assert not out.exists()


def test_bench_out_that_is_a_file_fails_before_timing(leg_fmu, tmp_path):
    # Used to time everything (two minutes) and then fail in os.makedirs with a traceback.
    afile = tmp_path / "afile"
    afile.write_text("")
    proc = subprocess.run([sys.executable, "bench/run_bench.py", "--quick", "--no-commands",
                           "--fmu", leg_fmu, "--out", str(afile)], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == [
        f"error: the output directory {afile} is a file, not a directory; pass another --out"], proc.stderr
    assert afile.read_text() == ""


@pytest.mark.parametrize("args,fragment", [
    (["--cycles", "0"], "cycles must be a whole number >= 1"),  # were ConfigError tracebacks
    (["--fmu", "README.md"], "not an FMU"),
])
def test_drift_bench_bad_arguments_get_one_line(args, fragment):
    proc = subprocess.run([sys.executable, "bench/drift.py", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], proc.stderr


def test_bench_measures_the_viewer_page(bench):
    data, stdout, _ = bench
    v = data["viewer"]
    assert "failed" not in v, v
    assert len(v["first_frame_s"]) == len(v["browser_s"]) == data["config"]["command_repeats"]
    assert all(_positive(x) for x in v["first_frame_s"] + v["browser_s"]) and v["errors"] == []
    assert data["walk_page_mb"] == v["page_mb"] and _positive(v["page_mb"])
    assert min(v["first_frame_s"]) <= data["walk_page_first_frame_s"] <= max(v["first_frame_s"])
    assert "3D viewer page, 3-cycle tripod walk" in stdout and "goal <= 5 MB" in stdout
