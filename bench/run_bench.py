"""``make bench``: how fast the co-simulation runs, beside fmpy's own loop and the C limit.

    python bench/run_bench.py --fmu fmus/HexapodLeg.fmu --c-loop reports/bench/c_loop --out reports/bench [--quick]

On one FMU, with one communication step and one duration, it measures

1. the master (cosim.engine.master.simulate) with its default controller, and the
   open InverseJacobianController too if that is not the default: us per step;
2. fmpy.simulate_fmu with a constant input and no controller: us per step;
3. bench/c_loop.c, the master's loop in C through the FMI 3 C API: us per step;
4. whole commands: make fmu (after touching a .mo file), make simulate,
   make report (skipped, with a note, while the Makefile has no such rule);
5. the tripod walk's real-time factor (simulated s per wall s), the kinematic
   body beside the dynamic one, both with the compiled engine (bench/robot_bench.py);

plus where the master's step time goes (each call timed alone, and a
cProfile run) and the peak memory of a 60 s run at 1 ms. Each figure is
repeated; the table gives median, min and max. Results go to
OUT/bench.json (written atomically). Benchmarks print; they never fail on a
figure. --quick runs the same code with short runs and few repeats (tests).
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

import anatomy  # noqa: E402
import commands  # noqa: E402
import compiled_bench  # noqa: E402
import loops  # noqa: E402
import numpy as np  # noqa: E402
import robot_bench  # noqa: E402
import viewer_bench  # noqa: E402

from cosim import tables  # noqa: E402
from cosim.app.cli import guarded  # noqa: E402
from cosim.control import InverseJacobianController  # noqa: E402
from cosim.engine import master
from cosim.engine.results import atomic_outputs, check_out_dir, file_sha256  # noqa: E402
from cosim.errors import CosimError  # noqa: E402
from cosim.fmi import leg_fmu

#: Settings of a full run and of --quick.
FULL = {"duration": 6.0, "repeats": 7, "command_repeats": 3, "memory_duration": 60.0, "calls": 5000,
        "walk_cycles": 3, "walk_repeats": 3}
QUICK = {"duration": 0.2, "repeats": 2, "command_repeats": 1, "memory_duration": 2.0, "calls": 200,
         "walk_cycles": 1, "walk_repeats": 1}


def stats(samples):
    """Median, min and max of a list of numbers (None for an empty list)."""
    if not samples:
        return {"median": None, "min": None, "max": None, "samples": []}
    return {"median": statistics.median(samples), "min": min(samples), "max": max(samples),
            "samples": list(samples)}


def start_values(fmu_path):
    """Link lengths (m), initial angles (rad) and the start values the master sets, by name."""
    lengths, q0 = leg_fmu.fmu_defaults(fmu_path)
    start = {**dict(zip(leg_fmu.LENGTHS, lengths)), **dict(zip(leg_fmu.INITIAL_ANGLES, q0))}
    return lengths, q0, start


def measure_loops(fmu_path, c_loop, step, duration, repeats, log):
    """The three per-step figures, interleaved repeat by repeat so machine load hits them alike."""
    lengths, q0, start = start_values(fmu_path)
    leg = leg_fmu.leg_from_fmu(fmu_path)
    # Warm-up: first imports, page cache, the FMU's first unpacking.
    timing, res = loops.time_master(fmu_path, step, duration)
    default_name = timing["controller"]
    also_open = default_name != InverseJacobianController.name
    n = timing["n_steps"]
    u_const = res.qdot_cmd[0].copy()
    loops.time_fmpy(fmu_path, step, duration, start, u_const)

    samples = {"master": [], "master_total": [], "fmpy": [], "fmpy_total": [], "open": [], "open_total": [],
               "six": [], "six_total": [], "compiled": [], "ecos": [], "six_compiled": []}
    loops.time_walk(fmu_path, step, duration)
    compiled_bench.time_master(fmu_path, step, duration, "compiled")  # compiles once, if not cached
    open_res = res
    for i in range(repeats):
        t, res = loops.time_master(fmu_path, step, duration)
        samples["master"].append(t["loop_us_per_step"])
        samples["master_total"].append(t["total_s"])
        if also_open:
            t, open_res = loops.time_master(fmu_path, step, duration, InverseJacobianController(leg))
            samples["open"].append(t["loop_us_per_step"])
            samples["open_total"].append(t["total_s"])
        t, fres = loops.time_fmpy(fmu_path, step, duration, start, u_const)
        samples["fmpy"].append(t["loop_us_per_step"])
        samples["fmpy_total"].append(t["total_s"])
        t = loops.time_walk(fmu_path, step, duration)
        samples["six"].append(t["loop_us_per_step"])
        samples["six_total"].append(t["total_s"])
        us, cres = compiled_bench.time_master(fmu_path, step, duration, "compiled")
        samples["compiled"].append(us)
        samples["six_compiled"].append(loops.time_walk(fmu_path, step, duration, engine="compiled")["loop_us_per_step"])
        try:
            samples["ecos"].append(compiled_bench.time_ecos(fmu_path, step, n, u_const)[0])
        except Exception as exc:  # Ecos missing here: the other figures still stand
            log(f"bench: Ecos not timed: {exc}")
        log(f"bench: repeat {i + 1}/{repeats}: master {samples['master'][-1]:.2f} us/step, "
            f"fmpy {samples['fmpy'][-1]:.2f} us/step, six legs {samples['six'][-1]:.2f} us/step")
    if not also_open:
        samples["open"], samples["open_total"] = samples["master"], samples["master_total"]

    # The C loop runs the open controller's loop on the master's own desired path.
    traj = loops.make_scenario(duration)(open_res.foot[0])
    p_des, v_des = loops.desired_path(traj, step, n)
    checks = {"desired_path_matches_master": bool(np.array_equal(p_des, open_res.foot_des))}
    with tempfile.TemporaryDirectory(prefix="bench-") as tmp, loops.UnpackedFMU(fmu_path) as unpacked:
        path_file = os.path.join(tmp, "path.bin")
        loops.write_path_file(path_file, p_des, v_des)
        c = loops.time_c_loop(c_loop, unpacked, step, n, start, lengths, path_file, repeats)
    open_final = np.concatenate([open_res.q[-1], open_res.foot[-1], open_res.knee[-1], open_res.ankle[-1],
                                 *[v[-1:] for v in open_res.outputs.values()]])
    checks["c_loop_vs_master_open_final_outputs_max_abs_diff"] = float(np.max(np.abs(c["final"] - open_final)))
    checks["c_loop_vs_master_open_last_command_max_abs_diff"] = float(np.max(np.abs(c["u_last"] - open_res.qdot_cmd[-1])))
    # With the commands held constant the kinematic leg's angles are q0 + u t: fmpy ran what we think.
    q_fmpy = np.array([fres[name][-1] for name in leg_fmu.JOINT_ANGLES])
    q_exact = np.asarray(q0) + u_const * n * step
    checks["fmpy_final_angles_vs_q0_plus_u_T_max_abs_diff"] = float(np.max(np.abs(q_fmpy - q_exact)))
    return {
        "n_steps": n,
        "default_controller": default_name,
        "fmpy_constant_input_rad_s": u_const.tolist(),
        "master": stats(samples["master"]),
        "master_total_s": stats(samples["master_total"]),
        "master_open": stats(samples["open"]),
        "master_open_total_s": stats(samples["open_total"]),
        "fmpy": stats(samples["fmpy"]),
        "fmpy_total_s": stats(samples["fmpy_total"]),
        "c_limit": stats(c["loop_us_per_step"]),
        "c_total_s": stats(c["total_s"]),
        "paired_ratio_master_fmpy": stats([a / b for a, b in zip(samples["master"], samples["fmpy"])]),
        "master_compiled": stats(samples["compiled"]),
        "ecos": stats(samples["ecos"]),
        "six_legs_compiled": stats(samples["six_compiled"]),
        "compiled_equals_python": bool(np.array_equal(cres.q, res.q) and np.array_equal(cres.qdot_cmd, res.qdot_cmd)),
        "six_legs": stats(samples["six"]),
        "six_legs_total_s": stats(samples["six_total"]),
        "paired_ratio_six_one": stats([a / b for a, b in zip(samples["six"], samples["master"])]),
        "checks": checks,
    }


def measure_memory(fmu_path, step, duration):
    """Peak RSS of a fresh process running the master for ``duration`` s (bench/memory_run.py)."""
    proc = subprocess.run([sys.executable, os.path.join(HERE, "memory_run.py"), "--fmu", fmu_path,
                           "--duration", repr(duration), "--step", repr(step)],
                          capture_output=True, text=True, timeout=1200)
    if proc.returncode != 0:
        return {"failed": (proc.stderr.strip().splitlines() or ["(no output)"])[-1]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _fmt(x, spec=".2f"):
    return "-" if x is None else format(x, spec)


def report_text(data):
    """The table and notes a person reads."""
    L = data["loops"]
    cfg = data["config"]
    lines = [
        f"make bench: {cfg['fmu']} (sha256 {cfg['fmu_sha256'][:12]}), step {1e3 * cfg['step_s']:g} ms, "
        f"{cfg['duration_s']:g} s = {L['n_steps']} steps, {cfg['repeats']} repeats"
        + (" [--quick]" if cfg["quick"] else ""),
        f"scenario: {cfg['scenario']}",
        f"machine: {cfg['cpu']}, {cfg['cores']} cores, load average {cfg['load_average'][0]:.2f} at the end "
        "(other work on the machine widens the spread; the three loops are interleaved repeat by repeat)",
        "",
        f"{'time per communication step (us)':<52}{'median':>9}{'min':>9}{'max':>9}   whole call (s, median)",
    ]
    rows = [(f"(1) master, default controller '{L['default_controller']}'", L["master"], L["master_total_s"])]
    if L["default_controller"] != InverseJacobianController.name:
        rows.append(("(1o) master, open InverseJacobianController", L["master_open"], L["master_open_total_s"]))
    rows += [("(6) six-leg walk: the same loop, six instances", L["six_legs"], L["six_legs_total_s"]),
             ("(1c) master, closed controller, compiled engine", L["master_compiled"], stats([])),
             ("(6c) six-leg walk, compiled engine", L["six_legs_compiled"], stats([])),
             ("(4) Ecos stepping the FMU, open loop (its own loop)", L["ecos"], stats([])),
             ("(2) fmpy.simulate_fmu, constant input", L["fmpy"], L["fmpy_total_s"]),
             ("(3) C loop via the FMI 3 C API (limit)", L["c_limit"], L["c_total_s"])]
    for label, s, tot in rows:
        lines.append(f"{label:<52}{_fmt(s['median']):>9}{_fmt(s['min']):>9}{_fmt(s['max']):>9}   {_fmt(tot['median'], '.4f')}")
    lines.append("  (loop only: the master between its progress hook's start and close, fmpy between its first and "
                 "last step_finished callback, C around its loop; whole call adds loading, checks, teardown)")
    r12, r13 = data["ratio_master_fmpy"], data["ratio_master_c"]
    verdict = "met" if r12 is not None and r12 <= 0.75 else "NOT met"
    pr = L["paired_ratio_master_fmpy"]
    r61, p61 = data["ratio_six_legs_one_leg"], L["paired_ratio_six_one"]
    lines += [
        "",
        f"ratio 1/2 (master / fmpy)   {_fmt(r12)}   target <= 0.75: {verdict} "
        f"(per-repeat ratios {_fmt(pr['min'])}..{_fmt(pr['max'])})",
        f"ratio 1/3 (master / C loop) {_fmt(r13, '.1f')}",
        f"ratio 6/1 (six legs / one leg) {_fmt(r61)}   target <= 6.5: {'met' if r61 <= 6.5 else 'NOT met'} "
        f"(per-repeat {_fmt(p61['min'])}..{_fmt(p61['max'])})",
        f"ratio 1c/3 (compiled / C limit) {_fmt(data['ratio_compiled_c'])}   target <= 1.5: "
        f"{'met' if data['ratio_compiled_c'] <= 1.5 else 'NOT met'}",
        f"ratio 1c/4 (compiled, closed loop / Ecos, open loop) {_fmt(data['ratio_compiled_ecos'])}   target <= 1: "
        f"{'met' if data['ratio_compiled_ecos'] is not None and data['ratio_compiled_ecos'] <= 1 else 'NOT met'}; "
        f"compiled = Python run bit for bit: {L['compiled_equals_python']}",
    ]
    if L["default_controller"] != InverseJacobianController.name:
        lines.append(f"ratio 1o/2 (open master / fmpy) {_fmt(data['ratio_master_open_fmpy'])}; "
                     f"ratio 1o/3 (open master / C loop, the same loop) {_fmt(data['ratio_master_open_c'], '.1f')}")
    ch = L["checks"]
    lines += [
        "checks: C loop reproduces the open master's final outputs to "
        f"{ch['c_loop_vs_master_open_final_outputs_max_abs_diff']:.1e} "
        f"and its last command to {ch['c_loop_vs_master_open_last_command_max_abs_diff']:.1e}; "
        f"fmpy's final angles = q0 + u T to {ch['fmpy_final_angles_vs_q0_plus_u_T_max_abs_diff']:.1e} rad",
        "",
        "whole commands (s)                      median      min      max",
    ]
    for name, entry in data["commands"].items():
        s = stats(entry["samples_s"])
        note = entry.get("skipped") or entry.get("failed") or ""
        label = f"make {name}" + (" (after touching Leg.mo)" if name == "fmu" else "")
        lines.append(f"  {label:<36}{_fmt(s['median']):>8}{_fmt(s['min']):>9}{_fmt(s['max']):>9}  {note}")
    m = data["memory"]
    lines.append("")
    if "failed" in m:
        lines.append(f"memory: the {cfg['memory_duration_s']:g} s run failed: {m['failed']}")
    else:
        lines.append(
            f"memory: {m['duration_s']:g} s at {1e3 * m['step_s']:g} ms ({m['rows']} rows, controller {m['controller']}): "
            f"peak RSS {m['peak_rss_mib']:.1f} MiB, {m['rss_before_run_mib']:.1f} MiB of it before the run; "
            f"result arrays {m['results_arrays_mib']:.1f} MiB (all numpy arrays: {m['results_all_numpy_arrays']}); "
            f"controller's per-step Python lists {m.get('controller_python_list_entries', 0)} entries, "
            f"{m.get('controller_python_lists_mib', 0.0):.1f} MiB, "
            f"its per-step log as numpy arrays {m.get('controller_log_arrays_mib', 0.0):.1f} MiB")
    lines += [""] + viewer_bench.lines(data["viewer"], stats, _fmt)
    if "realtime" in data:
        lines += [""] + robot_bench.lines(data["realtime"], stats, _fmt)
    lines += ["", "where one master step goes (each operation timed alone, us per call):"]
    costs = data["call_costs_us"]
    for name, us in costs.items():
        lines.append(f"  {name:<56}{us:8.2f}")
    c_us = L["c_limit"]["median"]
    lines.append(f"  {'inside the FMU + the C controller: one C loop step':<56}{c_us:8.2f}")
    fmi = sum(v for k, v in costs.items() if k.startswith("FMI: fmi3"))
    book = sum(v for k, v in costs.items() if k.startswith("loop:") and "(before)" not in k)
    for label, s in [(L["default_controller"], L["master"]), ("open", L["master_open"])]:
        key = f"controller '{label}' (whole call)"
        if key in costs:
            parts = fmi + costs[key] + book
            lines.append(f"  sum for '{label}': FMI calls {fmi:.1f} + controller {costs[key]:.1f} + loop {book:.1f} "
                         f"= {parts:.1f} us; measured {_fmt(s['median'], '.1f')} us per step")
        if L["default_controller"] == "open":
            break
    for key, title in (("profile", f"default controller '{L['default_controller']}'"), ("profile_open", "open controller")):
        if key in data:
            lines += ["", f"cProfile, one master run, {title} (own time per step, us; cProfile inflates Python calls):"]
            for row in data[key][:8]:
                lines.append(f"  {row['own_us_per_step']:8.2f}  {row['function']}")
    return "\n".join(lines)


def main(argv=None):
    """Run the bench; a bad argument, a broken FMU or Ctrl-C gives one line and writes nothing."""
    return guarded(_run, argv, outputs="nothing was written")


def _run(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fmu", default=os.path.join(ROOT, tables.fmu("HexapodLeg").path),
                   help=f"the FMU (default {tables.fmu('HexapodLeg').path})")
    p.add_argument("--c-loop", default=os.path.join(ROOT, "reports", "bench", "c_loop"),
                   help="the compiled bench/c_loop.c (make bench builds it)")
    p.add_argument("--out", default=os.path.join(ROOT, "reports", "bench"), help="directory for bench.json")
    p.add_argument("--step", type=float, default=1e-3, help="communication step, s (default 0.001)")
    p.add_argument("--duration", type=float, help="simulated time per timed run, s")
    p.add_argument("--repeats", type=int, help="repeats of each figure")
    p.add_argument("--quick", action="store_true", help="short runs, few repeats (for tests)")
    p.add_argument("--no-commands", action="store_true", help="skip the whole-command timings")
    args = p.parse_args(argv)

    cfg = dict(QUICK if args.quick else FULL)
    # "is None", not "or": --repeats 0 or --duration 0 is an error, not the default.
    cfg["duration"] = cfg["duration"] if args.duration is None else args.duration
    cfg["repeats"] = cfg["repeats"] if args.repeats is None else args.repeats
    ok = math.isfinite(args.step) and args.step > 0 and math.isfinite(cfg["duration"])
    n = round(cfg["duration"] / args.step) if ok else 0
    if not (args.step > 0 and n >= 2 and abs(n * args.step - cfg["duration"]) <= 1e-9 * cfg["duration"]):
        print(f"error: --duration {cfg['duration']:g} s must be at least two whole --step {args.step:g} s steps",
              file=sys.stderr)
        return 2
    if cfg["repeats"] < 1:
        print(f"error: --repeats must be at least 1, got {cfg['repeats']}", file=sys.stderr)
        return 2
    for path, what in ((args.fmu, "FMU"), (args.c_loop, "C loop program")):
        if not os.path.isfile(path):
            print(f"error: the {what} {path} is missing; run 'make bench' (it builds both)", file=sys.stderr)
            return 2
    if not os.access(args.c_loop, os.X_OK):
        print(f"error: the C loop program {args.c_loop} is not executable; run 'make bench' (it builds it)",
              file=sys.stderr)
        return 2
    check_out_dir(args.out)  # before two minutes of timing, not after

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    import fmpy

    data = {}
    try:
        lengths, q0, start = start_values(args.fmu)
        data["loops"] = measure_loops(args.fmu, args.c_loop, args.step, cfg["duration"], cfg["repeats"], log)
    except (CosimError, RuntimeError) as exc:  # a broken FMU or C loop: one line, no traceback
        print(f"error: {exc}", file=sys.stderr)
        return 2
    log("bench: where the step time goes")
    default = data["loops"]["default_controller"]
    leg = leg_fmu.leg_from_fmu(args.fmu)
    controllers = {"open": InverseJacobianController(leg)}
    if default != InverseJacobianController.name:
        controllers = {default: master.make_controller(None, leg, args.step), **controllers}
    data["call_costs_us"] = anatomy.call_costs(args.fmu, args.step, cfg["calls"], start, leg, controllers)
    data["profile"] = anatomy.profile_master(args.fmu, args.step, cfg["duration"])
    if default != InverseJacobianController.name:
        data["profile_open"] = anatomy.profile_master(args.fmu, args.step, cfg["duration"],
                                                      InverseJacobianController(leg))
    log(f"bench: memory of a {cfg['memory_duration']:g} s run")
    data["memory"] = measure_memory(args.fmu, args.step, cfg["memory_duration"])
    log("bench: the 3D viewer page of the 3-cycle tripod walk")
    data["viewer"] = viewer_bench.measure_viewer(args.fmu, cfg["command_repeats"], log)
    log("bench: the tripod walk's real-time factor, kinematic and dynamic body")
    data["realtime"] = robot_bench.measure_realtime(args.fmu, cfg["walk_repeats"], cfg["walk_cycles"], log)
    if args.no_commands:
        data["commands"] = {n: {"samples_s": [], "skipped": "--no-commands"} for n in commands.COMMANDS}
    else:
        data["commands"] = commands.time_commands(cfg["command_repeats"], log=log)

    L = data["loops"]
    med = {k: L[k]["median"] for k in ("master", "master_open", "fmpy", "c_limit")}
    cmd_med = {n: stats(e["samples_s"])["median"] for n, e in data["commands"].items()}
    head = {
        "master_us_per_step": med["master"],
        "master_open_us_per_step": med["master_open"],
        "fmpy_us_per_step": med["fmpy"],
        "c_limit_us_per_step": med["c_limit"],
        "ratio_master_fmpy": med["master"] / med["fmpy"],
        "ratio_master_open_fmpy": med["master_open"] / med["fmpy"],
        "ratio_master_c": med["master"] / med["c_limit"],
        "master_compiled_us_per_step": L["master_compiled"]["median"],
        "ecos_us_per_step": L["ecos"]["median"],
        "ratio_compiled_c": L["master_compiled"]["median"] / med["c_limit"],
        "ratio_compiled_ecos": (L["master_compiled"]["median"] / L["ecos"]["median"]) if L["ecos"]["median"] else None,
        "ratio_python_compiled": med["master"] / L["master_compiled"]["median"],
        "six_legs_compiled_us_per_step": L["six_legs_compiled"]["median"],
        "six_legs_us_per_step": L["six_legs"]["median"],
        "ratio_six_legs_one_leg": L["six_legs"]["median"] / med["master"],
        "ratio_master_open_c": med["master_open"] / med["c_limit"],
        "make_fmu_s": cmd_med.get("fmu"),
        "make_simulate_s": cmd_med.get("simulate"),
        "make_report_s": cmd_med.get("report"),
        "peak_rss_mib": data["memory"].get("peak_rss_mib"),
        "walk_page_mb": data["viewer"].get("page_mb"),
        "walk_page_first_frame_s": stats(data["viewer"].get("first_frame_s", []))["median"],
        "walk_kinematic_realtime": stats(data["realtime"]["kinematic"]["realtime"])["median"],
        "walk_dynamic_realtime": stats(data["realtime"]["dynamic"]["realtime"])["median"],
        "master_setup_s": _setup_s(L["master_total_s"], L["master"], L["n_steps"]),
        "fmpy_setup_s": _setup_s(L["fmpy_total_s"], L["fmpy"], L["n_steps"]),
    }
    data = {**head, **data}
    data["config"] = {
        "fmu": os.path.relpath(args.fmu, ROOT) if os.path.abspath(args.fmu).startswith(ROOT) else args.fmu,
        "fmu_sha256": file_sha256(args.fmu),
        "step_s": args.step,
        "duration_s": cfg["duration"],
        "repeats": cfg["repeats"],
        "command_repeats": cfg["command_repeats"],
        "memory_duration_s": cfg["memory_duration"],
        "quick": bool(args.quick),
        "scenario": "step_cycle: 40 mm stance stroke at 20 mm/s, 20 mm swing lift in 1 s, repeated",
        "units": "us per communication step for *_us_per_step; s for make_*_s and *_first_frame_s; MiB for "
                 "peak_rss_mib; MB (1e6 bytes) for walk_page_mb; simulated s per wall s for *_realtime",
        "python": platform.python_version(),
        "numpy": np.__version__,
        "fmpy": fmpy.__version__,
        "cpu": _cpu_name(),
        "cores": os.cpu_count(),
        "load_average": list(os.getloadavg()),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    text = report_text(data)
    with atomic_outputs(args.out) as target:
        with open(target("bench.json"), "w") as f:
            json.dump(data, f, indent=2)
            f.write("\n")
        with open(target("bench.txt"), "w") as f:
            f.write(text + "\n")
    print(text)
    print(f"\nwrote {os.path.join(args.out, 'bench.json')} and bench.txt")
    return 0


def _setup_s(total, loop, n):
    """Median whole-call time minus the stepping loop's: loading, initialising, checking, saving (s)."""
    pairs = [t - 1e-6 * us * n for t, us in zip(total["samples"], loop["samples"])]
    return statistics.median(pairs) if pairs else None


def _cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


if __name__ == "__main__":
    sys.exit(main())
