"""Progress bars (tqdm) for long work: a run's steps, a payload search's walks, a sweep's points, a report's sections.

Every bar writes to stderr and only when stderr is a terminal: under CI or
into a log file it stays silent (tqdm's ``disable=None``), and ``--quiet``
turns it off everywhere. Results and summaries go to stdout as before.
"""

from __future__ import annotations

import sys


def bar(total=None, unit="it", desc=None, quiet=False, delay=0.0, leave=False, **kwargs):
    """A tqdm bar on stderr, drawn only on a terminal.

    Parameters
    ----------
    total : int, optional
        The count at the end; None for a search whose length is not known ahead (the bar counts).
    unit, desc : str
    quiet : bool
        No bar at all (``--quiet``).
    delay : float
        Seconds before the bar first shows: short work shows none, s.
    leave : bool
        Keep the finished bar on the screen.
    **kwargs
        More of tqdm's options (``initial``, ``smoothing``, ...).

    Returns
    -------
    tqdm.tqdm
    """
    from tqdm import tqdm

    return tqdm(total=total, unit=unit, desc=desc, file=sys.stderr, disable=True if quiet else None,
                delay=delay, leave=leave, dynamic_ncols=True, **kwargs)


def steps_bar(n_steps):
    """A bar over a run's steps, shown once the run has lasted a second: the ``progress`` hook of the loops.

    Returns an object with ``update(k)`` (k steps done so far) and ``close()``, as
    :func:`cosim.engine.master.run_loop` calls it.
    """
    b = bar(total=n_steps, unit="step", delay=1.0)

    class _Steps:
        def update(self, k):
            b.update(k - b.n)

        def close(self):
            b.close()

    return _Steps()


def write(b, line):
    """Print ``line`` to stdout above the bar ``b`` (which is redrawn below it)."""
    b.write(line, file=sys.stdout)


def counted(writers, quiet=False, desc="writing"):
    """``writers`` (of :func:`cosim.engine.results.write_results`), each counted by one bar as it finishes.

    The bar (files written, the one being written) shows once writing has lasted
    a second, on a terminal only. Returns ``(writers, bar)``; close the bar after
    the writing, also when it failed.
    """
    b = bar(total=len(writers), unit="writer", desc=desc, quiet=quiet, delay=1.0,
            bar_format="{desc}: {n_fmt}/{total_fmt} [{elapsed}{postfix}]")

    def count(writer):
        def write(results, target):
            b.set_postfix_str(getattr(writer, "label", getattr(writer, "__name__", "")))
            names = writer(results, target)
            b.update(1)
            return names

        return write

    return tuple(count(w) for w in writers), b
