"""The robot's mass and weight: centre of mass, and the weight shared out over the stance feet.

The body is quasi-static: at every communication point the stance feet's
ground forces balance the robot's weight and have no moment about its centre
of mass, as if the body did not accelerate (its accelerations are not fed
back; ``docs/hexapod.md`` bounds what that neglects). The forces are
vertical (no friction is needed to stand still) and of least norm:

    minimise sum f_j^2   subject to   sum f_j = M g,
                                      sum f_j (p_j - c)_x = 0,  sum f_j (p_j - c)_y = 0,

with p_j the stance feet and c the centre of mass. With three feet the
three equations fix the three forces; with more, the least-norm solution
``f = A^T (A A^T)^-1 b`` spreads the load as evenly as the moments allow
(among all balancing distributions it has the smallest sum of squared leg
loads, so no leg takes more than it must), and it is continuous in the
feet's positions. A swing foot carries nothing.

Units: m, kg, N.
"""

from __future__ import annotations

import numpy as np

from cosim import tables
from cosim.hexapod.stability import stance_groups

#: Standard gravity, m/s^2: the dynamic leg's default ``g`` (cosim.tables.GRAVITY).
G = tables.GRAVITY


def distribute_weight(feet, com, weight):
    """Vertical ground forces on the stance feet that balance ``weight`` with no moment about ``com``.

    Parameters
    ----------
    feet : 2D array_like, shape (m, 2) or (m, 3)
        Stance feet, m, world.
    com : 1D array_like, shape (2,) or (3,)
        Centre of mass, m, world.
    weight : float
        M g, N.

    Returns
    -------
    1D array, shape (m,)
        The vertical forces, N (least norm; see the module docstring).
        With fewer than three stance feet, or all on one line, the
        balance has no exact solution: the least-squares one is returned.
        Non-finite feet, centre of mass or weight give NaN forces (refused by :func:`cosim.hexapod.walk.walk`).
    """
    P = np.asarray(feet, dtype=float)[:, :2]
    c = np.asarray(com, dtype=float)[:2]
    if len(P) == 0:
        return np.zeros(0)
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(c)) and np.isfinite(weight)):
        # No balance to solve (lstsq would fail on NaN): NaN forces, which walk refuses before any FMU gets them.
        return np.full(len(P), np.nan)
    A = np.vstack([np.ones(len(P)), P[:, 0] - c[0], P[:, 1] - c[1]])
    b = np.array([weight, 0.0, 0.0])
    # lstsq gives the least-norm solution of an under-determined consistent system.
    return np.linalg.lstsq(A, b, rcond=None)[0]


def _as_slice(rows):
    """Ascending indices ``rows`` as a slice when they are one unbroken run (cheaper to index with), else themselves."""
    if len(rows) and rows[-1] - rows[0] == len(rows) - 1:
        return slice(int(rows[0]), int(rows[-1]) + 1)
    return rows


def distribute_weight_all(feet, stance, com, weight):
    """:func:`distribute_weight` at every point of a walk at once (that function is the reference).

    Points with three or more stance feet, finite and not all on one line,
    are solved together: with three, the square system itself (Cramer's rule); with more,
    the least-norm solution ``f = Q R^-T b`` from the QR factors of ``A^T``
    (the solution lstsq gives, to rounding); the others go to
    :func:`distribute_weight` one by one.

    Parameters
    ----------
    feet : 3D array, shape (6, N, 2) or (6, N, 3)
        Every foot at every point, m, world.
    stance : 2D bool array, shape (N, 6)
    com : 2D array, shape (N, 2) or (N, 3), m, world
    weight : float
        M g, N.

    Returns
    -------
    2D array, shape (6, N)
        Vertical forces, N; 0 on swing feet.
    """
    feet = np.asarray(feet, dtype=float)[:, :, :2]
    com = np.asarray(com, dtype=float)[:, :2]
    stance = np.asarray(stance, dtype=bool)
    F = np.zeros(stance.shape[::-1])
    for mask, rows in stance_groups(stance):
        legs = np.flatnonzero(mask)
        if len(legs) == 0:
            continue
        if len(legs) == 3:
            # Three feet: the balance [1 1 1; dx; dy] f = (M g, 0, 0) is square, its one solution the least-norm
            # one; by Cramer's rule f_j = M g C_j / det, C_j the cofactor of the first row's entry j (the signed
            # area the other two feet make with the centre of mass), det = C_1 + C_2 + C_3. On 1D columns of
            # the points (gathering (r, 3, 2) blocks cost more than the solve).
            at = _as_slice(rows)
            cx, cy = com[at, 0], com[at, 1]
            dx = [feet[j, at, 0] - cx for j in legs]
            dy = [feet[j, at, 1] - cy for j in legs]
            C = [dx[1] * dy[2] - dx[2] * dy[1], dx[2] * dy[0] - dx[0] * dy[2], dx[0] * dy[1] - dx[1] * dy[0]]
            det = C[0] + C[1] + C[2]
            scale = np.ones(len(rows))  # the matrix's largest entry
            for v in dx + dy:
                np.maximum(scale, np.abs(v), out=scale)
            # Feet (nearly) on one line, or not finite: no exact balance; the reference's least squares there.
            one_by_one = ~((np.abs(det) > 1e-9 * scale ** 3) & np.isfinite(det) & np.isfinite(weight))
            det[one_by_one] = 1.0
            share = weight / det
            for j, Cj in zip(legs, C):
                F[j, at] = Cj * share
            for k in np.flatnonzero(one_by_one):
                F[legs, rows[k]] = distribute_weight(feet[legs, rows[k]], com[rows[k]], weight)
            continue
        P = np.moveaxis(feet[legs][:, rows], 0, 1)  # (r, m, 2)
        c = com[rows]
        one_by_one = ~(np.all(np.isfinite(P), axis=(1, 2)) & np.all(np.isfinite(c), axis=1)
                       & np.isfinite(weight))
        if len(legs) > 3:
            At = np.concatenate([np.ones(P.shape[:2] + (1,)), P - c[:, None, :]], axis=2)  # (r, m, 3)
            At[one_by_one] = 0.0
            Q, R = np.linalg.qr(At)
            d = np.abs(np.diagonal(R, axis1=1, axis2=2))
            # Feet (nearly) on one line: no exact balance; the reference's least squares there.
            one_by_one |= d.min(axis=1) <= 1e-9 * np.maximum(d.max(axis=1), 1e-300)
            b = np.zeros((len(rows), 3, 1))
            b[:, 0, 0] = weight
            R[one_by_one] = np.eye(3)
            y = np.linalg.solve(np.swapaxes(R, 1, 2), b)
            F[np.ix_(legs, rows)] = (Q @ y)[..., 0].T
        else:
            one_by_one[:] = True
        for k in np.flatnonzero(one_by_one):
            F[legs, rows[k]] = distribute_weight(P[k], c[k], weight)
    return F
