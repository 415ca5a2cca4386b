"""The dynamic robot's payload on slopes (issue 19 point 4): the plan turned onto the ground, the slope
directions' signs, ``payload --slopes`` (its spec field, errors, outputs)."""

import json
import math

import numpy as np
import pytest

from conftest import FMU_PATHS, run_cli
from cosim.hexapod import dynamic_walk, gait, ground, payload, payload_criterion
from cosim.hexapod.frames import body_transforms
from cosim.hexapod.robot import load_robot
from cosim.jobs import specs

ROBOT = load_robot()


def ground_normal(slope_x, slope_y):
    """The ground's normal as HexapodLeg.RobotDynamic writes it: Rot_y(slope_y) Rot_x(slope_x) e_z."""
    return np.array([math.sin(slope_y) * math.cos(slope_x), -math.sin(slope_x), math.cos(slope_y) * math.cos(slope_x)])


@pytest.mark.parametrize("slope", [(0.0, -0.3), (0.2, 0.0), (0.15, -0.25)])
def test_the_plan_on_a_slope_puts_the_stance_feet_on_the_ground_and_the_body_above_it(slope):
    flat = gait.plan_walk(ROBOT, gait.GAITS["tripod"], gait.WalkCommand(cycles=1, yaw_rate=0.2), 1e-3)
    plan = ground.on_ground(flat, slope)
    n = ground_normal(*slope)
    # The ground plane passes through the world origin: a point p is on it when n . p = 0.
    on_plane = np.einsum("j,lkj->lk", n, plan.foot_world)
    assert np.abs(on_plane[flat.stance.T]).max() < 1e-12
    assert np.abs(flat.foot_world[..., 2][flat.stance.T]).max() < 1e-12  # the flat plan's stance feet at z = 0
    # The body at its planned height above the ground, along the normal; parallel to it as it was to the flat.
    assert plan.body[:, :3] @ n == pytest.approx(flat.body[:, 2], abs=1e-12)
    assert np.einsum("j,kj->k", n, plan.body_T[:, :3, 2]) == pytest.approx(np.cos(flat.body[:, 3])
                                                                           * np.cos(flat.body[:, 4]), abs=1e-12)
    # The pose's roll, pitch and yaw are its transform's; the legs' targets are the flat plan's.
    assert np.abs(body_transforms(plan.body) - plan.body_T).max() < 1e-12
    assert np.array_equal(plan.foot_leg, flat.foot_leg) and np.array_equal(plan.q0, flat.q0)
    assert ground.on_ground(flat, (0.0, 0.0)) is flat


def test_up_the_hill_rises_along_the_walk_and_across_to_the_left():
    a = math.radians(10)
    for direction, rising in (("up", np.array([1.0, 0.0])), ("across", np.array([0.0, 1.0]))):
        n = ground_normal(*payload.slope_of(direction, a))
        # Height of the ground one metre along `rising`, and one metre along the other horizontal axis.
        height = -(n[:2] @ rising) / n[2]
        other = -(n[:2] @ rising[::-1]) / n[2]
        assert height == pytest.approx(math.tan(a), rel=1e-12) and other == pytest.approx(0.0, abs=1e-15)
    with pytest.raises(ValueError, match="unknown slope direction"):
        payload.slope_of("down", a)


def test_slopes_field_takes_one_or_more_angles_and_needs_the_dynamic_body():
    spec = specs.from_user(specs.PayloadSpec, {"body": "dynamic", "slopes": [0, 10], "slope_directions": ["up"]})
    assert spec.slopes == pytest.approx((0.0, math.radians(10))) and spec.slope_directions == ("up",)
    for values, message in (({"slopes": [10]}, "needs --body dynamic"),
                            ({"body": "dynamic", "slopes": [10], "slope": [1, 0]}, "not both"),
                            ({"body": "dynamic", "slopes": [50]}, "beyond 45 deg"),
                            ({"body": "dynamic", "slopes": []}, "one or more values"),
                            ({"body": "dynamic", "slopes": [5], "slope_directions": ["down"]}, "invalid choice")):
        with pytest.raises(specs.SpecError, match=message):
            specs.from_user(specs.PayloadSpec, values)


def test_payload_slopes_bad_input_is_one_line(tmp_path):
    proc = run_cli("payload", "--slopes", 10, "--out", tmp_path / "p")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "--slopes needs --body dynamic" in proc.stderr
    assert not (tmp_path / "p").exists()


@pytest.mark.fmu
@pytest.mark.slow
def test_payload_slopes_writes_a_search_per_slope(tmp_path):
    # Coarse (a 20 % bracket) to stay quick: 0 and 15 deg, up and across; 0 deg is one search for both.
    out = tmp_path / "s"
    proc = run_cli("payload", "--body", "dynamic", "--slopes", 0, 15, "--slope-directions", "up", "across",
                   "--tolerance-rel", 0.2, "--tolerance-kg", 0.5, "--robot-fmu", FMU_PATHS["HexapodRobotDynamic"],
                   "--out", out)
    assert proc.returncode == 0, proc.stderr
    data = json.loads((out / "slopes.json").read_text())
    rows = data["searches"]
    assert [(r["direction"], round(math.degrees(r["angle_rad"]))) for r in rows] == [
        ("up", 0), ("up", 15), ("across", 0), ("across", 15)]
    assert rows[1]["slope_rad"] == pytest.approx([0.0, -math.radians(15)])
    assert rows[3]["slope_rad"] == pytest.approx([math.radians(15), 0.0])
    assert rows[1]["ground"]["slope_rad"] == pytest.approx(rows[1]["slope_rad"])
    assert rows[0]["steps"] == rows[2]["steps"]  # the flat ground searched once
    assert proc.stdout.count("slope up 0 deg") == 1 and "slope across 0 deg" not in proc.stdout
    for r in rows:
        assert r["payload_kg"] < r["saturating_kg"] <= r["payload_kg"] + max(0.5, 0.2 * r["payload_kg"]) + 1e-12
        assert any(s["carries"] and s["body_mass_kg"] == r["payload_kg"] for s in r["steps"])
    assert (out / "slopes.png").stat().st_size > 10_000
    assert "payload against slope" in proc.stdout and proc.stdout.count(" up ") + proc.stdout.count(" across ") >= 4


def test_the_dynamic_searchs_limiting_joint_is_the_one_judged_on_the_steady_cycles():
    # The dynamic rule judges the steady cycles only; the joint it names, its peak and the peak's time are the
    # largest share of stall over those rows of the walk at the mass found, recomputed here from its outputs.
    fmu = FMU_PATHS["HexapodRobotDynamic"]
    criterion = payload_criterion.PayloadCriterion()
    command = gait.WalkCommand(cycles=3)
    walk_at = lambda m: dynamic_walk.walk_dynamic(ROBOT.with_body_mass(m), gait.GAITS["tripod"], command,  # noqa: E731
                                                  str(fmu))
    e = payload.evaluate(walk_at, 2.0, judge=criterion)
    res = walk_at(2.0)
    rows = res.steady_rows()
    T = res.meta["cycle_time_s"]
    assert T - 1e-9 <= e.worst["peak_time_s"] <= 3 * T + 1e-9
    stall = res.meta["stall_torque_Nm"]
    shares = {(name, joint): np.abs(res.outputs[i][f"tau_{j + 1}"][rows]).max() / stall[j]
              for i, name in enumerate(res.meta["leg_names"]) for j, joint in enumerate(("hip", "knee", "ankle"))}
    leg, joint = max(shares, key=shares.get)
    assert (e.worst["leg"], e.worst["joint"]) == (leg, joint)
    assert e.worst["peak_share_of_stall"] == pytest.approx(shares[leg, joint], rel=1e-12)
    # Over the whole walk the start-up's peaks count too: never less than over the steady cycles.
    whole = payload.evaluate(walk_at, 2.0)
    assert whole.worst["peak_share_of_stall"] >= e.worst["peak_share_of_stall"]
