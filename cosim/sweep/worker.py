"""What runs on a Dask worker: one point, from its spec to a row of numbers.

Nothing here writes results: the worker returns the row and the client
writes it. Input files arrive as bytes, keyed by SHA-256, and each worker
process stores each of them once in its local directory.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import tempfile
import threading
import time

import numpy as np

from cosim.errors import ConfigError, CosimError, UnreachableError
from cosim.fmi.fmu import first_line

#: A row's status: the run completed; the design cannot be built or walked (UnreachableError); the run failed.
STATUSES = ("ok", "infeasible", "error")

#: Idle pools of open FMU instances (:class:`cosim.fmi.fmu.FMUPool`), each used by one run at a time.
_idle_pools = []
_pools_lock = threading.Lock()


@contextlib.contextmanager
def fmu_pool():
    """An :class:`cosim.fmi.fmu.FMUPool` of this process for the block's runs alone: instances reused with fmi3Reset.

    A pool is handed out under a lock and given back at the end of the
    block, so two threads of one worker (``dask worker`` starts as many as
    the machine has cores) never step the same instance: the FMI standard
    does not ask an instance to be thread-safe (two threads stepping one
    instance ended most points of a 2-thread worker in fmi3Error), while
    distinct instances of our FMUs run in parallel threads (tests/test_threads.py).
    A block that never ends (a hung point) keeps its pool: nobody else gets it.
    The one place that decides reuse: yield None here for a fresh instance per point.
    """
    with _pools_lock:
        pool = _idle_pools.pop() if _idle_pools else None
    if pool is None:
        from cosim.fmi.fmu import FMUPool

        pool = FMUPool()
    try:
        yield pool
    finally:
        with _pools_lock:
            _idle_pools.append(pool)


def run_point(command, spec, start_values, file_names, *file_data, pool=None):
    """Run one point and return its row (everything but the parameters).

    Parameters
    ----------
    command : str
        A key of :data:`cosim.sweep.kinds.KINDS`.
    spec : cosim.jobs.specs.Spec
        The point's run, its input files named by the paths on the client.
    start_values : dict of str to float
        FMU start values (SI).
    file_names : dict of str to (str, str)
        Per spec field: (SHA-256, file name) of an input file.
    *file_data : bytes
        The files' contents, in the order of ``file_names``.
    pool : cosim.fmi.fmu.FMUPool, optional
        Instances to reuse, used by this run alone (:func:`fmu_pool`); default: one checked out for this point.

    Returns
    -------
    dict
        ``status`` (one of :data:`STATUSES`), ``error`` (one line, "" if ok),
        ``wall_s`` (s), ``worker`` (its address) and ``metrics`` (flat dict
        of str to float; empty on error).
    """
    from cosim.sweep.kinds import KINDS

    t0 = time.perf_counter()
    status, error, metrics = "ok", "", {}
    try:
        local = {field: local_file(sha, name, data)
                 for (field, (sha, name)), data in zip(file_names.items(), file_data)}
        spec = spec.replace(**local) if local else spec
        if pool is None:
            with fmu_pool() as own:
                res = KINDS[command].run(spec, dict(start_values), own)
        else:
            res = KINDS[command].run(spec, dict(start_values), pool)
        metrics = flatten(res.summary())
    except UnreachableError as exc:
        # A design that cannot be built or walked (a foot out of reach, past a joint limit): an answer of the
        # sweep, not a failure of its run.
        status, error = "infeasible", first_line(exc)
    except CosimError as exc:
        status, error = "error", first_line(exc)
    except Exception as exc:
        # Not a failure the run foresaw (a bug, an FMU crash caught by ctypes): still one row, named as such.
        status, error = "error", f"unexpected {type(exc).__name__}: {first_line(exc)}"
    return {"status": status, "error": error, "wall_s": time.perf_counter() - t0,
            "worker": worker_name(), "metrics": metrics}


def run_points(command, points, file_names, *file_data, timeout_s=None):
    """:func:`run_point` for each (spec, start_values) of ``points``, in order; returns their rows.

    Each point gets at most ``timeout_s`` seconds (None: no limit). A point
    over it gets the row "timed out after S s" (with ``timed_out`` true) and
    is the last one run: its run goes on in a thread this process cannot
    stop, so the rows end there and the client replaces this worker and
    sends the points after it elsewhere. Fewer rows than ``points`` mean that.

    With a limit the points run in one thread per call, handing each row
    over as it is done, while this thread waits for each row at most
    ``timeout_s``. A thread rather than a child process keeps a crash in the
    FMU a crash of the worker (Dask's allowed-failures then turns a point
    that kills every worker into an error row) and keeps the instances reused
    across points; the C call of a hung FMU releases the GIL, so the waiting
    thread wakes on time. One thread for all the points, not one each: a
    thread's start and join cost about 0.5 ms in a busy worker, some 5 % of
    the cheapest points.
    """
    if timeout_s is None:
        with fmu_pool() as pool:
            return [run_point(command, spec, start_values, file_names, *file_data, pool=pool)
                    for spec, start_values in points]
    import contextvars
    import queue

    done = queue.SimpleQueue()
    stop = threading.Event()  # set at a timeout: should the hung point ever return, run no more

    def run_all():
        with fmu_pool() as pool:  # kept by this thread for good if one of its points hangs
            for spec, start_values in points:
                if stop.is_set():
                    return
                try:
                    row = run_point(command, spec, start_values, file_names, *file_data, pool=pool)
                except BaseException:  # SystemExit, which run_point lets through: a row, and on to the next point
                    row = error_row("the point's run ended without a result")
                done.put(row)

    context = contextvars.copy_context()  # the worker (get_worker) stays visible in the thread
    threading.Thread(target=context.run, args=(run_all,), daemon=True, name="cosim-points").start()
    rows = []
    for _ in points:
        t0 = time.perf_counter()
        try:
            rows.append(done.get(timeout=timeout_s))
        except queue.Empty:
            stop.set()
            _take_no_more_work()
            rows.append(error_row(f"timed out after {timeout_s:g} s", time.perf_counter() - t0, timed_out=True))
            break
    return rows


def error_row(error, wall_s=math.nan, worker=None, **extra):
    """The row of a point without a run's numbers: status "error", ``error`` (one line), no metrics.

    ``worker`` defaults to this process's (:func:`worker_name`); ``extra`` adds keys (``timed_out``).
    """
    return {"status": "error", "error": error, "wall_s": wall_s,
            "worker": worker_name() if worker is None else worker, "metrics": {}, **extra}


def _take_no_more_work():
    """Tell the scheduler this worker is leaving (closing gracefully): it gets no further task.

    Sent before the timed-out row, on the same stream, so the scheduler knows
    before it could hand this worker the next task, which the client's
    restart would then kill (and count against that task's allowed failures).
    """
    try:
        from distributed import get_worker
        from distributed.core import Status

        worker = get_worker()
    except (ImportError, ValueError):
        return  # not on a Dask worker
    import threading

    done = threading.Event()

    def leave():
        try:
            worker.status = Status.closing_gracefully
        finally:
            done.set()

    worker.loop.add_callback(leave)
    done.wait(10)


def flatten(summary, prefix=""):
    """The numbers of a run's summary, nested dicts as dotted keys, lists of numbers as ``name.1`` ...

    Strings, None and lists of lists (intervals) are no single number and
    are left out.

    Returns
    -------
    dict of str to float
    """
    out = {}
    for k, v in summary.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, name + "."))
        elif isinstance(v, (list, tuple, np.ndarray)):
            if all(_is_number(x) for x in v):
                out.update({f"{name}.{i + 1}": float(x) for i, x in enumerate(v)})
        elif _is_number(v):
            out[name] = float(v)
    return out


def _is_number(x):
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, str)


def file_content(data):
    """``data`` itself: the task that holds an input file's bytes for the points that use it."""
    return data


def local_file(sha, name, data):
    """Path of the input file with SHA-256 ``sha`` in this worker's directory, written on first use.

    Raises
    ------
    ConfigError
        If ``data`` does not have the SHA-256 the client computed.
    """
    path = os.path.join(_local_dir(), "cosim-files", sha, name)
    if not os.path.isfile(path):
        if hashlib.sha256(data).hexdigest() != sha:
            raise ConfigError(f"{name} arrived corrupted on worker {worker_name()} (SHA-256 differs)")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        tmp = f"{path}.{os.getpid()}-{threading.get_ident()}.partial"  # per thread: two may write at once
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, path)  # several threads or processes may race here: the same bytes win
    return path


def _local_dir():
    try:
        from distributed import get_worker

        return get_worker().local_directory
    except (ImportError, ValueError):
        return os.path.join(tempfile.gettempdir(), f"cosim-sweep-{os.getuid()}")


def worker_name():
    """The address of this worker (tcp://HOST:PORT), or ``local-PID`` outside a Dask worker."""
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"local-{os.getpid()}"
