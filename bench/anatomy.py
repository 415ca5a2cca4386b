"""Where the master's per-step time goes: each call of its loop timed alone, and a profile.

:func:`call_costs` opens the FMU the way the master does (reader, writer and
stepper closures of :class:`cosim.fmi.fmu.CoSimulationFMU`) and times, call by
call, every operation of one communication step: the three FMI calls through
fmpy, the controller and its parts (Jacobian, determinant and solve), and
the loop's own bookkeeping (storing rows, the finiteness check). The C
loop's time per step is the part of an FMI call spent inside the FMU; the
rest of an FMI call is fmpy's Python wrapper and ctypes.

:func:`profile_master` runs the master once under cProfile and returns the
functions that take the most time per step.
"""

from __future__ import annotations

import cProfile
import ctypes
import math
import pstats
import time

import loops
import numpy as np

from cosim.engine import master
from cosim.fmi import leg_fmu
from cosim.fmi.fmu import CoSimulationFMU, value_references
from cosim.leg import kinematics


def _per_call_us(fn, n, *args):
    """Mean wall time of ``fn(*args)`` over ``n`` calls, in us, the empty loop's cost taken off."""
    def empty(*a):
        return None

    def run(f):
        t0 = time.perf_counter()
        for _ in range(n):
            f(*args)
        return time.perf_counter() - t0

    base = min(run(empty) for _ in range(3))
    best = min(run(fn) for _ in range(3))
    return 1e6 * max(best - base, 0.0) / n


def call_costs(fmu_path, step, n_calls, start_values, leg, controllers):
    """Time of each operation of one master step, in us per call.

    Parameters
    ----------
    fmu_path : str
    step : float
        Communication step h, s.
    n_calls : int
        Calls per operation (best of three batches).
    start_values : dict
        Start values as the master sets them (lengths, initial angles).
    leg : Leg
        The leg (its link lengths, m).
    controllers : dict of str to callable
        The controllers to time whole, by label.

    Returns
    -------
    dict of str to float
        us per call, by operation.
    """
    costs = {}
    with CoSimulationFMU(fmu_path, start_values=start_values) as fmu:
        md = fmu.model_description
        names = loops.output_names(md)
        read = fmu.reader(names)
        write = fmu.writer(leg_fmu.COMMANDS)
        do_step = fmu.stepper()
        u = np.zeros(3)
        costs["FMI: fmi3GetFloat64 via reader()"] = _per_call_us(read, n_calls)
        costs["FMI: fmi3SetFloat64 via writer()"] = _per_call_us(write, n_calls, u)
        k = [0]

        def step_once():
            do_step(k[0] * step, step)
            k[0] += 1

        costs["FMI: fmi3DoStep via stepper()"] = _per_call_us(step_once, n_calls)
        # The raw ctypes function, without fmpy's status-checking wrapper.
        slave = fmu._slave
        n_out = len(names)
        vr = (ctypes.c_uint32 * n_out)(*value_references(md, names))
        buf = (ctypes.c_double * n_out)()
        costs["FMI: raw ctypes fmi3GetFloat64 (no fmpy wrapper)"] = _per_call_us(
            slave.dll.fmi3GetFloat64, n_calls, slave.component, vr, n_out, buf, n_out)
        y = read()

    q, x = y[0:3], y[3:6]
    x_d = x + 1e-6
    v = np.array([-0.02, 0.0, 0.0])
    for label, ctrl in controllers.items():
        costs[f"controller '{label}' (whole call)"] = _per_call_us(ctrl, n_calls, 0.0, q, x, x_d, v)
        ctrl.reset()  # the closed controller logs every call
    J = kinematics.linear_jacobian(q, leg)
    costs["  kinematics.linear_jacobian"] = _per_call_us(kinematics.linear_jacobian, n_calls, q, leg)
    costs["  numpy: np.linalg.solve (3x3)"] = _per_call_us(np.linalg.solve, n_calls, J, v)
    costs["  numpy: np.linalg.det (3x3)"] = _per_call_us(np.linalg.det, n_calls, J)
    costs["  numpy: np.linalg.svd (3x3)"] = _per_call_us(np.linalg.svd, n_calls, J)
    costs["  numpy: np.clip on a scalar"] = _per_call_us(np.clip, n_calls, np.float64(0.5), 0.0, 1.0)
    costs["  numpy: np.where on (3,)"] = _per_call_us(np.where, n_calls, v > 0, v, np.inf)
    costs["  numpy: np.linalg.norm on (3,)"] = _per_call_us(np.linalg.norm, n_calls, v)

    def errstate():
        with np.errstate(divide="ignore", invalid="ignore"):
            pass

    costs["  numpy: with np.errstate(...)"] = _per_call_us(errstate, n_calls)
    Y = np.empty((4, len(y)))
    U = np.empty((4, 3))
    costs["loop: Y[k] = y; U[k] = u"] = _per_call_us(lambda: (Y.__setitem__(1, y), U.__setitem__(1, u)), n_calls)
    costs["loop: all(map(math.isfinite, y.tolist()))"] = _per_call_us(lambda: all(map(math.isfinite, y.tolist())), n_calls)
    costs["loop: (before) np.all(np.isfinite(y))"] = _per_call_us(lambda: np.all(np.isfinite(y)), n_calls)
    costs["loop: y[0:3], y[3:6] and four row lookups"] = _per_call_us(
        lambda: (y[0:3], y[3:6], Y[1], Y[2], U[1], U[2]), n_calls)
    return costs


def profile_master(fmu_path, step, duration, controller=None, top=12):
    """Run the master once under cProfile; the ``top`` functions by own time.

    Returns
    -------
    list of dict
        ``function``, ``calls``, ``own_us_per_step``, ``cumulative_us_per_step``
        (cProfile's own overhead inflates every figure; compare them with each other).
    """
    prof = cProfile.Profile()
    prof.enable()
    res = master.simulate(fmu_path, loops.make_scenario(duration), step=step, duration=duration,
                          controller=controller)
    prof.disable()
    n = len(res.time) - 1
    stats = pstats.Stats(prof)
    rows = []
    for (file, line, name), (_cc, nc, tt, ct, _) in stats.stats.items():
        rows.append({"function": f"{name} ({_short(file)}:{line})", "calls": nc,
                     "own_us_per_step": 1e6 * tt / n, "cumulative_us_per_step": 1e6 * ct / n})
    rows.sort(key=lambda r: -r["own_us_per_step"])
    return rows[:top]


def _short(path):
    parts = str(path).replace("\\", "/").split("/")
    return "/".join(parts[-2:]) if len(parts) > 1 else str(path)
