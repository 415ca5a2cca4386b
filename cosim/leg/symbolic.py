"""Symbolic derivation of the leg's kinematics with sympy, from the DH table.

Everything here is derived, not typed in: the DH rows are read from
:func:`cosim.leg.kinematics.dh_table` (the one place that defines the geometry),
each link transform is the product ``Rot_z Trans_z Trans_x Rot_x``, the
Jacobian is built by the direct method, and the singularity analysis is
proved by identities that sympy reduces to zero.

Symbols: joint angles ``theta_1..theta_3`` (rad, real) and link lengths
``L_1..L_3`` (m, positive); see :data:`THETA` and :data:`L`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import sympy as sp

from cosim.leg import kinematics
from cosim.leg.description import STUDY_LEG, Leg

#: Joint angles theta_1, theta_2, theta_3 (rad).
THETA = sp.symbols("theta_1:4", real=True)
#: Link lengths L_1, L_2, L_3 (m).
L = sp.symbols("L_1:4", positive=True)


def rot_z(theta):
    """Elementary homogeneous rotation about z by ``theta`` (sympy 4x4)."""
    c, s = sp.cos(theta), sp.sin(theta)
    return sp.Matrix([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def rot_x(alpha):
    """Elementary homogeneous rotation about x by ``alpha`` (sympy 4x4)."""
    c, s = sp.cos(alpha), sp.sin(alpha)
    return sp.Matrix([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def trans(x=0, y=0, z=0):
    """Elementary homogeneous translation (sympy 4x4; lengths in m)."""
    M = sp.eye(4)
    M[0, 3], M[1, 3], M[2, 3] = x, y, z
    return M


@dataclass(frozen=True)
class SymbolicDHRow:
    """One DH row with sympy entries: lengths in terms of :data:`L`, angles exact."""

    a: sp.Expr
    alpha: sp.Expr
    d: sp.Expr
    theta: sp.Expr


def symbolic_dh_table():
    """The DH table of :func:`cosim.leg.kinematics.dh_table`, with symbolic lengths.

    ``dh_table`` takes a leg of numbers, so its rows are probed: each of ``a`` and
    ``d`` is read as an affine function of (L1, L2, L3) from four evaluations,
    and the angles are recognised as rational multiples of pi. A table that
    is not of this form raises ValueError rather than being misread.

    Returns
    -------
    tuple of 3 SymbolicDHRow
    """
    base = np.ones(3)
    probes = [base] + [base + e for e in np.eye(3)]
    tables = [kinematics.dh_table(Leg(tuple(p))) for p in probes]
    rows = []
    for i in range(3):
        # Both helpers are called at once, inside this iteration: binding i late is what is meant.
        def affine(attr, i=i):
            v0 = getattr(tables[0][i], attr)
            coeff = [getattr(tables[1 + j][i], attr) - v0 for j in range(3)]
            const = v0 - sum(coeff)
            expr = sp.nsimplify(const, tolerance=1e-12) + sum(
                sp.nsimplify(c, tolerance=1e-12) * L[j] for j, c in enumerate(coeff))
            return sp.expand(expr)

        def angle(attr, i=i):
            values = {getattr(t[i], attr) for t in tables}
            if len(values) != 1:
                raise ValueError(f"DH row {i + 1}: {attr} depends on the link lengths")
            frac = sp.nsimplify(values.pop() / np.pi, tolerance=1e-12, rational=True)
            return frac * sp.pi

        rows.append(SymbolicDHRow(a=affine("a"), alpha=angle("alpha"), d=affine("d"),
                                  theta=THETA[i] + angle("theta_offset")))
    return tuple(rows)


@dataclass(frozen=True)
class Derivation:
    """The leg's kinematics, symbolically (all sympy objects).

    Attributes
    ----------
    table : tuple of 3 SymbolicDHRow
    factors : tuple of 3 tuples of 4 Matrix
        (Rot_z(theta_i), Trans_z(d_i), Trans_x(a_i), Rot_x(alpha_i)) per link.
    links : tuple of 3 Matrix (4x4)
        T_1^0, T_2^1, T_3^2: the products of ``factors``, simplified.
    frames : tuple of 4 Matrix (4x4)
        T_0^0, T_1^0, T_2^0, T_3^0.
    z, t : tuple of 4 Matrix (3x1)
        Joint axes z_0..z_3 (unit vectors) and frame origins t_0..t_3 (m),
        base frame.
    J : Matrix (6x3)
        Geometric Jacobian by the direct method.
    Jv : Matrix (3x3)
        Its linear rows (m/rad).
    det_Jv : Expr
        det(J_v), factorised (m^3).
    reach : Expr
        L1 + L2 cos theta_2 + L3 cos(theta_2 + theta_3): the foot's distance
        from the hip axis z_0, signed (m).
    """

    table: tuple
    factors: tuple
    links: tuple
    frames: tuple
    z: tuple
    t: tuple
    J: sp.Matrix
    Jv: sp.Matrix
    det_Jv: sp.Expr
    reach: sp.Expr


def _simplify_matrix(M):
    return M.applyfunc(sp.trigsimp)


@functools.lru_cache(maxsize=1)
def derive():
    """Derive transforms, axes, origins, Jacobian and det(J_v) from the DH table (a few seconds, cached).

    Returns
    -------
    Derivation
    """
    table = symbolic_dh_table()
    factors = tuple((rot_z(r.theta), trans(z=r.d), trans(x=r.a), rot_x(r.alpha)) for r in table)
    links = tuple(_simplify_matrix(f[0] * f[1] * f[2] * f[3]) for f in factors)
    frames = [sp.eye(4)]
    for A in links:
        frames.append(_simplify_matrix(frames[-1] * A))
    z = tuple(T[:3, 2] for T in frames)
    t = tuple(T[:3, 3] for T in frames)
    cols = []
    for i in range(3):
        # Revolute joint i: linear column z_{i-1} x (t_3 - t_{i-1}), angular column z_{i-1}.
        cols.append(sp.Matrix.vstack(z[i].cross(t[3] - t[i]), z[i]))
    J = _simplify_matrix(sp.Matrix.hstack(*cols))
    Jv = J[:3, :]
    det_Jv = sp.factor(sp.trigsimp(Jv.det()))
    t2, t3 = THETA[1], THETA[2]
    reach = L[0] + L[1] * sp.cos(t2) + L[2] * sp.cos(t2 + t3)
    return Derivation(table=table, factors=factors, links=links, frames=tuple(frames), z=z, t=t,
                      J=J, Jv=Jv, det_Jv=det_Jv, reach=reach)


def is_zero(expr):
    """Whether a sympy expression (or matrix) simplifies to exactly 0."""
    if isinstance(expr, sp.MatrixBase):
        return all(is_zero(e) for e in expr)
    return sp.simplify(sp.expand_trig(sp.expand(expr))) == 0


@dataclass(frozen=True)
class Singularities:
    """The rank analysis of J (6x3) and J_v (3x3), with the identities that prove it.

    Every ``identities`` entry is (statement, expression that is zero), and
    :func:`singularity_analysis` has checked that each simplifies to 0.

    Attributes
    ----------
    det_factored : Expr
        det J_v = L2 L3 sin(theta_3) * reach.
    identities : list of (str, Expr)
    rank_J_minor_sum : Expr
        Sum of squares of six 3x3 minors of J; equal to L2^2, never 0, so
        rank J = 3 at every configuration.
    """

    det_factored: sp.Expr
    identities: list
    rank_J_minor_sum: sp.Expr


@functools.lru_cache(maxsize=1)
def singularity_analysis():
    """Prove the rank structure of J and J_v symbolically.

    J_v's first column (hip) is ``reach * (-sin theta_1, cos theta_1, 0)``,
    normal to the leg's vertical plane; its second and third columns (knee,
    ankle) lie in that plane, where they form a 2x2 matrix of determinant
    ``-L2 L3 sin theta_3``; the ankle column never vanishes (its norm is L3).
    Hence rank J_v = 1 + [reach != 0] + [sin theta_3 != 0], and

    * rank 2 on the families theta_3 = k pi, and reach = 0 (foot on the hip axis);
    * rank 1 where both hold at once.

    For J (6x3), the sum of squares of the minors from rows (omega_z,
    omega_x or omega_y, one linear row) is L2^2 > 0: rank J = 3 everywhere.

    Returns
    -------
    Singularities

    Raises
    ------
    AssertionError
        If an identity does not simplify to zero (the derivation is wrong).
    """
    d = derive()
    t1, t2, t3 = THETA
    L1, L2, L3 = L
    Jv, J = d.Jv, d.J
    c1, c2, c3 = Jv[:, 0], Jv[:, 1], Jv[:, 2]
    normal = sp.Matrix([-sp.sin(t1), sp.cos(t1), 0])  # z_1: normal of the leg plane
    e_r = sp.Matrix([sp.cos(t1), sp.sin(t1), 0])  # horizontal direction in the leg plane
    e_z = sp.Matrix([0, 0, 1])
    plane = sp.Matrix([[e_r.dot(c2), e_r.dot(c3)], [e_z.dot(c2), e_z.dot(c3)]])
    det_factored = L2 * L3 * sp.sin(t3) * d.reach
    identities = [
        ("det J_v = L2 L3 sin(theta_3) (L1 + L2 cos theta_2 + L3 cos(theta_2 + theta_3))",
         d.det_Jv - det_factored),
        ("hip column = reach * z_1", c1 - d.reach * normal),
        ("knee column . z_1 = 0 (in the leg plane)", c2.dot(normal)),
        ("ankle column . z_1 = 0 (in the leg plane)", c3.dot(normal)),
        # (e_r, e_z, z_1) is a left-handed triad (e_r x e_z = -z_1), hence the sign.
        ("in-plane 2x2 determinant in (e_r, e_z) = -L2 L3 sin(theta_3)", plane.det() + L2 * L3 * sp.sin(t3)),
        ("|ankle column|^2 = L3^2 (never zero)", c3.dot(c3) - L3**2),
        ("foot position = reach * e_r - (L2 sin theta_2 + L3 sin(theta_2+theta_3)) e_z",
         d.t[3] - (d.reach * e_r - (L2 * sp.sin(t2) + L3 * sp.sin(t2 + t3)) * e_z)),
    ]
    minors = []
    for ang in (3, 4):
        for lin in range(3):
            minors.append(J.extract([5, ang, lin], [0, 1, 2]).det())
    minor_sum = sp.simplify(sum(m**2 for m in minors))
    identities.append(("sum of squares of the minors of rows (omega_z, omega_x|omega_y, v_k) = L2^2",
                       minor_sum - L2**2))
    for statement, expr in identities:
        assert is_zero(expr), f"identity failed: {statement}"
    return Singularities(det_factored=det_factored, identities=identities, rank_J_minor_sum=minor_sum)


@dataclass(frozen=True)
class SingularFamily:
    """A family of configurations where J_v loses rank (theta_1 is free in all of them).

    Attributes
    ----------
    name : str
        What happens to the leg.
    condition : str
        The equation defining the family.
    rank_Jv : int
        Rank of J_v on the family (at its generic points).
    example_q : tuple of 3 floats or None
        One configuration on the family (rad), or None if the family is empty
        for these lengths.
    """

    name: str
    condition: str
    rank_Jv: int
    example_q: tuple | None


def singular_families(leg=STUDY_LEG):
    """Every configuration family where J_v loses rank, for the link lengths (m) of ``leg`` (a Leg).

    Returns
    -------
    list of SingularFamily
        theta_3 = 0 (stretched), theta_3 = pi (folded), foot on the hip axis
        (rank 2), and the rank-1 intersections that exist for these lengths.
    """
    L1, L2, L3 = leg.lengths
    fams = [
        SingularFamily("leg stretched (knee-ankle-foot aligned)", "θ3 = 0 (mod 2π)", 2, (0.0, 0.3, 0.0)),
        SingularFamily("leg folded back on itself", "θ3 = π (mod 2π)", 2, (0.0, 0.3, np.pi)),
    ]
    on_axis = hip_axis_theta3(np.array([np.pi / 2]), leg)
    q_axis = None
    if np.isfinite(on_axis[0][0]):
        q_axis = (0.0, np.pi / 2, float(on_axis[0][0]))
    else:
        c2 = np.linspace(-1, 1, 2001)
        ok = np.abs(L1 + L2 * c2) <= L3
        if ok.any():
            t2 = float(np.arccos(c2[ok][0]))
            q_axis = (0.0, t2, float(hip_axis_theta3(np.array([t2]), leg)[0][0]))
    fams.append(SingularFamily("foot on the hip axis z0", "L1 + L2 cos θ2 + L3 cos(θ2+θ3) = 0", 2, q_axis))
    for t3, name, denom in ((0.0, "stretched leg with the foot on the hip axis", L2 + L3),
                            (np.pi, "folded leg with the foot on the hip axis", L2 - L3)):
        c2 = -L1 / denom if denom != 0 else np.inf
        q = (0.0, float(np.arccos(c2)), t3) if abs(c2) <= 1 else None
        sign = "+" if t3 == 0 else "−"
        fams.append(SingularFamily(name, f"θ3 = {'0' if t3 == 0 else 'π'} and cos θ2 = −L1 / (L2 {sign} L3)", 1, q))
    return fams


def hip_axis_theta3(theta2, leg=STUDY_LEG):
    """The foot-on-hip-axis curve solved for theta_3: both branches, in rad.

    ``L1 + L2 cos t2 + L3 cos(t2 + t3) = 0`` gives
    ``t3 = +/- arccos(-(L1 + L2 cos t2) / L3) - t2`` where the argument is in
    [-1, 1]; NaN elsewhere.

    Parameters
    ----------
    theta2 : 1D array, rad
    leg : Leg
        Its link lengths L1, L2, L3, m.

    Returns
    -------
    (plus, minus) : two 1D arrays like ``theta2``, rad
    """
    L1, L2, L3 = leg.lengths
    theta2 = np.asarray(theta2, dtype=float)
    u = -(L1 + L2 * np.cos(theta2)) / L3
    with np.errstate(invalid="ignore"):
        # 1e-12 of slack: at the ends of the theta_2 intervals |u| = 1 up to rounding, where the branches meet.
        phi = np.where(np.abs(u) <= 1.0 + 1e-12, np.arccos(np.clip(u, -1.0, 1.0)), np.nan)
    return phi - theta2, -phi - theta2


def hip_axis_theta2_intervals(leg=STUDY_LEG):
    """The theta_2 intervals in [0, 2 pi) where the foot of ``leg`` (a Leg) can reach the hip axis (rad).

    ``|L1 + L2 cos t2| <= L3``, i.e. cos t2 in [(-L3 - L1)/L2, (L3 - L1)/L2].

    Returns
    -------
    list of (lo, hi) pairs, rad; empty if the foot can never reach the axis
    """
    L1, L2, L3 = leg.lengths
    lo_c, hi_c = max((-L3 - L1) / L2, -1.0), min((L3 - L1) / L2, 1.0)
    if lo_c > hi_c:
        return []
    a, b = float(np.arccos(hi_c)), float(np.arccos(lo_c))  # 0 <= a <= b <= pi
    if np.isclose(b, np.pi) and np.isclose(a, 0.0):
        return [(0.0, 2 * np.pi)]
    if np.isclose(b, np.pi):
        return [(a, 2 * np.pi - a)]
    if np.isclose(a, 0.0):
        return [(-b, b)]
    return [(a, b), (2 * np.pi - b, 2 * np.pi - a)]


def lambdified(expr):
    """A numpy function of (theta_1, theta_2, theta_3, L1, L2, L3) evaluating ``expr``."""
    return sp.lambdify((*THETA, *L), expr, "numpy")
