"""Design points: the product of value lists, and Latin hypercube samples within ranges."""

from __future__ import annotations

import itertools

import numpy as np


def grid_product(values):
    """Every combination of the value lists, the last name varying fastest.

    Parameters
    ----------
    values : dict of str to list
        Values per parameter name, in the sweep file's order.

    Returns
    -------
    list of dict
        One dict per combination; ``[{}]`` for no lists (a product of nothing).
    """
    names = list(values)
    return [dict(zip(names, combo)) for combo in itertools.product(*(values[n] for n in names))]


def latin_hypercube(bounds, n, seed, integer=None):
    """``n`` points of a scrambled Latin hypercube (scipy.stats.qmc) scaled to ``bounds``.

    Parameters
    ----------
    bounds : dict of str to (float, float)
        (low, high) per parameter name, low < high, in the parameter's units.
    n : int
        Number of points.
    seed : int
        Seed of the hypercube's generator: the same seed gives the same points.
    integer : dict of str to bool, optional
        Parameters whose values are rounded to whole numbers.

    Returns
    -------
    list of dict
        ``n`` dicts of parameter name -> float (or int), each value within
        [low, high].
    """
    from scipy.stats import qmc

    names = list(bounds)
    low = np.array([bounds[k][0] for k in names], dtype=float)
    high = np.array([bounds[k][1] for k in names], dtype=float)
    unit = qmc.LatinHypercube(d=len(names), rng=np.random.default_rng(seed)).random(n)
    x = qmc.scale(unit, low, high)
    integer = integer or {}
    rows = []
    for r in x:
        rows.append({k: (int(round(v)) if integer.get(k) else float(v)) for k, v in zip(names, r)})
    return rows
