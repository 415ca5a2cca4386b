"""Sweep and optimisation throughput: points (trials) per second with 1 and 2 local worker processes.

    python bench/sweep_bench.py [--fmu fmus/HexapodLeg.fmu] [--points 100] [--trials 32] [--quick] [--json FILE]

The sweep is a grid of link lengths L2 x L3 on the step scenario (the shape
of ``make sweep``). Each cluster is started and warmed up (every worker has
imported the workbench and run one point) before the clock starts; the time
counted is from the first submission to the last row written to disk, as in
``python -m cosim sweep``. Goal (issue 13): 2 workers >= 1.8 x 1 worker. The
machine has 2 cores and the client (scheduler, table writer) shares them:
this prints, it never fails on a figure. Beside it, the same points in 1 and
2 plain processes (no Dask, no table): how much two processes of this work
gain on this machine at all, the ceiling of the sweep's ratio. The four run
back to back in each repeat, and the ratios are the medians of the
repeats' own quotients (see :func:`repeated_runs`).

Before the clusters, in this process: a sweep point's time in the worker
(:func:`cosim.sweep.worker.run_point`: the run, its results and summary)
over the time of its co-simulation loop (:func:`cosim.engine.master.run_loop`),
for ``simulate`` (the step scenario) and ``walk`` (tripod), both on the
compiled engine (goal, issue 23: at most 1.5 for both), and a payload
search's time over the sum of its walks' loop times.

After the sweep: an optimisation (``sweeps/optimise/payload_lengths.toml``,
``--trials`` trials in batches of 8) on warmed-up clusters of 1 and 2
workers, back to back; trials per second as ``python -m cosim optimise``
runs them, sampler and batch barriers included. Goal (issue 33): 2 workers
>= 1.8 x 1 worker.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import statistics
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

from cosim import tables  # noqa: E402
from cosim.errors import CosimError  # noqa: E402


def bench_sweep(fmu, points):
    """A :class:`cosim.sweep.spec.Sweep` of about ``points`` points (a square grid of L2 x L3)."""
    import numpy as np

    from cosim.sweep import spec

    side = max(1, round(math.sqrt(points)))
    values = [float(v) for v in np.round(np.linspace(0.07, 0.13, side), 6)]
    data = {"command": "simulate",
            "options": {"fmu": fmu, "scenario": "step", "lengths": [0.05, 0.10, 0.10]},
            "grid": {"L2": values, "L3": values},
            "metrics": {"keep": ["max_error_m", "max_abs_qdot_rad_s", "min_abs_det_Jv_m3"]}}
    return spec.from_dict(data, "<bench>")


#: Goal of a sweep point's time over its loop's time (issue 23), for simulate and walk.
POINT_GOAL = 1.5


@contextlib.contextmanager
def loop_clock():
    """Time every :func:`cosim.engine.master.run_loop` call inside the block; yields a list of seconds."""
    from cosim.engine import master

    inner, times = master.run_loop, []

    def timed(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            times.append(time.perf_counter() - t0)

    master.run_loop = timed  # simulate and walk both call it through the module
    try:
        yield times
    finally:
        master.run_loop = inner


def point_over_loop(command, make_spec, points):
    """A sweep point's time in the worker over its loop's time, for ``points`` points of ``command``.

    Each point's quotient is of its own times (the loop and the work around it run within a second of each
    other, so the machine's drift cancels); the figure is their median.

    Parameters
    ----------
    command : str
        A key of :data:`cosim.sweep.kinds.KINDS`.
    make_spec : callable (i) -> Spec
        The i-th point's spec (i = 0 is also the warm-up).
    points : int

    Returns
    -------
    dict
        ``command``, ``points``, ``point_s`` and ``loop_s`` (sums over the points, s), ``loops`` (loop
        calls), ``ratios`` (each point's time over its loops' time) and ``ratio`` (their median).
    """
    from cosim.sweep.worker import run_point

    def run(i):
        row = run_point(command, make_spec(i), {}, {})
        if row["status"] != "ok":
            raise CosimError(f"{command} point {i} failed: {row['error']}")
        return row["wall_s"]

    run(0)  # warm-up: imports, the FMU loaded into this process's pool, the compiled library
    point_s, loop_s, ratios, loops = [], [], [], 0
    for i in range(points):
        with loop_clock() as times:
            point_s.append(run(i))
        loop_s.append(sum(times))
        ratios.append(point_s[-1] / loop_s[-1])
        loops += len(times)
    return {"command": command, "points": points, "point_s": sum(point_s), "loop_s": sum(loop_s), "loops": loops,
            "ratios": ratios, "ratio": statistics.median(ratios)}


def point_figures(fmu, dynamic_fmu, quick):
    """:func:`point_over_loop` for simulate and walk, and the payload search's, as ``make bench`` prints them."""
    from cosim.jobs import specs

    n = 4 if quick else 20

    def simulate(i):
        return specs.SimulateSpec(fmu=fmu, scenario="step", lengths=(0.05, 0.08 + 0.002 * (i % 10), 0.10),
                                  engine="compiled")

    def walk(i):
        return specs.WalkSpec(fmu=fmu, gait="tripod", cycles=1.0 if quick else 3.0,
                              lengths=(0.05, 0.095 + 0.001 * (i % 10), 0.10), engine="compiled")

    def payload(i):
        return specs.PayloadSpec(fmu=dynamic_fmu, gait="tripod", tolerance_kg=0.2 if quick else 0.01,
                                 lengths=(0.05, 0.10 + 0.001 * i, 0.10), engine="compiled")

    return [point_over_loop("simulate", simulate, n), point_over_loop("walk", walk, max(2, n // 2)),
            point_over_loop("payload", payload, 1)]


def throughput(sweep, workers):
    """Points per second of ``sweep`` on a warmed-up local cluster of ``workers`` processes.

    Returns
    -------
    dict
        ``workers``, ``points``, ``seconds`` (wall, s), ``points_per_s``.
    """
    from cosim.sweep import cli
    from cosim.sweep.store import SweepStore, read_table
    from cosim.sweep.worker import run_point

    client, cluster = cli.connect(None, workers, 60.0)
    try:
        # Warm-up: one point on every worker (imports, the FMU unpacked and loaded once).
        p = sweep.points[0]
        names, data = point_files(sweep)
        warm = [client.submit(run_point, sweep.command, p.spec, p.start_values, names, *data, pure=False,
                              workers=[w]) for w in client.scheduler_info()["workers"]]
        client.gather(warm)
        with tempfile.TemporaryDirectory() as tmp:
            files = {path: open(path, "rb").read() for path in sweep.file_sha256}
            store = SweepStore(os.path.join(tmp, "run"), sweep)
            t0, c0 = time.perf_counter(), time.process_time()
            cli.run_on_cluster(client, sweep, sweep.points, files, store, total=len(sweep.points), quiet=True)
            seconds = time.perf_counter() - t0
            client_cpu = time.process_time() - c0
            store.close({})
            failed = sum(r["status"] != "ok" for r in read_table(os.path.join(tmp, "run")).to_pylist())
    finally:
        cli._shutdown(client, cluster)
    n = len(sweep.points)
    return {"workers": workers, "points": n, "failed": failed, "seconds": seconds,
            "client_cpu_s": client_cpu, "points_per_s": n / seconds}


#: The optimisation of the bench: the shipped file's (the tripod payload over L2 and L3), smaller.
OPTIMISATION = os.path.join(ROOT, "sweeps", "optimise", "payload_lengths.toml")


def bench_optimisation(fmu, budget, batch):
    """The :class:`cosim.optimise.spec.Optimisation` of :data:`OPTIMISATION` with ``budget`` trials in batches
    of ``batch``, on the dynamic leg ``fmu``.
    """
    import tomllib

    from cosim.optimise import spec

    with open(OPTIMISATION, "rb") as f:
        data = tomllib.load(f)
    data.update(budget=budget, batch=batch)
    data["options"]["fmu"] = fmu
    return spec.from_dict(data, OPTIMISATION)


def optimise_throughput(opt, workers):
    """Trials per second of the optimisation ``opt`` on a warmed-up local cluster of ``workers`` processes.

    As ``python -m cosim optimise`` runs it (:func:`cosim.optimise.cli.run_trials`: the sampler asked a batch
    at a time, the batch's trials on the cluster, each trial's row written as its batch ends); every worker
    has run the file's first design once before the clock starts.

    Returns
    -------
    dict
        ``workers``, ``trials``, ``failed``, ``seconds`` (wall, s), ``trials_per_s``.
    """
    from cosim.optimise import cli as optimise_cli
    from cosim.optimise.store import TrialStore
    from cosim.sweep import cli
    from cosim.sweep.worker import run_point

    client, cluster = cli.connect(None, workers, 60.0)
    try:
        p = opt.point(0, {v.name: v.low for v in opt.variables})
        warm = [client.submit(run_point, opt.command, p.spec, p.start_values, {}, pure=False, workers=[w])
                for w in client.scheduler_info()["workers"]]
        client.gather(warm)
        with tempfile.TemporaryDirectory() as tmp:
            store = TrialStore(os.path.join(tmp, "run"), opt, False, False)
            t0 = time.perf_counter()
            optimise_cli.run_trials(client, opt, store, quiet=True)
            seconds = time.perf_counter() - t0
            store.close()
            failed = sum(r["status"] == "error" for r in store.rows.values())
    finally:
        cli._shutdown(client, cluster)
    return {"workers": workers, "trials": len(store.rows), "failed": failed, "seconds": seconds,
            "trials_per_s": len(store.rows) / seconds}


def point_files(sweep):
    """What a worker gets of the sweep's input files: (names as :func:`cosim.sweep.worker.run_point` takes them,
    their bytes), for the first point's files (every point of this bench has the same)."""
    p = sweep.points[0]
    names = {dest: (sweep.file_sha256[path], os.path.basename(path)) for dest, path in p.files.items()}
    return names, [open(path, "rb").read() for path in p.files.values()]


def _warm(command, point, names, data):
    from cosim.sweep.worker import run_point

    run_point(command, point[0], point[1], names, *data)


def _run_share(command, points, names, data):
    from cosim.sweep.worker import run_points

    return run_points(command, points, names, *data)


def process_ceiling(sweep, processes):
    """Points per second of ``sweep`` in ``processes`` plain processes, each running its share in one call.

    No scheduler, no client, no table: what the machine gives two processes of this work, the ceiling of the
    Dask sweep's 2 / 1 ratio. Each process is warmed up (imports, one point) before the clock starts.

    Returns
    -------
    dict
        ``processes``, ``points``, ``seconds`` (wall, s), ``points_per_s``.
    """
    import multiprocessing

    names, data = point_files(sweep)
    pairs = [(q.spec, q.start_values) for q in sweep.points]
    shares = [pairs[k::processes] for k in range(processes)]
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(processes, initializer=_warm, initargs=(sweep.command, pairs[0], names, data)) as pool:
        pool.starmap(_warm, [(sweep.command, pairs[0], names, data)] * processes)  # every process up
        t0 = time.perf_counter()
        rows = [r for share in pool.starmap(_run_share, [(sweep.command, s, names, data) for s in shares])
                for r in share]
        seconds = time.perf_counter() - t0
    return {"processes": processes, "points": len(rows), "failed": sum(r["status"] != "ok" for r in rows),
            "seconds": seconds, "points_per_s": len(rows) / seconds}


def median_run(runs):
    """The run of median points per second among ``runs`` (one configuration), with every repeat's figure."""
    ranked = sorted(runs, key=lambda r: r["points_per_s"])
    return {**ranked[(len(ranked) - 1) // 2], "repeats_points_per_s": [r["points_per_s"] for r in runs]}


#: The four configurations of a repeat: (JSON key, what runs it, its process count).
CONFIGURATIONS = (("dask_1", throughput, 1), ("dask_2", throughput, 2),
                  ("plain_1", process_ceiling, 1), ("plain_2", process_ceiling, 2))
#: The optimisation's two configurations of a repeat, run after the sweep's.
OPTIMISE_CONFIGURATIONS = (("optimise_1", 1), ("optimise_2", 2))


def repeated_optimisations(opt, repeats):
    """:func:`optimise_throughput` on 1 and 2 workers, back to back, ``repeats`` times (every other repeat the
    other way round); per repeat both runs and ``ratio`` (trials per second, 2 over 1).
    """
    out = []
    for k in range(repeats):
        order = OPTIMISE_CONFIGURATIONS if k % 2 == 0 else OPTIMISE_CONFIGURATIONS[::-1]
        rep = {key: optimise_throughput(opt, n) for key, n in order}
        rep["ratio"] = rep["optimise_2"]["trials_per_s"] / rep["optimise_1"]["trials_per_s"]
        out.append(rep)
    return out


def repeated_runs(sweep, repeats):
    """Every configuration of :data:`CONFIGURATIONS` once per repeat, back to back, ``repeats`` times.

    The machine's speed drifts (by up to 2x within a minute here: other guests on its host), so each
    repeat's quotients (2 workers over 1, 2 plain processes over 1) are taken between runs a few seconds
    apart, and the figures are the medians of those quotients; every other repeat runs the four in reverse
    order, so a steady drift does not favour one side.

    Returns
    -------
    list of dict
        Per repeat: each configuration's run (see :func:`throughput`, :func:`process_ceiling`) under its key,
        ``sweep_ratio`` and ``plain_ratio`` (points per second, 2 over 1) and ``share_of_ceiling``
        (sweep_ratio / plain_ratio).
    """
    out = []
    for k in range(repeats):
        order = CONFIGURATIONS if k % 2 == 0 else CONFIGURATIONS[::-1]
        rep = {key: run(sweep, n) for key, run, n in order}
        rep["sweep_ratio"] = rep["dask_2"]["points_per_s"] / rep["dask_1"]["points_per_s"]
        rep["plain_ratio"] = rep["plain_2"]["points_per_s"] / rep["plain_1"]["points_per_s"]
        rep["share_of_ceiling"] = rep["sweep_ratio"] / rep["plain_ratio"]
        out.append(rep)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", default=os.path.join(ROOT, tables.fmu("HexapodLeg").path))
    ap.add_argument("--dynamic-fmu", default=os.path.join(ROOT, tables.fmu("HexapodLegDynamic").path),
                    help="the dynamic leg, for the payload search's figure")
    ap.add_argument("--points", type=int, default=400, help="points in the sweep (a square grid; default 400)")
    ap.add_argument("--repeats", type=int, default=5, help="repeats of the four throughput runs (1 and 2 "
                    "workers, 1 and 2 plain processes), back to back (default 5; the medians count)")
    ap.add_argument("--trials", type=int, default=32, help="trials of the optimisation timed on 1 and 2 workers "
                    "(the tripod payload over L2 and L3, batches of 8; default 32)")
    ap.add_argument("--quick", action="store_true", help="9 points, 4 trials, one repeat (tests)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)
    try:
        per_point = point_figures(args.fmu, args.dynamic_fmu, args.quick)
        sweep = bench_sweep(args.fmu, 9 if args.quick else args.points)
        reps = repeated_runs(sweep, 1 if args.quick else args.repeats)
        opt = bench_optimisation(args.dynamic_fmu, 4 if args.quick else args.trials, 4 if args.quick else 8)
        opt_reps = repeated_optimisations(opt, 1 if args.quick else max(1, args.repeats // 2))
    except CosimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    runs = [median_run([r[f"dask_{n}"] for r in reps]) for n in (1, 2)]
    plain = [median_run([r[f"plain_{n}"] for r in reps]) for n in (1, 2)]
    ratios = [r["sweep_ratio"] for r in reps]
    ceilings = [r["plain_ratio"] for r in reps]
    shares = [r["share_of_ceiling"] for r in reps]
    ratio, ceiling, share = statistics.median(ratios), statistics.median(ceilings), statistics.median(shares)

    def spread(values, fmt="{:.2f}"):
        return ", ".join(fmt.format(v) for v in values)

    print(f"a sweep point's time in the worker over its loop's time (compiled engine; goal <= {POINT_GOAL:g} "
          "for simulate and walk; the median of the points' own quotients, their range in brackets):")
    what = {"simulate": "simulate, step scenario", "walk": "walk, tripod", "payload": "payload search, tripod"}
    for p in per_point:
        print(f"  {what[p['command']]:24s} {1e3 * p['point_s'] / p['points']:9.1f} ms per point, its "
              f"{p['loops'] // p['points']} loop{'s' if p['loops'] > p['points'] else ''} "
              f"{1e3 * p['loop_s'] / p['points']:9.1f} ms: ratio {p['ratio']:.2f} "
              f"({min(p['ratios']):.2f}-{max(p['ratios']):.2f})")
    print(f"sweep throughput ({runs[0]['points']} points, step scenario, L2 x L3 grid; medians of {len(reps)} "
          "repeats, each running the four configurations below back to back):")
    for r in runs:
        failed = f", {r['failed']} points failed" if r["failed"] else ""
        print(f"  {r['workers']} worker{'s' if r['workers'] > 1 else ' '}: {r['points_per_s']:7.2f} points/s "
              f"({r['seconds']:.2f} s; client and scheduler CPU {r['client_cpu_s']:.2f} s{failed})")
    print(f"  2 workers / 1 worker = {ratio:.2f} (goal >= 1.8; the median of the repeats' {spread(ratios)}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    print("the same points in plain processes (no Dask: each process runs its share in one call), the "
          "machine's ceiling for the ratio above:")
    for r in plain:
        print(f"  {r['processes']} process{'es' if r['processes'] > 1 else '  '}: {r['points_per_s']:7.2f} "
              f"points/s ({r['seconds']:.2f} s)")
    print(f"  2 processes / 1 process = {ceiling:.2f}, the median of the repeats' {spread(ceilings)}; "
          f"in the same repeats the Dask sweep reached {share:.0%} of it ({spread(shares, '{:.0%}')})")
    opt_runs = [median_run([{**r[f"optimise_{n}"], "points_per_s": r[f"optimise_{n}"]["trials_per_s"]}
                            for r in opt_reps]) for n in (1, 2)]
    opt_ratio = statistics.median(r["ratio"] for r in opt_reps)
    print(f"optimisation throughput ({opt.budget} trials of {os.path.relpath(OPTIMISATION, ROOT)}, batches of "
          f"{opt.batch}; medians of {len(opt_reps)} repeats, 1 and 2 workers back to back):")
    for r in opt_runs:
        failed = f", {r['failed']} trials failed" if r["failed"] else ""
        print(f"  {r['workers']} worker{'s' if r['workers'] > 1 else ' '}: {r['trials_per_s']:7.2f} trials/s "
              f"({r['seconds']:.2f} s{failed})")
    print(f"  2 workers / 1 worker = {opt_ratio:.2f} (goal >= 1.8, issue 33; the median of the repeats' "
          f"{spread([r['ratio'] for r in opt_reps])})")
    if args.json:
        with open(args.json + ".partial", "w") as f:
            json.dump({"sweep_points_per_s_1": runs[0]["points_per_s"],
                       "sweep_points_per_s_2": runs[1]["points_per_s"],
                       "sweep_ratio_2_1": ratio, "runs": runs, "plain_ratio_2_1": ceiling, "plain_runs": plain,
                       "share_of_ceiling": share, "repeats": reps,
                       **{f"{p['command']}_point_over_loop": p["ratio"] for p in per_point},
                       "point_over_loop_goal": POINT_GOAL, "points": per_point,
                       "optimise_trials_per_s_1": opt_runs[0]["trials_per_s"],
                       "optimise_trials_per_s_2": opt_runs[1]["trials_per_s"], "optimise_ratio_2_1": opt_ratio,
                       "optimise_repeats": opt_reps}, f, indent=2)
        os.replace(args.json + ".partial", args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
