"""Independent runs on every core: a map over worker processes (the standard library's process pool).

A dynamic payload search is a dozen walks one after the other (a bisection), but the searches of a slope
table, of the report's gaits and models, are independent of each other: :func:`map_runs` runs them in
processes of their own, as many at once as there are cores (or as asked), and returns their results in the
order given, the same as one after the other (each search is deterministic; tests/test_parallel.py). The
processes are spawned, not forked: a fork of a process that holds open FMU instances, a compiled library and
threads is not safe. (A Dask cluster is the sweep's; these runs are one command's, on one machine.)
"""

from __future__ import annotations

import os

from cosim.errors import CosimError


class WorkerDied(CosimError, RuntimeError):
    """A process of :func:`map_runs` ended without a result (killed, or a crash in native code)."""


def workers_for(asked, tasks):
    """How many processes to run ``tasks`` tasks in: ``asked`` (0: one per core), never more than the tasks."""
    n = int(asked) if asked else (os.cpu_count() or 1)
    return max(1, min(n, tasks))


def map_runs(fn, items, workers=0, done=None):
    """``[fn(x) for x in items]``, in up to ``workers`` processes at once (0: one per core).

    Parameters
    ----------
    fn : callable
        A module-level function (it travels to the processes by name).
    items : sequence
        Its arguments, one each; picklable (run specs are).
    workers : int
        Processes at most; 1 (or a single item) runs them here, in this process.
    done : callable (index, result) -> None, optional
        Called in this process as each result arrives (a progress display), in the order they finish.

    Returns
    -------
    list
        The results in the order of ``items``. The first exception a task raised is raised here (the other
        tasks are stopped): the same error as the run alone gives.
    """
    items = list(items)
    n = workers_for(workers, len(items))
    if n <= 1:
        out = []
        for k, x in enumerate(items):
            out.append(fn(x))
            if done is not None:
                done(k, out[-1])
        return out
    import concurrent.futures as cf
    import multiprocessing

    results = [None] * len(items)
    # A process pool that says when a worker dies (a crash in an FMU: BrokenProcessPool, one line at the command
    # line) rather than waiting for it. Ctrl-C is this process's to handle (the workers ignore it): the pool's
    # processes are ended and the run is interrupted here.
    pool = cf.ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"),
                                  initializer=_ignore_interrupts)
    try:
        futures = {pool.submit(fn, x): k for k, x in enumerate(items)}
        for fut in cf.as_completed(futures):
            k = futures[fut]
            try:
                results[k] = fut.result()
            except cf.process.BrokenProcessPool:
                raise WorkerDied(f"a process running {n} of these runs at once died (a crash inside an FMU?); run "
                                 "them one at a time (--workers 1) to see which and why") from None
            if done is not None:
                done(k, results[k])
    except BaseException:
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:  # the tasks still running: no one waits for them any more
            process.terminate()
        raise
    pool.shutdown(wait=True)
    return results


def _ignore_interrupts():
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
