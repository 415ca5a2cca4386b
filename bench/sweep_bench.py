"""Sweep throughput: points per second with 1 and 2 local worker processes on the same sweep.

    python bench/sweep_bench.py [--fmu fmus/HexapodLeg.fmu] [--points 100] [--quick] [--json FILE]

The sweep is a grid of link lengths L2 x L3 on the step scenario (the shape
of ``make sweep``). Each cluster is started and warmed up (every worker has
imported the workbench and run one point) before the clock starts; the time
counted is from the first submission to the last row written to disk, as in
``python -m cosim sweep``. Goal (issue 13): 2 workers >= 1.8 x 1 worker. The
machine has 2 cores and the client (scheduler, table writer) shares them:
this prints, it never fails on a figure.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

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
        names = {dest: (sweep.file_sha256[path], os.path.basename(path)) for dest, path in p.files.items()}
        data = [open(path, "rb").read() for path in p.files.values()]
        warm = [client.submit(run_point, sweep.command, p.spec, p.start_values, names, *data, pure=False,
                              workers=[w]) for w in client.scheduler_info()["workers"]]
        client.gather(warm)
        with tempfile.TemporaryDirectory() as tmp:
            files = {path: open(path, "rb").read() for path in sweep.file_sha256}
            store = SweepStore(os.path.join(tmp, "run"), sweep)
            t0, c0 = time.perf_counter(), time.process_time()
            cli._run_points(client, sweep, sweep.points, files, store, total=len(sweep.points), quiet=True)
            seconds = time.perf_counter() - t0
            client_cpu = time.process_time() - c0
            store.close({})
            failed = sum(r["status"] != "ok" for r in read_table(os.path.join(tmp, "run")).to_pylist())
    finally:
        cli._shutdown(client, cluster)
    n = len(sweep.points)
    return {"workers": workers, "points": n, "failed": failed, "seconds": seconds,
            "client_cpu_s": client_cpu, "points_per_s": n / seconds}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", default=os.path.join(ROOT, "fmus", "HexapodLeg.fmu"))
    ap.add_argument("--points", type=int, default=100, help="points in the sweep (a square grid; default 100)")
    ap.add_argument("--quick", action="store_true", help="9 points (tests)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)
    try:
        sweep = bench_sweep(args.fmu, 9 if args.quick else args.points)
        runs = [throughput(sweep, w) for w in (1, 2)]
    except CosimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    ratio = runs[1]["points_per_s"] / runs[0]["points_per_s"]
    print(f"sweep throughput ({runs[0]['points']} points, step scenario, L2 x L3 grid):")
    for r in runs:
        failed = f", {r['failed']} points failed" if r["failed"] else ""
        print(f"  {r['workers']} worker{'s' if r['workers'] > 1 else ' '}: {r['points_per_s']:7.2f} points/s "
              f"({r['seconds']:.2f} s; client and scheduler CPU {r['client_cpu_s']:.2f} s{failed})")
    print(f"  2 workers / 1 worker = {ratio:.2f} (goal >= 1.8; load average {os.getloadavg()[0]:.1f} "
          f"on {os.cpu_count()} cores)")
    if args.json:
        with open(args.json + ".partial", "w") as f:
            json.dump({"sweep_points_per_s_1": runs[0]["points_per_s"],
                       "sweep_points_per_s_2": runs[1]["points_per_s"],
                       "sweep_ratio_2_1": ratio, "runs": runs}, f, indent=2)
        os.replace(args.json + ".partial", args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
