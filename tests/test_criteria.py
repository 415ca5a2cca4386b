"""The dynamic payload criterion, one rule at a time (issue 36): results built by hand so that exactly one
rule decides.

`cosim.hexapod.payload_criterion.PayloadCriterion` is a pure function of a walk's arrays. docs/hexapod.md
states its four rules: over the steady cycles (from the end of the first cycle to the end of the last
whole one) no servo stays saturated longer than 20 ms at a stretch, the body stays within 10 mm of its
planned height and within 10 deg of its planned roll and pitch, and (over the whole walk) no stance foot
slips more than 5 mm. Each test here starts from a walk that breaks none of them (the body as planned,
every foot still, no servo saturated) and moves one quantity to just inside and just beyond its bound,
so a criterion that dropped or loosened that one rule passes a walk it must fail. The bounds are written
here from the documentation, not read from the class.
"""

import math

import numpy as np
import pytest

from cosim.hexapod.dynamic_results import DynamicWalkResults
from cosim.hexapod.payload_criterion import PayloadCriterion

LEGS = ("left_front", "left_middle", "left_rear", "right_front", "right_middle", "right_rear")
H = 1e-3  # s, the communication step
CYCLE = 0.1  # s
WALK = 0.3  # s: three cycles, so the steady rows are t in [0.1, 0.3]
TIME = np.round(np.arange(0, round(0.35 / H) + 1) * H, 12)  # 0.05 s of stop after the walk
STEADY = (TIME >= CYCLE - 1e-9) & (TIME <= WALK + 1e-9)
START_UP = TIME < CYCLE - 1e-9

# The documented bounds, SI.
SATURATED_S = 0.020
SAG_M = 0.010
TILT_RAD = math.radians(10.0)
SLIP_M = 0.005


def still_walk():
    """A walk that carries: the body exactly as planned (at z = 0), every foot still, no servo saturated.

    Legs 0, 2, 4 stand on [0, 0.15) s and 1, 3, 5 on [0.15, 0.35]; one stance each is enough for the slip
    rule (the distance a foot moves from its touch-down within one stance).
    """
    n = len(TIME)
    body = np.zeros((n, 6))
    stance = np.zeros((n, 6), dtype=bool)
    first = TIME < 0.15
    stance[:, 0::2] = first[:, None]
    stance[:, 1::2] = ~first[:, None]
    feet = np.zeros((6, n, 3))
    outputs = [{f"sat_{j}": np.zeros(n) for j in (1, 2, 3)} for _ in LEGS]
    meta = {"step": H, "leg_names": list(LEGS), "cycle_time_s": CYCLE, "walk_time_s": WALK}
    res = DynamicWalkResults(time=TIME.copy(), body=body, com=np.zeros((n, 3)), margin=np.ones(n), stance=stance,
                             foot=feet, foot_des=feet.copy(), outputs=outputs, meta=meta)
    res.body_actual, res.contact, res.posture = body.copy(), stance.copy(), np.zeros((n, 3))
    return res


def judge(res):
    return PayloadCriterion()(res)


def test_a_walk_that_breaks_no_rule_carries():
    assert judge(still_walk()) == (True, [])


def test_the_default_bounds_are_the_documented_ones():
    c = PayloadCriterion()
    assert (c.max_saturated_s, c.max_sag_m, c.max_slip_m) == (SATURATED_S, SAG_M, SLIP_M)
    assert c.max_tilt_rad == pytest.approx(TILT_RAD, rel=1e-15)
    # payload.json records the criterion: its four bounds by name.
    assert c.as_dict() == {"max_saturated_s": SATURATED_S, "max_sag_m": SAG_M, "max_tilt_rad": c.max_tilt_rad,
                           "max_slip_m": SLIP_M}


@pytest.mark.parametrize("axis", [3, 4], ids=["roll", "pitch"])
def test_tilt_alone_decides(axis):
    # Tilted by more than 10 deg against the plan for one sample of the steady cycles: it tips, though the
    # body is at its height, no foot moves and no servo saturates. Exactly 10 deg is within.
    for tilt, carries in ((TILT_RAD, True), (math.radians(10.5), False), (-math.radians(10.5), False),
                          (math.radians(30.0), False)):
        res = still_walk()
        res.body_actual[200, axis] = tilt
        assert judge(res) == (carries, []), (axis, tilt)
    # The plan's own tilt is no tilt: the body following a planned 20 deg roll exactly carries.
    res = still_walk()
    res.body[:, axis] = res.body_actual[:, axis] = math.radians(20.0)
    assert judge(res) == (True, [])
    # Only the steady cycles are judged: a start-up that tips (and recovers) still carries.
    res = still_walk()
    res.body_actual[START_UP, axis] = math.radians(30.0)
    assert judge(res) == (True, [])


def test_tilt_about_yaw_is_not_tipping():
    # The rule is on roll and pitch: a body that turns 30 deg off its planned heading has not tipped.
    res = still_walk()
    res.body_actual[STEADY, 5] = math.radians(30.0)
    assert judge(res) == (True, [])


def test_sag_alone_decides():
    for dz, carries in ((-SAG_M, True), (-0.0105, False), (0.0105, False), (-0.05, False)):
        res = still_walk()
        res.body_actual[STEADY, 2] = dz
        assert judge(res) == (carries, []), dz
    # Sag is against the planned height, wherever that is: at 120 mm, a body at 120 mm carries, at 109 mm not.
    for dz, carries in ((0.0, True), (-0.011, False)):
        res = still_walk()
        res.body[:, 2] = 0.12
        res.body_actual[:, 2] = 0.12 + dz
        assert judge(res) == (carries, []), dz
    # A body 50 mm low during the start-up only carries; so does one 50 mm off sideways (x, y are not sag).
    res = still_walk()
    res.body_actual[START_UP, 2] = -0.05
    res.body_actual[:, 0] = res.body_actual[:, 1] = 0.05
    assert judge(res) == (True, [])


@pytest.mark.parametrize("leg", [0, 5])
def test_slip_alone_decides(leg):
    # A stance foot that creeps along x during its stance: 5 mm from its touch-down is within, 5.5 mm is not.
    # The body, its height and tilt are as planned and no servo saturates.
    in_stance = np.flatnonzero(still_walk().stance[:, leg])
    for creep, carries in ((SLIP_M, True), (0.0055, False), (0.05, False)):
        res = still_walk()
        res.foot[leg, in_stance, 0] = np.linspace(0.0, creep, len(in_stance))
        assert judge(res) == (carries, []), (leg, creep)
    # The foot in the air may move anywhere: a swing is not a slip.
    res = still_walk()
    swing = ~res.stance[:, leg]
    res.foot[leg, swing, 2] = 0.03
    assert judge(res) == (True, [])


def test_slip_is_judged_over_the_whole_walk():
    # Unlike the other three rules, slip counts in the start-up too (docs/hexapod.md: no stance foot slips
    # more than 5 mm, over the whole walk): leg 0's stance is [0, 0.15) s, its creep here ends by 0.05 s.
    res = still_walk()
    creeping = np.flatnonzero(TIME <= 0.05)
    res.foot[0, creeping, 1] = np.linspace(0.0, 0.006, len(creeping))
    res.foot[0, creeping[-1] + 1:, 1] = 0.006
    assert judge(res) == (False, [])


@pytest.mark.parametrize("leg, joint", [(0, 1), (3, 2), (5, 3)])
def test_saturation_alone_decides(leg, joint):
    names = {1: "hip", 2: "knee", 3: "ankle"}
    # 20 samples of 1 ms saturated at a stretch is 20 ms: within. 21 is beyond.
    for samples, carries in ((20, True), (21, False), (200, False)):
        res = still_walk()
        res.outputs[leg][f"sat_{joint}"][150:150 + samples] = 1.0
        assert judge(res) == (carries, [] if carries else [(LEGS[leg], names[joint])]), samples
    # Many short saturations (15 ms each, 5 ms apart) are not one long one.
    res = still_walk()
    for start in range(110, 290, 20):
        res.outputs[leg][f"sat_{joint}"][start:start + 15] = 1.0
    assert judge(res) == (True, [])
    # A start-up saturated for 80 ms is not judged.
    res = still_walk()
    res.outputs[leg][f"sat_{joint}"][START_UP] = 1.0
    assert judge(res) == (True, [])


def test_every_joint_saturated_too_long_is_named_in_leg_and_joint_order():
    res = still_walk()
    for leg, joint in ((4, 3), (1, 1), (1, 2)):
        res.outputs[leg][f"sat_{joint}"][120:160] = 1.0
    assert judge(res) == (False, [(LEGS[1], "hip"), (LEGS[1], "knee"), (LEGS[4], "ankle")])


def test_the_bounds_are_the_criterions_own():
    # A criterion built with other bounds judges by them (a search on rougher ground may loosen one).
    res = still_walk()
    res.body_actual[STEADY, 3] = math.radians(15.0)
    assert not judge(res)[0]
    assert PayloadCriterion(max_tilt_rad=math.radians(20.0))(res) == (True, [])
    res = still_walk()
    in_stance = np.flatnonzero(res.stance[:, 2])
    res.foot[2, in_stance, 0] = np.linspace(0.0, 0.008, len(in_stance))
    assert PayloadCriterion(max_slip_m=0.01)(res) == (True, []) and not judge(res)[0]
    res = still_walk()
    res.body_actual[STEADY, 2] = -0.015
    assert PayloadCriterion(max_sag_m=0.02)(res) == (True, []) and not judge(res)[0]
    res = still_walk()
    res.outputs[0]["sat_1"][150:180] = 1.0
    assert PayloadCriterion(max_saturated_s=0.05)(res) == (True, []) and not judge(res)[0]
