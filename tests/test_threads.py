"""Runs safe across threads (issue 29): our FMUs, the compiled loops and the sweep's workers.

Importers step FMU instances from several threads (a Dask worker's threads,
thread pools, libcosim's parallel stepping). Two distinct instances of every
FMU of ours, FMI 3 and FMI 2, are stepped concurrently from two threads of one
process, each with inputs of its own, and must give, bit for bit, what each
gives stepped alone. The same for two walks in the compiled loops, and for a
sweep on a ``dask worker`` with two threads (as the README starts one)
against the rows of a one-thread sweep.
"""

import os
import shutil
import subprocess
import sys
import tempfile
import threading
import zipfile

import numpy as np
import pytest

from conftest import ENV, ROOT, dask_processes
from cosim import tables
from cosim.fmi.fmu import CoSimulationFMU, read_model_description

pytestmark = pytest.mark.fmu

#: Every FMU of ours, both FMI versions, by path.
ALL_FMUS = [f.path for f in tables.FMUS] + [f.path2 for f in tables.FMUS if f.fmi2]
STEPS = 600
H = 1e-3


def _scalars(md, causality):
    return [v for v in md.modelVariables
            if v.causality == causality and v.type in ("Float64", "Real") and not getattr(v, "dimensions", None)]


def _run(path, amplitude, instance, barrier=None):
    """``STEPS`` steps of an instance with every input its start value plus ``amplitude`` sin(...); every output."""
    md = read_model_description(str(ROOT / path))
    inputs, outputs = _scalars(md, "input"), _scalars(md, "output")
    start = np.array([float(v.start or 0.0) for v in inputs])
    phase = np.arange(len(inputs))
    with CoSimulationFMU(str(ROOT / path), instance_name=instance) as fmu:
        read = fmu.reader([v.name for v in outputs])
        write = fmu.writer([v.name for v in inputs]) if inputs else None
        step = fmu.stepper()
        Y = np.empty((STEPS + 1, len(outputs)))
        if barrier is not None:
            barrier.wait()  # both threads step at once from here
        for k in range(STEPS):
            Y[k] = read()
            if write is not None:
                write(start + amplitude * np.sin(2 * np.pi * (1.0 + 0.3 * phase) * k * H + phase))
            step(k * H, H)
        Y[STEPS] = read()
    return Y


@pytest.mark.parametrize("path", ALL_FMUS)
def test_two_instances_in_two_threads_equal_the_runs_one_after_the_other(path):
    # Different inputs per instance: state shared between them would show in both.
    alone = [_run(path, a, f"i{n}") for n, a in enumerate((0.05, 0.2))]
    assert not np.array_equal(alone[0], alone[1]) or not _scalars(read_model_description(str(ROOT / path)), "input")
    results = [None, None]
    errors = []
    barrier = threading.Barrier(2)

    def worker(n, a):
        try:
            results[n] = _run(path, a, f"i{n}", barrier)
        except BaseException as exc:  # noqa: BLE001 - reported below, with the thread's name
            errors.append((n, exc))

    for _ in range(2):
        threads = [threading.Thread(target=worker, args=(n, a)) for n, a in enumerate((0.05, 0.2))]
        for t in threads:
            t.start()
        for t in threads:
            t.join(120)
        assert not errors, errors
        for n in range(2):
            assert results[n].tobytes() == alone[n].tobytes(), (path, n)


@pytest.mark.parametrize("path", ALL_FMUS)
def test_fmu_binaries_keep_no_writable_data_of_their_own(path, tmp_path):
    """No file-scope or static variable in the generated code (nm: no data or bss symbol of the model)."""
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm (binutils) is not installed")
    with zipfile.ZipFile(ROOT / path) as z:
        binaries = [n for n in z.namelist() if n.startswith("binaries/") and n.endswith(".so")]
        assert binaries, path
        z.extract(binaries[0], tmp_path)
    out = subprocess.run([nm, str(tmp_path / binaries[0])], capture_output=True, text=True, check=True).stdout
    # The C runtime's own (completed.0 of crtstuff, __dso_handle, ...) are not the model's.
    runtime = ("completed.", "__dso_handle", "__TMC_END__", "_GLOBAL_OFFSET_TABLE_", "_DYNAMIC", "__bss_start",
               "_edata", "_end", "__frame_dummy", "__do_global", "__init_array", "__fini_array")
    data = [line for line in out.splitlines() if len(line.split()) == 3 and line.split()[1] in "bBdD"
            and not line.split()[2].startswith(runtime)]
    assert data == [], data


def _walks_in_threads(run, arguments):
    """``run(*a)`` for each of ``arguments``, all at once in threads; their results in order."""
    results, errors = [None] * len(arguments), []

    def go(n):
        try:
            results[n] = run(*arguments[n])
        except BaseException as exc:  # noqa: BLE001
            errors.append(exc)

    threads = [threading.Thread(target=go, args=(n,)) for n in range(len(arguments))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(300)
    assert not errors, errors
    return results


def test_compiled_walks_in_two_threads_equal_the_walks_alone():
    """Six leg instances each, the compiled loop (it releases the GIL): two walks at once, as two alone."""
    from cosim.fmi.fmu import FMUPool
    from cosim.jobs import specs
    from cosim.jobs.runs import walk_run

    def walk(speed):
        spec = specs.from_user(specs.WalkSpec, {"fmu": str(ROOT / "fmus/HexapodLegDynamic.fmu"), "speed": speed,
                                                "cycles": 1.0, "engine": "compiled"})
        with FMUPool() as pool:
            res = walk_run(spec, pool=pool, table=False)
        return res.table()

    alone = [walk(20.0), walk(40.0)]
    together = _walks_in_threads(walk, [(20.0,), (40.0,)])
    for a, b in zip(alone, together):
        assert a.tobytes() == b.tobytes()


def test_dynamic_robot_walks_in_two_threads_equal_the_walks_alone():
    """The robot FMU in the compiled robot loop: two at once, as each alone."""
    from cosim.jobs import specs
    from cosim.jobs.runs import walk_run

    def walk(speed):
        spec = specs.from_user(specs.WalkSpec, {"body": "dynamic", "robot_fmu": str(ROOT / "fmus/HexapodRobotDynamic.fmu"),
                                                "speed": speed, "cycles": 1.0})
        return walk_run(spec, table=False).table()

    alone = [walk(20.0), walk(35.0)]
    together = _walks_in_threads(walk, [(20.0,), (35.0,)])
    for a, b in zip(alone, together):
        assert a.tobytes() == b.tobytes()


def test_a_worker_never_hands_one_pool_to_two_threads():
    from cosim.sweep import worker

    with worker.fmu_pool() as first:  # made, then idle
        pass
    held, seen = threading.Barrier(2), []

    def take():
        with worker.fmu_pool() as pool:
            seen.append(pool)
            held.wait(10)  # both hold theirs at once

    _walks_in_threads(take, [(), ()])
    assert seen[0] is not seen[1] and any(p is first for p in seen)  # the idle one reused, once
    with worker.fmu_pool() as again:  # given back: reused, not made anew
        assert any(again is p for p in seen)


# -- a sweep on a worker with two threads ----------------------------------------------------------------------

SWEEP_TEXT = """
description = "L2 x L3 of the dynamic-leg tripod walk, as sweeps/hexapod_lengths.toml but 3 x 3 and half a cycle"
command = "walk"
[options]
fmu = "{fmu}"
gait = "tripod"
speed = 30.0
cycles = 1.0
lengths = [0.05, 0.10, 0.10]
[grid]
L2 = [0.06, 0.10, 0.14]
L3 = [0.06, 0.10, 0.14]
[metrics]
keep = ["min_stability_margin_mm", "max_tracking_error_mm", "weakest_joint.peak_share_of_stall"]
objective = "weakest_joint.peak_share_of_stall"
goal = "min"
best = 5
"""



def _sweep(args, out):
    proc = subprocess.run([sys.executable, "-m", "cosim", "sweep", *args, "--out", str(out), "--quiet", "--no-plot"],
                          cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=600)
    from cosim.sweep.store import read_table

    return proc, {r["point"]: r for r in read_table(str(out)).to_pylist()} if proc.returncode in (0, 1) else None


@pytest.mark.slow
def test_a_worker_with_two_threads_gives_the_rows_of_one_thread(tmp_path):
    """`dask scheduler`, then `dask worker ADDRESS` with two threads (Dask's default here), as the README says."""
    sweep = tmp_path / "lengths.toml"
    sweep.write_text(SWEEP_TEXT.format(fmu=ROOT / "fmus/HexapodLegDynamic.fmu"))
    ref, ref_rows = _sweep([str(sweep), "--workers", "1"], tmp_path / "one")
    assert ref.returncode == 0, ref.stderr
    work = tempfile.mkdtemp(dir=tmp_path)
    with dask_processes(work, nthreads=2) as (address, _):
        proc, rows = _sweep([str(sweep), "--scheduler", address], tmp_path / "two")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert " 0 error" in proc.stdout and "1 worker (2 threads)" in proc.stdout, proc.stdout
    assert sum(r["status"] == "ok" for r in rows.values()) >= 6
    assert rows.keys() == ref_rows.keys()
    for k, r in rows.items():
        for col, v in ref_rows[k].items():
            if col not in ("wall_s", "worker"):
                assert r[col] == v or (v != v and r[col] != r[col]), (k, col, r[col], v)


def test_fmus_opened_from_two_threads_at_once_leave_the_working_directory_where_it_was():
    # fmpy changes the process's working directory while it loads a library: without one load at a time, a thread
    # can end up in the other's unpacked folder, deleted when that FMU closes, and every later load fails.
    path = str(ROOT / tables.fmu("HexapodLeg").path)
    cwd = os.getcwd()
    errors = []
    start = threading.Barrier(2)

    def opener():
        try:
            start.wait()
            for k in range(150):
                with CoSimulationFMU(path, instance_name=f"t{threading.get_ident()}_{k}"):
                    pass
        except BaseException as exc:  # noqa: BLE001 - the thread's failure is the test's
            errors.append(exc)

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # switch threads as often as the interpreter can: the race's window is wide open
    try:
        threads = [threading.Thread(target=opener) for _ in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    assert not errors, errors[0]
    assert os.getcwd() == cwd
