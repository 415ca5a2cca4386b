"""Per-call controller signals kept in one preallocated array."""

from __future__ import annotations

import numpy as np


class SignalLog:
    """Per-call scalar signals in one preallocated float64 array, one row per call.

    Python lists cost 32 bytes and an object per number (11 MiB for a 60 s
    run at 1 ms); here a call costs one row assignment and 8 bytes per
    number. Given the number of calls the array is allocated once; beyond
    its capacity it doubles (amortised constant time per call).

    Parameters
    ----------
    fields : sequence of str
        Names of the columns.
    capacity : int, optional
        Calls to make room for (default 4096).
    """

    def __init__(self, fields, capacity=None):
        self.fields = tuple(fields)
        capacity = 4096 if capacity is None else max(int(capacity), 1)
        self._rows = np.empty((capacity, len(self.fields)))
        self._n = 0

    def __len__(self):
        return self._n

    @property
    def capacity(self):
        """Rows allocated (calls the log holds before it next grows)."""
        return self._rows.shape[0]

    def append(self, row):
        """Add one call's values (a tuple of floats, one per field)."""
        n = self._n
        if n == self._rows.shape[0]:
            grown = np.empty((2 * n, len(self.fields)))
            grown[:n] = self._rows
            self._rows = grown
        self._rows[n] = row
        self._n = n + 1

    def extend(self, rows):
        """Add many calls at once: ``rows`` of shape (m, len(fields)) (a compiled loop's log)."""
        rows = np.asarray(rows, dtype=float)
        need = self._n + rows.shape[0]
        if need > self._rows.shape[0]:
            grown = np.empty((max(need, 2 * self._rows.shape[0]), len(self.fields)))
            grown[:self._n] = self._rows[:self._n]
            self._rows = grown
        self._rows[self._n:need] = rows
        self._n = need

    def columns(self):
        """Name -> 1D array view (shape (calls,)) of the values so far."""
        rows = self._rows[:self._n]
        return {name: rows[:, i] for i, name in enumerate(self.fields)}


def intervals(t, active, h):
    """[start, end] times (s) of the runs of ``active`` samples, each run ending one step after its last sample.

    Parameters
    ----------
    t : 1D array, shape (N,)
        Sample times, s.
    active : 1D bool array, shape (N,)
    h : float
        Step, s.

    Returns
    -------
    list of [float, float]
    """
    out = []
    idx = np.flatnonzero(active)
    if idx.size == 0:
        return out
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    for a, b in zip(starts, ends):
        out.append([float(t[a]), float(t[b] + h)])
    return out
