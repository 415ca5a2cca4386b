"""Gaits and the walk plan's closed forms against what they are defined as (issue 36).

A gait's support intervals against its definition (leg i is down while its phase is below the duty);
the cycle time against T = stride / (v_max duty) with v_max worked out from the legs' neutral points; the
speed ramp's integral and the walking frame against numerical integration of the speed profile and of
the planar motion it scales (scipy); the swing's minimum-jerk blend against the six boundary conditions
that define it. No FMU.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from cosim.errors import ConfigError
from cosim.hexapod import gait
from cosim.hexapod.gait import GAITS, Gait, WalkCommand
from cosim.hexapod.robot import load_robot

ROBOT = load_robot(None)


@pytest.mark.parametrize("duty, offsets, message", [
    (0.0, (0,) * 6, "duty factor must be in"), (1.0, (0,) * 6, "duty factor must be in"),
    (-0.5, (0,) * 6, "duty factor must be in"), ("0.5", (0,) * 6, "duty factor must be in"),
    (0.5, (0,) * 5, "needs six phase offsets"), (0.5, (0,) * 7, "needs six phase offsets"),
    (0.5, (0, 0, 0, 0, 0, 1.0), "needs six phase offsets in"), (0.5, (0, 0, 0, 0, 0, -0.1), "needs six")])
def test_a_gait_needs_a_duty_in_0_1_and_six_offsets_in_0_1(duty, offsets, message):
    with pytest.raises(ConfigError, match=f"gait 'x': .*{message}"):
        Gait("x", duty, offsets)


def test_a_gait_at_the_edges_of_its_ranges_is_accepted():
    Gait("edges", 0.999, (0.0, 0.999, 0.5, 0.0, 0.0, 0.0))
    Gait("small", 0.001, (0.0,) * 6)


def test_tripod_support_is_two_halves_of_three_legs():
    assert GAITS["tripod"].support() == [(0.0, 0.5, (0, 2, 4)), (0.5, 1.0, (1, 3, 5))]
    assert GAITS["tripod"].feet_down() == 3


def test_support_of_a_gait_worked_out_by_hand():
    # Duty 0.6; offsets 0, 0.2, 0.4, 0.6, 0.8, 0.1. Leg i is down where (t + o_i) mod 1 < 0.6, i.e. on
    # [-o_i, 0.6 - o_i) mod 1: leg 0 [0, 0.6), leg 1 [0.8, 1) + [0, 0.4), leg 2 [0.6, 1) + [0, 0.2),
    # leg 3 [0.4, 1), leg 4 [0.2, 0.8), leg 5 [0.9, 1) + [0, 0.5).
    g = Gait("hand", 0.6, (0.0, 0.2, 0.4, 0.6, 0.8, 0.1))
    expected = [(0.0, 0.2, (0, 1, 2, 5)), (0.2, 0.4, (0, 1, 4, 5)), (0.4, 0.5, (0, 3, 4, 5)),
                (0.5, 0.6, (0, 3, 4)), (0.6, 0.8, (2, 3, 4)), (0.8, 0.9, (1, 2, 3)), (0.9, 1.0, (1, 2, 3, 5))]
    got = g.support()
    assert [legs for _, _, legs in got] == [legs for _, _, legs in expected]
    np.testing.assert_allclose([(a, b) for a, b, _ in got], [(a, b) for a, b, _ in expected], rtol=0, atol=1e-12)
    assert g.feet_down() == 3


def test_support_covers_the_cycle_when_no_leg_changes_at_phase_zero():
    # No offset is 0 and no duty - offset is a whole number: the cycle's start is no gait event, and the
    # intervals still run from 0 to 1. Leg 0 is down on [0.9, 1) + [0, 0.4), so down at phase 0 and 0.95.
    g = Gait("late", 0.5, (0.1, 0.2, 0.3, 0.6, 0.7, 0.8))
    spans = g.support()
    assert spans[0][0] == 0.0 and spans[-1][1] == 1.0
    assert all(a1 == pytest.approx(b0, abs=1e-12) for (_, b0, _), (a1, _, _) in zip(spans, spans[1:]))
    assert 0 in spans[0][2] and 0 in spans[-1][2]


def test_events_a_rounding_apart_are_one():
    # Ripple and amble have offsets in thirds: 1/3 + 1/3 is not 2/3 in binary, and no sliver of an
    # interval may come of it. Every interval is a sixth (ripple) or a third (amble) of the cycle.
    for name, width in (("ripple", 1 / 6), ("amble", 1 / 3), ("wave", 1 / 6)):
        spans = [b - a for a, b, _ in GAITS[name].support()]
        np.testing.assert_allclose(spans, width, rtol=1e-9)
    assert [GAITS[n].feet_down() for n in ("tripod", "ripple", "amble", "wave")] == [3, 4, 4, 5]


def test_phase_is_time_over_the_cycle_plus_the_offset_modulo_one():
    g = Gait("p", 0.5, (0.0, 0.25, 0.5, 0.75, 0.9, 0.1))
    ph = g.phase([0.0, 0.3, 1.45], 0.6)
    assert ph.shape == (3, 6)
    np.testing.assert_allclose(ph[0], g.offsets, atol=1e-15)
    np.testing.assert_allclose(ph[1], [0.5, 0.75, 0.0, 0.25, 0.4, 0.6], atol=1e-12)
    np.testing.assert_allclose(ph[2], np.mod(1.45 / 0.6 + np.array(g.offsets), 1.0), atol=1e-12)


def test_gaits_by_name_from_the_registry_and_the_robot_file():
    assert gait.gait("wave") is GAITS["wave"]
    own = Gait("mine", 0.7, (0.0,) * 6)
    robot = ROBOT.__class__(**{**ROBOT.__dict__, "gaits": {"mine": own}})
    assert gait.gait("mine", robot) is own and gait.gait("tripod", robot) is GAITS["tripod"]
    with pytest.raises(ConfigError, match="unknown gait 'trot'; did you mean 'tripod'[?] choose one of tripod, ripple, "
                                          "amble, wave, mine$"):
        gait.gait("trot", robot)
    with pytest.raises(ConfigError, match="unknown gait 'zzz'; choose one of tripod, ripple, amble, wave, mine$"):
        gait.gait("zzz", robot)
    with pytest.raises(ConfigError, match="unknown gait 'mine'; choose one of tripod, ripple, amble, wave$"):
        gait.gait("mine")


def neutral_points():
    return np.array([rl.neutral for rl in ROBOT.legs])


def test_the_cycle_covers_the_stride_at_the_fastest_foots_speed():
    g = GAITS["ripple"]
    # Straight ahead: every neutral point moves at the body's speed.
    cmd = WalkCommand(speed=0.03, stride=0.04)
    assert gait.foot_speed(cmd, ROBOT) == pytest.approx(0.03, rel=1e-12)
    assert gait.cycle_time(g, cmd, ROBOT) == pytest.approx(0.04 / (0.03 * 2 / 3), rel=1e-12)
    # Turning while walking sideways: v + omega z x n at each neutral point n, the fastest decides.
    cmd = WalkCommand(speed=0.02, heading=math.pi / 2, yaw_rate=0.3, stride=0.05)
    v = np.array([0.02 * math.cos(math.pi / 2), 0.02])
    n = neutral_points()
    speeds = [np.hypot(*(v + 0.3 * np.array([-y, x]))) for x, y in n]
    assert gait.foot_speed(cmd, ROBOT) == pytest.approx(max(speeds), rel=1e-12)
    assert gait.cycle_time(g, cmd, ROBOT) == pytest.approx(0.05 / (max(speeds) * 2 / 3), rel=1e-12)
    # The left legs alone (neutral points at y > 0, not mirrored on the right), the front legs alone (x > 0,
    # not mirrored at the rear): the sign of each term of omega z x n = omega (-n_y, n_x) now matters.
    for legs in ((0, 1, 2), (0, 3)):
        some = ROBOT.__class__(**{**ROBOT.__dict__, "legs": [ROBOT.legs[i] for i in legs]})
        for cmd in (WalkCommand(speed=0.02, yaw_rate=0.3), WalkCommand(speed=0.02, heading=math.pi / 2, yaw_rate=0.3)):
            v = 0.02 * np.array([math.cos(cmd.heading), math.sin(cmd.heading)])
            speeds = [np.hypot(*(v + 0.3 * np.array([-y, x]))) for x, y in neutral_points()[list(legs)]]
            assert gait.foot_speed(cmd, some) == pytest.approx(max(speeds), rel=1e-12)
    # Turning on the spot.
    cmd = WalkCommand(speed=0.0, yaw_rate=-0.2, stride=0.03)
    r = np.hypot(n[:, 0], n[:, 1]).max()
    assert gait.cycle_time(g, cmd, ROBOT) == pytest.approx(0.03 / (0.2 * r * 2 / 3), rel=1e-12)


def test_a_given_cycle_time_is_the_cycle_and_bad_ones_are_refused():
    g = GAITS["tripod"]
    assert gait.cycle_time(g, WalkCommand(cycle_time=1.7), ROBOT) == 1.7
    assert gait.cycle_time(g, WalkCommand(speed=0.0, cycle_time=2), ROBOT) == 2.0
    assert gait.cycle_time(g, WalkCommand(cycle_time=0.4), ROBOT) == 0.4
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ConfigError, match="--cycle-time must be a positive number of s"):
            gait.cycle_time(g, WalkCommand(cycle_time=bad), ROBOT)
    for bad, typed in ((0.0, "0"), (-0.01, "-10"), (math.nan, "nan")):
        with pytest.raises(ConfigError, match=f"^--stride must be a positive number of mm, got {typed}$"):
            gait.cycle_time(g, WalkCommand(stride=bad), ROBOT)
    with pytest.raises(ConfigError, match=r"^with no body motion \(--speed 0 and --yaw-rate 0\) the cycle follows from "
                                          r"--cycle-time, not --stride; give --cycle-time S$"):
        gait.cycle_time(g, WalkCommand(speed=0.0, yaw_rate=0.0), ROBOT)


def speed_scale(t, T_walk, T):
    """The ramp s(t) as docs/hexapod.md describes it: sin^2 up over half a cycle, 1, sin^2 down, 0 after."""
    if t < 0.5 * T:
        return math.sin(math.pi * t / T) ** 2
    if t <= T_walk - 0.5 * T:
        return 1.0
    if t < T_walk:
        return math.sin(math.pi * (T_walk - t) / T) ** 2
    return 0.0


@pytest.mark.parametrize("T_walk, T", [(3.0, 1.0), (1.0, 1.0), (2.5, 0.8)])
def test_the_ramp_integral_is_the_integral_of_the_speed_scale(T_walk, T):
    t = np.array([0.0, 0.1 * T, 0.5 * T, 0.7 * T, T_walk - 0.5 * T, T_walk - 0.2 * T, T_walk, T_walk + 1.0])
    S = gait.ramp_integral(t, T_walk, T)
    points = [0.5 * T, T_walk - 0.5 * T, T_walk]
    for tk, Sk in zip(t, S):
        ref = quad(speed_scale, 0.0, tk, args=(T_walk, T), points=[p for p in points if 0 < p < tk] or None,
                   epsabs=1e-13, epsrel=1e-13, limit=200)[0]
        assert Sk == pytest.approx(ref, abs=1e-11), tk
    # After the walk: the whole ramp, T_walk - T / 2 (two ramps of half a cycle lose half a cycle).
    assert S[-1] == pytest.approx(T_walk - 0.5 * T, abs=1e-12)


@pytest.mark.parametrize("speed, heading, yaw_rate", [(0.03, 0.0, 0.0), (0.02, 0.7, 0.0), (0.025, -0.4, 0.3),
                                                      (0.0, 0.0, -0.2)])
def test_the_walking_frame_is_the_integral_of_the_scaled_motion(speed, heading, yaw_rate):
    T_walk, T = 2.4, 0.8
    cmd = WalkCommand(speed=speed, heading=heading, yaw_rate=yaw_rate)

    def rhs(t, y):
        s = speed_scale(t, T_walk, T)
        return [speed * s * math.cos(y[2] + heading), speed * s * math.sin(y[2] + heading), yaw_rate * s]

    t = np.array([0.0, 0.3, 0.4, 1.0, 2.0, 2.3, 2.4, 3.0])
    sol = solve_ivp(rhs, (0.0, 3.0), [0.0, 0.0, 0.0], t_eval=t, rtol=1e-11, atol=1e-13, max_step=0.01)
    x, y, psi = gait.walking_frame(t, cmd, T_walk, T)
    np.testing.assert_allclose(np.broadcast_to(x, t.shape), sol.y[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.broadcast_to(y, t.shape), sol.y[1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.broadcast_to(psi, t.shape), sol.y[2], rtol=0, atol=1e-9)


def test_the_swing_blend_is_the_minimum_jerk_quintic():
    # The quintic with m(0) = 0, m(1) = 1 and zero first and second derivatives at both ends.
    m = gait._min_jerk
    h = 1e-4
    assert m(0.0) == 0.0 and m(1.0) == 1.0 and m(0.5) == pytest.approx(0.5, abs=1e-15)
    for u in (0.0, 1.0):
        assert (m(u + h) - m(u - h)) / (2 * h) == pytest.approx(0.0, abs=1e-6)
        assert (m(u + h) - 2 * m(u) + m(u - h)) / h ** 2 == pytest.approx(0.0, abs=1e-2)
    # Its peak speed, at the middle, is 15/8.
    assert (m(0.5 + h) - m(0.5 - h)) / (2 * h) == pytest.approx(15 / 8, rel=1e-7)
    u = np.linspace(0, 1, 11)
    np.testing.assert_allclose(m(u), 10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5, rtol=0, atol=1e-14)
