"""The weight shared out over the stance feet, on feet laid out by hand (issue 36).

The forces are vertical, balance the weight W, have no moment about the centre of mass c, and are of
least norm (cosim/hexapod/loads.py). For feet at the corners (+-s, +-s) of a square that is
``f_j = W / 4 (1 + 4 (c . p_j) / (4 s^2))``: the least-norm solution ``A^T (A A^T)^-1 b`` with
``A A^T = diag(4, 4 s^2, 4 s^2)`` worked out by hand; for three feet the 3 x 3 balance has one
solution, numpy's solve; fewer than three, or all on one line, get the least-squares one. No FMU.
"""

import numpy as np
import pytest

from cosim.hexapod.loads import G, distribute_weight, distribute_weight_all

W = 2.5 * G


def square(s=0.1):
    return np.array([[s, s], [-s, s], [-s, -s], [s, -s]])


def balance_matrix(P, c):
    P, c = np.asarray(P, float)[:, :2], np.asarray(c, float)[:2]
    return np.vstack([np.ones(len(P)), P[:, 0] - c[0], P[:, 1] - c[1]])


@pytest.mark.parametrize("c", [(0.0, 0.0), (0.03, 0.0), (-0.02, 0.05), (0.09, -0.09)])
def test_four_feet_of_a_square_share_by_the_hand_formula(c):
    s = 0.1
    P = square(s)
    f = distribute_weight(P, c, W)
    np.testing.assert_allclose(f, W / 4 * (1 + P @ np.asarray(c) / s ** 2), rtol=1e-12, atol=1e-12)
    # And what defines them: the weight carried, no moment about c.
    np.testing.assert_allclose(balance_matrix(P, c) @ f, [W, 0, 0], atol=1e-12)


def test_three_feet_carry_the_one_balance():
    P = np.array([[0.12, 0.0, -0.02], [-0.06, 0.1, 0.01], [-0.05, -0.09, 0.0]])
    c = np.array([0.01, 0.0, 0.3])
    f = distribute_weight(P, c, W)
    np.testing.assert_allclose(f, np.linalg.solve(balance_matrix(P, c), [W, 0, 0]), rtol=1e-12)
    # The centre of mass at the centroid of an equilateral triangle: a third each.
    tri = np.array([[1.0, 0.0], [-0.5, np.sqrt(3) / 2], [-0.5, -np.sqrt(3) / 2]])
    np.testing.assert_allclose(distribute_weight(tri, (0.0, 0.0), W), W / 3, rtol=1e-12)


def test_six_feet_are_the_least_norm_balance():
    rng = np.random.default_rng(36)
    for _ in range(20):
        P = rng.normal(scale=0.1, size=(6, 2))
        c = rng.normal(scale=0.02, size=2)
        f = distribute_weight(P, c, W)
        A = balance_matrix(P, c)
        np.testing.assert_allclose(A @ f, [W, 0, 0], atol=1e-9)
        # Least norm: f in the row space of A (no part along its null space), i.e. f = A^T y.
        y = np.linalg.solve(A @ A.T, [W, 0, 0])
        np.testing.assert_allclose(f, A.T @ y, rtol=1e-9, atol=1e-9)


def test_fewer_than_three_feet_or_none_or_not_finite():
    assert distribute_weight(np.zeros((0, 2)), (0, 0), W).shape == (0,)
    # Two feet with the centre of mass between them: the balance holds, half each when midway.
    np.testing.assert_allclose(distribute_weight([[-0.1, 0.0], [0.1, 0.0]], (0.0, 0.0), W), [W / 2, W / 2], rtol=1e-12)
    np.testing.assert_allclose(distribute_weight([[-0.1, 0.0], [0.1, 0.0]], (0.05, 0.0), W), [W / 4, 3 * W / 4],
                               rtol=1e-12)
    # One foot carries it all.
    np.testing.assert_allclose(distribute_weight([[0.3, 0.2]], (0.3, 0.2), W), [W], rtol=1e-12)
    f = distribute_weight([[0.0, 0.0], [np.nan, 0.0], [0.1, 0.1]], (0.0, 0.0), W)
    assert f.shape == (3,) and np.all(np.isnan(f))
    assert np.all(np.isnan(distribute_weight(square(), (0.0, np.inf), W)))
    assert np.all(np.isnan(distribute_weight(square(), (0.0, 0.0), np.nan)))


def test_four_feet_on_a_line_get_the_least_squares_balance():
    # All four on the line y = 0, the centre of mass off it: no exact balance; the least-squares forces of
    # the balance equations, the same in a walk as for the one row.
    P = np.array([[-0.15, 0.0], [-0.05, 0.0], [0.05, 0.0], [0.2, 0.0]])
    c = (0.01, 0.03)
    ref = np.linalg.lstsq(balance_matrix(P, c), [W, 0, 0], rcond=None)[0]
    np.testing.assert_allclose(distribute_weight(P, c, W), ref, rtol=1e-9, atol=1e-9)
    feet = np.zeros((6, 3, 2))
    feet[:4] = P[:, None, :]
    feet[4:] = [[0.0, 0.2]]
    stance = np.array([[1, 1, 1, 1, 0, 0]] * 3, dtype=bool)
    F = distribute_weight_all(feet, stance, np.tile(c, (3, 1)), W)
    np.testing.assert_allclose(F[:4].T, np.tile(ref, (3, 1)), rtol=1e-9, atol=1e-9)


def walk_of(feet, stance, com):
    """(6, N, 2) feet, (N, 6) stance, (N, 2) centre of mass from per-row lists."""
    return np.moveaxis(np.asarray(feet, float), 0, 1), np.asarray(stance, bool), np.asarray(com, float)


def test_a_walk_at_once_is_each_row_by_hand():
    # Six feet: four on the square's corners (legs 0, 1, 3, 4), two at (0, +-0.1) (legs 2, 5).
    row = [[0.1, 0.1], [-0.1, 0.1], [0.0, 0.1], [-0.1, -0.1], [0.1, -0.1], [0.0, -0.1]]
    feet = [row] * 6
    stance = [[1, 1, 0, 1, 1, 0],   # the square: the hand formula
              [1, 0, 0, 1, 0, 0],   # (0.1, 0.1) and (-0.1, -0.1): a diagonal, c on it
              [1, 1, 0, 1, 1, 0],
              [0, 0, 0, 0, 0, 0],   # nobody down: nobody carries
              [1, 1, 1, 0, 0, 0],   # three on one line y = 0.1, c off it: the least squares of the reference
              [0, 1, 0, 0, 1, 1]]   # three feet: the one balance
    com = [[0.02, -0.03], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.01, 0.0]]
    F = distribute_weight_all(*walk_of(feet, stance, com), W)
    assert F.shape == (6, 6)
    sq = np.array([row[i] for i in (0, 1, 3, 4)])
    np.testing.assert_allclose(F[[0, 1, 3, 4], 0], W / 4 * (1 + sq @ [0.02, -0.03] / 0.01), rtol=1e-12)
    np.testing.assert_allclose(F[[0, 3], 1], [W / 2, W / 2], rtol=1e-12)
    np.testing.assert_allclose(F[[0, 1, 3, 4], 2], W / 4, rtol=1e-12)
    assert np.all(F[:, 3] == 0.0)
    line = np.array([row[i] for i in (0, 1, 2)])
    np.testing.assert_allclose(F[[0, 1, 2], 4], np.linalg.lstsq(balance_matrix(line, (0, 0)), [W, 0, 0], rcond=None)[0],
                               rtol=1e-9, atol=1e-9)
    tri = np.array([row[i] for i in (1, 4, 5)])
    np.testing.assert_allclose(F[[1, 4, 5], 5], np.linalg.solve(balance_matrix(tri, (0.01, 0.0)), [W, 0, 0]),
                               rtol=1e-12)
    # Swing feet carry nothing.
    assert np.all(F[~np.asarray(stance, bool).T] == 0.0)


def test_rows_of_one_stance_apart_in_time_are_solved_alike():
    # The same three feet down at rows 0, 2 and 5 (not one run of rows), the centre of mass moving: each row
    # its own balance.
    row = [[0.12, 0.0], [-0.06, 0.1], [-0.05, -0.09], [0.3, 0.3], [0.3, -0.3], [-0.3, 0.0]]
    stance = np.zeros((6, 6), dtype=bool)
    stance[[0, 2, 5], :3] = True
    stance[[1, 3, 4], 3:] = True
    com = np.array([[0.0, 0.0], [0.0, 0.0], [0.02, 0.01], [0.05, 0.0], [0.0, -0.05], [-0.01, 0.02]])
    F = distribute_weight_all(*walk_of([row] * 6, stance, com), W)
    for k in range(6):
        legs = np.flatnonzero(stance[k])
        P = np.array([row[i] for i in legs])
        np.testing.assert_allclose(F[legs, k], np.linalg.solve(balance_matrix(P, com[k]), [W, 0, 0]), rtol=1e-11)
    # Three feet down at rows 0 and 3 only (rows 1, 2 another stance): each of those rows its own balance.
    stance = np.zeros((4, 6), dtype=bool)
    stance[[0, 3], :3] = True
    stance[[1, 2], 3:] = True
    F = distribute_weight_all(*walk_of([row] * 4, stance, com[:4]), W)
    for k in range(4):
        legs = np.flatnonzero(stance[k])
        P = np.array([row[i] for i in legs])
        np.testing.assert_allclose(F[legs, k], np.linalg.solve(balance_matrix(P, com[k]), [W, 0, 0]), rtol=1e-11)
    # Four feet, some rows not finite: those rows NaN, the others the least-norm balance.
    feet = np.array([[[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1], [0, 0], [0, 0]]] * 3, dtype=float)
    feet[1, 2] = np.nan
    stance = np.array([[1, 1, 1, 1, 0, 0]] * 3, dtype=bool)
    F = distribute_weight_all(*walk_of(feet, stance, np.zeros((3, 2))), W)
    np.testing.assert_allclose(F[:4, [0, 2]], W / 4, rtol=1e-12)
    assert np.all(np.isnan(F[:4, 1]))
