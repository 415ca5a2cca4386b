"""Benchmark (prints, never fails): the compiled step beside the Python master, the C limit and Ecos.

    .venv/bin/python bench/compiled_bench.py [--fmu fmus/HexapodLeg.fmu] [--c-loop reports/bench/c_loop]
                                             [--duration 6] [--repeats 7] [--quick]

On one FMU, one step (1 ms) and one scenario (make bench's step cycles), per
repeat and interleaved, so machine load hits them alike:

* ``master_compiled_us_per_step``: cosim.engine.master.simulate(engine="compiled")
  with the closed controller (damping, speed and joint limits included),
  its loop only (timed by the progress hook around it);
* ``master_us_per_step``: the same with engine="python";
* ``c_limit_us_per_step``: bench/c_loop.c, the open controller's loop in C
  through the FMI 3 C API (compiled here if the path given does not exist);
* ``ecos_us_per_step``: Ecos stepping the same FMU open-loop (commands held
  constant), the same number of steps, in one ``step(n)`` call.

Prints the medians (and min..max), the ratios, and how far the compiled
run's results are from the Python master's (the same run: should be ~1e-15).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)

import loops  # noqa: E402
import numpy as np  # noqa: E402

from cosim import tables  # noqa: E402
from cosim.engine import compiled, master
from cosim.errors import CosimError  # noqa: E402
from cosim.fmi.leg_fmu import (  # noqa: E402
    COMMANDS,
    JOINT_ANGLES,
    fmu_defaults,
    leg_from_fmu,  # noqa: E402
    start_values,
)


def time_master(fmu_path, step, duration, engine):
    """cosim.engine.master.simulate of the bench scenario, closed controller: (us per step of its loop, Results).

    The loop is timed by the progress hook, which both engines call right before and after their loop.
    """
    clock = loops._LoopClock()
    res = master.simulate(fmu_path, loops.make_scenario(duration), step=step, duration=duration,
                          controller="closed", progress=clock, engine=engine)
    return 1e6 * (clock.t1 - clock.t0) / (len(res.time) - 1), res


def time_ecos(fmu_path, step, n, u_const):
    """Ecos stepping the FMU n steps open-loop (commands held at ``u_const``) in one step(n) call: us per step."""
    from cosim.exchange.ecos import ecospy, quiet_stdio

    mod = ecospy()
    lengths, q0, start = _start(fmu_path)
    with quiet_stdio():
        structure = mod.EcosSimulationStructure()
        structure.add_model("leg", os.path.abspath(fmu_path))
        structure.add_parameter_set("start", {f"leg::{k}": float(v) for k, v in start.items()})
        sim = mod.EcosSimulation(structure=structure, step_size=float(step))
    try:
        with quiet_stdio():
            if not sim.init(0.0, "start"):
                raise CosimError(f"Ecos could not initialise {fmu_path}: {mod.EcosLib.get_last_error()}")
        for name, u in zip(COMMANDS, u_const):
            sim.set_real(f"leg::{name}", float(u))
        t0 = time.perf_counter()
        sim.step(n)
        loop = time.perf_counter() - t0
        q_end = np.array([sim.get_real(f"leg::{name}") for name in JOINT_ANGLES])
        sim.terminate()
    finally:
        sim.free()
        structure.free()
    return 1e6 * loop / n, q_end


def c_loop_binary(path, tmp):
    """``path`` if it exists, else bench/c_loop.c compiled into ``tmp`` as the Makefile does."""
    if path and os.path.isfile(path):
        return path
    out = os.path.join(tmp, "c_loop")
    subprocess.run([shutil.which("cc") or "cc", "-O2", "-Wall", "-I", compiled.fmi_include_dir(), "-o", out,
                    os.path.join(HERE, "c_loop.c"), "-ldl", "-lm"], check=True, capture_output=True)
    return out


def _start(fmu_path):
    lengths, q0 = fmu_defaults(fmu_path)
    return lengths, q0, start_values(leg_from_fmu(fmu_path))


def _stats(xs):
    return statistics.median(xs), min(xs), max(xs)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fmu", default=os.path.join(ROOT, tables.fmu("HexapodLeg").path))
    p.add_argument("--c-loop", default=os.path.join(ROOT, "reports", "bench", "c_loop"))
    p.add_argument("--step", type=float, default=1e-3, help="communication step, s (default 0.001)")
    p.add_argument("--duration", type=float, default=6.0, help="simulated time per run, s (default 6)")
    p.add_argument("--repeats", type=int, default=7, help="interleaved repeats (default 7)")
    p.add_argument("--quick", action="store_true", help="0.3 s runs, 2 repeats")
    args = p.parse_args()
    if args.quick:
        args.duration, args.repeats = 0.3, 2
    ok, reason = compiled.available()
    if not ok:
        print(f"error: {reason}", file=sys.stderr)
        return 2
    step, duration = args.step, args.duration
    n = int(round(duration / step))
    lengths, q0, start = _start(args.fmu)
    try:
        # Warm-up (imports, page cache, the first unpacking, the engine's build), and the runs compared.
        _, res_c = time_master(args.fmu, step, duration, "compiled")
        _, res = time_master(args.fmu, step, duration, "python")
        u_const = res.qdot_cmd[0].copy()
        samples = {"compiled": [], "master": [], "c": [], "ecos": []}
        with tempfile.TemporaryDirectory(prefix="compiled-bench-") as tmp, loops.UnpackedFMU(args.fmu) as unpacked:
            c_loop = c_loop_binary(args.c_loop, tmp)
            traj = loops.make_scenario(duration)(res.foot[0])
            p_des, v_des = loops.desired_path(traj, step, n)
            path_file = os.path.join(tmp, "path.bin")
            loops.write_path_file(path_file, p_des, v_des)
            for i in range(args.repeats):
                samples["compiled"].append(time_master(args.fmu, step, duration, "compiled")[0])
                samples["master"].append(time_master(args.fmu, step, duration, "python")[0])
                samples["c"].extend(loops.time_c_loop(c_loop, unpacked, step, n, start, lengths, path_file,
                                                      1)["loop_us_per_step"])
                us, q_ecos = time_ecos(args.fmu, step, n, u_const)
                samples["ecos"].append(us)
                print(f"repeat {i + 1}/{args.repeats}: compiled {samples['compiled'][-1]:.3f}, "
                      f"master {samples['master'][-1]:.2f}, C {samples['c'][-1]:.3f}, Ecos {us:.3f} us/step",
                      file=sys.stderr)
    except (CosimError, RuntimeError, subprocess.CalledProcessError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    med = {k: _stats(v) for k, v in samples.items()}
    print(f"# {args.fmu}, step {1e3 * step:g} ms, {n} steps, {args.repeats} interleaved repeats; "
          "median (min..max) us per step")
    for key, name in (("compiled", "master_compiled_us_per_step"), ("master", "master_us_per_step"),
                      ("c", "c_limit_us_per_step"), ("ecos", "ecos_us_per_step")):
        m, lo, hi = med[key]
        print(f"{name} {m:.3f}  ({lo:.3f}..{hi:.3f})")
    c, mc, e, py = med["c"][0], med["compiled"][0], med["ecos"][0], med["master"][0]
    paired_c = [a / b for a, b in zip(samples["compiled"], samples["c"])]
    paired_e = [a / b for a, b in zip(samples["compiled"], samples["ecos"])]
    print(f"ratio_compiled_over_c_limit {mc / c:.3f}  (per repeat {min(paired_c):.2f}..{max(paired_c):.2f}; "
          f"goal <= 1.5: {'met' if mc / c <= 1.5 else 'NOT met'})")
    print(f"ratio_compiled_over_ecos {mc / e:.3f}  (per repeat {min(paired_e):.2f}..{max(paired_e):.2f}; "
          f"goal <= 1.0: {'met' if mc <= e else 'NOT met'})")
    lo = {k: v[1] for k, v in med.items()}
    print(f"ratio_of_minima compiled/C {lo['compiled'] / lo['c']:.3f}, compiled/Ecos {lo['compiled'] / lo['ecos']:.3f} "
          "(the minima suffer least from other load on the machine)")
    print(f"ratio_master_over_compiled {py / mc:.1f}")
    print(f"check_compiled_vs_python_q_max_abs_diff {np.max(np.abs(res_c.q - res.q)):.1e}")
    print(f"check_compiled_vs_python_command_max_abs_diff {np.max(np.abs(res_c.qdot_cmd - res.qdot_cmd)):.1e}")
    q_const = np.asarray(q0) + u_const * n * step
    print(f"check_ecos_final_angles_vs_q0_plus_u_T_max_abs_diff {np.max(np.abs(q_ecos - q_const)):.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
