"""The sympy derivation against the study's printed expressions (typed here again, from the
study's text) and against the numeric code; the singularity analysis against numeric ranks."""

import numpy as np
import pytest
import sympy as sp

from cosim.leg import kinematics as kin
from cosim.leg import study, symbolic
from cosim.leg.description import Leg
from cosim.report import analysis

t1, t2, t3 = symbolic.THETA
L1, L2, L3 = symbolic.L
c, s = sp.cos, sp.sin
RNG = np.random.default_rng(7)
Q = RNG.uniform(-2 * np.pi, 2 * np.pi, size=(30, 3))
LEN = RNG.uniform(0.02, 0.2, size=(30, 3))
#: The study's leg and two others, for the singular families.
LEGS = [kin.STUDY_LEG, Leg((0.05, 0.12, 0.10)), Leg((0.02, 0.15, 0.08))]


@pytest.fixture(scope="module")
def d():
    return symbolic.derive()


def zero(expr):
    return symbolic.is_zero(expr)


def test_dh_table_is_read_from_the_numeric_table():
    rows = symbolic.symbolic_dh_table()
    assert [r.a for r in rows] == [L1, L2, L3]
    assert [r.alpha for r in rows] == [-sp.pi / 2, 0, 0]
    assert [r.d for r in rows] == [0, 0, 0]
    assert [r.theta for r in rows] == [t1, t2, t3]


def test_link_transforms_equal_the_studys_products(d):
    # The study's four factors of T_1^0 and the three products, as printed.
    assert d.factors[0][3] == sp.Matrix([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]])
    assert d.factors[0][2] == sp.Matrix([[1, 0, 0, L1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    T10 = sp.Matrix([[c(t1), 0, -s(t1), L1 * c(t1)], [s(t1), 0, c(t1), L1 * s(t1)], [0, -1, 0, 0], [0, 0, 0, 1]])
    T21 = sp.Matrix([[c(t2), -s(t2), 0, L2 * c(t2)], [s(t2), c(t2), 0, L2 * s(t2)], [0, 0, 1, 0], [0, 0, 0, 1]])
    T32 = sp.Matrix([[c(t3), -s(t3), 0, L3 * c(t3)], [s(t3), c(t3), 0, L3 * s(t3)], [0, 0, 1, 0], [0, 0, 0, 1]])
    for got, printed in zip(d.links, (T10, T21, T32)):
        assert zero(got - printed)


def test_T20_T30_and_origins_equal_the_study(d):
    sig = L1 + L2 * c(t2)
    T20 = sp.Matrix([[c(t1) * c(t2), -c(t1) * s(t2), -s(t1), c(t1) * sig],
                     [c(t2) * s(t1), -s(t1) * s(t2), c(t1), s(t1) * sig],
                     [-s(t2), -c(t2), 0, -L2 * s(t2)], [0, 0, 0, 1]])
    sig = L1 + L3 * c(t2 + t3) + L2 * c(t2)
    T30 = sp.Matrix([[c(t2 + t3) * c(t1), -s(t2 + t3) * c(t1), -s(t1), c(t1) * sig],
                     [c(t2 + t3) * s(t1), -s(t2 + t3) * s(t1), c(t1), s(t1) * sig],
                     [-s(t2 + t3), -c(t2 + t3), 0, -L3 * s(t2 + t3) - L2 * s(t2)], [0, 0, 0, 1]])
    assert zero(d.frames[2] - T20) and zero(d.frames[3] - T30)
    assert zero(d.frames[2] - study.T20) and zero(d.frames[3] - study.T30)
    for i in (1, 2, 3):
        assert zero(d.z[i] - sp.Matrix([-s(t1), c(t1), 0]))
    assert zero(d.t[2] - sp.Matrix([L1 * c(t1) + L2 * c(t1) * c(t2), L1 * s(t1) + L2 * c(t2) * s(t1), -L2 * s(t2)]))
    assert zero(d.t[3] - T30[:3, 3])


def test_jacobian_and_determinant_equal_the_study(d):
    sig1 = L3 * s(t2 + t3) + L2 * s(t2)
    sig3 = L3 * c(t2 + t3)
    sig2 = L1 + sig3 + L2 * c(t2)
    J = sp.Matrix([[-s(t1) * sig2, -c(t1) * sig1, -L3 * s(t2 + t3) * c(t1)],
                   [c(t1) * sig2, -s(t1) * sig1, -L3 * s(t2 + t3) * s(t1)],
                   [0, -sig3 - L2 * c(t2), -sig3],
                   [0, -s(t1), -s(t1)], [0, c(t1), c(t1)], [1, 0, 0]])
    assert zero(d.J - J) and zero(d.J - study.J)
    det = L2 * L3 * (L3 * s(t2) * c(t3) ** 2 + L3 * c(t2) * s(t3) * c(t3) + L1 * s(t3) - L3 * s(t2)
                     + L2 * c(t2) * s(t3))
    # The study's det(J) is det(J_v) itself, with the same sign.
    assert zero(d.det_Jv - det) and not zero(d.det_Jv + det)
    assert zero(d.det_Jv - L2 * L3 * s(t3) * (L1 + L2 * c(t2) + L3 * c(t2 + t3)))
    assert analysis.analyse().det_sign_vs_study == 1


@pytest.mark.parametrize("i", range(len(Q)))
def test_symbolic_results_equal_the_numeric_code(d, i):
    q, Ls = Q[i], LEN[i]
    args = (*q, *Ls)
    for k in range(4):
        T = np.array(symbolic.lambdified(d.frames[k])(*args), dtype=float)
        np.testing.assert_allclose(T, kin.frame_transforms(q, Leg(Ls))[k], atol=1e-12)
    J = np.array(symbolic.lambdified(d.J)(*args), dtype=float)
    np.testing.assert_allclose(J, kin.geometric_jacobian(q, Leg(Ls)), atol=1e-12)
    assert float(symbolic.lambdified(d.det_Jv)(*args)) == pytest.approx(
        np.linalg.det(kin.linear_jacobian(q, Leg(Ls))), abs=1e-15)


def test_singularity_identities_hold_and_rank_of_J_is_always_3():
    sing = symbolic.singularity_analysis()
    assert len(sing.identities) == 8
    assert zero(sing.rank_J_minor_sum - L2**2)
    for q, Ls in zip(Q, LEN):
        assert kin.matrix_rank(kin.geometric_jacobian(q, Leg(Ls)), Leg(Ls)) == 3


@pytest.mark.parametrize("leg", LEGS)
def test_every_singular_family_has_the_rank_it_claims(leg):
    fams = symbolic.singular_families(leg)
    assert [f.rank_Jv for f in fams] == [2, 2, 2, 1, 1]
    for f in fams:
        if f.example_q is None:
            continue
        for theta1 in (0.0, 1.1, -2.5):  # theta_1 is free on every family
            q = (theta1, *f.example_q[1:])
            assert kin.matrix_rank(kin.linear_jacobian(q, leg), leg) == f.rank_Jv, f.name
            assert kin.matrix_rank(kin.geometric_jacobian(q, leg), leg) == 3
    # The stretched-leg-on-axis family exists whenever L1 < L2 + L3; the folded one needs L1 <= |L2 - L3|.
    L1_, L2_, L3_ = leg.lengths
    assert (fams[3].example_q is not None) == (L1_ <= L2_ + L3_)
    assert (fams[4].example_q is not None) == (L2_ != L3_ and L1_ <= abs(L2_ - L3_))


def test_study_rank_claim_is_wrong_for_Jv_rank_one_exists():
    q = symbolic.singular_families()[3].example_q
    # Stretched (theta_3 = 0) with the foot on the hip axis: L1 + (L2 + L3) cos theta_2 = 0, the study's 50/100/100 mm.
    assert np.rad2deg(q[1]) == pytest.approx(np.rad2deg(np.arccos(-0.05 / (0.10 + 0.10))), abs=1e-9)
    Jv = kin.linear_jacobian(q)
    assert np.linalg.svd(Jv, compute_uv=False)[1] < 1e-15
    np.testing.assert_allclose(kin.foot_position(q)[:2], 0.0, atol=1e-15)  # foot on the hip axis


@pytest.mark.parametrize("leg", LEGS)
def test_hip_axis_curve_is_exact(leg):
    A, B, C = leg.lengths
    intervals = symbolic.hip_axis_theta2_intervals(leg)
    assert intervals  # L1 < L2 + L3 for each: the foot does reach the axis, so the loop below runs
    for lo, hi in intervals:
        t = np.linspace(lo, hi, 201)
        for branch in symbolic.hip_axis_theta3(t, leg):
            assert np.all(np.isfinite(branch))
            np.testing.assert_allclose(A + B * np.cos(t) + C * np.cos(t + branch), 0.0, atol=1e-12)
    # Outside the intervals the foot cannot reach the axis.
    t = np.linspace(0, 2 * np.pi, 2001)
    inside = np.abs(A + B * np.cos(t)) <= C
    assert np.array_equal(np.isfinite(symbolic.hip_axis_theta3(t, leg)[0]), inside)
    # and the intervals are exactly that set (mod 2 pi), not just some part of it
    in_intervals = np.zeros(t.shape, dtype=bool)
    for lo, hi in intervals:
        in_intervals |= np.mod(t - lo, 2 * np.pi) <= hi - lo
    assert np.array_equal(in_intervals, inside)


def test_studys_printed_table_two_entries_truncated():
    checks = analysis.entry_checks(kin.geometric_jacobian(kin.STUDY_LEG.q0))
    bad = {(e.row, e.col): e for e in checks if not e.ok}
    assert set(bad) == {(1, 2), (2, 1)}
    # By hand: y = sin(theta_1) (L1 + L2 cos theta_2 + L3 cos(theta_2 + theta_3)) and
    # z = -(L2 sin theta_2 + L3 sin(theta_2 + theta_3)), so at q0 = (90, 50, 90) deg with L2 = L3 = 100 mm
    # dy/dtheta_3 = -L3 sin 140 deg and dz/dtheta_2 = -(L2 cos 50 deg + L3 cos 140 deg), in mm/rad.
    deg = np.deg2rad
    assert bad[(1, 2)].computed == pytest.approx(-100 * np.sin(deg(140)), abs=1e-9)
    assert bad[(2, 1)].computed == pytest.approx(-(100 * np.cos(deg(50)) + 100 * np.cos(deg(140))), abs=1e-9)
    assert all("truncated" in e.verdict for e in bad.values())


def test_studys_statements_at_q0_and_the_forward_translation():
    J = kin.geometric_jacobian(kin.STUDY_LEG.q0)
    claims = analysis.claims_at_q0(J)
    assert [letter for letter, _, _, _ in claims] == ["a", "b", "c", "d", "e"]  # all five, none dropped
    assert all(holds for _, _, holds, _ in claims)
    # The check can fail: at a generic configuration (a) (only J11 in row x-dot) and (b) do not hold.
    generic = {letter: holds for letter, _, holds, _ in analysis.claims_at_q0(kin.geometric_jacobian((1.2, 0.6, 1.4)))}
    assert not generic["a"] and not generic["b"]
    qdot, omega = analysis.forward_translation(J)
    np.testing.assert_allclose(J[:3] @ qdot, [1, 0, 0], atol=1e-12)
    # Only the hip moves at q0, and the foot yaws at the hip's rate.
    assert abs(qdot[1]) < 1e-12 and abs(qdot[2]) < 1e-12
    assert omega[2] == pytest.approx(qdot[0]) and abs(qdot[0]) == pytest.approx(1 / 0.0376743, rel=1e-5)
    # Elsewhere the same forward foot velocity needs the knee and ankle too.
    q = (1.2, 0.6, 1.4)
    qdot, _ = analysis.forward_translation(kin.geometric_jacobian(q))
    assert abs(qdot[1]) > 1 and abs(qdot[2]) > 1
