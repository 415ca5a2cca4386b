"""``python -m cosim sweep SWEEP.toml --out DIR [--workers N] [--scheduler ADDRESS] [--resume]``.

Runs every point of a sweep file on Dask's distributed scheduler: a local
cluster of worker processes by default, or an existing cluster with
``--scheduler``. The points go out in tasks of several points each, the
largest first and single points at the end (:func:`batch_size`); rows reach
the disk as tasks finish (see :mod:`cosim.sweep.store`); figures and the
best designs follow at the end.
"""

from __future__ import annotations

import datetime
import math
import os
import sys
import time

from cosim.errors import CosimError
from cosim.fmi.fmu import first_line

DEFAULT_OUT = "reports/sweep"
#: Times a point is submitted again after its input files were lost with the workers holding them.
MAX_RESUBMIT = 3
#: Most points in one task: about 0.3 s of the cheapest points (the step scenario, 8-10 ms each), over
#: which a task's own cost (about 6 ms of the client's and scheduler's CPU, 5 ms of its worker waiting for
#: it) is a few per cent.
MAX_BATCH = 32
#: A task takes at most 1 / (GUIDED_SHARE x workers) of the points not yet given to a task.
GUIDED_SHARE = 2


def add_parser(subparsers):
    """Add the ``sweep`` command to the ``python -m cosim`` subparsers; returns its parser."""
    s = subparsers.add_parser(
        "sweep", help="run a design sweep (many co-simulations) on a Dask cluster",
        description="Run every point of a sweep file (grid and/or Latin hypercube over options and FMU "
                    "parameters) on Dask's distributed scheduler; write sweep.parquet, sweep.csv, "
                    "sweep.json, best.csv and figures to --out as points finish.")
    s.add_argument("sweep_file", metavar="SWEEP.toml", help="the sweep file (see sweeps/ for examples)")
    s.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    add_cluster_options(s)
    s.add_argument("--resume", action="store_true",
                   help="keep the rows already in --out and run only the points missing")
    s.add_argument("--no-plot", action="store_true", help="write the tables only")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(run=run)
    return s


def add_cluster_options(parser):
    """The options that choose the cluster (a sweep's, an optimisation's): --workers, --scheduler, TLS, the timeout."""
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes of the local cluster (default: one per core)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="tcp://HOST:PORT (or tls://HOST:PORT) of a running 'dask scheduler' to submit to "
                             "instead of a local cluster")
    parser.add_argument("--connect-timeout", type=float, default=10.0, metavar="S",
                        help="seconds to wait for the scheduler and its first worker (default 10)")
    for name, what in (("ca", "the certificate authority's certificate (PEM)"),
                       ("cert", "this client's certificate (PEM), signed by that authority"),
                       ("key", "this client's private key (PEM)")):
        parser.add_argument(f"--tls-{name}", metavar="FILE",
                            help=f"with --scheduler tls://...: {what} (docs/sweeps.md, a cluster over TLS)")


def cluster_of(args):
    """(scheduler address or None, local workers or None, timeout s, distributed Security or None) of the options
    of :func:`add_cluster_options`, checked; CosimError naming the option otherwise.
    """
    if args.workers is not None and args.workers < 1:
        raise CosimError(f"--workers must be at least 1, got {args.workers}")
    if args.workers is not None and args.scheduler:
        raise CosimError("--workers sizes the local cluster; with --scheduler the cluster's own workers run "
                         "the sweep: drop one of them")
    if not (math.isfinite(args.connect_timeout) and args.connect_timeout > 0):
        raise CosimError(f"--connect-timeout must be a positive number of seconds, got {args.connect_timeout:g}")
    tls = {name: getattr(args, f"tls_{name}") for name in ("ca", "cert", "key")}
    given = [name for name, path in tls.items() if path]
    if given and not (args.scheduler or "").startswith("tls://"):
        raise CosimError(f"--tls-{given[0]} is for a scheduler over TLS: pass --scheduler tls://HOST:PORT")
    security = None
    if given:
        missing = [name for name, path in tls.items() if not path]
        if missing:
            names = " and ".join(f"--tls-{m}" for m in missing)
            raise CosimError(f"a TLS client needs --tls-ca, --tls-cert and --tls-key; {names} "
                             f"{'is' if len(missing) == 1 else 'are'} missing")
        for name, path in tls.items():
            if not os.path.isfile(path):
                raise CosimError(f"--tls-{name} file not found: {path}")
        from distributed.security import Security

        security = Security(tls_ca_file=tls["ca"], tls_client_cert=tls["cert"], tls_client_key=tls["key"],
                            require_encryption=True)
    return args.scheduler, args.workers, args.connect_timeout, security


def run(args):
    """The ``sweep`` command: returns its exit status (0, 130 on Ctrl-C); CosimError on bad input."""
    from cosim.engine.results import check_out_dir
    from cosim.sweep import spec
    from cosim.sweep.store import CSV_NAME, SweepStore

    scheduler, workers, timeout, security = cluster_of(args)
    sweep = spec.load(args.sweep_file)
    check_out_dir(args.out)
    store = SweepStore(args.out, sweep, resume=args.resume)
    todo = [p for p in sweep.points if p.key not in store.done]
    if not args.resume and os.path.isfile(os.path.join(args.out, CSV_NAME)):
        print(f"note: replacing the sweep in {args.out} (--resume would complete it instead)", file=sys.stderr)

    files = {path: _read(path) for path in sweep.file_sha256}
    started = time.time()
    client, cluster = (None, None)
    interrupted = failed = False
    n_workers = n_threads = 0
    try:
        if todo:
            client, cluster = connect(scheduler, workers, timeout, security)
            workers = client.scheduler_info()["workers"]
            n_workers, n_threads = len(workers), sum(int(w.get("nthreads", 1)) for w in workers.values())
            run_on_cluster(client, sweep, todo, files, store, total=len(sweep.points), quiet=args.quiet)
    except KeyboardInterrupt:
        interrupted = True
    except BaseException:
        failed = True
        raise
    finally:
        try:
            meta = _meta(sweep, store, args, started, n_workers, complete=not (interrupted or failed))
            # After an error (an unreachable scheduler, a metric the runs lack) the rows held back
            # are dropped: the sweep did not run as asked, and nothing new should look as if it had.
            written = store.close(meta, keep_pending=not failed)
        finally:
            _shutdown(client, cluster)
    if interrupted:
        print(f"error: interrupted; {store.new_rows + len(store.done)} of {len(sweep.points)} points are kept "
              f"in {args.out}: run the same command with --resume to finish", file=sys.stderr)
        return 130

    rows = _all_rows(args.out)
    seconds = time.time() - started
    counts = status_counts(rows)
    print(f"sweep {sweep.path}: {len(rows)} points ({counts_text(counts)}); "
          f"{len(todo)} run in {seconds:.1f} s on {n_workers} worker{'s' if n_workers != 1 else ''}"
          + (f" ({n_threads} threads)" if n_threads != n_workers else "")
          + (f" ({len(todo) / seconds:.2f} points/s)" if todo and seconds > 0 else ""))
    for status in ("infeasible", "error"):
        first = next((r for r in rows if r["status"] == status), None)
        if first is not None:
            print(f"  first {'failure' if status == 'error' else 'infeasible design'} (point {first['point']}): "
                  f"{first['error']}")
    written += _best_and_figures(rows, sweep, store.metrics or [], args.out, plot=not args.no_plot)
    for path in written:
        print(f"  wrote {path}")
    if counts["error"]:
        # Not an answer: the best designs above are of the points that completed, and may not be the sweep's.
        print(f"error: {counts['error']} of {len(rows)} points failed by an error (not an infeasible design), so "
              f"the sweep's answer is incomplete; their rows have status 'error' in {os.path.join(args.out, CSV_NAME)}"
              f" (first: point {next(r['point'] for r in rows if r['status'] == 'error')})", file=sys.stderr)
        return 1
    return 0


def _statuses():
    from cosim.sweep.worker import STATUSES

    return STATUSES


def status_counts(rows):
    """Rows per status, every one of :data:`cosim.sweep.worker.STATUSES` (0 if none): dict of str to int."""
    counts = dict.fromkeys(_statuses(), 0)
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    return counts


def counts_text(counts):
    """``"22 ok, 3 infeasible, 0 error"``: the counts of :func:`status_counts` under the statuses the table has."""
    return ", ".join(f"{counts[status]} {status}" for status in _statuses())


def connect(scheduler, workers, timeout, security=None):
    """A Dask client on ``scheduler`` (an address) or on a new local cluster of ``workers`` processes.

    ``security``: the client's certificates for a scheduler over TLS (:func:`cluster_of`).

    Returns
    -------
    (distributed.Client, distributed.LocalCluster or None)

    Raises
    ------
    CosimError
        If the scheduler cannot be reached, or no worker joins, within ``timeout`` s.
    """
    import logging

    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout=timeout, security=security)
        except Exception as exc:  # OSError, TimeoutError, ValueError for a malformed address, TLS refused
            tls = scheduler.startswith("tls://")
            hint = ("a scheduler over TLS lets in only clients with its authority's certificates: pass --tls-ca, "
                    "--tls-cert and --tls-key (docs/sweeps.md)" if tls
                    else "start one with 'dask scheduler' (see README), drop --scheduler for a local cluster, or, "
                         "for a scheduler over TLS, give its tls:// address and certificates")
            # Without certificates Dask's own complaint is about its internals (an ssl_context argument).
            why = "" if tls and security is None else f" ({first_line(exc)})"
            raise CosimError(f"cannot reach the Dask scheduler at {scheduler} within {timeout:g} s{why}; "
                             f"{hint}") from None
        try:
            client.wait_for_workers(1, timeout=timeout)
        except Exception:
            client.close()
            raise CosimError(f"the Dask scheduler at {scheduler} has no workers after {timeout:g} s; start some "
                             f"with 'dask worker {scheduler}'") from None
        return client, None
    n = workers or os.cpu_count() or 1
    # Ctrl-C in a terminal reaches the whole process group. The worker processes are
    # started with SIGINT ignored (they inherit it), so only this process handles it:
    # it keeps the finished rows and closes the cluster, with one line, not a traceback per worker.
    import signal
    import threading

    import dask

    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main_thread else None
    try:
        # One thread per process: the co-simulation loop holds the GIL, so processes are what run in parallel.
        # No dashboard; the scheduler's HTTP endpoint on a free loopback port (not 8787, maybe taken).
        # One task at a time on each worker (worker-saturation 1.0, not 1.1: the scheduler rounds up to two):
        # a worker that dies then takes only the task it was running with it, so its allowed failures
        # count against the point that crashed, never against one waiting behind it.
        # No statistical profiler in the workers (a stack sample every 10 ms, for a dashboard there is not):
        # on a machine with as many cores as workers its time is taken from the points.
        with dask.config.set({"distributed.scheduler.worker-saturation": 1.0,
                              "distributed.worker.profile.enabled": False}):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                                   dashboard_address=None, silence_logs=logging.CRITICAL,
                                   scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    finally:
        if main_thread:
            signal.signal(signal.SIGINT, previous)
    return Client(cluster), cluster


def batch_size(remaining, n_workers):
    """Points in the next task when ``remaining`` points are not yet in one (guided self-scheduling).

    A share of the remaining points, 1 / (GUIDED_SHARE x ``n_workers``), at
    most MAX_BATCH and at least one: the first tasks spread their cost over
    many points, and the sizes fall towards the end, to single points, so
    that the workers finish together rather than one waiting for another's
    last large task.
    """
    return max(1, min(MAX_BATCH, remaining // (GUIDED_SHARE * max(1, n_workers))))


def _batches(points, n_workers):
    """``points`` in lists sized by :func:`batch_size`, largest first; the points of one list use the same
    input files.
    """
    groups = {}
    for p in points:
        groups.setdefault(tuple(sorted(p.files.items())), []).append(p)
    remaining = len(points)
    out = []
    for group in groups.values():
        start = 0
        while start < len(group):
            out.append(group[start:start + batch_size(remaining, n_workers)])
            start += len(out[-1])
            remaining -= len(out[-1])
    # A group's last task may be small while the next group's first is large: the largest go first.
    return sorted(out, key=len, reverse=True)


def run_on_cluster(client, sweep, todo, files, store, total, quiet, desc="sweep"):
    """Run ``todo`` (spec Points) on ``client``'s cluster; hand each row to ``store`` as it arrives.

    ``sweep`` gives the points' ``command``, ``file_sha256`` (by path) and ``timeout_s``; ``files`` the input
    files' bytes by path; ``store`` takes each ``add(point, row)``. A point that crashes every worker it runs on,
    or hangs past the time limit, is an error row (:mod:`cosim.sweep.worker`); a progress bar named ``desc``
    counts the points of ``total`` on a terminal. An optimisation (:mod:`cosim.optimise`) runs its trials so.
    """
    from distributed import KilledWorker, as_completed

    from cosim.jobs import progress
    from cosim.sweep.worker import file_content, run_points

    data = {}
    futures = {}

    def send_files():
        # Each input file is a task of its own (file_content of the bytes) rather than scattered data:
        # the scheduler keeps the bytes in its graph, so when every worker holding them dies (a crashing
        # point, a hung one replaced) it computes them again instead of cancelling the points that need them.
        for path, content in files.items():
            if path not in data or data[path].status not in ("pending", "finished"):
                data[path] = client.submit(file_content, content, pure=False)

    def submit(points):
        first = points[0]
        names = {dest: (sweep.file_sha256[path], os.path.basename(path)) for dest, path in first.files.items()}
        fut = client.submit(run_points, sweep.command, [(p.spec, p.start_values) for p in points], names,
                            *(data[path] for path in first.files.values()), timeout_s=sweep.timeout_s, pure=False)
        futures[fut] = points
        return fut

    send_files()
    # All at once, in order: the scheduler queues them (one task at a time per worker) and hands out the
    # largest first.
    # Sized by the threads that run tasks (a worker with several threads runs as many tasks at once).
    threads = sum(int(w.get("nthreads", 1)) for w in client.scheduler_info()["workers"].values())
    for points in _batches(todo, threads):
        submit(points)
    resubmitted = {}
    # On a terminal only (cosim.jobs.progress), with the failures so far beside the count; it stays at the end.
    bar = progress.bar(total=total, initial=total - len(todo), unit="point", desc=desc, quiet=quiet,
                       smoothing=0.1, postfix={"failed": 0}, leave=True)
    failed = 0
    try:
        pending = as_completed(list(futures))
        for fut in pending:
            points = futures.pop(fut)
            key = points[0].index
            if fut.status == "cancelled" and resubmitted.get(key, 0) < MAX_RESUBMIT:
                # Its input files were lost with every worker that held them (all died at once):
                # send them again and run the points again, rather than record a failure not their own.
                resubmitted[key] = resubmitted.get(key, 0) + 1
                send_files()
                pending.add(submit(points))
                continue
            if fut.status == "error" and len(points) > 1 and isinstance(fut.exception(), KilledWorker):
                # One point of the batch kills its worker: run them one by one to find which.
                for p in points:
                    pending.add(submit([p]))
                continue
            rows = _results(fut, len(points))
            for p, row in zip(points, rows):
                store.add(p, row)
            fut.release()
            failed += sum(row["status"] != "ok" for row in rows)
            bar.set_postfix(failed=failed, refresh=False)
            bar.update(len(rows))
            hung = [row["worker"] for row in rows if row.get("timed_out")]
            if hung:
                # The hung run goes on in that worker process: replace it (its nanny starts a new one),
                # and run the points of the task after the one that hung elsewhere.
                _restart(client, hung)
                if len(rows) < len(points):
                    pending.add(submit(points[len(rows):]))
    finally:
        bar.close()
        if futures:
            try:
                client.cancel(list(futures))
            except Exception:
                pass  # shutting down after Ctrl-C or an error: the rows on disk are what matters


def _results(fut, n):
    """The workers' rows of a task of ``n`` points (fewer after a timeout), or error rows if it could not run."""
    import dask
    from distributed import KilledWorker

    from cosim.sweep.worker import error_row

    try:
        return fut.result()
    except KilledWorker:
        # The scheduler gave up on it after distributed.scheduler.allowed-failures workers died running it.
        tries = dask.config.get("distributed.scheduler.allowed-failures", None)
        times = f"on each of its {tries + 1} tries" if isinstance(tries, int) else "each time it was tried"
        message = (f"the worker process running this point died {times} (a crash inside the FMU: abort, "
                   "segmentation fault?); run the point alone with python -m cosim to see why")
    except Exception as exc:
        message = f"unexpected {type(exc).__name__}: {first_line(exc)}"
    return [error_row(message, worker="")] * n


def _restart(client, workers):
    """Replace the worker processes at ``workers`` (addresses) through their nannies; never raises.

    A worker without a nanny cannot be restarted: it is retired instead, so it
    runs nothing more (the cluster's own deployment may start another).
    """
    try:
        client.restart_workers(workers, timeout=60, raise_for_error=False)
    except Exception:
        try:
            client.retire_workers(workers, close_workers=True)
        except Exception:
            pass  # the sweep goes on with the workers it has


def _shutdown(client, cluster):
    for thing in (client, cluster):
        if thing is not None:
            try:
                thing.close()
            except Exception:
                pass  # the sweep's rows are already on disk; a failing shutdown must not hide them


def versions():
    """The versions of Python, the packages that run a sweep or optimisation and this tree's git commit (None
    outside a checkout): what sweep.json and best.json record.
    """
    import importlib.metadata as md
    import platform
    import subprocess

    versions = {"python": platform.python_version()}
    for pkg in ("hexapod-leg-cosim", "fmpy", "numpy", "scipy", "dask", "distributed", "pyarrow", "optuna"):
        try:
            versions[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            pass
    try:
        here = os.path.dirname(os.path.abspath(__file__))
        versions["cosim_git_commit"] = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                                                      text=True, timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        versions["cosim_git_commit"] = None
    return versions


def _meta(sweep, store, args, started, n_workers, complete):
    from cosim.engine.results import file_sha256
    from cosim.sweep.store import param_types

    types = param_types(sweep)
    sweep_sha = file_sha256(sweep.path)
    fmu = sweep.kind.fmu_option
    fmus = sorted({p.files[fmu] for p in sweep.points if fmu in p.files})
    return {
        "sweep_file": sweep.path,
        "sweep_file_sha256": sweep_sha,
        "description": sweep.description,
        "command": sweep.command,
        "points": len(sweep.points),
        "complete": bool(complete),
        # Completed points, infeasible designs and failed runs (those last make the sweep's answer incomplete).
        "counts": {status: store.counts.get(status, 0) for status in _statuses()},
        "parameters": types,
        "metrics": store.metrics or [],
        "objective": sweep.objective,
        "goal": sweep.goal,
        "seed": sweep.seed,
        "timeout_s": sweep.timeout_s,
        "fmu_sha256": {path: sweep.file_sha256[path] for path in fmus},
        "files_sha256": dict(sweep.file_sha256),
        "scheduler": args.scheduler or f"local cluster of {n_workers} processes",
        "workers": n_workers,
        "started_utc": _utc(started),
        "finished_utc": _utc(time.time()),
        "versions": versions(),
    }


def _all_rows(out_dir):
    from cosim.sweep.store import read_table

    rows = read_table(out_dir).to_pylist()
    return sorted(rows, key=lambda r: r["point"])


def best_rows(rows, objective, goal, k):
    """The ``k`` ok rows best by ``objective`` (smallest for goal "min"), NaN last; best first."""
    ok = [r for r in rows if r["status"] == "ok" and r.get(objective) is not None
          and not math.isnan(r[objective])]
    ok.sort(key=lambda r: (r[objective] if goal == "min" else -r[objective], r["point"]))
    return ok[:k]


def _best_and_figures(rows, sweep, metrics, out_dir, plot):
    import csv

    from cosim.engine.results import atomic_outputs
    from cosim.sweep.store import CSV_NAME, META_NAME, PARQUET_NAME

    params = [p.name for p in sweep.parameters]
    best = []
    if sweep.objective:
        if sweep.objective not in metrics:
            print(f"  note: the objective {sweep.objective!r} is not among the metrics ({', '.join(metrics)})")
        else:
            best = best_rows(rows, sweep.objective, sweep.goal, sweep.best)
    written = []
    # The directory is the sweep's: its tables (written by the store) are kept, an earlier sweep's figures not.
    tables = [n for n in (CSV_NAME, PARQUET_NAME, META_NAME) if os.path.isfile(os.path.join(out_dir, n))]
    with atomic_outputs(out_dir, run="sweep", kept=tables) as target:
        if best:
            cols = ["point", *params, *metrics]
            with open(target("best.csv"), "w", newline="") as f:
                w = csv.writer(f, lineterminator="\n")
                w.writerow(cols)
                for r in best:
                    w.writerow([repr(r[c]) if isinstance(r[c], float) else r[c] for c in cols])
            written.append("best.csv")
            fewer = (f" ({len(best)} completed point{'s' if len(best) != 1 else ''}, {sweep.best} asked for)"
                     if len(best) < sweep.best else "")
            print(f"  best by {sweep.objective} ({sweep.goal}){fewer}:")
            for r in best:
                values = ", ".join(f"{p} = {r[p]:.6g}" if isinstance(r[p], float) else f"{p} = {r[p]}"
                                   for p in params)
                print(f"    point {r['point']}: {values}: {sweep.objective} = {r[sweep.objective]:.6g}")
        if plot:
            from cosim.sweep import figures

            written += figures.write_figures(rows, params, metrics, target, objective=sweep.objective,
                                             goal=sweep.goal, best=best)
    return [os.path.join(out_dir, n) for n in written]


def _read(path):
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as exc:
        raise CosimError(f"cannot read {path}: {exc.strerror}") from None


def _utc(t):
    return datetime.datetime.fromtimestamp(t, datetime.UTC).isoformat(timespec="seconds")


def main(argv=None):
    """``python -m cosim.sweep ARGS``: the sweep command on its own, until ``python -m cosim sweep`` has it."""
    from cosim.jobs.commandline import OneLineParser, guarded

    parser = OneLineParser(prog="python -m cosim")
    add_parser(parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser))
    args = parser.parse_args(["sweep", *(sys.argv[1:] if argv is None else argv)])
    return guarded(args.run, args)
