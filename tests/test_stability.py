"""The stability margin and the fall checks against geometry done by hand (issue 36: tests that notice).

Every expected value here is plane geometry written out for the case: the inradius of a 3-4-5 triangle,
the distance to a segment's end, the phase at which a gait's legs are down. `tests/test_walk.py` holds
the margin to a square and to random triangles, `tests/test_speed_paths.py` the all-at-once margins to
the one-point reference, `tests/test_refusals.py` the falls through the command line.
"""

import math

import numpy as np
import pytest

from cosim.hexapod import stability
from cosim.hexapod.gait import Gait
from cosim.hexapod.robot import load_robot

ROBOT = load_robot(None)
#: A 3-4-5 right triangle: its inradius is (3 + 4 - 5) / 2 = 1, its incentre (1, 1).
TRIANGLE = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]])


def test_the_support_polygon_is_the_hull_counter_clockwise():
    # A square with a foot inside it and one on an edge: the hull is the four corners.
    feet = np.array([[1, -1, 0.3], [0.2, 0.1, 0], [-1, -1, 0], [1, 1, 0], [0, 1, 0], [-1, 1, 0]], dtype=float)
    V = stability.support_polygon(feet)
    assert V.shape == (4, 2)
    assert {tuple(v) for v in V} == {(1, -1), (-1, -1), (1, 1), (-1, 1)}
    # Counter-clockwise: the shoelace area is positive (+4 for a square of side 2).
    area = 0.5 * sum(V[k, 0] * V[(k + 1) % 4, 1] - V[(k + 1) % 4, 0] * V[k, 1] for k in range(4))
    assert area == pytest.approx(4.0, rel=1e-12)
    # Two feet, or three on a line, have no hull: the feet themselves, in their order.
    assert np.array_equal(stability.support_polygon(feet[:2]), feet[:2, :2])
    line = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]])
    assert np.array_equal(stability.support_polygon(line), line)
    # Three feet given clockwise come back counter-clockwise (positive area), as any hull does.
    cw = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    V = stability.support_polygon(cw)
    assert 0.5 * sum(V[k, 0] * V[(k + 1) % 3, 1] - V[(k + 1) % 3, 0] * V[k, 1] for k in range(3)) == pytest.approx(0.5)


def test_margin_inside_a_triangle_is_the_distance_to_the_nearest_side():
    assert stability.stability_margin(TRIANGLE, [1.0, 1.0]) == pytest.approx(1.0, rel=1e-12)
    # Nearer the leg along x (y = 0.25) than the others: 0.25.
    assert stability.stability_margin(TRIANGLE, [1.0, 0.25]) == pytest.approx(0.25, rel=1e-12)
    # On the hypotenuse 4x + 3y = 12: the point (1.5, 1.9) is (12 - 6 - 5.7) / 5 = 0.06 inside it.
    assert stability.stability_margin(TRIANGLE, [1.5, 1.9]) == pytest.approx(0.06, rel=1e-9)
    # z of the feet and of the centre of mass is ignored.
    feet3 = np.column_stack([TRIANGLE, [0.1, -0.2, 0.3]])
    assert stability.stability_margin(feet3, [1.0, 1.0, 5.0]) == pytest.approx(1.0, rel=1e-12)


def test_margin_outside_is_minus_the_distance_to_the_polygon():
    # Beyond the side along y = 0: the perpendicular distance, 0.5.
    assert stability.stability_margin(TRIANGLE, [1.0, -0.5]) == pytest.approx(-0.5, rel=1e-12)
    # Beyond the corner (3, 0) along x and down: the distance to that corner, not to a side's line.
    assert stability.stability_margin(TRIANGLE, [4.0, -1.0]) == pytest.approx(-math.sqrt(2.0), rel=1e-12)
    # Beyond the corner (0, 0): to the corner.
    assert stability.stability_margin(TRIANGLE, [-3.0, -4.0]) == pytest.approx(-5.0, rel=1e-12)
    # Beyond the hypotenuse: (3, 4) is (12 + 12 - 12) / 5 = 2.4 beyond 4x + 3y = 12, its foot within the side.
    assert stability.stability_margin(TRIANGLE, [3.0, 4.0]) == pytest.approx(-2.4, rel=1e-12)


def test_margin_of_fewer_than_three_feet_or_feet_on_a_line():
    assert stability.stability_margin(np.empty((0, 2)), [0.0, 0.0]) == -np.inf
    # One foot: minus the distance to it.
    assert stability.stability_margin([[3.0, 4.0]], [0.0, 0.0]) == pytest.approx(-5.0, rel=1e-12)
    assert stability.stability_margin([[3.0, 4.0]], [1.0, 1.0]) == pytest.approx(-math.sqrt(13.0), rel=1e-12)
    # Two feet: minus the distance to the segment between them; past its ends, to the nearer end.
    seg = np.array([[0.0, 0.0], [2.0, 0.0]])
    assert stability.stability_margin(seg, [1.0, 0.7]) == pytest.approx(-0.7, rel=1e-12)
    assert stability.stability_margin(seg, [5.0, 4.0]) == pytest.approx(-5.0, rel=1e-12)
    assert stability.stability_margin(seg, [-3.0, -4.0]) == pytest.approx(-5.0, rel=1e-12)
    # Three on a line (no inside): the segment between the two farthest apart, (0, 0) to (3, 0) here, the
    # middle foot listed first.
    line = np.array([[1.0, 0.0], [3.0, 0.0], [0.0, 0.0]])
    assert stability.stability_margin(line, [2.0, 1.0]) == pytest.approx(-1.0, rel=1e-12)
    assert stability.stability_margin(line, [-1.0, 0.0]) == pytest.approx(-1.0, rel=1e-12)
    assert stability.stability_margin(line, [7.0, 3.0]) == pytest.approx(-5.0, rel=1e-12)
    assert stability.stability_margin(line, [0.5, 0.0]) == 0.0


def test_stance_groups_of_a_long_walk_keep_their_rows_in_order():
    rng = np.random.default_rng(7)
    stance = rng.random((20_000, 6)) < 0.5
    seen = np.zeros(len(stance), dtype=int)
    for mask, rows in stability.stance_groups(stance):
        assert np.all(np.diff(rows) > 0)  # ascending: the walk's order
        assert np.all(stance[rows] == mask)
        seen[rows] += 1
    assert np.all(seen == 1)


def test_stance_groups_are_the_rows_of_each_set_of_feet_in_order():
    stance = np.array([[1, 1, 1, 0, 0, 0], [0, 0, 0, 1, 1, 1], [1, 1, 1, 0, 0, 0], [1, 1, 1, 1, 1, 1],
                       [0, 0, 0, 1, 1, 1], [1, 1, 1, 0, 0, 0]], dtype=bool)
    groups = stability.stance_groups(stance)
    assert len(groups) == 3
    by_mask = {tuple(m): list(rows) for m, rows in groups}
    assert by_mask == {(True,) * 3 + (False,) * 3: [0, 2, 5], (False,) * 3 + (True,) * 3: [1, 4], (True,) * 6: [3]}


def test_margins_of_a_walk_are_the_hand_derived_ones():
    # Six feet at the corners and the middle of two sides of a rectangle 4 x 2 (x in [-2, 2], y in [-1, 1]),
    # the centre of mass moving along x; rows with all six feet down, with a tripod, with two feet only.
    feet = np.zeros((6, 5, 2))
    corners = [(-2, 1), (0, 1), (2, 1), (-2, -1), (0, -1), (2, -1)]
    for i, (x, y) in enumerate(corners):
        feet[i, :] = (x, y)
    com = np.array([[0.0, 0.0], [1.5, 0.0], [0.0, 0.5], [3.0, 0.0], [0.0, 0.0]])
    stance = np.ones((5, 6), dtype=bool)
    stance[2] = [True, False, True, False, True, False]   # (-2, 1), (2, 1), (0, -1): a triangle
    stance[4] = [True, False, False, False, False, True]  # (-2, 1), (2, -1): a diagonal
    m = stability.stability_margins(feet, stance, com)
    # Rectangle: 1 to the long sides at x = 0; 0.5 to the side x = 2 at x = 1.5; outside by 1 at x = 3.
    # Triangle (-2, 1), (2, 1), (0, -1) at (0, 0.5): 0.5 to y = 1; to the side from (0, -1) to (2, 1),
    # x - y - 1 = 0, |0 - 0.5 - 1| / sqrt(2) = 1.06: the margin is 0.5.
    # Diagonal through the origin: the centre of mass is on it, margin 0.
    expected = [1.0, 0.5, 0.5, -1.0, 0.0]
    np.testing.assert_allclose(m, expected, rtol=0, atol=1e-12)


def test_margins_as_a_foot_leaves_the_hull_or_joins_it():
    # The same six feet down throughout; the middle left foot (leg 1) moves out to (0, 1.5), making the hull
    # a pentagon, then back to (0, 1) on its edge, then in to (0, 0.5). The centre of mass at (0, 0.9).
    feet = np.zeros((6, 4, 2))
    for i, (x, y) in enumerate([(-2, 1), (0, 1), (2, 1), (-2, -1), (0, -1), (2, -1)]):
        feet[i, :] = (x, y)
    feet[1, 1] = (0.0, 1.5)
    feet[1, 3] = (0.0, 0.5)
    com = np.tile([0.0, 0.9], (4, 1))
    m = stability.stability_margins(feet, np.ones((4, 6), dtype=bool), com)
    # Pentagon: the nearest edges are (0, 1.5) to (+-2, 1), the line x + 4 y = 6 (and its mirror):
    # |0 + 3.6 - 6| / sqrt(17).
    pentagon = 2.4 / math.sqrt(17.0)
    np.testing.assert_allclose(m, [0.1, pentagon, 0.1, 0.1], rtol=0, atol=1e-12)


def test_margins_where_a_foot_is_on_the_hull_edge_are_the_reference_ones():
    # A foot on the edge between two others makes a corner that is not strictly convex: the fast path must
    # not take it for a corner; the margin is that of the rectangle.
    feet = np.zeros((6, 3, 2))
    for i, (x, y) in enumerate([(-2, 1), (0, 1), (2, 1), (-2, -1), (0, -1), (2, -1)]):
        feet[i, :] = (x, y)
    feet[1, 1] = (0.0, 1.0 + 1e-12)  # next to on the edge: within the check's tolerance
    com = np.array([[0.0, 0.9], [0.0, 0.9], [0.0, 0.0]])
    m = stability.stability_margins(feet, np.ones((3, 6), dtype=bool), com)
    np.testing.assert_allclose(m, [0.1, 0.1, 1.0], rtol=0, atol=1e-9)


def test_a_gait_with_two_feet_down_falls_where_it_has_them():
    # Legs 0 and 3 down on [0, 0.4), the others on [0.4, 1): two feet down, then four.
    g = Gait("pairs", 0.4, (0.0, 0.4, 0.4, 0.0, 0.4, 0.4))
    fall = stability.support_fall(g, ROBOT)
    assert fall["phase"] == pytest.approx([0.0, 0.4], abs=1e-12)
    assert fall["legs_down"] == [ROBOT.legs[0].name, ROBOT.legs[3].name]
    assert fall["reason"] == (f"gait 'pairs' leaves only {ROBOT.legs[0].name}, {ROBOT.legs[3].name} down from phase "
                              "0.000 to 0.400 of its cycle (fewer than 3 feet)")
    # Three feet down is enough to stand (the margin decides the rest): a tripod does not fall.
    assert stability.support_fall(Gait("tri", 0.5, (0.0, 0.5, 0.0, 0.5, 0.0, 0.5)), ROBOT) is None
    # Exactly three down at the least: still none.
    assert stability.support_fall(Gait("three", 0.5, (0.0, 0.0, 0.0, 0.5, 0.5, 0.5)), ROBOT) is None


def test_a_gait_with_no_foot_down_says_so():
    fall = stability.support_fall(Gait("hop", 0.5, (0.0,) * 6), ROBOT)
    assert fall["legs_down"] == [] and fall["reason"] == ("gait 'hop' leaves no foot down from phase 0.500 to "
                                                          "1.000 of its cycle (fewer than 3 feet)")
    assert fall["phase"] == pytest.approx([0.5, 1.0], abs=1e-12)


def test_a_margin_at_zero_or_within_the_tolerance_is_no_fall():
    time = np.arange(5) * 0.1
    stance = np.ones((5, 6), dtype=bool)
    assert stability.margin_fall(ROBOT, time, stance, np.array([0.01, 0.0, -1e-10, -1e-9, 0.01]), 0.4) is None
    fall = stability.margin_fall(ROBOT, time, stance, np.array([0.01, 0.0, -2e-9, -0.5e-3, 0.01]), 0.4)
    assert fall["time_s"] == pytest.approx(0.2) and fall["margin_m"] == -0.5e-3
    assert fall["phase"] == pytest.approx(0.5) and len(fall["legs_down"]) == 6
    assert "t = 0.200 s" in fall["reason"] and "margin down to -0.5 mm" in fall["reason"]
    # In the second cycle, two feet down, 250 mm outside: the phase within its cycle, the legs named.
    time = np.arange(5) * 0.25
    stance = np.zeros((5, 6), dtype=bool)
    stance[3, [0, 5]] = True
    fall = stability.margin_fall(ROBOT, time, stance, np.array([0.0, 0.0, 0.0, -0.25, -0.1]), 0.4)
    assert fall["phase"] == pytest.approx(0.75 / 0.4 - 1)
    assert fall["reason"] == (f"the planned centre of mass leaves the support polygon at t = 0.750 s (phase 0.875 of the "
                              f"cycle, {ROBOT.legs[0].name}, {ROBOT.legs[5].name} down; margin down to -250.0 mm)")
    fall = stability.margin_fall(ROBOT, time, np.zeros((5, 6), dtype=bool), np.array([-1.0] * 5), 0.3)
    assert "(phase 0.000 of the cycle, no foot down; margin down to -1000.0 mm)" in fall["reason"]


def test_a_fall_is_refused_unless_allowed():
    fall = {"reason": "gait 'x' leaves no foot down"}
    with pytest.raises(stability.FallingError) as e:
        stability.refuse_fall(fall, allow=False)
    assert str(e.value) == ("gait 'x' leaves no foot down: the robot falls; choose another gait or pose, or pass "
                            "--allow-falling to walk it for study")
    assert stability.refuse_fall(fall, allow=True) is fall
    assert stability.refuse_fall(None, allow=False) is None
