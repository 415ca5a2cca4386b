"""The three timed loops of ``make bench``, each on the same FMU, step and duration.

1. :func:`time_master` -- :func:`cosim.engine.master.simulate`, controller included;
2. :func:`time_fmpy` -- :func:`fmpy.simulate_fmu` with a constant input, no controller;
3. :func:`time_c_loop` -- ``bench/c_loop.c``: the master's loop in C through the FMI 3 C API.

Each returns the wall time of the stepping loop alone, divided by the number
of communication steps (us/step), and the wall time of the whole call (s,
with loading, instantiation and teardown). The loop is timed from inside
where that costs nothing measurable: the master's progress hook is called
once before and once after its loop, fmpy's ``step_finished`` callback once
per step (a trivial Python call, about 0.1 us), the C program reads the
monotonic clock around its own loop.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import tempfile
import time
import zipfile

import numpy as np

from cosim.engine import master
from cosim.fmi import leg_fmu
from cosim.fmi.fmu import read_model_description, value_references
from cosim.leg import trajectory

#: The benchmark scenario: the study's step cycle (40 mm stance stroke at
#: 20 mm/s, 20 mm swing lift in 1 s), repeated to fill the duration, so the
#: leg moves at every step.
CYCLE_S = 40e-3 / 20e-3 + 1.0


def make_scenario(duration):
    """The trajectory factory p0 -> Trajectory for a run of ``duration`` s."""
    cycles = max(1, math.ceil(duration / CYCLE_S - 1e-9))

    def make(p0):
        return trajectory.step_cycle(p0, 0.04, 0.02, 0.02, 1.0, cycles=cycles)

    return make


def output_names(md):
    """The Float64 outputs the master reads, in its order (angles, foot, joints, every other output)."""
    fixed = leg_fmu.JOINT_ANGLES + leg_fmu.FOOT + leg_fmu.JOINTS_DRAWN
    extra = tuple(v.name for v in md.modelVariables
                  if v.causality == "output" and v.type == "Float64" and not v.dimensions and v.name not in fixed)
    return fixed + extra


class _LoopClock:
    """A progress display for :func:`cosim.engine.master.simulate` that only reads the clock.

    The master calls it with the step count right before its loop and calls
    ``close()`` right after (in a ``finally``), so t1 - t0 is the loop's time.
    """

    def __call__(self, n_steps):
        self.t0 = time.perf_counter()
        return self

    def update(self, k):
        pass

    def close(self):
        self.t1 = time.perf_counter()


def time_master(fmu_path, step, duration, controller=None):
    """Run the master once; return its timing and its Results.

    Parameters
    ----------
    controller : callable, optional
        As for :func:`cosim.engine.master.simulate`; None runs the master's default.

    Returns
    -------
    timing : dict
        ``loop_us_per_step`` (us), ``total_s`` (s), ``n_steps``, ``controller`` (its name).
    results : cosim.engine.results.Results
    """
    clock = _LoopClock()
    t0 = time.perf_counter()
    res = master.simulate(fmu_path, make_scenario(duration), step=step, duration=duration,
                          controller=controller, progress=clock)
    total = time.perf_counter() - t0
    n = len(res.time) - 1
    return {"loop_us_per_step": 1e6 * (clock.t1 - clock.t0) / n, "total_s": total, "n_steps": n,
            "controller": res.meta.get("controller")}, res


def time_walk(fmu_path, step, duration, engine="python"):
    """Run the hexapod walk (six instances of the FMU, the same loop) once; return its timing.

    A tripod walk of two cycles filling ``duration`` (default robot, closed
    controllers): per communication step the loop reads, commands, writes
    and steps six instances.

    Returns
    -------
    dict
        ``loop_us_per_step`` (us per step of all six), ``total_s`` (s), ``n_steps``.
    """
    from cosim.hexapod.gait import GAITS, WalkCommand
    from cosim.hexapod.robot import load_robot
    from cosim.hexapod.walk import walk

    clock = _LoopClock()
    t0 = time.perf_counter()
    res = walk(load_robot(), GAITS["tripod"], WalkCommand(cycle_time=duration / 2, cycles=2.0), fmu_path,
               step=step, progress=clock, engine=engine)
    total = time.perf_counter() - t0
    n = len(res.time) - 1
    return {"loop_us_per_step": 1e6 * (clock.t1 - clock.t0) / n, "total_s": total, "n_steps": n}


def time_fmpy(fmu_path, step, duration, start_values, u_const):
    """Run fmpy.simulate_fmu once with the commands held at ``u_const`` (rad/s).

    It records the same outputs as the master, every step.

    Returns
    -------
    timing : dict
        ``loop_us_per_step`` (us), ``total_s`` (s), ``n_steps``.
    result : numpy structured array
        fmpy's result (time and the recorded outputs).
    """
    import fmpy

    md = read_model_description(fmu_path)
    signals = np.array([(0.0, *u_const), (duration, *u_const)],
                       dtype=[("time", np.float64)] + [(c, np.float64) for c in leg_fmu.COMMANDS])
    stamps = {"first": None, "last": None, "calls": 0}

    def step_finished(t, recorder):
        now = time.perf_counter()
        if stamps["first"] is None:
            stamps["first"] = now
        stamps["last"] = now
        stamps["calls"] += 1
        return True

    t0 = time.perf_counter()
    res = fmpy.simulate_fmu(fmu_path, validate=False, start_time=0.0, stop_time=duration, step_size=step,
                            output_interval=step, fmi_type="CoSimulation", start_values=dict(start_values),
                            input=signals, output=list(output_names(md)), step_finished=step_finished)
    total = time.perf_counter() - t0
    n = len(res) - 1
    # The first callback comes after the first step: the stamps span n - 1 steps.
    per_step = (stamps["last"] - stamps["first"]) / (stamps["calls"] - 1) if stamps["calls"] > 1 else total / max(n, 1)
    return {"loop_us_per_step": 1e6 * per_step, "total_s": total, "n_steps": n}, res


class UnpackedFMU:
    """The FMU unzipped into a temporary directory (removed on exit), for the C loop."""

    def __init__(self, fmu_path):
        self.fmu_path = os.fspath(fmu_path)
        self.md = read_model_description(self.fmu_path)

    def __enter__(self):
        self.dir = tempfile.mkdtemp(prefix="bench-fmu-")
        with zipfile.ZipFile(self.fmu_path) as z:
            z.extractall(self.dir)
        ident = self.md.coSimulation.modelIdentifier
        self.binary = os.path.join(self.dir, "binaries", "x86_64-linux", ident + ".so")
        if not os.path.isfile(self.binary):
            raise RuntimeError(f"{self.fmu_path} has no x86_64-linux binary {ident}.so")
        self.resources = os.path.join(self.dir, "resources") + os.sep
        return self

    def __exit__(self, *exc):
        shutil.rmtree(self.dir, ignore_errors=True)
        return False


def write_path_file(path, p_des, v_des):
    """Write the desired path as (n+1) rows of (p_des [m], v_des [m/s]), float64, row-major."""
    np.ascontiguousarray(np.hstack([p_des, v_des]), dtype=np.float64).tofile(path)


def desired_path(traj, step, n):
    """Desired positions and chord velocities at t_k = k h, exactly as the master computes them."""
    t = np.arange(n + 1) * step
    p = traj.position(t)
    v = np.vstack([np.diff(p, axis=0) / step, traj.velocity(t[-1:])])
    return p, v


def time_c_loop(c_loop, unpacked, step, n, start_values, lengths, path_file, repeats, singular_tol=1e-3, gain=0.0):
    """Run the C loop ``repeats`` times in one process.

    Returns
    -------
    timing : dict
        ``loop_us_per_step`` (list, one per repeat, us), ``total_s`` (list, s),
        ``final`` (outputs at t_N, shape (m,)), ``u_last`` (command at t_N, shape (3,)).
    """
    md = unpacked.md
    out_vr = value_references(md, output_names(md))
    in_vr = value_references(md, leg_fmu.COMMANDS)
    start_vr = value_references(md, list(start_values))
    args = [c_loop, unpacked.binary, md.guid, unpacked.resources, str(n), repr(float(step)), path_file,
            _ints(out_vr), _ints(in_vr), _ints(start_vr), _floats(start_values.values()),
            _floats(lengths), repr(float(singular_tol)), repr(float(gain)), str(repeats)]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise RuntimeError((proc.stderr.strip() or f"c_loop exited with {proc.returncode}").splitlines()[-1])
    out = {"loop_us_per_step": [], "total_s": []}
    for line in proc.stdout.splitlines():
        key, *vals = line.split()
        if key == "loop_s":
            out["loop_us_per_step"].append(1e6 * float(vals[0]) / n)
        elif key == "total_s":
            out["total_s"].append(float(vals[0]))
        elif key in ("final", "u_last"):
            out[key] = np.array([float(v) for v in vals])
    return out


def _ints(xs):
    return ",".join(str(int(x)) for x in xs)


def _floats(xs):
    # repr() of a float round-trips exactly through C's strtod.
    return ",".join(repr(float(x)) for x in xs)
