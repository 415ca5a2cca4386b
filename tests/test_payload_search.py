"""The payload search's bisection and rule on walks whose answer is known (issue 36).

`cosim.hexapod.payload.search` takes the walk as a function of the body mass. Here that function builds
the results of a walk whose servo torques are worked out by hand: every knee carries
``TORQUE_PER_KG * (body mass + LEGS_KG)`` N m (a torque proportional to the weight carried), the other
joints a tenth of that, against a stall torque of 1 N m, and the servo's saturation flag is set where the
demand reaches stall. So a mass carries exactly below ``THRESHOLD_KG = 1 / TORQUE_PER_KG - LEGS_KG`` and
the search's walks, doubling then halving, can be written down in advance (docs/hexapod.md: double the
mass until a walk saturates, then bisect the bracket to max(10 g, 1 %)). The FMU runs of the search are in
tests/test_loads.py and tests/test_dynamic_payload.py.
"""

import time

import numpy as np
import pytest

from cosim.errors import ConfigError
from cosim.hexapod import gait, payload
from cosim.hexapod.robot import load_robot
from cosim.hexapod.walk import WalkResults

LEGS = ("left_front", "left_middle", "left_rear", "right_front", "right_middle", "right_rear")
LEGS_KG = 0.6
TORQUE_PER_KG = 1.0 / 3.2  # N m per kg carried: stall at 3.2 kg in all, a body of 2.6 kg
THRESHOLD_KG = 1.0 / TORQUE_PER_KG - LEGS_KG
STALL = [1.0, 1.0, 1.0]
N = 101


def hand_walk(mass, threshold=THRESHOLD_KG, fmu="fmus/HexapodLegDynamic.fmu"):
    """A walk at body ``mass`` (kg): the knees' torque rises to its peak at t = 0.05 s, sets the flag at stall."""
    time = np.linspace(0.0, 0.1, N)
    shape = np.sin(np.pi * time / 0.1)  # 0 .. 1 .. 0, peak at t = 0.05 s
    peak = (mass + LEGS_KG) / (threshold + LEGS_KG)  # N m: 1 (stall) at the threshold
    outputs = []
    for i in range(6):
        knee = np.minimum(peak * shape * (1.0 - 0.01 * i), 1.0)  # the servo clamps at stall
        out = {"tau_1": 0.1 * knee, "tau_2": -knee, "tau_3": 0.1 * knee}
        for j in (1, 2, 3):
            out[f"sat_{j}"] = (np.abs(out[f"tau_{j}"]) >= 1.0).astype(float)
        outputs.append(out)
    meta = {"step": 1e-3, "leg_names": list(LEGS), "stall_torque_Nm": STALL, "fmu": fmu, "fmu_sha256": "0" * 64,
            "mass": {"total_kg": mass + LEGS_KG, "legs_kg": LEGS_KG}}
    return WalkResults(time=time, body=np.zeros((N, 6)), com=np.zeros((N, 3)), margin=np.ones(N),
                       stance=np.ones((N, 6), dtype=bool), outputs=outputs, meta=meta)


def masses(found):
    return [e.body_mass_kg for e in found.steps]


def test_a_walk_carries_below_the_threshold_and_not_at_it():
    below = payload.evaluate(hand_walk, THRESHOLD_KG - 0.01)
    assert below.carries and below.saturated == []
    assert below.total_mass_kg == pytest.approx(THRESHOLD_KG - 0.01 + LEGS_KG)
    # The limiting joint: leg 0's knee (the others carry 1 % less each), its peak at 0.05 s.
    assert (below.worst["leg"], below.worst["joint"]) == ("left_front", "knee")
    assert below.worst["peak_time_s"] == pytest.approx(0.05)
    assert below.worst["peak_share_of_stall"] == pytest.approx((THRESHOLD_KG - 0.01 + LEGS_KG) / 3.2, rel=1e-12)
    assert below.peak_torque_Nm["left_front"] == pytest.approx([0.1 * below.worst["peak_torque_Nm"],
                                                                below.worst["peak_torque_Nm"],
                                                                0.1 * below.worst["peak_torque_Nm"]])
    above = payload.evaluate(hand_walk, THRESHOLD_KG + 0.5)
    assert not above.carries and ("left_front", "knee") in above.saturated
    assert ("left_front", "hip") not in above.saturated


def test_a_peak_at_stall_without_the_flag_does_not_carry():
    # The servo clamps at stall: a peak that reaches it is a saturation even where no flag was set.
    res = hand_walk(THRESHOLD_KG + 0.5)
    for out in res.outputs:
        out["sat_2"][:] = 0.0
    e = payload.evaluate(lambda m: res, THRESHOLD_KG + 0.5)
    assert not e.carries and e.saturated == []
    # Just under stall and no flag: carries.
    res = hand_walk(THRESHOLD_KG - 1e-9)
    assert payload.evaluate(lambda m: res, THRESHOLD_KG - 1e-9).carries


def test_the_bisection_walks_the_masses_worked_out_by_hand():
    found = payload.search(hand_walk, 1.0)
    # 1, 2 carry, 4 does not; then halves of [2, 4] until the bracket is within max(0.01, 1 % of its lower end).
    assert masses(found) == [1.0, 2.0, 4.0, 3.0, 2.5, 2.75, 2.625, 2.5625, 2.59375, 2.609375]
    assert (found.payload_kg, found.upper_kg) == (2.59375, 2.609375)
    assert found.tolerance_kg == pytest.approx(0.015625)
    assert found.payload_kg < THRESHOLD_KG < found.upper_kg
    assert found.at_payload.body_mass_kg == 2.59375 and found.at_payload.carries
    assert found.limiting == found.at_payload.worst


def test_a_bracket_exactly_as_wide_as_the_tolerance_is_done():
    # 1, 2 carry, 4 not; [2, 4] -> 3 no -> 2.5 yes -> 2.75 no: [2.5, 2.75] is 0.25 kg wide, the tolerance.
    found = payload.search(hand_walk, 1.0, tolerance_kg=0.25, tolerance_rel=0.01)
    assert masses(found) == [1.0, 2.0, 4.0, 3.0, 2.5, 2.75]
    # The relative tolerance given, not the default: 10 % of 25 kg is 2.5 kg, and [25, 27.5] is that wide.
    walk = lambda m: hand_walk(m, threshold=26.0)  # noqa: E731
    assert masses(payload.search(walk, 10.0, tolerance_kg=0.01, tolerance_rel=0.1)) == [10, 20, 40, 30, 25, 27.5]


def test_a_start_that_does_not_carry_brackets_from_zero():
    found = payload.search(hand_walk, 5.0, tolerance_kg=0.5, tolerance_rel=0.01)
    # 5 saturates, 0 carries: halves of [0, 5] until within 0.5 kg.
    assert masses(found) == [5.0, 0.0, 2.5, 3.75, 3.125, 2.8125]
    assert (found.payload_kg, found.upper_kg) == (2.5, 2.8125)


def test_the_relative_tolerance_decides_above_ten_grams_a_percent():
    # A threshold of 26 kg: 1 % of the payload (0.26 kg) is wider than 10 g, and ends the search sooner.
    walk = lambda m: hand_walk(m, threshold=26.0)  # noqa: E731
    found = payload.search(walk, 10.0)
    assert masses(found)[:3] == [10.0, 20.0, 40.0]
    assert found.upper_kg - found.payload_kg <= 0.01 * found.payload_kg
    assert found.upper_kg - found.payload_kg > 0.01 * found.payload_kg / 2  # one halving fewer would not do
    assert found.payload_kg < 26.0 < found.upper_kg
    assert payload.tolerance(26.0) == pytest.approx(0.26) and payload.tolerance(0.5) == 0.01
    assert payload.tolerance(2.0, tolerance_kg=0.1, tolerance_rel=0.2) == pytest.approx(0.4)
    assert payload.tolerance(2.0, tolerance_kg=0.5, tolerance_rel=0.2) == 0.5


def test_a_body_mass_of_zero_starts_at_a_hundred_grams():
    found = payload.search(hand_walk, 0.0, tolerance_kg=1.0)
    assert masses(found)[:2] == [payload.MIN_START_KG, 2 * payload.MIN_START_KG] == [0.1, 0.2]


def test_no_payload_when_the_legs_alone_saturate_or_nothing_ever_does():
    with pytest.raises(payload.PayloadError, match=r"even with body mass 0 \(the legs alone, 0\.600 kg\) the "
                                                   r"left_front knee servo saturates \(1\.000 N m of 1\.000 N m stall "
                                                   r"at t = 0\.0\d\d s\): no payload at these commands; walk slower "
                                                   r"\(--speed\), with a longer --stride or --cycle-time, or a lower "
                                                   r"--step-height$"):
        payload.search(lambda m: hand_walk(m, threshold=-0.1), 1.0)
    steps = []
    with pytest.raises(payload.PayloadError, match=r"no servo saturated up to a body mass of 104858 kg; check the "
                                                   r"FMU's stall torques \(tau_stall_1\.\.3\)$"):
        payload.search(lambda m: steps.append(m) or hand_walk(m, threshold=1e9), 0.1)
    # The start and twenty doublings: 0.1 kg * 2^20.
    assert len(steps) == 1 + payload.MAX_DOUBLINGS and steps[-1] == pytest.approx(0.1 * 2 ** 20)


def test_bad_search_input_is_refused():
    for kwargs, message in (({"tolerance_kg": 0.0}, "--tolerance-kg must be a positive number"),
                            ({"tolerance_rel": -0.1}, "--tolerance-rel must be a positive number")):
        with pytest.raises(ConfigError, match=message):
            payload.search(hand_walk, 1.0, **kwargs)
    with pytest.raises(ConfigError, match="the body mass must be >= 0 kg, got -1: pass a mass of 0 or more with "
                                          "--body-mass KG$"):
        payload.search(hand_walk, -1.0)
    with pytest.raises(ConfigError, match="the body mass must be >= 0 kg"):
        payload.search(hand_walk, float("nan"))
    # A walk without servo torques (a kinematic leg) cannot be judged.
    res = hand_walk(1.0, fmu="fmus/HexapodLeg.fmu")
    res.meta.pop("stall_torque_Nm")
    with pytest.raises(ConfigError, match="needs the dynamic leg's torques .* which fmus/HexapodLeg.fmu lacks"):
        payload.evaluate(lambda m: res, 1.0)


class FirstHalf:
    """Judges the first half of the walk only: carries up to 3.5 kg in all (a body of 2.9 kg), whatever the torques."""

    def rows(self, res):
        return np.arange(len(res.time) // 2)

    def __call__(self, res):
        carries = res.meta["mass"]["total_kg"] <= 3.5
        return carries, [] if carries else [("left_rear", "hip")]


def test_a_judge_decides_on_its_own_rows():

    e = payload.evaluate(hand_walk, 2.8, judge=FirstHalf())
    assert e.carries and e.saturated == []  # its verdict, though the knees reach stall (at 2.6 kg)
    e = payload.evaluate(hand_walk, THRESHOLD_KG - 0.5, judge=FirstHalf())
    # Its peaks are those of its rows: the last row judged (t = 0.049 s), not the walk's at 0.05 s.
    assert e.worst["peak_time_s"] == pytest.approx(0.049)
    e = payload.evaluate(hand_walk, 3.0, judge=FirstHalf())
    assert not e.carries and e.saturated == [("left_rear", "hip")]


def test_the_search_and_find_payload_judge_by_the_judge_given():
    # FirstHalf carries a body of up to 2.9 kg: not the torques' 2.6 kg.
    found = payload.search(hand_walk, 1.0, tolerance_kg=0.05, judge=FirstHalf())
    assert 2.6 < found.payload_kg <= 2.9 < found.upper_kg <= found.payload_kg + 0.05
    lines = []
    robot = load_robot(None).with_body_mass(1.0)
    found, _ = payload.find_payload(robot, gait.GAITS["tripod"], gait.WalkCommand(cycles=1), hand_walk,
                                    tolerance_kg=0.05, report=lines.append, judge=FirstHalf())
    assert 2.6 < found.payload_kg <= 2.9 < found.upper_kg and len(lines) == len(found.steps)


def test_a_walks_seconds_are_its_own():
    t0 = time.perf_counter()
    e = payload.evaluate(hand_walk, 1.0)
    assert 0 <= e.seconds <= time.perf_counter() - t0


def test_the_report_gets_a_line_per_walk():
    lines = []
    found = payload.search(hand_walk, 1.0, report=lines.append)
    assert len(lines) == len(found.steps)
    assert lines[0].startswith("  [ 1] body   1.0000 kg (robot   1.600 kg)") and "carries" in lines[0]
    assert "SATURATES left_front knee" in lines[2]


def test_find_payload_starts_at_the_robots_body_mass_and_says_what_it_walked():
    robot = load_robot(None).with_body_mass(1.0)
    g, command = gait.GAITS["tripod"], gait.WalkCommand(cycles=1)
    found, meta = payload.find_payload(robot, g, command, hand_walk, settings={"step_s": 1e-3})
    assert masses(found)[0] == 1.0 and found.payload_kg == 2.59375
    assert meta["gait"] == {"name": "tripod", "duty": 0.5, "offsets": [0.0, 0.5, 0.0, 0.5, 0.0, 0.5]}
    assert meta["step_s"] == 1e-3 and meta["legs_kg"] == LEGS_KG and meta["stall_torque_Nm"] == STALL
    assert meta["robot"]["body_mass_kg"] == 1.0 and meta["tolerance"] == {"kg": 0.01, "rel": 0.01}
    assert meta["fmu"] == "fmus/HexapodLegDynamic.fmu" and meta["leg_names"] == list(LEGS)
    assert meta["fmu_sha256"] == "0" * 64 and meta["command"] == command.as_dict()
    assert meta["robot"] == {"name": robot.name, "source": robot.source, "body_mass_kg": 1.0}
    # A robot file's body mass of 0, or below 1 kg, starts there (at 0.1 kg: doubling from 0 goes nowhere).
    for start in (0.0, 0.5):
        found, _ = payload.find_payload(robot, g, command, hand_walk, start_kg=start, tolerance_kg=1.0)
        assert masses(found)[0] == max(start, 0.1)
    found, _ = payload.find_payload(robot, g, command, hand_walk, start_kg=5.0, tolerance_kg=0.5)
    assert masses(found)[:2] == [5.0, 0.0]
    with pytest.raises(ConfigError, match="the first body mass must be >= 0 kg"):
        payload.find_payload(robot, g, command, hand_walk, start_kg=-2.0)


def test_slopes_up_and_across():
    assert payload.slope_of("up", 0.2) == (0.0, -0.2) and payload.slope_of("across", 0.2) == (0.2, 0.0)
    with pytest.raises(ConfigError, match="unknown slope direction 'down': choose one of up, across"):
        payload.slope_of("down", 0.2)


def test_an_evaluation_carries_its_walks_servo_work_and_cost_of_transport():
    mass = THRESHOLD_KG - 0.5  # below stall: the knees unclamped, peak * sin
    res = hand_walk(mass)
    for out in res.outputs:
        out.update(qd_1=np.zeros(N), qd_2=np.full(N, 2.0), qd_3=np.zeros(N))  # only the knees turn, 2 rad/s
    res.body[:, 0] = np.linspace(0.0, 0.1, N)  # 100 mm forward
    e = payload.evaluate(lambda m: res, mass)
    # The knee torque of leg i is peak (1 - 0.01 i) sin(pi t / 0.1): its work at 2 rad/s over 0.1 s is
    # 2 peak (1 - 0.01 i) 0.2 / pi (the integral; the sum over the steps is within 1e-4 of it).
    peak = (mass + LEGS_KG) / (THRESHOLD_KG + LEGS_KG)
    work = sum(2.0 * peak * (1.0 - 0.01 * i) * 0.2 / np.pi for i in range(6))
    assert e.energy_J == pytest.approx(work, rel=1e-3)
    assert e.cost_of_transport == pytest.approx(work / ((mass + LEGS_KG) * 9.80665 * 0.1), rel=1e-3)
    # A walk without joint speeds has neither.
    bare = payload.evaluate(hand_walk, mass)
    assert bare.energy_J is None and bare.cost_of_transport is None
