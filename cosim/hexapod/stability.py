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

from cosim.errors import ConfigError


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
        legs = np.flatnonzero(mask)
        if len(legs) < 3:
            P = np.moveaxis(feet[mask][:, pending], 0, 1)  # (rows, m, 2)
            out[pending] = [stability_margin(p, x) for p, x in zip(P, com[pending])]
            continue
        # On 1D columns, one per foot and coordinate (gathering (rows, m, 2) blocks cost more than the margins).
        X, Y = [feet[j, pending, 0] for j in legs], [feet[j, pending, 1] for j in legs]
        cx, cy = com[pending, 0], com[pending, 1]
        while len(pending):
            done, margins = _margins_on_hull(X, Y, cx, cy, tol)
            if not done[0]:
                # The first point's polygon is degenerate or not Qhull's: that point alone, by the reference.
                done[:] = False
                done[0] = True
                out[pending[0]] = stability_margin(np.array([[x[0], y[0]] for x, y in zip(X, Y)]), (cx[0], cy[0]))
            else:
                out[pending[done]] = margins[done]
            keep = ~done
            pending, cx, cy = pending[keep], cx[keep], cy[keep]
            X, Y = [x[keep] for x in X], [y[keep] for y in Y]
    return out


def _margins_on_hull(X, Y, cx, cy, tol):
    """Margins of points (cx, cy) over feet (X[j], Y[j]) on the hull of the feet of the first row.

    Parameters
    ----------
    X, Y : lists of m 1D arrays, shape (r,)
        Each foot's x and y at every row, m.
    cx, cy : 1D arrays, shape (r,)
        The centre of mass at every row, m.

    Returns
    -------
    ok : 1D bool array, shape (r,)
        Rows the hull of the first row's feet is checked to be the hull of.
    margins : 1D array, shape (r,), m
        Their margins (meaningless where not ``ok``).
    """
    r = len(cx)
    try:
        order = ConvexHull(np.array([[x[0], y[0]] for x, y in zip(X, Y)])).vertices.tolist()
    except QhullError:
        return np.zeros(r, dtype=bool), np.full(r, np.nan)
    ok = np.ones(r, dtype=bool)
    inside = np.ones(r, dtype=bool)
    signed = dist = None  # the largest signed distance and the smallest distance, over the edges so far
    for e, a in enumerate(order):  # counter-clockwise edges a -> b
        b = order[(e + 1) % len(order)]
        abx, aby = X[b] - X[a], Y[b] - Y[a]
        # Every other foot strictly on the inner side of the edge.
        for j in range(len(X)):
            if j != a and j != b:
                ok &= abx * (Y[j] - Y[a]) - aby * (X[j] - X[a]) > tol
        # The unit outward normal (right of the edge) and the signed distance of c; the distance to the edge.
        length = np.sqrt(abx * abx + aby * aby)
        scale = np.maximum(length, 1e-300)
        acx, acy = cx - X[a], cy - Y[a]
        s = aby / scale * acx + (-abx / scale) * acy
        inside &= s <= 0
        u = np.clip((acx * abx + acy * aby) / np.maximum(length ** 2, 1e-300), 0.0, 1.0)
        ex, ey = X[a] + u * abx - cx, Y[a] + u * aby - cy
        d = np.sqrt(ex * ex + ey * ey)
        signed, dist = (s, d) if signed is None else (np.maximum(signed, s), np.minimum(dist, d))
    return ok, np.where(inside, -signed, -dist)


# -- gaits and plans the robot cannot stand on ------------------------------------------------------------

#: The fewest stance feet whose support polygon has an inside: fewer, and the body falls.
MIN_FEET = 3

#: What lets a walk that falls run anyway (for study): the walk option, as a person types it.
ALLOW = "--allow-falling"


class FallingError(ConfigError):
    """A gait or a plan that leaves the robot without static support: fewer than three feet, or a margin below 0."""


def support_fall(g, robot):
    """How gait ``g`` fails to hold ``robot`` up: the first phase with fewer than :data:`MIN_FEET` feet down, or None.

    Returns
    -------
    dict or None
        ``reason`` (one line), ``phase`` ([start, end] of the cycle, in cycles), ``legs_down`` (names).
    """
    for a, b, legs in g.support():
        if len(legs) < MIN_FEET:
            names = [robot.legs[i].name for i in legs]
            down = f"only {', '.join(names)} down" if names else "no foot down"
            return {"reason": f"gait {g.name!r} leaves {down} from phase {a:.3f} to {b:.3f} of its cycle "
                              f"(fewer than {MIN_FEET} feet)", "phase": [a, b], "legs_down": names}
    return None


def margin_fall(robot, time, stance, margin, cycle_time, tol=1e-9):
    """Where a planned walk's stability margin first falls below 0 (the body would tip), or None.

    Parameters
    ----------
    robot : Robot
    time : 1D array, shape (N,), s
    stance : 2D bool array, shape (N, 6)
    margin : 1D array, shape (N,), m
        The planned margin (:func:`stability_margins` of the planned feet and centre of mass).
    cycle_time : float
        The gait cycle, s (the phase is named with the time).

    Returns
    -------
    dict or None
        ``reason`` (one line), ``time_s``, ``phase`` (of the cycle, in cycles), ``legs_down`` (names),
        ``margin_m`` (the least margin, m).
    """
    below = np.flatnonzero(margin < -tol)
    if not len(below):
        return None
    k = int(below[0])
    worst = float(margin[below].min())
    names = [robot.legs[i].name for i in np.flatnonzero(stance[k])]
    phase = float(np.mod(time[k] / cycle_time, 1.0))
    return {"reason": f"the planned centre of mass leaves the support polygon at t = {time[k]:.3f} s (phase "
                      f"{phase:.3f} of the cycle, {', '.join(names) or 'no foot'} down; margin down to "
                      f"{1e3 * worst:.1f} mm)", "time_s": float(time[k]), "phase": phase, "legs_down": names,
            "margin_m": worst}


def refuse_fall(fall, allow):
    """``fall`` (of :func:`support_fall` or :func:`margin_fall`) as a :class:`FallingError`, unless ``allow``.

    Returns ``fall`` (None if the walk stands) for the walk's summary to say that it falls.
    """
    if fall is not None and not allow:
        raise FallingError(f"{fall['reason']}: the robot falls; choose another gait or pose, or pass {ALLOW} "
                           "to walk it for study")
    return fall
