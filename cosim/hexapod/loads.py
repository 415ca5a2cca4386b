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

#: Standard gravity, m/s^2 (the dynamic leg's default ``g``).
G = 9.80665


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
