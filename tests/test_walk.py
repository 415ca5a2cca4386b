"""The hexapod walk: six real instances of the leg FMU, checked against independent computations."""

import math

import numpy as np
import pytest

from conftest import ROOT, run_cli
from cosim.fmi.fmu import CoSimulationFMU
from cosim.fmi.leg_fmu import COMMANDS, STANDARD_OUTPUTS, start_values
from cosim.hexapod import gait, stability
from cosim.hexapod import robot as robot_mod
from cosim.hexapod.gait import GAITS, WalkCommand, plan_walk
from cosim.hexapod.robot import body_transform, load_robot
from cosim.hexapod.walk import walk
from cosim.leg import kinematics as kin

ROBOT = load_robot()


@pytest.fixture(scope="module")
def tripod(leg_fmu):
    return walk(ROBOT, GAITS["tripod"], WalkCommand(cycles=2.0), leg_fmu)


def _world_feet_from_angles(res, robot):
    """Body pose o mount o forward kinematics of the recorded joint angles: shape (6, N, 3)."""
    out = np.empty_like(res.foot)
    for k, pose in enumerate(res.body):
        T_wb = body_transform(*pose)
        for i, rl in enumerate(robot.legs):
            p = kin.foot_position(res.q[i, k], rl.leg)
            out[i, k] = (T_wb @ rl.mount.transform() @ np.append(p, 1.0))[:3]
    return out


def test_every_foot_is_the_pose_the_mount_and_the_kinematics_of_its_angles(tripod):
    expected = _world_feet_from_angles(tripod, ROBOT)
    assert np.abs(tripod.foot - expected).max() < 1e-9


def test_the_csv_columns_carry_the_same_numbers(tripod, tmp_path):
    from cosim.engine.results import write_results

    write_results(tripod, tmp_path)
    data = np.genfromtxt(tmp_path / "results.csv", delimiter=",", names=True)
    for i in range(6):
        for j, a in enumerate("xyz"):
            np.testing.assert_array_equal(data[f"leg{i + 1}_foot_{a}"], tripod.foot[i, :, j])
            np.testing.assert_array_equal(data[f"leg{i + 1}_foot_des_{a}"], tripod.foot_des[i, :, j])
        np.testing.assert_array_equal(data[f"leg{i + 1}_q_1"], tripod.q[i, :, 0])
        np.testing.assert_array_equal(data[f"leg{i + 1}_stance"], tripod.stance[:, i].astype(float))
    for name in ("body_x", "body_y", "body_z", "body_roll", "body_pitch", "body_yaw", "com_x", "stability_margin"):
        assert name in data.dtype.names


@pytest.mark.parametrize("name", list(GAITS))
def test_measured_duty_factor_is_the_gaits(name):
    g = GAITS[name]
    plan = plan_walk(ROBOT, g, WalkCommand(cycles=4.0), 1e-3)
    T = plan.cycle_time
    # Whole cycles away from the start and the stop, where the pattern is periodic.
    window = (plan.time >= T) & (plan.time < 3 * T)
    measured = plan.stance[window].mean(axis=0)
    np.testing.assert_allclose(measured, g.duty, atol=2e-3)


def test_stance_feet_stay_put_in_the_plan_and_swing_feet_land_softly():
    plan = plan_walk(ROBOT, GAITS["ripple"], WalkCommand(yaw_rate=math.radians(8)), 1e-3)
    h = plan.time[1]
    for i in range(6):
        s = plan.stance[:, i]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], s.astype(int), [0]])))
        for a, b in zip(edges[0::2], edges[1::2]):
            assert np.abs(plan.foot_world[i, a:b] - plan.foot_world[i, a]).max() == 0.0
            if a > 0:
                # Vertical speed at touch-down: the swing's last chord is O(h^3) of the step height.
                vz = (plan.foot_world[i, a, 2] - plan.foot_world[i, a - 1, 2]) / h
                assert abs(vz) < 1e-3
        lifting = ~s & np.concatenate([[True], s[:-1]])  # the first sample of a swing: at or just after lift-off
        assert plan.foot_world[i, ~s & ~lifting, 2].min() > 0.0  # a swing foot is above the ground
        assert plan.foot_world[i, lifting, 2].min() >= 0.0 and plan.foot_world[i, lifting, 2].max() < 1e-6


def test_stable_and_planted_in_every_gait(leg_fmu):
    for name in GAITS:
        s = walk(ROBOT, GAITS[name], WalkCommand(cycles=1.0), leg_fmu).summary()
        assert s["min_stability_margin_mm"] > 0, name
        assert s["max_stance_slip_mm"] < 0.05, name


def test_turning_and_sideways_walks_run(leg_fmu):
    turn = walk(ROBOT, GAITS["tripod"], WalkCommand(yaw_rate=math.radians(10), cycles=1.0), leg_fmu)
    s = turn.summary()
    assert s["yaw_change_rad"] > math.radians(5) and s["max_stance_slip_mm"] < 0.05
    side = walk(ROBOT, GAITS["tripod"], WalkCommand(heading=math.pi / 2, cycles=1.0), leg_fmu)
    d = side.body[-1, :2] - side.body[0, :2]
    assert d[1] > 0.02 and abs(d[0]) < 1e-9
    assert side.summary()["max_stance_slip_mm"] < 0.05


def test_six_instances_are_exactly_six_single_runs(tripod, leg_fmu):
    # Replay each leg's recorded commands through one instance alone: the same outputs, bit for bit.
    h = tripod.meta["step"]
    n = len(tripod.time) - 1
    for i in (0, 3, 5):
        leg = ROBOT.legs[i].leg.replace(q0=tripod.meta["q0_rad"][i])
        with CoSimulationFMU(leg_fmu, start_values=start_values(leg), instance_name="alone") as fmu:
            read, write, step = fmu.reader(STANDARD_OUTPUTS[:6]), fmu.writer(COMMANDS), fmu.stepper()
            Y = [read()]
            for k in range(n):
                write(tripod.qdot_cmd[i, k])
                step(k * h, h)
                Y.append(read())
        np.testing.assert_array_equal(np.array(Y)[:, 0:3], tripod.q[i])


def test_stability_margin_is_the_distance_to_the_nearest_edge():
    # A square of side 2 centred on the origin: the margin is 1 - |x| - ... computed by hand.
    sq = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
    assert stability.stability_margin(sq, [0.0, 0.0]) == pytest.approx(1.0)
    assert stability.stability_margin(sq, [0.5, -0.2]) == pytest.approx(0.5)
    assert stability.stability_margin(sq, [3.0, 0.0]) == pytest.approx(-2.0)
    assert stability.stability_margin(sq, [2.0, 2.0]) == pytest.approx(-math.sqrt(2.0))
    # Random triangles against the inscribed-point formula: distance to each edge line, by cross products.
    rng = np.random.default_rng(3)
    for _ in range(50):
        P = rng.normal(size=(3, 2))
        w = rng.dirichlet([1, 1, 1])
        c = w @ P  # inside
        d = []
        for a, b in ((0, 1), (1, 2), (2, 0)):
            e = P[b] - P[a]
            d.append(abs(e[0] * (c - P[a])[1] - e[1] * (c - P[a])[0]) / np.linalg.norm(e))
        assert stability.stability_margin(P, c) == pytest.approx(min(d), rel=1e-12, abs=1e-12)
    assert stability.stability_margin(sq[:2], [0.0, 0.0]) == pytest.approx(-1.0)  # two feet: no inside


@pytest.mark.fmu
def test_walk_command_writes_its_files(tmp_path):
    out = tmp_path / "walk"
    r = run_cli("walk", "--gait", "wave", "--cycles", "1", "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    for name in ("results.csv", "summary.json", "gait.png", "footprints.png", "stability.png",
                 "hexapod_stills.png", "hexapod.gif"):
        assert (out / name).is_file(), name
    assert "min stability margin" in r.stdout


@pytest.mark.parametrize("f", [0.0, 0.1, 0.3])
def test_swing_feet_lift_straight_off_and_set_straight_down(f):
    # Below the height the vertical profile H 64 u^3 (1 - u)^3 has at u = f, a swing foot stands over the
    # foothold it left (rising) or the one it lands on (falling); above it, it moves on between them.
    c = WalkCommand(lift_fraction=f)
    plan = plan_walk(ROBOT, GAITS["tripod"], c, 1e-3)
    z_f = c.step_height * 64 * f ** 3 * (1 - f) ** 3
    swings = 0
    for i in range(6):
        s = plan.stance[:, i]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], (~s).astype(int), [0]])))
        for a, b in zip(edges[0::2], edges[1::2]):  # swing samples a..b-1, stance before and after
            seg, start, end = plan.foot_world[i, a:b], plan.foot_world[i, max(a - 1, 0)], plan.foot_world[i, b]
            half = np.arange(b - a) < (b - a) / 2
            low = seg[:, 2] < z_f * (1 - 1e-9)
            np.testing.assert_allclose(seg[low & half, :2], np.broadcast_to(start[:2], seg[low & half, :2].shape),
                                       rtol=0, atol=1e-12)
            np.testing.assert_allclose(seg[low & ~half, :2], np.broadcast_to(end[:2], seg[low & ~half, :2].shape),
                                       rtol=0, atol=1e-12)
            high = seg[:, 2] > z_f * (1 + 1e-6)
            moving = np.linalg.norm(np.diff(seg[high, :2], axis=0), axis=1) > 0
            assert moving.all()
            assert seg[:, 2].max() == pytest.approx(c.step_height, rel=1e-5)
            swings += 1
    assert swings >= 6


@pytest.mark.parametrize("args, message", [
    (["--gait", "trot"], "unknown gait 'trot'"),
    (["--stride", "400"], "cannot reach its foot target"),
    (["--step-height", "200"], "would cross its"),
    (["--lift-fraction", "0.5"], "--lift-fraction must be in [0, 0.5), got 0.5"),
    (["--robot", "ROBOT_NO_MOUNT"], "has no mount"),
    (["--robot", "ROBOT_BAD_TOML"], "is not valid TOML"),
    (["--robot", "ROBOT_BAD_DUTY", "--gait", "slow"], "duty factor must be in (0, 1)"),
])
@pytest.mark.fmu
def test_bad_walk_input_gets_one_line_and_writes_nothing(tmp_path, args, message):
    text = (ROOT / "cosim" / "hexapod" / "robots" / "default.toml").read_text()
    files = {
        "ROBOT_NO_MOUNT": text.replace('mount = { x = 0.0, y = 0.095, z = 0.0, yaw = 0.0 }', ""),
        "ROBOT_BAD_TOML": text + "\n[[legs\n",
        "ROBOT_BAD_DUTY": text + "\n[gaits.slow]\nduty = 1.2\noffsets = [0, 0.5, 0, 0.5, 0, 0.5]\n",
    }
    for k, v in files.items():
        if k in args:
            (tmp_path / f"{k}.toml").write_text(v)
            args = [str(tmp_path / f"{k}.toml") if a == k else a for a in args]
    out = tmp_path / "out"
    r = run_cli("walk", *args, "--out", out, "--quiet")
    assert r.returncode == 2
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not out.exists()


def test_custom_gait_from_the_robot_file(tmp_path):
    text = (ROOT / "cosim" / "hexapod" / "robots" / "default.toml").read_text()
    path = tmp_path / "r.toml"
    path.write_text(text + "\n[gaits.quad]\nduty = 0.75\noffsets = [0.0, 0.25, 0.5, 0.5, 0.75, 0.0]\n")
    r = robot_mod.load_robot(path)
    g = gait.gait("quad", r)
    assert g.duty == 0.75 and g.offsets[4] == 0.75


@pytest.mark.parametrize("name, feet", [("tripod", 3), ("ripple", 4), ("amble", 4), ("wave", 5)])
def test_never_fewer_feet_down_than_the_gait_keeps(name, feet):
    # Events that fall on a sample within rounding (t = 2 as 1.9999999999999998) must not drop a foot.
    for h in (1e-3, 2e-3, 5e-4):
        plan = plan_walk(ROBOT, GAITS[name], WalkCommand(cycles=3.0), h)
        assert plan.stance.sum(axis=1).min() == feet, (name, h)


def test_the_robot_files_leg_masses_are_the_dynamic_legs_bodies():
    """default.toml's [leg_mass] links (for a kinematic leg FMU) are the dynamic leg's default link masses from
    cosim.tables.BODY: each link's tube (mass per length times its length) and the body at its far end."""
    from cosim import tables
    from cosim.hexapod.robot import load_robot
    from cosim.leg.description import STUDY_LEG

    body = {d.name: d.values for d in tables.BODY}
    expected = [rho * L + m for rho, L, m in zip(body["rho"], STUDY_LEG.lengths, body["m_end"])]
    assert load_robot(None).leg_link_masses == pytest.approx(expected, rel=0, abs=1e-12)


def test_a_stance_written_as_a_robot_file_reads_back_and_stands_where_it_says(tmp_path, leg_fmu):
    # An optimised design (other lengths, a lower body, feet nearer the hips) as best_robot.toml writes it.
    design = load_robot().with_leg_lengths((0.045, 0.08, 0.12)).with_stance(height=0.09, foot_radius=0.095)
    path = tmp_path / "best_robot.toml"
    path.write_text(robot_mod.robot_toml(design))
    back = load_robot(str(path))
    assert back.stance_height == design.stance_height == 0.09
    assert (back.body_mass, back.body_com, back.leg_link_masses) == (design.body_mass, design.body_com,
                                                                      design.leg_link_masses)
    for rl, rb in zip(design.legs, back.legs):
        assert (rb.name, rb.mount, rb.neutral, rb.leg.lengths) == (rl.name, rl.mount, rl.neutral, (0.045, 0.08, 0.12))
        np.testing.assert_array_equal(rb.leg.q0, rl.leg.q0)
        # The neutral foot 95 mm from the hip along the leg's rest direction (its base +y, turned by the yaw) ...
        d = np.subtract(rb.neutral, (rb.mount.x, rb.mount.y))
        np.testing.assert_allclose(d, 0.095 * np.array([-math.sin(rb.mount.yaw), math.cos(rb.mount.yaw)]), atol=1e-12)
        # ... and the standing angles put the foot there, 90 mm below the body (the DH kinematics, the mount).
        foot = rb.mount.transform() @ np.append(kin.foot_position(rb.leg.q0, rb.leg), 1)
        np.testing.assert_allclose(foot[:3], [*rb.neutral, -0.09], atol=1e-9)
    # walk --robot takes it, and --foot-radius on the default robot puts the feet at the same radius.
    proc = run_cli("walk", "--robot", path, "--fmu", leg_fmu, "--cycles", "1", "--out", tmp_path / "w")
    assert proc.returncode == 0, proc.stderr
    radius = run_cli("walk", "--foot-radius", "95", "--fmu", leg_fmu, "--cycles", "1", "--out", tmp_path / "r")
    assert radius.returncode == 0, radius.stderr
    import csv

    with open(tmp_path / "r" / "results.csv", newline="") as f:
        first = next(csv.DictReader(f))
    for i, rl in enumerate(load_robot().legs, start=1):
        foot = np.array([float(first[f"leg{i}_foot_{a}"]) for a in "xy"]) - float(first["body_x"]) * np.array([1, 0])
        assert np.hypot(*(foot - (rl.mount.x, rl.mount.y))) == pytest.approx(0.095, abs=1e-6), rl.name
