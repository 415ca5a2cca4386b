"""Faults at scale (issue 22): FMUs that crash, hang or fail mid-run, a killed sweep, corrupt and foreign files.

The failing FMUs are built here from a few lines of C (tests/fault_fmu.py):
a leg with the leg FMU's interface whose fmi3DoStep aborts, segfaults,
never returns, returns fmi3Discard or fmi3Error, or gives NaN outputs once
the simulated time reaches ``fault_time``. docs/verification.md lists what
each fault does and the test here that shows it.
"""

import csv
import json
import os
import signal
import subprocess
import sys
import time
import tomllib
import zipfile

import fault_fmu
import numpy as np
import pytest
import toml_text

from conftest import ROOT
from cosim.app.cli import main

#: When the failing FMUs fail, s: after some steps, so the error names a time other than the start.
FAULT_TIME = 0.05
ENV = dict(os.environ, PYTHONPATH=str(ROOT))


@pytest.fixture(scope="module")
def fault_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("fault_fmus")


def run(argv, capsys):
    """``python -m cosim ARGV`` in this process: (status, stdout, stderr)."""
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def assert_one_line(status, err, *fragments):
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ") and "Traceback" not in err, err
    for frag in fragments:
        assert frag in lines[0], lines[0]
    return lines[0]


def assert_nothing_written(out):
    assert not out.exists() or list(out.iterdir()) == []


# -- FMU errors mid-run: one line with the instance, the function, the status and the time ------------

MID_RUN = {
    "discard": (fault_fmu.DISCARD, ("fmi3DoStep", "status fmi3Discard")),
    "error": (fault_fmu.ERROR, ("fmi3DoStep", "status fmi3Error")),
    "nan": (fault_fmu.NAN, ("fmi3GetFloat64", "foot_y = nan", "status fmi3OK")),
}
RUNS = {
    "simulate": ["simulate", "--engine", "python"],
    "simulate-compiled": ["simulate", "--engine", "compiled"],
    "walk": ["walk", "--engine", "python"],
    "walk-compiled": ["walk", "--engine", "compiled"],
}


@pytest.mark.parametrize("command", RUNS)
@pytest.mark.parametrize("fault", MID_RUN)
def test_fmu_error_mid_run_is_one_line_naming_instance_function_status_time(fault, command, fault_dir, tmp_path,
                                                                            capsys):
    code, fragments = MID_RUN[fault]
    fmu = fault_fmu.build(fault_dir, f"{fault}.fmu", fault=code, fault_time=FAULT_TIME)
    out = tmp_path / "out"
    status, _, err = run([*RUNS[command], "--fmu", fmu, "--out", out, "--no-plot", "--quiet"], capsys)
    # The step from t_k fails at the first k with t_k >= FAULT_TIME; NaN shows in the outputs read after it.
    step = 1e-3
    k = int(np.ceil(FAULT_TIME / step - 1e-9))
    t = (k + 1) * step if fault == "nan" else k * step
    instance = "'leg'" if command.startswith("simulate") else "'leg1'"
    assert_one_line(status, err, f"instance {instance}", f"at t = {t:.6g} s", fmu, *fragments)
    assert_nothing_written(out)


# -- corrupt and foreign files: one line, exit 2 --------------------------------------------------------

def _fmi1_fmu(path):
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", '<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription '
                   'fmiVersion="1.0" modelName="Old" modelIdentifier="Old" guid="{old}" '
                   'numberOfContinuousStates="0" numberOfEventIndicators="0"><ModelVariables/>'
                   '</fmiModelDescription>\n')
    return str(path)


def test_corrupt_and_foreign_fmus_are_one_line(fault_dir, tmp_path, capsys):
    good = fault_fmu.build(fault_dir, "good.fmu")
    truncated = tmp_path / "truncated.fmu"
    data = open(good, "rb").read()
    truncated.write_bytes(data[: len(data) // 2])
    cases = {
        truncated: ("not an FMU",),
        fault_fmu.build(fault_dir, "elsewhere.fmu", platform="aarch64-darwin"): (
            "no binary for this platform", "it has aarch64-darwin"),
        fault_fmu.build(fault_dir, "token.fmu", token="{another-build}"): (
            "instantiationToken '{another-build}'", "returned NULL", "rebuild the FMU"),
        _fmi1_fmu(tmp_path / "fmi1.fmu"): ("FMI 1.0",),
    }
    for fmu, fragments in cases.items():
        out = tmp_path / f"out-{os.path.basename(fmu)}"
        status, _, err = run(["simulate", "--fmu", fmu, "--out", out, "--quiet"], capsys)
        assert_one_line(status, err, str(fmu), *fragments)
        assert_nothing_written(out)


@pytest.mark.parametrize("where", ["connection", "declared"])
def test_ssp_naming_a_connector_that_does_not_exist_is_one_line(where, tmp_path, capsys):
    """A connection to a connector the SSD does not declare; a declared connector the FMU does not have."""
    src = ROOT / "fmus" / "HexapodLegStroke.ssp"
    if not src.is_file():
        pytest.fail(f"{src} is missing: run 'make ssp' (make test does it)")
    bad = tmp_path / "connector.ssp"
    with zipfile.ZipFile(src) as a, zipfile.ZipFile(bad, "w") as b:
        for item in a.infolist():
            body = a.read(item)
            if item.filename == "SystemStructure.ssd":
                old = b'startConnector="foot_vx_des"' if where == "connection" else b"foot_vx_des"
                assert old in body
                body = body.replace(old, old.replace(b"foot_vx_des", b"foot_vw_des"))
            b.writestr(item, body)
    status, _, err = run(["ssp", bad, "--out", tmp_path / "out"], capsys)
    assert_one_line(status, err, "foot_vw_des")
    assert_nothing_written(tmp_path / "out")


def default_robot():
    with open(ROOT / "cosim" / "hexapod" / "robots" / "default.toml", "rb") as f:
        return tomllib.load(f)


#: Valid TOML, the wrong shape: the default robot with one entry changed, and the word the error names.
WRONG_SHAPE_ROBOTS = {
    "legs a number": (lambda d: {**d, "legs": 3}, "legs"),
    "body a list": (lambda d: {**d, "body": [1, 2]}, "body"),
    "mass a string": (lambda d: {**d, "body": {**d["body"], "mass": "heavy"}}, "mass"),
    "leg name a number": (lambda d: {**d, "legs": [{**d["legs"][0], "name": 7}, *d["legs"][1:]]}, "name"),
    "mount a list": (lambda d: {**d, "legs": [{**d["legs"][0], "mount": [0.1, 0.0]}, *d["legs"][1:]]}, "mount"),
    "height a list": (lambda d: {**d, "stance": {**d["stance"], "height": [0.1]}}, "height"),
}


@pytest.mark.parametrize("case", WRONG_SHAPE_ROBOTS)
def test_robot_file_of_the_wrong_shape_is_one_line(case, leg_fmu, tmp_path, capsys):
    change, word = WRONG_SHAPE_ROBOTS[case]
    robot = tmp_path / "robot.toml"
    robot.write_text(toml_text.dumps(change(default_robot())))
    status, _, err = run(["walk", "--robot", robot, "--fmu", leg_fmu, "--out", tmp_path / "out", "--quiet"], capsys)
    assert_one_line(status, err, "robot.toml", word)
    assert_nothing_written(tmp_path / "out")


WRONG_SHAPE_SWEEPS = {
    'command = "simulate"\noptions = [1, 2]\n[grid]\nspeed = [10.0]\n': "options",
    'command = "simulate"\ngrid = "speed"\n': "grid",
    'command = 3\n[grid]\nspeed = [10.0]\n': "command",
    'command = "simulate"\ntimeout_s = -1\n[grid]\nspeed = [10.0]\n': "timeout_s",
    'command = "simulate"\n[grid]\nspeed = 10.0\n': "speed",
}


@pytest.mark.parametrize("text", WRONG_SHAPE_SWEEPS)
def test_sweep_file_of_the_wrong_shape_is_one_line(text, tmp_path, capsys):
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    status, _, err = run(["sweep", path, "--out", tmp_path / "out", "--quiet"], capsys)
    assert_one_line(status, err, WRONG_SHAPE_SWEEPS[text])
    assert_nothing_written(tmp_path / "out")


# -- sweeps: a point that crashes every worker, a point that hangs, a killed client ------------------------

def _rows(out_dir):
    from cosim.sweep.store import read_table

    return sorted(read_table(out_dir).to_pylist(), key=lambda r: r["point"])


@pytest.mark.slow
def test_poison_and_hung_points_become_error_rows_and_the_workers_come_back(fault_dir, tmp_path, capsys):
    import logging

    import dask
    from distributed import Client, LocalCluster

    from cosim.jobs.runs import simulate_run
    from cosim.sweep import spec
    from cosim.sweep.worker import flatten

    fmu = fault_fmu.build(fault_dir, "sweep.fmu", fault_time=FAULT_TIME)
    faults = [fault_fmu.NONE, fault_fmu.ABORT, fault_fmu.NONE, fault_fmu.HANG, fault_fmu.SEGFAULT, fault_fmu.NONE]
    path = tmp_path / "sweep.toml"
    path.write_text(f'command = "simulate"\ntimeout_s = 3\n[options]\nfmu = "{fmu}"\nscenario = "stroke"\n'
                    f'duration = 0.2\n[grid]\n"start.fault" = {[float(f) for f in faults]}\n')
    out = tmp_path / "out"
    # Two tries per point (allowed-failures 1), one task at a time per worker (as the sweep's own cluster).
    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.scheduler.worker-saturation": 1.0}):
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, silence_logs=logging.CRITICAL)
        with cluster:
            # The sweep is the only client while it runs, as with a cluster of its own.
            status, stdout, err = run(["sweep", path, "--out", out, "--scheduler", cluster.scheduler_address,
                                       "--no-plot", "--quiet"], capsys)
            # Points that failed by an error: the sweep's answer is incomplete, and it says so.
            assert status == 1, err
            assert err.strip().splitlines() == [err.strip()] and err.startswith(
                f"error: 3 of {len(faults)} points failed by an error"), err
            with Client(cluster) as client:
                # The nannies have put back every worker that died or was replaced.
                client.wait_for_workers(2, timeout=60)
                workers = set(client.scheduler_info()["workers"])
                assert len(workers) == 2
    rows = _rows(out)
    # The worker that ran the hung point is gone: a new process (a new address) took its place.
    hung = rows[faults.index(fault_fmu.HANG)]["worker"]
    assert hung.startswith("tcp://") and hung not in workers
    assert [r["point"] for r in rows] == list(range(len(faults)))
    points = spec.load(str(path)).points
    for fault, row, point in zip(faults, rows, points):
        if fault == fault_fmu.NONE:
            assert row["status"] == "ok", row["error"]
            direct = flatten(simulate_run(point.spec, start_values=point.start_values).summary())
            for name, value in direct.items():
                assert row[name] == pytest.approx(value, rel=1e-12, abs=1e-15), name
        elif fault == fault_fmu.HANG:
            assert (row["status"], row["error"]) == ("error", "timed out after 3 s")
        else:
            assert row["status"] == "error"
            assert "died on each of its 2 tries" in row["error"] and "\n" not in row["error"]
    assert f"{len(faults)} points (3 ok, 0 infeasible, 3 error)" in stdout
    assert json.loads((out / "sweep.json").read_text())["counts"] == {"ok": 3, "infeasible": 0, "error": 3}


def _sweep_file(path, fmu):
    path.write_text(f'command = "simulate"\n[options]\nfmu = "{fmu}"\nscenario = "stroke"\nduration = 0.5\n'
                    'lengths = [0.05, 0.10, 0.10]\n[grid]\nspeed = [10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0]\n'
                    'L2 = [0.08, 0.09, 0.10, 0.11, 0.12]\n')
    return path


def _comparable(rows):
    return [{k: v for k, v in r.items() if k not in ("wall_s", "worker")} for r in rows]


@pytest.mark.slow
def test_sweep_client_killed_then_resumed_equals_an_uninterrupted_sweep(leg_fmu, tmp_path, capsys):
    path = _sweep_file(tmp_path / "sweep.toml", leg_fmu)
    n_points = 40
    out = tmp_path / "killed"
    journal = out / "sweep.csv"
    proc = subprocess.Popen([sys.executable, "-m", "cosim", "sweep", str(path), "--out", str(out), "--workers", "2",
                             "--no-plot", "--quiet"], env=ENV, cwd=ROOT, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            lines = journal.read_text().count("\n") - 1 if journal.is_file() else 0
            if lines >= 5 or proc.poll() is not None:
                break
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)  # the client and its cluster, at once
    finally:
        proc.wait(timeout=60)
    with open(journal, newline="") as f:
        kept = list(csv.reader(f))[1:]
    assert 0 < len(kept) < n_points, "the sweep was to be killed mid-run"
    # The last row torn as a write cut short leaves it: half a line, no newline. That point runs again.
    text = journal.read_text()
    last = text.rstrip("\n").rsplit("\n", 1)[1]
    journal.write_text(text[: len(text) - len(last) - 1] + last[: len(last) // 2])
    torn_point = int(last.split(",")[0])

    status, stdout, err = run(["sweep", path, "--out", out, "--workers", "2", "--resume", "--no-plot", "--quiet"],
                              capsys)
    assert status == 0, err
    assert f"{n_points - len(kept) + 1} run in" in stdout
    resumed = _rows(out)
    assert sorted(r["point"] for r in resumed) == list(range(n_points))
    assert any(r["point"] == torn_point for r in resumed)
    with open(journal, newline="") as f:
        assert len(list(csv.reader(f))) == n_points + 1  # the torn line is gone, not kept beside the rerun

    fresh = tmp_path / "fresh"
    status, _, err = run(["sweep", path, "--out", fresh, "--workers", "2", "--no-plot", "--quiet"], capsys)
    assert status == 0, err
    assert _comparable(resumed) == _comparable(_rows(fresh))
