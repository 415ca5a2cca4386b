"""SI inside, millimetres where a person reads: the conversions printed and reported values share."""

from __future__ import annotations

import numpy as np


def mm_T(T):
    """A homogeneous transform with its translation in mm (rotation untouched).

    Parameters
    ----------
    T : array_like, shape (4, 4)
        Translation in m.

    Returns
    -------
    2D array, shape (4, 4), float
        A copy; ``T[:3, 3]`` in mm.
    """
    T = np.array(T, dtype=float)
    T[:3, 3] *= 1e3
    return T


def mm_list(lengths):
    """Lengths in m as a person reads them in mm: ``(0.05, 0.1, 0.1)`` -> ``"50, 100, 100"``."""
    return ", ".join(f"{1e3 * x:g}" for x in lengths)
