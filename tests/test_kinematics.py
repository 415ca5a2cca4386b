"""Kinematics against independent computations: elementary-matrix products,
finite differences of forward kinematics, and the study's printed numbers."""

import numpy as np
import pytest

from cosim.leg import kinematics as kin
from cosim.leg.description import Leg

RNG = np.random.default_rng(20221020)
RANDOM_Q = RNG.uniform(-np.pi, np.pi, size=(50, 3))
RANDOM_L = RNG.uniform(0.02, 0.2, size=(50, 3))


def rot_z(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def trans(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def test_dh_transform_is_the_product_of_elementary_motions():
    for q, L in zip(RANDOM_Q, RANDOM_L):
        for row, th in zip(kin.dh_table(Leg(L)), q):
            expected = rot_z(th) @ trans(0, 0, row.d) @ trans(row.a, 0, 0) @ rot_x(row.alpha)
            np.testing.assert_allclose(kin.dh_transform(row, th), expected, atol=1e-15)


def test_foot_position_matches_the_studys_closed_form():
    for q, (L1, L2, L3) in zip(RANDOM_Q, RANDOM_L):
        t1, t2, t3 = q
        sigma = L1 + L3 * np.cos(t2 + t3) + L2 * np.cos(t2)
        expected = [np.cos(t1) * sigma, np.sin(t1) * sigma, -L3 * np.sin(t2 + t3) - L2 * np.sin(t2)]
        np.testing.assert_allclose(kin.foot_position(q, Leg((L1, L2, L3))), expected, atol=1e-15)


def test_jacobian_at_the_initial_configuration_reproduces_the_study_table():
    study_mm = np.array([[-37.67, 0, 0], [0, -140.88, -64.27], [0, 12.32, 76.60]])
    Jv_mm = 1e3 * kin.linear_jacobian(kin.STUDY_LEG.q0)
    np.testing.assert_allclose(Jv_mm, study_mm, atol=0.01)
    J = kin.geometric_jacobian(kin.STUDY_LEG.q0)
    np.testing.assert_allclose(J[3:], [[0, -1, -1], [0, 0, 0], [1, 0, 0]], atol=1e-12)


@pytest.mark.parametrize("i", range(len(RANDOM_Q)))
def test_linear_jacobian_equals_finite_differences_of_forward_kinematics(i):
    q, L = RANDOM_Q[i], Leg(RANDOM_L[i])
    h = 1e-6
    fd = np.column_stack([
        (kin.foot_position(q + h * e, L) - kin.foot_position(q - h * e, L)) / (2 * h) for e in np.eye(3)
    ])
    np.testing.assert_allclose(kin.linear_jacobian(q, L), fd, atol=1e-9)
    np.testing.assert_allclose(kin.geometric_jacobian(q, L)[:3], kin.linear_jacobian(q, L), atol=1e-15)


@pytest.mark.parametrize("i", range(0, len(RANDOM_Q), 5))
def test_angular_jacobian_equals_finite_differences_of_orientation(i):
    q, L = RANDOM_Q[i], Leg(RANDOM_L[i])
    h = 1e-6
    R = kin.forward_kinematics(q, L)[:3, :3]
    cols = []
    for e in np.eye(3):
        dR = (kin.forward_kinematics(q + h * e, L)[:3, :3] - kin.forward_kinematics(q - h * e, L)[:3, :3]) / (2 * h)
        W = dR @ R.T  # skew matrix of the angular velocity per unit joint speed
        cols.append([W[2, 1], W[0, 2], W[1, 0]])
    np.testing.assert_allclose(kin.geometric_jacobian(q, L)[3:], np.array(cols).T, atol=1e-8)


def test_determinant_factorisation_equals_numeric_determinant_and_study_expression():
    for q, (L1, L2, L3) in zip(RANDOM_Q, RANDOM_L):
        t1, t2, t3 = q
        s2, c2, s3, c3 = np.sin(t2), np.cos(t2), np.sin(t3), np.cos(t3)
        study = L2 * L3 * (L3 * s2 * c3**2 + L3 * c2 * s3 * c3 + L1 * s3 - L3 * s2 + L2 * c2 * s3)
        numeric = np.linalg.det(kin.linear_jacobian(q, Leg((L1, L2, L3))))
        assert kin.det_linear_jacobian(q, Leg((L1, L2, L3))) == pytest.approx(numeric, abs=1e-15)
        assert study == pytest.approx(numeric, abs=1e-15)


def test_linear_jacobian_factors_rebuild_the_geometric_jacobian_and_split_its_singular_values():
    for q, L in zip(RANDOM_Q, RANDOM_L):
        leg = Leg(L)
        c1, s1, reach, A = kin.linear_jacobian_factors(q, leg)
        R = np.array([[-s1, c1, 0.0], [c1, s1, 0.0], [0.0, 0.0, 1.0]])  # columns e_t, e_r, e_z
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)
        B = np.zeros((3, 3))
        B[0, 0], B[1:, 1:] = reach, A
        J = kin.geometric_jacobian(q, leg)[:3]  # the direct method: an independent computation
        np.testing.assert_allclose(R @ B, J, atol=1e-15)
        assert reach == pytest.approx(np.hypot(*kin.foot_position(q, leg)[:2]) * np.sign(reach), abs=1e-15)
        assert np.linalg.det(A) == pytest.approx(-L[1] * L[2] * np.sin(q[2]), abs=1e-15)
        split = np.sort(np.concatenate([[abs(reach)], np.linalg.svd(A, compute_uv=False)]))[::-1]
        np.testing.assert_allclose(split, np.linalg.svd(J, compute_uv=False), rtol=1e-12, atol=1e-15)


def test_singular_configurations_lose_rank():
    stretched = (0.3, 0.4, 0.0)  # theta_3 = 0: leg straight
    over_hip = (0.2, np.pi / 2, np.pi / 6)  # L1 + L2 c2 + L3 c23 = 0.05 - 0.1 * 0.5 = 0: foot on the hip axis
    np.testing.assert_allclose(kin.foot_position(over_hip)[:2], 0.0, atol=1e-15)
    for q in (stretched, over_hip):
        assert kin.matrix_rank(kin.linear_jacobian(q)) == 2
        assert abs(kin.det_linear_jacobian(q)) < 1e-15
    assert kin.matrix_rank(kin.linear_jacobian(kin.STUDY_LEG.q0)) == 3
    assert kin.matrix_rank(kin.geometric_jacobian(stretched)) == 3


def test_reachable_accepts_every_forward_kinematics_point_and_rejects_far_points():
    for q, L in zip(RANDOM_Q, RANDOM_L):
        assert kin.reachable(kin.foot_position(q, Leg(L)), Leg(L))
    assert not kin.reachable((0.0, 0.0, -0.26))
    assert not kin.reachable((0.3, 0.0, 0.0))
    assert kin.reachable((0.0, 0.25, 0.0))  # fully stretched along y: on the boundary


def test_bad_arguments_raise_value_error():
    with pytest.raises(ValueError, match="three positive"):
        Leg((0.05, -0.1, 0.1))  # lengths are checked once, when the leg is made
    with pytest.raises(ValueError, match="finite"):
        kin.foot_position((0, np.nan, 0))
