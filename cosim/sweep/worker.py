"""What runs on a Dask worker: one point, from its spec to a row of numbers.

Nothing here writes results: the worker returns the row and the client
writes it. Input files arrive as bytes, keyed by SHA-256, and each worker
process stores each of them once in its local directory.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import time

import numpy as np

from cosim.errors import ConfigError, CosimError
from cosim.fmi.fmu import first_line

_pool = None


def fmu_pool():
    """The :class:`cosim.fmi.fmu.FMUPool` of this process: one instance per FMU, reused across points with fmi3Reset.

    The one place that decides reuse: return None here for a fresh
    instance per point.
    """
    global _pool
    if _pool is None:
        from cosim.fmi.fmu import FMUPool

        _pool = FMUPool()
    return _pool


def run_point(command, spec, start_values, file_names, *file_data):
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

    Returns
    -------
    dict
        ``status`` ("ok" or "error"), ``error`` (one line, "" if ok),
        ``wall_s`` (s), ``worker`` (its address) and ``metrics`` (flat dict
        of str to float; empty on error).
    """
    from cosim.sweep.kinds import KINDS

    t0 = time.perf_counter()
    status, error, metrics = "ok", "", {}
    try:
        local = {field: local_file(sha, name, data)
                 for (field, (sha, name)), data in zip(file_names.items(), file_data)}
        res = KINDS[command].run(spec.replace(**local) if local else spec, dict(start_values), fmu_pool())
        metrics = flatten(res.summary())
    except CosimError as exc:
        status, error = "error", first_line(exc)
    except Exception as exc:
        # Not a failure the run foresaw (a bug, an FMU crash caught by ctypes): still one row, named as such.
        status, error = "error", f"unexpected {type(exc).__name__}: {first_line(exc)}"
    return {"status": status, "error": error, "wall_s": time.perf_counter() - t0,
            "worker": worker_name(), "metrics": metrics}


def run_points(command, points, file_names, *file_data):
    """:func:`run_point` for each (spec, start_values) of ``points``, in order; returns their rows."""
    return [run_point(command, spec, start_values, file_names, *file_data) for spec, start_values in points]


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
        tmp = f"{path}.{os.getpid()}.partial"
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
