"""Static stability: the support polygon and the stability margin.

The support polygon is the convex hull of the stance feet projected on the
ground (computed by Qhull through :class:`scipy.spatial.ConvexHull`). The
static stability margin is the signed distance from the ground projection
of the robot's centre of mass to the nearest edge of that polygon: positive
inside (the distance the centre of mass may move before the robot tips),
negative outside (minus its distance to the polygon). With fewer than three
stance feet, or all of them on one line, the polygon has no inside and the
margin is minus the distance to the segment or point they span (<= 0).

Units: m.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError


def support_polygon(feet):
    """Vertices of the support polygon, counter-clockwise.

    Parameters
    ----------
    feet : 2D array_like, shape (m, 2) or (m, 3)
        Stance foot positions, m (z is ignored).

    Returns
    -------
    2D array, shape (v, 2)
        The hull's vertices (v >= 3); for a degenerate set the points
        themselves (v = m).
    """
    P = np.asarray(feet, dtype=float)[:, :2]
    if len(P) < 3:
        return P
    try:
        hull = ConvexHull(P)
    except QhullError:
        return P
    return P[hull.vertices]  # Qhull gives 2-D hull vertices counter-clockwise


def stability_margin(feet, com):
    """Signed distance (m) from the centre of mass's ground projection to the support polygon's edges.

    Parameters
    ----------
    feet : 2D array_like, shape (m, 2) or (m, 3)
        Stance foot positions, m.
    com : 1D array_like, shape (2,) or (3,)
        Centre of mass, m (z is ignored).

    Returns
    -------
    float
        > 0 inside (distance to the nearest edge), < 0 outside (minus the
        distance to the polygon), -inf with no stance foot.
    """
    P = np.asarray(feet, dtype=float)[:, :2]
    c = np.asarray(com, dtype=float)[:2]
    if len(P) == 0:
        return -np.inf
    if len(P) >= 3:
        try:
            hull = ConvexHull(P)
        except QhullError:
            hull = None
        if hull is not None:
            # Qhull's facets: unit outward normal n and offset b with n.x + b <= 0 inside.
            signed = hull.equations[:, :2] @ c + hull.equations[:, 2]
            if np.all(signed <= 0):
                return float(-signed.max())
            return -_distance_to_edges(c, P[hull.vertices], closed=True)
    return -_distance_to_edges(c, P, closed=False)


def _distance_to_edges(c, V, closed):
    """Distance from point ``c`` to the polyline (or, ``closed``, polygon) through ``V`` (shape (v, 2))."""
    if len(V) == 1:
        return float(np.linalg.norm(c - V[0]))
    if not closed:
        # Degenerate (collinear) feet: the segment between the two farthest apart.
        d = np.linalg.norm(V[:, None] - V[None, :], axis=2)
        i, j = np.unravel_index(np.argmax(d), d.shape)
        V = V[[i, j]]
    A = V
    B = np.roll(V, -1, axis=0) if closed else V[1:]
    A = A if closed else V[:-1]
    AB = B - A
    u = np.clip(np.einsum("ij,ij->i", c - A, AB) / np.maximum(np.einsum("ij,ij->i", AB, AB), 1e-300), 0.0, 1.0)
    return float(np.min(np.linalg.norm(A + u[:, None] * AB - c, axis=1)))


def stance_groups(stance):
    """The points of a walk grouped by which feet are down.

    Parameters
    ----------
    stance : 2D bool array, shape (N, m)

    Returns
    -------
    list of (1D bool array of shape (m,), 1D int array)
        Each set of stance feet that occurs, with the indices of its points in order.
    """
    stance = np.asarray(stance, dtype=bool)
    # One integer per row (a bit per foot): np.unique on rows of bools sorts them, many times slower.
    codes = stance.astype(np.int64) @ (np.int64(1) << np.arange(stance.shape[1], dtype=np.int64))
    values, first, group = np.unique(codes, return_index=True, return_inverse=True)
    order = np.argsort(group, kind="stable")
    bounds = np.searchsorted(group[order], np.arange(len(values) + 1))
    return [(stance[first[g]], order[bounds[g]:bounds[g + 1]]) for g in range(len(values))]


def stability_margins(feet, stance, com, tol=1e-9):
    """:func:`stability_margin` at every point of a walk at once (that function is the reference).

    Points with the same stance feet are taken together: the support
    polygon is found by Qhull at the first of them and then checked at
    every other (each foot strictly inside, or a strictly convex corner, by
    ``tol`` m^2 in the cross products); the margins where it holds are
    computed from its edges all at once, and the first point where it does
    not starts the next round. A polygon near degenerate (feet almost on
    one line) goes to :func:`stability_margin` point by point.

    Parameters
    ----------
    feet : 3D array, shape (6, N, 2) or (6, N, 3)
        Every foot at every point, m.
    stance : 2D bool array, shape (N, 6)
    com : 2D array, shape (N, 2) or (N, 3), m

    Returns
    -------
    1D array, shape (N,), m
    """
    feet = np.asarray(feet, dtype=float)[:, :, :2]
    com = np.asarray(com, dtype=float)[:, :2]
    stance = np.asarray(stance, dtype=bool)
    out = np.empty(len(com))
    for mask, pending in stance_groups(stance):
        P = np.moveaxis(feet[mask][:, pending], 0, 1)  # (rows, m, 2)
        c = com[pending]
        if mask.sum() < 3:
            out[pending] = [stability_margin(p, x) for p, x in zip(P, c)]
            continue
        while len(pending):
            done, margins = _margins_on_hull(P, c, tol)
            if not done[0]:
                # The first point's polygon is degenerate or not Qhull's: that point alone, by the reference.
                done[:] = False
                done[0] = True
                out[pending[0]] = stability_margin(P[0], c[0])
            else:
                out[pending[done]] = margins[done]
            keep = ~done
            pending, P, c = pending[keep], P[keep], c[keep]
    return out


def _margins_on_hull(P, c, tol):
    """Margins of points ``c`` (shape (r, 2)) over feet ``P`` (shape (r, m, 2)) on the hull of ``P[0]``.

    Returns
    -------
    ok : 1D bool array, shape (r,)
        Rows the hull of ``P[0]`` is checked to be the hull of.
    margins : 1D array, shape (r,), m
        Their margins (meaningless where not ``ok``).
    """
    r = len(P)
    try:
        order = ConvexHull(P[0]).vertices
    except QhullError:
        return np.zeros(r, dtype=bool), np.full(r, np.nan)
    V = P[:, order]  # (r, v, 2), counter-clockwise
    A, B = V, np.roll(V, -1, axis=1)
    AB = B - A
    # Every foot on the inner side of every edge, strictly unless it is the edge's own corner.
    rel = P[:, None, :, :] - A[:, :, None, :]  # (r, v, m, 2)
    cross = AB[:, :, None, 0] * rel[..., 1] - AB[:, :, None, 1] * rel[..., 0]
    own = np.zeros((len(order), P.shape[1]), dtype=bool)
    own[np.arange(len(order)), order] = True
    own[np.arange(len(order)), np.roll(order, -1)] = True
    ok = np.all((cross > tol) | own[None], axis=(1, 2))
    # Unit outward normals (right of each counter-clockwise edge) and the signed distances of c.
    def dot(a, b):  # over the last axis of length 2, written out (einsum is slow on such short rows)
        return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]

    length = np.sqrt(dot(AB, AB))
    n = np.stack([AB[..., 1], -AB[..., 0]], axis=2) / np.maximum(length, 1e-300)[..., None]
    Ac = c[:, None, :] - A
    signed = dot(n, Ac)
    inside = np.all(signed <= 0, axis=1)
    u = np.clip(dot(Ac, AB) / np.maximum(length ** 2, 1e-300), 0.0, 1.0)
    dist = np.min(np.linalg.norm(A + u[..., None] * AB - c[:, None, :], axis=2), axis=1)
    return ok, np.where(inside, -signed.max(axis=1), -dist)
