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
