"""Design sweeps on Dask's distributed scheduler (issue 13).

The points run the real leg FMU from the specs the command line makes, on
real Dask clusters: a LocalCluster of worker processes, and a ``dask
scheduler`` with two ``dask worker`` processes on 127.0.0.1. Each row is
checked against a direct ``python -m cosim simulate`` run of its point, a
killed worker and a Ctrl-C against the run without the fault.
"""

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import ENV, ROOT, dask_processes, run_cli
from cosim.sweep import spec
from cosim.sweep.cli import MAX_BATCH, _batches, best_rows, main
from cosim.sweep.points import grid_product, latin_hypercube
from cosim.sweep.store import read_table
from cosim.sweep.worker import flatten, run_point, run_points

#: The sweep command, as a user runs it.
SWEEP = [sys.executable, "-m", "cosim", "sweep"]
#: With L3 = 0.02 m the stroke's end is out of the leg's reach: those points fail, as rows.
L2 = [0.08, 0.10, 0.12, 0.14]
L3 = [0.02, 0.08, 0.11, 0.14]


def sweep_text(fmu, extra=""):
    return f"""
command = "simulate"
[options]
fmu = "{fmu}"
scenario = "stroke"
stroke = 100.0
speed = 50.0
lengths = [0.05, 0.10, 0.10]
[grid]
L2 = {L2}
L3 = {L3}
{extra}
"""


# -- points -------------------------------------------------------------------------

def test_grid_is_the_product_with_the_last_list_fastest():
    assert grid_product({"a": [1, 2], "b": ["x", "y", "z"]}) == [
        {"a": 1, "b": "x"}, {"a": 1, "b": "y"}, {"a": 1, "b": "z"},
        {"a": 2, "b": "x"}, {"a": 2, "b": "y"}, {"a": 2, "b": "z"}]
    assert grid_product({}) == [{}]


def test_latin_hypercube_has_one_sample_per_stratum_and_repeats_with_its_seed():
    bounds = {"L2": (0.06, 0.14), "speed": (10.0, 40.0)}
    n = 16
    rows = latin_hypercube(bounds, n, seed=3)
    for name, (lo, hi) in bounds.items():
        v = np.array([r[name] for r in rows])
        assert np.all((v >= lo) & (v <= hi))
        # The defining property: each of the n equal slices of the range holds exactly one sample.
        assert sorted(np.floor((v - lo) / (hi - lo) * n).astype(int)) == list(range(n))
    assert latin_hypercube(bounds, n, seed=3) == rows
    assert latin_hypercube(bounds, n, seed=4) != rows
    ints = latin_hypercube({"cycles": (1.0, 4.0)}, 8, seed=0, integer={"cycles": True})
    assert all(isinstance(r["cycles"], int) and 1 <= r["cycles"] <= 4 for r in ints)


def test_flatten_keeps_numbers_with_dotted_names():
    s = {"scenario": "stroke", "steps": 3, "max_error_m": 1.5e-3, "none": None, "peak": [1.0, 2.0],
         "intervals": [[0.1, 0.2]], "ctrl": {"gain": 2.0, "name": "x"}}
    assert flatten(s) == {"steps": 3.0, "max_error_m": 1.5e-3, "peak.1": 1.0, "peak.2": 2.0, "ctrl.gain": 2.0}


def test_best_rows_rank_by_the_objective():
    rows = [{"point": i, "status": s, "e": e} for i, (s, e) in
            enumerate([("ok", 3.0), ("ok", 1.0), ("error", math.nan), ("ok", 2.0), ("ok", math.nan)])]
    assert [r["point"] for r in best_rows(rows, "e", "min", 2)] == [1, 3]
    assert [r["point"] for r in best_rows(rows, "e", "max", 5)] == [0, 3, 1]


# -- bad input: one line, exit 2, nothing written --------------------------------------

BAD = {
    "malformed TOML": ('command = simulate\n', "not valid TOML"),
    "unknown parameter": ('command = "simulate"\n[options]\nfmu = "x.fmu"\n[grid]\nL9 = [0.1]\n',
                          "unknown parameter 'L9'"),
    "unknown option": ('command = "simulate"\n[options]\nspead = 3.0\n[grid]\nspeed = [1.0]\n',
                       "'spead' is not an option"),
    "empty range": ('command = "simulate"\n[samples]\nn = 4\nranges = { speed = [40.0, 10.0] }\n',
                    "is empty"),
    "empty list": ('command = "simulate"\n[grid]\nspeed = []\n', "empty list"),
    "whole multi-value option": ('command = "simulate"\n[grid]\nlengths = [[0.05, 0.1, 0.1]]\n',
                                 "sweep them one by one (L1, L2, L3)"),
    "a value name options share": ('command = "walk"\n[grid]\nX = [1.0]\n',
                                   "write one of shift.X, slope.X, payload_at.X"),
    "value the command rejects": ('command = "simulate"\n[grid]\ncontroller = ["fast"]\n',
                                  "invalid choice: 'fast'"),
    "per-point output option": ('command = "simulate"\n[options]\nout = "x"\n[grid]\nspeed = [1.0]\n',
                                "drop it"),
    "unknown command": ('command = "fly"\n[grid]\nspeed = [1.0]\n', "command must be one of"),
    "nothing to sweep": ('command = "simulate"\n', "nothing to sweep"),
}


def _one_line_error(capsys, rc):
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("error: "), (rc, err)
    return err[0]


class _Point:
    def __init__(self, index, files):
        self.index, self.files = index, files


@pytest.mark.parametrize("n_points, n_workers", [(1, 2), (7, 2), (400, 2), (1089, 2), (400, 1), (50, 16)])
def test_tasks_shrink_to_single_points_and_keep_every_point_once(n_points, n_workers):
    # Two input-file groups (a swept FMU): a task never mixes them.
    points = [_Point(i, {"fmu": "a.fmu" if i % 3 else "b.fmu"}) for i in range(n_points)]
    tasks = _batches(points, n_workers)
    assert sorted(p.index for t in tasks for p in t) == list(range(n_points))
    assert all(len({p.files["fmu"] for p in t}) == 1 for t in tasks)
    sizes = [len(t) for t in tasks]
    assert all(1 <= n <= MAX_BATCH for n in sizes)
    assert sizes == sorted(sizes, reverse=True)  # the largest first
    # The last task of each worker is a single point (the workers finish together), and a task takes at
    # most half the points per worker that were left when it was made (guided self-scheduling).
    assert sizes[-n_workers:] == [1] * min(n_workers, len(sizes))
    left = n_points
    for n in sizes:
        assert n <= max(1, left / (2 * n_workers))
        left -= n
    if n_points >= 400:
        # Large sweeps: much fewer tasks than points (each task costs the client and the worker some ms).
        assert len(tasks) < n_points / 10



@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_sweep_file_is_one_line_and_writes_nothing(tmp_path, capsys, case):
    text, words = BAD[case]
    (tmp_path / "s.toml").write_text(text)
    out = tmp_path / "out"
    line = _one_line_error(capsys, main([str(tmp_path / "s.toml"), "--out", str(out)]))
    assert words in line
    assert not out.exists()


@pytest.mark.fmu
@pytest.mark.parametrize("grid, words", [('"start.Kp_9" = [1.0]', "has no variable 'Kp_9'"),
                                         ('"start.L2" = [0.1]', "set by the command's --lengths")])
def test_bad_start_value_names_the_fmu_variable(tmp_path, capsys, dyn_fmu, grid, words):
    (tmp_path / "s.toml").write_text(f'command = "simulate"\n[options]\nfmu = "{dyn_fmu}"\n[grid]\n{grid}\n')
    line = _one_line_error(capsys, main([str(tmp_path / "s.toml"), "--out", str(tmp_path / "out")]))
    assert words in line
    assert not (tmp_path / "out").exists()


@pytest.mark.fmu
def test_unreachable_scheduler_is_one_line_and_writes_nothing(tmp_path, capsys, leg_fmu):
    (tmp_path / "s.toml").write_text(sweep_text(leg_fmu))
    out = tmp_path / "out"
    rc = main([str(tmp_path / "s.toml"), "--out", str(out), "--scheduler", f"tcp://127.0.0.1:{_closed_port()}",
               "--connect-timeout", "1"])
    assert "cannot reach the Dask scheduler" in _one_line_error(capsys, rc)
    assert not out.exists()


def _closed_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.fmu
def test_grid_times_samples_and_command_lines(leg_fmu):
    sweep = spec.from_dict({"command": "simulate",
                            "options": {"fmu": leg_fmu, "lengths": [0.05, 0.10, 0.10]},
                            "grid": {"scenario": ["stroke", "step"]},
                            "samples": {"n": 3, "seed": 7, "ranges": {"L2": [0.06, 0.14], "speed": [10, 40]}}})
    assert [p.values["scenario"] for p in sweep.points] == ["stroke"] * 3 + ["step"] * 3
    samples = latin_hypercube({"L2": (0.06, 0.14), "speed": (10.0, 40.0)}, 3, seed=7)
    for p, s in zip(sweep.points, samples + samples):
        assert {k: p.values[k] for k in s} == s
        # The spec holds the very numbers (speed typed in mm/s, SI inside), and so does the point's command line.
        assert p.spec.lengths == (0.05, s["L2"], 0.10) and p.spec.speed == s["speed"] * 1e-3
        assert p.spec.scenario == p.values["scenario"] and p.spec.fmu == leg_fmu
        from cosim.app.cli import parse

        assert parse(p.argv)[0] == p.spec
    assert len({p.key for p in sweep.points}) == 6


@pytest.mark.fmu
def test_a_kept_metric_the_run_lacks_is_an_error_before_anything_is_written(tmp_path, leg_fmu):
    from cosim.errors import ConfigError
    from cosim.sweep.store import SweepStore

    sweep = spec.from_dict({"command": "simulate", "options": {"fmu": leg_fmu}, "grid": {"speed": [10.0, 20.0]},
                            "metrics": {"keep": ["max_error_m", "nope"]}})
    store = SweepStore(str(tmp_path / "out"), sweep)
    store.add(sweep.points[0], {"status": "error", "error": "x", "wall_s": 0.1, "worker": "w", "metrics": {}})
    with pytest.raises(ConfigError, match="'nope' is not in the run's summary"):
        store.add(sweep.points[1], {"status": "ok", "error": "", "wall_s": 0.1, "worker": "w",
                                    "metrics": {"max_error_m": 1e-6}})
    assert store.close({}, keep_pending=False) == []  # as the command closes it after an error
    assert not (tmp_path / "out").exists()


# -- start values reach the FMU ------------------------------------------------------------

@pytest.mark.fmu
def test_swept_start_value_reaches_the_fmu(tmp_path, dyn_fmu):
    """The knee's stall torque, swept as start.tau_stall_2, caps the knee torque the FMU reports."""
    sweep = spec.from_dict({"command": "simulate",
                            "options": {"fmu": dyn_fmu, "stroke": 10.0, "speed": 20.0},
                            "grid": {"start.tau_stall_2": [0.05, 1.08]}})
    rows = [run_point(sweep.command, p.spec, p.start_values, {}) for p in sweep.points]
    assert [r["status"] for r in rows] == ["ok", "ok"], rows
    low, high = (r["metrics"]["peak_torque_N_m.2"] for r in rows)
    assert low <= 0.05 * (1 + 1e-9) < high


# -- sweeps on clusters ------------------------------------------------------------------

@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory, leg_fmu):
    path = tmp_path_factory.mktemp("sweepfile") / "lengths.toml"
    path.write_text(sweep_text(leg_fmu))
    return path


@pytest.fixture(scope="module")
def local_run(sweep_file, tmp_path_factory):
    """The sweep on a LocalCluster of 2 processes, in this process; the reference of the fault tests."""
    out = tmp_path_factory.mktemp("local")
    assert main([str(sweep_file), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    return out, _rows(out)


def slow_text(fmu):
    """The same points with 0.05 ms steps (~0.4 s each): long enough to interrupt a sweep mid-way, also when
    the first rows reach the disk with a task of several points."""
    return sweep_text(fmu).replace("speed = 50.0", "speed = 50.0\nstep = 0.00005")


@pytest.fixture(scope="module")
def slow_run(tmp_path_factory, leg_fmu):
    """The slow sweep's file, and its rows from a LocalCluster run without any fault."""
    tmp = tmp_path_factory.mktemp("slow")
    path = tmp / "slow.toml"
    path.write_text(slow_text(leg_fmu))
    assert main([str(path), "--out", str(tmp / "out"), "--workers", "2", "--quiet", "--no-plot"]) == 0
    return path, _rows(tmp / "out")


def _rows(out):
    rows = read_table(str(out)).to_pylist()
    points = [r["point"] for r in rows]
    assert sorted(points) == list(range(len(L2) * len(L3))), "every point exactly once"
    return {r["point"]: r for r in rows}


def _same_numbers(rows, reference):
    """Equal parameters, status, error and metrics (wall time and worker differ by nature)."""
    assert rows.keys() == reference.keys()
    for k, r in rows.items():
        ref = reference[k]
        for col in ref:
            if col in ("wall_s", "worker"):
                continue
            a, b = r[col], ref[col]
            assert a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b)), (k, col, a, b)


@pytest.mark.fmu
def test_local_sweep_rows_and_files(local_run):
    out, rows = local_run
    assert len(rows) == 16
    # Designs the leg cannot run, not failures: the sweep exits 0 (local_run) and counts them apart.
    assert {r["status"] for r in rows.values()} == {"ok", "infeasible"}
    assert json.loads((out / "sweep.json").read_text())["counts"] == {"ok": 12, "infeasible": 4, "error": 0}
    bad = [r for r in rows.values() if r["status"] == "infeasible"]
    assert sorted(r["L2"] for r in bad) == L2 and {r["L3"] for r in bad} == {0.02}, bad
    from cosim.leg.description import Leg
    from cosim.leg.kinematics import forward_kinematics

    for r in bad:
        # Out of reach indeed: the stroke's end (100 mm along x from the initial foot) is farther
        # than L2 + L3 from the knee axis, wherever the hip turns the knee to face it.
        L1, L2_, L3_ = 0.05, r["L2"], r["L3"]
        x, y, z = forward_kinematics(np.deg2rad([90.0, 50.0, 90.0]), Leg((L1, L2_, L3_)))[:3, 3] + [0.1, 0.0, 0.0]
        assert math.hypot(math.hypot(x, y) - L1, z) > L2_ + L3_
        assert "out of the leg's reach" in r["error"] and math.isnan(r["max_error_m"])
    assert all(math.isfinite(r["max_error_m"]) and r["error"] == "" for r in rows.values() if r["status"] == "ok")
    for name in ("sweep.csv", "sweep.parquet", "sweep.json"):
        assert (out / name).is_file()
    meta = json.loads((out / "sweep.json").read_text())
    from cosim.engine.results import file_sha256

    assert meta["complete"] and meta["points"] == 16
    assert list(meta["fmu_sha256"].values()) == [file_sha256(str(ROOT / "fmus" / "HexapodLeg.fmu"))]
    # The CSV holds the same numbers as the Parquet table, exactly (repr round-trips).
    import csv

    with open(out / "sweep.csv") as f:
        for rec in csv.DictReader(f):
            row = rows[int(rec["point"])]
            for col in ("L2", "L3", "max_error_m", "min_abs_det_Jv_m3"):
                assert (float(rec[col]) if rec[col] else math.nan) == row[col] or math.isnan(row[col])


@pytest.mark.fmu
def test_points_under_a_time_limit_give_the_rows_of_points_without_one(sweep_file):
    # With a limit the points run in a thread of their own, handing rows over one by one.
    sweep = spec.load(str(sweep_file))
    points = [(p.spec, p.start_values) for p in sweep.points if p.values["L3"] > 0.05][:3]  # in reach
    limited = run_points(sweep.command, points, {}, timeout_s=600.0)
    free = run_points(sweep.command, points, {})
    assert len(limited) == len(free) == 3
    for a, b in zip(limited, free):
        assert a["status"] == b["status"] == "ok", (a["error"], b["error"])
        assert a["metrics"] == b["metrics"] and len(a["metrics"]) >= 5
        assert a["wall_s"] > 0 and "timed_out" not in a


@pytest.mark.fmu
def test_a_row_equals_a_direct_run_of_its_point(local_run, sweep_file, tmp_path):
    """python -m cosim simulate with the point's options writes the same numbers as its row."""
    _, rows = local_run
    sweep = spec.load(str(sweep_file))
    point = next(p for p in sweep.points if p.values == {"L2": 0.12, "L3": 0.11})
    proc = run_cli(*point.argv, "--out", tmp_path / "direct", "--no-plot", "--quiet")
    assert proc.returncode == 0, proc.stderr
    summary = flatten(json.loads((tmp_path / "direct" / "summary.json").read_text())["summary"])
    row = rows[point.index]
    metrics = {k: row[k] for k in summary}
    assert metrics == summary
    assert len(summary) >= 5


@pytest.mark.fmu
def test_heat_map_shows_the_rows(local_run):
    from cosim.sweep.figures import metric_figure

    _, rows = local_run
    fig = metric_figure(list(rows.values()), ["L2", "L3"], "max_error_m")
    mesh = fig.axes[0].collections[0]
    Z = np.asarray(mesh.get_array()).reshape(3, 4)  # ok rows: L3 in 0.08, 0.11, 0.14 (y) x L2 (x)
    for i, l3 in enumerate(L3[1:]):
        for j, l2 in enumerate(L2):
            row = next(r for r in rows.values() if r["L2"] == l2 and r["L3"] == l3)
            assert Z[i, j] == pytest.approx(1e3 * row["max_error_m"], rel=1e-12)


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """A real `dask scheduler` and two `dask worker` processes (with nannies) on 127.0.0.1, random ports.

    Yields the scheduler's address and the pid of each worker's nanny by worker name.
    """
    from distributed import Client

    tmp = tmp_path_factory.mktemp("dask")

    def named(i):
        return "--name", f"w{i}", "--local-directory", str(tmp / f"w{i}")

    with dask_processes(tmp, workers=2, worker_args=named) as (address, workers):
        with Client(address, timeout=30) as c:
            c.wait_for_workers(2, timeout=30)
        yield address, {f"w{i}": p.pid for i, p in enumerate(workers)}


@pytest.mark.fmu
@pytest.mark.slow
def test_scheduler_sweep_gives_the_local_rows(local_run, sweep_file, dask_cluster, tmp_path):
    out = tmp_path / "remote"
    proc = subprocess.run(SWEEP + [str(sweep_file), "--out", str(out), "--scheduler", dask_cluster[0], "--quiet",
                                   "--no-plot"], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    rows = _rows(out)
    _same_numbers(rows, local_run[1])
    # Run by the cluster's worker processes (addresses on 127.0.0.1), not in the client.
    assert all(r["worker"].startswith("tcp://127.0.0.1:") for r in rows.values())


def _wait_rows(csv_path, n, proc, timeout=60):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if csv_path.is_file() and csv_path.read_text().count("\n") - 1 >= n:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.02)
    raise AssertionError(f"fewer than {n} rows after {timeout} s")


@pytest.mark.fmu
@pytest.mark.slow
@pytest.mark.parametrize("victims", [1, 2])
def test_a_killed_worker_loses_nothing(slow_run, tmp_path, dask_cluster, victims):
    """SIGKILL one worker process mid-sweep, or both at once (the FMU bytes they held are lost too):
    every point once, the numbers of the run without the fault."""
    slow = slow_run[0]
    out = tmp_path / "killed"
    proc = subprocess.Popen(SWEEP + [str(slow), "--out", str(out), "--scheduler", dask_cluster[0], "--quiet",
                                     "--no-plot"], cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    _wait_rows(out / "sweep.csv", 3, proc)
    import psutil
    from distributed import Client

    address, nannies = dask_cluster
    with Client(address, timeout=30) as c:
        # Each worker process is its nanny's child: found from the OS, with no call into a busy worker.
        by_name = {w["name"]: a for a, w in c.scheduler_info()["workers"].items()}
        in_flight = c.processing()
        busy = [name for name in sorted(nannies) if in_flight.get(by_name.get(name))]
        assert busy, "no worker had a point to lose"
        names = busy[:1] if victims == 1 else sorted(nannies)
        killed = [psutil.Process(nannies[name]).children()[0].pid for name in names]
        for pid in killed:
            os.kill(pid, signal.SIGKILL)
    kept = (out / "sweep.csv").read_text().count("\n") - 1
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    assert kept < 16, "the worker was killed after the sweep had finished"
    for pid in killed:
        assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    _same_numbers(_rows(out), slow_run[1])


@pytest.mark.fmu
@pytest.mark.slow
def test_ctrl_c_keeps_the_rows_and_resume_completes(slow_run, tmp_path):
    out = tmp_path / "interrupted"
    slow = slow_run[0]
    cmd = SWEEP + [str(slow), "--out", str(out), "--workers", "2", "--quiet", "--no-plot"]
    # Its own process group, as a terminal has: Ctrl-C reaches the client and its worker processes.
    proc = subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    _wait_rows(out / "sweep.csv", 3, proc)
    os.killpg(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: interrupted") and "--resume" in lines[0], stderr
    before = read_table(str(out)).to_pylist()
    assert 3 <= len(before) < 16
    proc = subprocess.run(cmd + ["--resume"], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    rows = _rows(out)
    _same_numbers(rows, slow_run[1])
    for r in before:  # kept as they were, not run again
        assert rows[r["point"]]["wall_s"] == r["wall_s"] and rows[r["point"]]["worker"] == r["worker"]


@pytest.mark.fmu
def test_resume_refuses_a_changed_sweep_file(local_run, sweep_file, tmp_path, capsys):
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(local_run[0], out)
    changed = tmp_path / "changed.toml"
    changed.write_text(sweep_file.read_text().replace("speed = 50.0", "speed = 40.0"))
    before = sorted(os.listdir(out))
    line = _one_line_error(capsys, main([str(changed), "--out", str(out), "--resume"]))
    assert "--resume" in line
    assert sorted(os.listdir(out)) == before


def _hexapod_sweep_and_direct(tmp_path, text, point_index, output):
    """Run the sweep file ``text`` on 2 workers, then its point ``point_index`` as a user would.

    Returns the rows (by point) and the direct run's ``output`` file (JSON) as a dict.
    """
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main([str(path), "--out", str(out), "--workers", "2", "--quiet", "--no-plot"]) == 0
    rows = {r["point"]: r for r in read_table(str(out)).to_pylist()}
    assert all(r["status"] == "ok" for r in rows.values())
    point = spec.load(str(path)).points[point_index]
    proc = run_cli(*point.argv, "--out", tmp_path / "direct", "--no-plot", "--quiet")
    assert proc.returncode == 0, proc.stderr
    return rows, json.loads((tmp_path / "direct" / output).read_text())


@pytest.mark.fmu
@pytest.mark.slow
def test_a_hexapod_walk_sweep_row_equals_a_direct_walk(tmp_path, dyn_fmu):
    """Walk points (six dynamic legs carrying the robot): each row is the direct `python -m cosim walk`."""
    rows, direct = _hexapod_sweep_and_direct(tmp_path, f'''command = "walk"
[options]
fmu = "{dyn_fmu}"
gait = "tripod"
cycles = 1.0
cycle-time = 1.0
lengths = [0.05, 0.10, 0.10]
[grid]
L2 = [0.09, 0.11]
body-mass = [0.5, 1.5]
''', 3, "summary.json")
    assert sorted(rows) == [0, 1, 2, 3]
    summary = flatten(direct["summary"])
    assert {k: rows[3][k] for k in summary} == summary
    # The heavier robot loads its weakest servo more: the swept option reached the run.
    assert rows[1]["weakest_joint.peak_torque_Nm"] > rows[0]["weakest_joint.peak_torque_Nm"]


@pytest.mark.fmu
@pytest.mark.slow
def test_a_payload_sweep_row_equals_a_direct_payload_search(tmp_path, dyn_fmu):
    """Payload points (a bisection over dynamic walks each): the row is `python -m cosim payload` of the point."""
    rows, direct = _hexapod_sweep_and_direct(tmp_path, f'''command = "payload"
[options]
fmu = "{dyn_fmu}"
gait = "tripod"
cycle-time = 1.0
tolerance-rel = 0.05
lengths = [0.05, 0.10, 0.10]
[grid]
L2 = [0.08, 0.12]
''', 1, "payload.json")
    assert sorted(rows) == [0, 1]
    for key in ("payload_kg", "saturating_kg", "evaluations"):
        assert rows[1][key] == direct[key], key
