"""SI inside, millimetres where a person reads: the conversions printed and reported values share."""

from __future__ import annotations

import numpy as np

#: Metres per millimetre: a length typed in mm times this is SI (the specs' user units).
M_PER_MM = 1e-3
#: Millimetres per metre: an SI length times this is what a figure or a printout shows.
MM_PER_M = 1e3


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
