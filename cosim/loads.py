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


def link_com_positions(Q, lengths, rc):
    """Centres of mass of a leg's three links in its base frame, for many configurations.

    Parameters
    ----------
    Q : 2D array, shape (n, 3)
        Joint angles, rad.
    lengths : tuple of 3 floats
        L1, L2, L3, m.
    rc : 2D array, shape (3, 3)
        Row i: link i's centre of mass in its joint frame (x along the link,
        z on the axis of the joint that turns it), m.

    Returns
    -------
    3D array, shape (n, 3, 3)
        ``[k, i]``: link i's centre of mass at configuration k, m.
    """
    from cosim.kinematics import dh_table

    Q = np.asarray(Q, dtype=float)
    rc = np.asarray(rc, dtype=float)
    n = len(Q)
    F = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()  # frame i-1 in the base frame
    out = np.empty((n, 3, 3))
    for i, row in enumerate(dh_table(lengths)):
        th = Q[:, i] + row.theta_offset
        ct, st = np.cos(th), np.sin(th)
        # The joint frame of link i: frame i-1 turned by theta_i about its z.
        Rz = np.zeros((n, 4, 4))
        Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1] = ct, -st, st, ct
        Rz[:, 2, 2] = Rz[:, 3, 3] = 1.0
        J = F @ Rz
        out[:, i] = J[:, :3, :3] @ rc[i] + J[:, :3, 3]
        # On to frame i: Trans_z(d) Trans_x(a) Rot_x(alpha), the fixed rest of the DH row.
        ca, sa = np.cos(row.alpha), np.sin(row.alpha)
        fixed = np.array([[1.0, 0.0, 0.0, row.a], [0.0, ca, -sa, 0.0], [0.0, sa, ca, row.d], [0.0, 0.0, 0.0, 1.0]])
        F = J @ fixed
    return out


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
        Non-finite feet, centre of mass or weight give NaN forces (refused by :func:`cosim.walk.walk`).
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
