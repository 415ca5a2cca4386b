"""How large a run may be: its steps and the table it writes, estimated before it starts.

A mistyped unit makes a run absurd rather than wrong: ``walk --speed 0.03``
(m/s typed where mm/s is asked) is a gait cycle of 2,667 s, 8 million steps
and 15 GB of results.csv. Every run checks its size against the limits in
force before its first step: its number of communication steps
(:func:`check_steps`, called where a run's time grid is made) and the size
of its results table (:func:`check_output`, called where its columns are
known). Beyond either, a :class:`RunSizeError` names the estimate, the
likely cause and the option that allows it.

The limits in force are a :class:`RunLimits`, set for a block with
:func:`applied` (a context variable, as :func:`numpy.errstate` sets a
block's floating-point rules): the jobs layer sets them from a run's spec
(``--max-steps``, ``--max-output``); without one, :data:`DEFAULT` holds.
Each thread has its own (a Dask worker's threads run points with limits of
their own).
"""

from __future__ import annotations

import contextlib
import contextvars
from dataclasses import dataclass

from cosim.errors import ConfigError

#: Most communication steps of a run unless allowed more: 1000 s at 1 ms.
DEFAULT_MAX_STEPS = 1_000_000
#: Largest results table written unless allowed more, bytes: 1 GB.
DEFAULT_MAX_OUTPUT_BYTES = 1e9
#: Bytes per value of a results.csv, on average: a %.17g number and its comma (17 digits, a point, often a sign
#: or an exponent; a flag or a zero is one digit). Measured: 14-20 in the runs' files; tests/test_refusals.py holds
#: the estimates to the files the runs write.
BYTES_PER_VALUE = 18


class RunSizeError(ConfigError):
    """A run larger than the limits in force (:class:`RunLimits`): too many steps, or too large a table."""


@dataclass(frozen=True)
class RunLimits:
    """The largest run allowed.

    Attributes
    ----------
    max_steps : int
        Communication steps of one run (of each walk of a payload search).
    max_output_bytes : float or None
        Size of the results table the run writes, bytes; None for a run
        that writes none (a sweep point, a payload search's walks).
    cause : str
        The likely cause of a run this large, in words (``--speed 0.03
        mm/s: a speed in m/s? ...``), or "": the caller's, which knows the
        options as typed.
    """

    max_steps: int = DEFAULT_MAX_STEPS
    max_output_bytes: float | None = DEFAULT_MAX_OUTPUT_BYTES
    cause: str = ""

    def _cause(self):
        return f"; likely cause: {self.cause}" if self.cause else ""


#: The limits when none were set.
DEFAULT = RunLimits()

_current = contextvars.ContextVar("cosim_run_limits", default=DEFAULT)


def current():
    """The :class:`RunLimits` in force in this thread."""
    return _current.get()


@contextlib.contextmanager
def applied(limits):
    """Put ``limits`` (a :class:`RunLimits`) in force for the block."""
    token = _current.set(limits)
    try:
        yield limits
    finally:
        _current.reset(token)


def check_steps(n, step, what="the run", at_least=False):
    """RunSizeError if ``n`` communication steps of ``step`` s are more than the limits in force allow.

    Parameters
    ----------
    n : float
        Steps of the run (may be fractional: an estimate).
    step : float
        Communication step, s.
    what : str
        The run, as the message names it.
    at_least : bool
        ``n`` is a lower bound of the run's steps (the message says so).
    """
    lim = current()
    if n > lim.max_steps:
        raise RunSizeError(f"{what} would take {'at least ' if at_least else ''}{n:,.0f} steps of {step:g} s "
                           f"({n * step:,.6g} s simulated), more "
                           f"than --max-steps {lim.max_steps:,}{lim._cause()}; fix that, or raise --max-steps to "
                           "run it anyway")


def output_bytes(rows, columns):
    """Estimated size of a results.csv of ``rows`` rows and ``columns`` columns, bytes."""
    return float(rows) * float(columns) * BYTES_PER_VALUE


def check_output(rows, columns, name="results.csv"):
    """RunSizeError if a table of ``rows`` x ``columns`` values is larger than the limits in force allow."""
    lim = current()
    if lim.max_output_bytes is None:
        return
    size = output_bytes(rows, columns)
    if size > lim.max_output_bytes:
        raise RunSizeError(f"the run would write about {_size(size)} to {name} ({rows:,} rows of {columns} "
                           f"columns), more than --max-output {lim.max_output_bytes / 1e6:g} MB{lim._cause()}; "
                           "fix that, or raise --max-output (MB) to write it anyway")


def _size(n):
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n:.0f} bytes"
