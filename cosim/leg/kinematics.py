"""Kinematics of the three-joint hexapod leg, in the study's DH convention.

Conventions used throughout (SI, as inside every module of this package):

* lengths in metres, angles in radians;
* ``q`` is a 1D array of shape (3,): (theta_1, theta_2, theta_3) for hip,
  knee and ankle;
* ``leg`` is a :class:`cosim.leg.description.Leg` (its ``lengths``, L1, L2,
  L3 in m, are what these functions read), :data:`STUDY_LEG` by default; it
  was checked when made and is not checked again here (the master calls some
  of these every step);
* frames 0..3 are the DH frames of the study: frame 0 is the base frame fixed
  on the robot body, frame i is attached to link i, frame 3 is the foot.

The DH table lives in :func:`dh_table`, and everything else (the transforms,
the foot position, the Jacobian) is built from it, so that the table is the
single place that defines the leg's geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# The study's leg is defined in cosim.leg.description; re-exported here as the functions' default.
from cosim import tables
from cosim.leg.description import STUDY_LEG


@dataclass(frozen=True)
class DHRow:
    """One row of a DH table: ``A = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)``.

    Attributes
    ----------
    a : float
        Link length along x_i, in m.
    alpha : float
        Link twist about x_i, in rad.
    d : float
        Link offset along z_{i-1}, in m.
    theta_offset : float
        Constant added to the joint variable, in rad (0 for this leg).
    """

    a: float
    alpha: float
    d: float = 0.0
    theta_offset: float = 0.0


def dh_table(leg=STUDY_LEG):
    """The leg's DH table (study, Table 1), one :class:`DHRow` per joint.

    Parameters
    ----------
    leg : Leg
        Its link lengths (L1, L2, L3), in m.

    Returns
    -------
    tuple of 3 DHRow
    """
    return tuple(DHRow(a=L, alpha=alpha) for L, alpha in zip(leg.lengths, tables.DH_ALPHA))


def dh_transform(row: DHRow, theta: float) -> np.ndarray:
    """Homogeneous transform T_i^{i-1} of one DH row at joint angle ``theta`` (rad).

    Returns
    -------
    T : 2D array, shape (4, 4)
        Rotation block dimensionless, translation column in m.
    """
    th = theta + row.theta_offset
    ct, st = np.cos(th), np.sin(th)
    ca, sa = np.cos(row.alpha), np.sin(row.alpha)
    # Product Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha), written out.
    return np.array(
        [
            [ct, -st * ca, st * sa, row.a * ct],
            [st, ct * ca, -ct * sa, row.a * st],
            [0.0, sa, ca, row.d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def link_transforms(q, leg=STUDY_LEG):
    """The three link transforms (T_1^0, T_2^1, T_3^2), each of shape (4, 4)."""
    q = _angles(q)
    return tuple(dh_transform(row, th) for row, th in zip(dh_table(leg), q))


def frame_transforms(q, leg=STUDY_LEG):
    """Transforms of every frame in the base frame: (T_0^0, T_1^0, T_2^0, T_3^0).

    Returns
    -------
    tuple of 4 arrays, each of shape (4, 4)
    """
    frames = [np.eye(4)]
    for A in link_transforms(q, leg):
        frames.append(frames[-1] @ A)
    return tuple(frames)


def forward_kinematics(q, leg=STUDY_LEG) -> np.ndarray:
    """Foot transform T_3^0 (shape (4, 4); translation in m)."""
    return frame_transforms(q, leg)[-1]


def foot_position(q, leg=STUDY_LEG) -> np.ndarray:
    """Foot (frame 3 origin) position in the base frame, shape (3,), in m."""
    return forward_kinematics(q, leg)[:3, 3]


def frame_origins(q, leg=STUDY_LEG) -> np.ndarray:
    """Origins t_0..t_3 of the four frames in the base frame, shape (4, 3), in m."""
    return np.array([T[:3, 3] for T in frame_transforms(q, leg)])


def geometric_jacobian(q, leg=STUDY_LEG) -> np.ndarray:
    """Geometric Jacobian of the foot in the base frame, by the direct method.

    Column i is ``[z_{i-1} x (t_3 - t_{i-1}); z_{i-1}]`` for revolute joint i.

    Returns
    -------
    J : 2D array, shape (6, 3)
        Rows 0-2: linear velocity per joint speed (m/rad); rows 3-5: angular
        velocity per joint speed (dimensionless).
    """
    frames = frame_transforms(q, leg)
    t_n = frames[-1][:3, 3]
    J = np.empty((6, 3))
    for i in range(3):
        z = frames[i][:3, 2]
        t = frames[i][:3, 3]
        J[:3, i] = np.cross(z, t_n - t)
        J[3:, i] = z
    return J


def linear_jacobian(q, leg=STUDY_LEG) -> np.ndarray:
    """Linear part J_v of the Jacobian, closed form of the study's ``inv_jacobian``.

    This is the 3x3 matrix the controller solves with; it equals rows 0-2 of
    :func:`geometric_jacobian` (a test checks that).

    Returns
    -------
    Jv : 2D array, shape (3, 3), in m/rad
    """
    c1, s1, reach, ((a, b), (c, d)) = linear_jacobian_factors(q, leg)
    # J_v = R B written out (see linear_jacobian_factors).
    return np.array(
        [
            [-s1 * reach, c1 * a, c1 * b],
            [c1 * reach, s1 * a, s1 * b],
            [0.0, c, d],
        ]
    )


def linear_jacobian_factors(q, leg=STUDY_LEG):
    """J_v factored as ``R(theta_1) B``: a rotation about z_0 times a block-diagonal matrix.

    The hip turns the leg's vertical plane about z_0; the knee and ankle move
    the foot inside that plane. With the unit vectors ``e_t = (-s1, c1, 0)``
    (horizontal, normal to the leg's plane: where the hip swings the foot),
    ``e_r = (c1, s1, 0)`` (horizontal, in the plane) and ``e_z = (0, 0, 1)``
    as the columns of the rotation ``R`` (s1, c1 = sin, cos theta_1)::

        J_v = R B,   B = [[reach, 0, 0],
                          [0,     a, b],
                          [0,     c, d]]

    ``reach`` (m) is the foot's horizontal distance from the hip axis (signed:
    negative behind it) and ``A = [[a, b], [c, d]]`` (m/rad) is the planar
    Jacobian of knee and ankle in (e_r, e_z). Since R is orthogonal, J_v's
    singular values are ``|reach|`` and those of A, ``det A = -L2 L3 sin theta_3``,
    and any least-squares problem in J_v splits into a scalar one and a 2x2 one
    (the closed-loop controller uses this instead of a 3x3 SVD per step).

    Parameters
    ----------
    q : 1D array_like, shape (3,)
        Joint angles in rad.
    leg : Leg
        Its link lengths (L1, L2, L3), in m.

    Returns
    -------
    c1, s1 : float
        cos theta_1 and sin theta_1.
    reach : float
        In m/rad (the hip's column of B: foot speed per hip speed).
    A : tuple of 2 tuples of 2 floats
        ((a, b), (c, d)) in m/rad.
    """
    L1, L2, L3 = leg.lengths
    t1, t2, t3 = _angles(q).tolist()
    return jacobian_factors(t1, t2, t3, L1, L2, L3)


def jacobian_factors(t1, t2, t3, L1, L2, L3):
    """:func:`linear_jacobian_factors` on Python floats, unchecked: the per-step path of the controllers.

    Parameters
    ----------
    t1, t2, t3 : float
        Joint angles, rad.
    L1, L2, L3 : float
        Link lengths, m (positive; not checked here).

    Returns
    -------
    As :func:`linear_jacobian_factors`.
    """
    # Python floats and math: the master calls this every step, and numpy's
    # per-call overhead on scalars was most of its cost (make bench); the
    # arithmetic is the same IEEE double arithmetic.
    s2, c2 = math.sin(t2), math.cos(t2)
    s23, c23 = math.sin(t2 + t3), math.cos(t2 + t3)
    reach = L1 + L3 * c23 + L2 * c2  # horizontal distance foot - hip axis
    height = L3 * s23 + L2 * s2
    return math.cos(t1), math.sin(t1), reach, ((-height, -L3 * s23), (-L3 * c23 - L2 * c2, -L3 * c23))


def det_linear_jacobian(q, leg=STUDY_LEG) -> float:
    """det(J_v) in m^3; factorised: L2 L3 sin(theta_3) (L1 + L2 cos theta_2 + L3 cos(theta_2+theta_3))."""
    L1, L2, L3 = leg.lengths
    _, t2, t3 = _angles(q).tolist()
    return float(L2 * L3 * math.sin(t3) * (L1 + L2 * math.cos(t2) + L3 * math.cos(t2 + t3)))


def det_linear_jacobian_all(Q, leg=STUDY_LEG) -> np.ndarray:
    """:func:`det_linear_jacobian` at many configurations at once (the reference is that scalar function).

    Parameters
    ----------
    Q : 2D array_like, shape (n, 3)
        Joint angles, rad (not checked: the rows a run recorded).

    Returns
    -------
    1D array, shape (n,), m^3
    """
    L1, L2, L3 = leg.lengths
    Q = np.asarray(Q, dtype=float).reshape(-1, 3)
    t2, t3 = Q[:, 1], Q[:, 2]
    return L2 * L3 * np.sin(t3) * (L1 + L2 * np.cos(t2) + L3 * np.cos(t2 + t3))


def manipulability(q, leg=STUDY_LEG) -> float:
    """Yoshikawa manipulability sqrt(det(J_v J_v^T)) = |det J_v|, in m^3."""
    Jv = linear_jacobian(q, leg)
    return float(np.sqrt(max(np.linalg.det(Jv @ Jv.T), 0.0)))


def smallest_singular_value(q, leg=STUDY_LEG) -> float:
    """Smallest singular value of J_v, in m/rad: the worst-case foot speed per joint speed."""
    return float(np.linalg.svd(linear_jacobian(q, leg), compute_uv=False)[-1])


def matrix_rank(J, leg=STUDY_LEG) -> int:
    """Numerical rank of a Jacobian, with a tolerance scaled to the leg's size.

    The tolerance is 1e-9 of the total leg length (m/rad) for linear rows; the
    angular rows are dimensionless, so the tolerance is applied to singular
    values of a matrix whose linear rows are divided by the leg length.
    """
    J = np.asarray(J, dtype=float)
    scale = float(leg.reach)
    Js = J.copy()
    Js[:3] /= scale
    return int(np.linalg.matrix_rank(Js, tol=1e-9))


def reachable(p, leg=STUDY_LEG) -> bool:
    """Whether the foot position ``p`` (shape (3,), m) is in the leg's workspace.

    The hip rotates the knee's vertical plane about z_0; in that plane the
    ankle circle of radius L2 around the knee and the foot circle of radius L3
    must meet, for either hip branch (knee towards or away from the foot).
    """
    L1, L2, L3 = leg.lengths
    p = np.asarray(p, dtype=float)
    r = float(np.hypot(p[0], p[1]))
    lo, hi = abs(L2 - L3), L2 + L3
    eps = 1e-12
    for rho in (r - L1, -r - L1):
        d = float(np.hypot(rho, p[2]))
        if lo - eps <= d <= hi + eps:
            return True
    return False


def reachable_all(P, leg=STUDY_LEG) -> np.ndarray:
    """:func:`reachable` at many foot positions at once (the reference is that scalar function).

    Parameters
    ----------
    P : 2D array_like, shape (n, 3)
        Foot positions, m.

    Returns
    -------
    1D bool array, shape (n,)
    """
    L1, L2, L3 = leg.lengths
    P = np.asarray(P, dtype=float).reshape(-1, 3)
    r = np.hypot(P[:, 0], P[:, 1])
    lo, hi = abs(L2 - L3), L2 + L3
    eps = 1e-12
    ok = np.zeros(len(P), dtype=bool)
    for rho in (r - L1, -r - L1):
        d = np.hypot(rho, P[:, 2])
        ok |= (lo - eps <= d) & (d <= hi + eps)
    return ok


def row_norms(D):
    """``np.linalg.norm(D, axis=-1)`` of 3-vectors (shape (..., 3)), the same values, summed on components.

    (numpy's norm over a last axis of 3 is several times slower.)
    """
    return np.sqrt(D[..., 0] * D[..., 0] + D[..., 1] * D[..., 1] + D[..., 2] * D[..., 2])


def _angles(q):
    # Fast path for the master's per-step call with a (3,) float64 array.
    if type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (3,):
        a, b, c = q.tolist()
        if math.isfinite(a) and math.isfinite(b) and math.isfinite(c):
            return q
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.shape != (3,):
        raise ValueError(f"joint angles must have shape (3,), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"joint angles must be finite, got {q.tolist()}")
    return q


def inverse_kinematics(p, leg=STUDY_LEG) -> np.ndarray:
    """Every joint configuration that puts the foot at ``p``, in closed form.

    The hip angle turns the leg's vertical plane towards the foot (knee
    towards it, ``theta_1 = atan2(y, x)``) or away from it (``theta_1 + pi``,
    the foot behind the hip axis); in that plane the knee and ankle solve
    the planar two-link problem, elbow up or down (``theta_3`` of either
    sign). A point on the workspace boundary (leg stretched or folded, theta_3
    = 0 or pi) gives coincident solutions; they are kept, not merged.

    Parameters
    ----------
    p : 1D array_like, shape (3,)
        Foot position in the base frame, in m.
    leg : Leg
        Its link lengths (L1, L2, L3), in m.

    Returns
    -------
    Q : 2D array, shape (m, 3), 0 <= m <= 4
        The solutions (rad), each angle in (-pi, pi]; m = 0 if ``p`` is out
        of reach. On the hip axis (x = y = 0) theta_1 is arbitrary and 0 is
        returned for it.
    """
    p = np.asarray(p, dtype=float).reshape(-1)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(f"foot position must be three finite numbers in m, got {p.tolist()}")
    Q = inverse_kinematics_all(p[None, :], leg)[0]
    return Q[np.all(np.isfinite(Q), axis=1)]


def inverse_kinematics_all(P, leg=STUDY_LEG) -> np.ndarray:
    """The four inverse-kinematics branches at many foot positions at once.

    Parameters
    ----------
    P : 2D array_like, shape (n, 3)
        Foot positions in the base frame, in m.

    Returns
    -------
    Q : 3D array, shape (n, 4, 3)
        Joint angles (rad, each in (-pi, pi]) of the branches (hip towards
        the foot, elbow +), (towards, -), (away, +), (away, -); NaN where a
        branch does not reach the point. See :func:`inverse_kinematics`.
    """
    return _branches(P, leg, range(4))


def inverse_kinematics_branch(P, leg, branch) -> np.ndarray:
    """One branch of :func:`inverse_kinematics_all` at many foot positions: the same values, a quarter of the work.

    Parameters
    ----------
    P : 2D array_like, shape (n, 3)
        Foot positions in the base frame, in m.
    branch : int
        0 to 3, in the order of :func:`inverse_kinematics_all`.

    Returns
    -------
    2D array, shape (n, 3)
        Joint angles, rad; NaN where the branch does not reach the point.
    """
    return _branches(P, leg, (int(branch),))[:, 0]


def _branches(P, leg, branches):
    """The inverse-kinematics ``branches`` (indices 0..3) at foot positions ``P``: shape (n, len(branches), 3)."""
    L1, L2, L3 = leg.lengths
    P = np.asarray(P, dtype=float).reshape(-1, 3)
    r = np.hypot(P[:, 0], P[:, 1])
    h = -P[:, 2]  # foot z = -(L2 sin theta_2 + L3 sin(theta_2 + theta_3))
    hip = np.where(r > 0, np.arctan2(P[:, 1], P[:, 0]), 0.0)
    tol = 1e-12 * (L1 + L2 + L3) / min(L2, L3)
    branches = list(branches)
    out = np.empty((P.shape[0], len(branches), 3))
    for b in (0, 1):
        columns = [(branches.index(2 * b + e), e) for e in (0, 1) if 2 * b + e in branches]
        if not columns:
            continue
        theta1, rho = (hip, r - L1) if b == 0 else (_wrap(hip + np.pi), -r - L1)
        c3 = (rho**2 + h**2 - L2**2 - L3**2) / (2.0 * L2 * L3)
        ok = np.abs(c3) <= 1.0 + tol
        a3 = np.arccos(np.clip(c3, -1.0, 1.0))
        toward = np.arctan2(h, rho)
        for col, e in columns:
            theta3 = a3 if e == 0 else -a3
            theta2 = toward - np.arctan2(L3 * np.sin(theta3), L2 + L3 * np.cos(theta3))
            # Written column by column and masked after (no stacking, no boolean gather).
            out[:, col, 0] = theta1
            out[:, col, 1] = _wrap(theta2)
            out[:, col, 2] = _wrap(theta3)
            out[~ok, col] = np.nan
    return out


def _wrap(a):
    """Angle(s) ``a`` (rad) mapped into (-pi, pi]."""
    return -((np.pi - np.asarray(a, dtype=float)) % (2.0 * np.pi) - np.pi)


def link_com_positions(Q, leg, rc):
    """Centres of mass of a leg's three links in its base frame, for many configurations.

    Parameters
    ----------
    Q : 2D array, shape (n, 3)
        Joint angles, rad.
    leg : Leg
        Its link lengths L1, L2, L3, m.
    rc : 2D array, shape (3, 3)
        Row i: link i's centre of mass in its joint frame (x along the link,
        z on the axis of the joint that turns it), m.

    Returns
    -------
    3D array, shape (n, 3, 3)
        ``[k, i]``: link i's centre of mass at configuration k, m.
    """
    rc = np.asarray(rc, dtype=float)
    out = np.empty((len(Q), 3, 3))
    for i, (x, y, z, t) in enumerate(_joint_frames(Q, leg)):
        for c in range(3):
            out[:, i, c] = x[c] * rc[i, 0] + y[c] * rc[i, 1] + z[c] * rc[i, 2] + t[c]
    return out


def link_mass_moment(Q, leg, rc, masses):
    """``sum_i m_i c_i``: the links' masses times their centres of mass, summed, for many configurations.

    What a centre of mass of the whole robot needs of a leg, without the
    three positions of :func:`link_com_positions` (equal to summing those).

    Parameters
    ----------
    Q : 2D array, shape (n, 3)
        Joint angles, rad.
    leg : Leg
    rc : 2D array, shape (3, 3)
        As for :func:`link_com_positions`, m.
    masses : sequence of 3 floats
        The links' masses, kg.

    Returns
    -------
    2D array, shape (n, 3), kg m
    """
    rc = np.asarray(rc, dtype=float).tolist()
    total = [0.0, 0.0, 0.0]
    for i, (x, y, z, t) in enumerate(_joint_frames(Q, leg)):
        m, (r0, r1, r2) = float(masses[i]), rc[i]
        for c in range(3):
            total[c] = _sum(total[c], _mul(m, _sum(_mul(x[c], r0), _mul(y[c], r1), _mul(z[c], r2), t[c])))
    out = np.empty((len(Q), 3))
    for c in range(3):
        out[:, c] = total[c]
    return out


def _is_zero(v):
    return isinstance(v, float) and v == 0.0  # a constant (Python or numpy float), never an array


def _mul(a, b):
    """``a * b`` where either may be a constant: an exact 0 or 1 factor costs no array operation.

    For finite values the result equals the product (up to the sign of a zero).
    """
    if _is_zero(a) or _is_zero(b):
        return 0.0
    if isinstance(a, float) and a == 1.0:
        return b
    if isinstance(b, float) and b == 1.0:
        return a
    return a * b


def _sum(*terms):
    """``terms[0] + terms[1] + ...`` left to right, the constant zeros left out (the same sum for finite values)."""
    out = None
    for term in terms:
        if _is_zero(term):
            continue
        out = term if out is None else out + term
    return 0.0 if out is None else out


def _sub(a, b):
    """``a - b``, a constant zero on either side costing no array operation."""
    if _is_zero(b):
        return a
    return -b if _is_zero(a) else a - b


def _joint_frames(Q, leg):
    """Each link's joint frame (frame i-1 turned by theta_i) in the base frame, for many configurations.

    Yields, for links 1..3, its axes x, y, z and origin t, each a tuple of its
    three components: a 1D array of shape (n,) each, or a Python float while
    the component is still a constant of the base frame. The DH products
    written on components, since batched 4x4 matrix products were most of a
    walk's results assembly; the constants stay out of the arrays (they were
    half of what was left), with the same values.
    """
    Q = np.asarray(Q, dtype=float)
    z, t = (0.0, 0.0, 1.0), (0.0, 0.0, 0.0)
    for i, row in enumerate(dh_table(leg)):
        th = Q[:, i] + row.theta_offset if row.theta_offset else Q[:, i]
        ct, st = np.cos(th), np.sin(th)
        if i == 0:
            # The base frame's own axes turned: the same values as the products below, without them.
            x, y = (ct, st, 0.0), (-st, ct, 0.0)
        else:
            x, y = (tuple(_sum(_mul(a, ct), _mul(b, st)) for a, b in zip(x, y)),
                    tuple(_sub(_mul(b, ct), _mul(a, st)) for a, b in zip(x, y)))
        yield x, y, z, t
        # On to frame i: Trans_z(d) Trans_x(a) Rot_x(alpha), the fixed rest of the DH row.
        ca, sa = float(np.cos(row.alpha)), float(np.sin(row.alpha))
        t = tuple(_sum(tc, _mul(xc, row.a), _mul(zc, row.d)) for tc, xc, zc in zip(t, x, z))
        y, z = (tuple(_sum(_mul(yc, ca), _mul(zc, sa)) for yc, zc in zip(y, z)),
                tuple(_sub(_mul(zc, ca), _mul(yc, sa)) for yc, zc in zip(y, z)))


def leg_frame_origins(Q, lengths):
    """Origins of a leg's four DH frames in its base frame, for many legs and configurations at once.

    The leg's DH table (:func:`cosim.leg.kinematics.dh_table`: alpha = -pi/2, 0, 0; no offsets) written
    out: the hip turns the leg's plane by theta_1, knee and ankle fold it, so the origins are
    ``(r c_1, r s_1, z)`` with ``r = L1 + L2 c_2 + L3 c_23`` and ``z = -(L2 s_2 + L3 s_23)``, built up link by
    link. The loop calls it every step for the six feet: one numpy expression instead of six chains of
    4x4 products.

    Parameters
    ----------
    Q : array_like, shape (..., 3)
        Joint angles, rad.
    lengths : array_like, shape (..., 3)
        Link lengths L1, L2, L3, m (broadcast against ``Q``).

    Returns
    -------
    ndarray, shape (..., 4, 3)
        The origins t_0..t_3, m.
    """
    Q = np.asarray(Q, dtype=float)
    L = np.broadcast_to(np.asarray(lengths, dtype=float), Q.shape)
    t1, t2, t23 = Q[..., 0], Q[..., 1], Q[..., 1] + Q[..., 2]
    r = np.stack([np.zeros_like(t1), L[..., 0], L[..., 0] + L[..., 1] * np.cos(t2),
                  L[..., 0] + L[..., 1] * np.cos(t2) + L[..., 2] * np.cos(t23)], axis=-1)
    z = np.stack([np.zeros_like(t1), np.zeros_like(t1), -L[..., 1] * np.sin(t2),
                  -L[..., 1] * np.sin(t2) - L[..., 2] * np.sin(t23)], axis=-1)
    return np.stack([r * np.cos(t1)[..., None], r * np.sin(t1)[..., None], z], axis=-1)


def feet_in_leg_frames(Q, lengths):
    """The feet of :func:`leg_frame_origins` alone (its t_3), shape (n, 3), m, for ``Q`` and ``lengths`` (n, 3).

    The same formula in fewer numpy calls: the loop runs it every step.
    """
    angles = Q.copy()
    angles[:, 2] += Q[:, 1]
    c, s = np.cos(angles), np.sin(angles)
    r = lengths[:, 0] + lengths[:, 1] * c[:, 1] + lengths[:, 2] * c[:, 2]
    return np.column_stack([r * c[:, 0], r * s[:, 0], -(lengths[:, 1] * s[:, 1] + lengths[:, 2] * s[:, 2])])
