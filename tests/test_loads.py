"""The robot's weight on the stance feet (cosim.hexapod.loads, cosim.hexapod.walk) and the payload search (cosim.hexapod.payload).

Every walk here runs the real dynamic leg FMU (six instances through fmpy).
The forces are checked against a centre of mass and a total mass computed
here from the DH frames (cosim.leg.kinematics.frame_transforms) and the FMU's
own body parameters, not from cosim.hexapod.loads; the servo torques against the
static balance g(q) + b qdot - J_v^T f with gravity and speeds read from the
FMU and J_v from the kinematics.
"""

import dataclasses
import json

import numpy as np
import pytest

from conftest import run_cli
from cosim.errors import ConfigError
from cosim.fmi.fmu import CoSimulationFMU
from cosim.hexapod import loads
from cosim.hexapod.gait import GAITS, WalkCommand, plan_walk
from cosim.hexapod.robot import body_transform, load_robot
from cosim.hexapod.walk import to_leg_frame, walk
from cosim.leg import kinematics as kin
from cosim.leg.description import Leg

pytestmark = pytest.mark.fmu

ROBOT = load_robot()
STEP = 1e-3


def fmu_bodies(dyn_fmu):
    """The dynamic leg's link masses (3,), centres of mass (3, 3), friction b (3,) and g, read from the FMU."""
    names = ["m_1", "m_2", "m_3"] + [f"rc_{i}_{a}" for i in (1, 2, 3) for a in "xyz"] + ["b_1", "b_2", "b_3", "g"]
    with CoSimulationFMU(dyn_fmu) as f:
        v = f.get(names)
    return v[0:3], v[3:12].reshape(3, 3), v[12:15], float(v[15])


@pytest.fixture(scope="module")
def walks(dyn_fmu):
    """A slow tripod walk (3 feet down) and a wave walk (5 feet down: the least-norm case), one cycle each."""
    slow = WalkCommand(speed=0.015, cycles=1.0)
    wave = WalkCommand(cycles=1.0)
    return {"tripod": (walk(ROBOT, GAITS["tripod"], slow, dyn_fmu), slow),
            "wave": (walk(ROBOT, GAITS["wave"], wave, dyn_fmu), wave)}


def planned_com(name, command, dyn_fmu):
    """The robot's centre of mass along the plan (world, shape (N, 3)) and its total mass, computed here.

    Each link's centre of mass is carried from its joint frame (frame i-1 turned by theta_i)
    with the DH frames of cosim.leg.kinematics.frame_transforms, then by mount and body pose.
    """
    m, rc, _, _ = fmu_bodies(dyn_fmu)
    plan = plan_walk(ROBOT, GAITS[name], command, STEP)
    total = ROBOT.body_mass + len(ROBOT.legs) * m.sum()
    com = np.zeros((len(plan.time), 3))
    for k, T_wb in enumerate(plan.body_T):
        acc = ROBOT.body_mass * (T_wb @ np.append(ROBOT.body_com, 1.0))[:3]
        for i, rl in enumerate(ROBOT.legs):
            q = plan.q_path[i, k]
            frames = kin.frame_transforms(q, rl.leg)
            for j in range(3):
                c, s = np.cos(q[j]), np.sin(q[j])
                joint = frames[j] @ np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
                acc += m[j] * (T_wb @ rl.mount.transform() @ joint @ np.append(rc[j], 1.0))[:3]
        com[k] = acc / total
    return com, total, plan


@pytest.mark.parametrize("name", ["tripod", "wave"])
def test_forces_balance_the_weight_and_have_no_moment_about_the_centre_of_mass(walks, name, dyn_fmu):
    res, command = walks[name]
    com, total, plan = planned_com(name, command, dyn_fmu)
    _, _, _, g = fmu_bodies(dyn_fmu)
    assert res.meta["mass"]["total_kg"] == pytest.approx(total, rel=1e-12)
    F = res.forces  # (6, N, 3), world
    # The forces act at the planned stance feet (the targets: fixed in the world during stance).
    np.testing.assert_array_equal(res.foot_des, plan.foot_world)
    assert np.abs(F.sum(axis=0)[:, 2] - total * g).max() < 1e-9
    assert np.all(F[:, :, 0:2] == 0.0)  # vertical: no friction needed
    r = res.foot_des - com[None]  # (6, N, 3): foot relative to the centre of mass
    moment = np.cross(r, F).sum(axis=0)  # (N, 3)
    assert np.abs(moment).max() < 1e-9
    # Not trivially balanced: the moment of each foot alone is of the order of N m * 0.1.
    assert np.abs(np.cross(r, F)).max() > 0.1
    # Feet down: 3 in tripod, 5 (least norm) in the wave's steady pattern; each carries a positive share.
    assert res.stance.sum(axis=1).min() == (3 if name == "tripod" else 5)
    assert F[:, :, 2][res.stance.T].min() > 0


def test_least_norm_with_more_than_three_feet(walks):
    # Among the distributions that balance the weight, the one used has the least sum of squares: adding any
    # null-space direction of the balance equations makes it larger.
    res, _ = walks["wave"]
    k = int(np.flatnonzero(res.stance.sum(axis=1) == 5)[10])
    s = res.stance[k]
    feet, f = res.foot_des[s, k, :2], res.forces[s, k, 2]
    com = res.foot_des[s, k, :2].T @ f / f.sum()  # the centre of pressure is the centre of mass
    A = np.vstack([np.ones(5), feet[:, 0] - com[0], feet[:, 1] - com[1]])
    _, _, Vt = np.linalg.svd(A)
    for n in Vt[3:]:
        assert np.allclose(A @ n, 0, atol=1e-12)
        assert np.dot(f + 0.01 * n, f + 0.01 * n) > np.dot(f, f)
        assert abs(np.dot(f, n)) < 1e-9  # orthogonal to the null space: least norm
    np.testing.assert_allclose(loads.distribute_weight(feet, com, f.sum()), f, atol=1e-9)


@pytest.mark.parametrize("name", ["tripod", "wave"])
def test_a_swing_foot_carries_nothing(walks, name):
    res, _ = walks[name]
    swing = ~res.stance.T  # (6, N)
    assert swing.sum() > 100
    assert np.all(res.forces[swing] == 0.0)


def test_the_fmu_gets_the_force_in_its_leg_frame(walks, tmp_path):
    from cosim.engine.results import write_results

    res, _ = walks["tripod"]
    write_results(res, tmp_path)
    data = np.genfromtxt(tmp_path / "results.csv", delimiter=",", names=True)
    for i, rl in enumerate(ROBOT.legs):
        for j, a in enumerate("xyz"):
            np.testing.assert_array_equal(data[f"leg{i + 1}_f_{a}"], res.forces[i, :, j])
        # Turned into the leg frame and back by the mount and body pose computed here.
        T = np.array([body_transform(*p) @ rl.mount.transform() for p in res.body])
        f_leg = to_leg_frame(rl, np.array([body_transform(*p) for p in res.body]), res.forces[i])
        np.testing.assert_allclose(np.einsum("kij,kj->ki", T[:, :3, :3], f_leg), res.forces[i], atol=1e-12)
        for name in ("tau_1", "tau_2", "tau_3", "sat_1", "sat_2", "sat_3"):
            assert f"leg{i + 1}_{name}" in data.dtype.names


def test_link_centres_of_mass_against_the_dh_frames():
    # Off the link axis (y and z too), at random angles and lengths: link i's centre of mass is
    # T_i^0 (Trans_z(d) Trans_x(a) Rot_x(alpha))^-1 rc_i, from frame_transforms.
    rng = np.random.default_rng(12)
    for _ in range(5):
        leg = Leg(tuple(rng.uniform(0.03, 0.15, 3)))
        rc = rng.uniform(-0.05, 0.05, (3, 3))
        Q = rng.uniform(-np.pi, np.pi, (20, 3))
        P = kin.link_com_positions(Q, leg, rc)
        rows = kin.dh_table(leg)
        for k, q in enumerate(Q):
            frames = kin.frame_transforms(q, leg)
            for i, row in enumerate(rows):
                ca, sa = np.cos(row.alpha), np.sin(row.alpha)
                rest = np.array([[1, 0, 0, row.a], [0, ca, -sa, 0], [0, sa, ca, row.d], [0, 0, 0, 1.0]])
                expected = (frames[i + 1] @ np.linalg.inv(rest) @ np.append(rc[i], 1.0))[:3]
                np.testing.assert_allclose(P[k, i], expected, atol=1e-12)


@pytest.mark.slow
def test_stance_torques_are_gravity_friction_and_ground_force(walks, dyn_fmu):
    """tau = g(q) + b qdot - J_v^T f on every stance leg, to 2 % of the stall torque.

    What is left out is the leg's own inertia (M(q) qddot + Coriolis), which a
    slow walk keeps small, and the servos taking up a load step: the weight
    moves between the feet at once at every touch-down and lift-off, and the
    speed loop needs some 50 ms to follow (its PI response). Those 50 ms after
    each stance change are left out and counted (under a tenth of the stance
    samples); the input over the step before sample k is the force of sample k-1.
    """
    res, _ = walks["tripod"]
    _, _, b, _ = fmu_bodies(dyn_fmu)
    stall = np.array(res.meta["stall_torque_Nm"])
    changes = np.flatnonzero(np.any(np.diff(res.stance.astype(int), axis=0) != 0, axis=1)) + 1
    settled = np.ones(len(res.time), dtype=bool)
    settled[0] = False
    for c in changes:
        settled[(res.time >= res.time[c]) & (res.time < res.time[c] + 0.05)] = False
    body_T = np.array([body_transform(*p) for p in res.body])
    worst, force_term, without_force = 0.0, 0.0, 0.0
    for i, rl in enumerate(ROBOT.legs):
        o = res.outputs[i]
        tau = np.column_stack([o[f"tau_{j}"] for j in (1, 2, 3)])
        grav = np.column_stack([o[f"tau_grav_{j}"] for j in (1, 2, 3)])
        qd = np.column_stack([o[f"qd_{j}"] for j in (1, 2, 3)])
        f_leg = to_leg_frame(rl, body_T, res.forces[i])
        sel = np.flatnonzero(res.stance[:, i] & settled)
        assert len(sel) > 0.9 * res.stance[1:, i].sum()
        Jf = np.array([kin.linear_jacobian(res.q[i, k], rl.leg).T @ f_leg[k - 1] for k in sel])
        predicted = grav[sel] + b * qd[sel] - Jf
        worst = max(worst, float((np.abs(tau[sel] - predicted) / stall).max()))
        force_term = max(force_term, float((np.abs(Jf) / stall).max()))
        without_force = max(without_force, float((np.abs(tau[sel] - grav[sel] - b * qd[sel]) / stall).max()))
    print(f"largest |tau - (g + b qd - Jv^T f)| = {100 * worst:.3f} % of stall")
    assert worst < 0.02
    # The check can fail: the ground's force is a large part of the torque, and leaving it out breaks the bound.
    assert force_term > 0.2 and without_force > 0.2


def test_the_servo_work_and_cost_of_transport_against_a_trapezoid_and_the_stride(walks, dyn_fmu):
    from scipy.integrate import trapezoid

    res, command = walks["tripod"]
    s = res.summary()
    # Another quadrature of the same power: the trapezoid over the time column, every joint of every leg.
    power = sum(np.abs(leg[f"tau_{j}"] * leg[f"qd_{j}"]) for leg in res.outputs for j in (1, 2, 3))
    energy = trapezoid(power, res.time)
    assert energy > 0.1
    assert s["mechanical_energy_J"] == pytest.approx(energy, rel=1e-3)
    # The weight from the FMU's own link masses, the way from the command (one stride a cycle).
    m, _, _, g = fmu_bodies(dyn_fmu)
    weight = (ROBOT.body_mass + len(ROBOT.legs) * m.sum()) * g
    assert s["cost_of_transport"] == pytest.approx(energy / (weight * command.stride * command.cycles), rel=1e-3)


def test_a_nan_force_is_refused_before_the_fmu(dyn_fmu):
    # A body mass of NaN past the robot's own check: the forces are NaN and walk refuses them before the loop.
    broken = dataclasses.replace(ROBOT, body_mass=float("nan"))
    with pytest.raises(ConfigError, match="foot force is not finite"):
        walk(broken, GAITS["tripod"], WalkCommand(cycles=1.0), dyn_fmu)


@pytest.fixture(scope="module")
def searches(dyn_fmu, tmp_path_factory):
    """``python -m cosim payload`` for the wave and the tripod gait: {gait: (CompletedProcess, out dir)}."""
    out = {}
    for name in ("wave", "tripod"):
        d = tmp_path_factory.mktemp(name) / "pl"
        out[name] = (run_cli("payload", "--fmu", dyn_fmu, "--gait", name, "--out", d), d)
    return out


@pytest.mark.slow
def test_payload_carries_and_one_percent_more_saturates(dyn_fmu, searches):
    proc, out = searches["wave"]
    assert proc.returncode == 0, proc.stderr
    data = json.loads((out / "payload.json").read_text())
    assert (out / "payload.png").read_bytes().startswith(b"\x89PNG")
    m = data["payload_kg"]
    assert f"largest body mass {m:.3f} kg" in proc.stdout
    assert proc.stdout.count("] body ") == data["evaluations"] == len(data["steps"])
    assert data["saturating_kg"] - m <= max(0.01, 0.01 * m) + 1e-12
    # Walked again here, outside the search: m carries, 1 % (or 10 g) more saturates.
    command = WalkCommand(cycles=1.0)
    at = walk(ROBOT.with_body_mass(m), GAITS["wave"], command, dyn_fmu).summary()
    above = walk(ROBOT.with_body_mass(max(1.01 * m, m + 0.01)), GAITS["wave"], command, dyn_fmu).summary()
    assert not at["saturated"] and at["weakest_joint"]["peak_share_of_stall"] < 1.0
    assert above["saturated"]
    w = at["weakest_joint"]
    assert (data["limiting_leg"], data["limiting_joint"]) == (w["leg"], w["joint"])
    assert data["limiting"]["peak_torque_Nm"] == pytest.approx(w["peak_torque_Nm"], rel=1e-12)
    # What carrying it costs is that walk's.
    assert data["payload_cost_of_transport"] == pytest.approx(at["cost_of_transport"], rel=1e-9)
    assert data["payload_energy_J"] == pytest.approx(at["mechanical_energy_J"], rel=1e-9)
    # Every step's peak torques are recorded for the figure.
    assert all(len(s["peak_torque_Nm"]) == 6 for s in data["steps"])


@pytest.mark.parametrize("args, fragment", [
    (["--body-mass", "-1"], "--body-mass must be >= 0 kg"),
    (["--body-mass", "nan"], "body mass must be finite"),
    (["--gait", "wave", "--speed", "90"], "even with body mass 0"),
    (["--fmu", "fmus/HexapodLeg.fmu"], "needs the dynamic leg's torques"),
    (["--tolerance-rel", "0"], "--tolerance-rel must be a positive number"),
])
def test_bad_payload_input_is_one_line_and_writes_nothing(tmp_path, args, fragment):
    out = tmp_path / "out"
    proc = run_cli("payload", "--out", out, "--quiet", *args)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], proc.stderr
    assert not out.exists() or list(out.iterdir()) == []



@pytest.mark.slow
def test_the_wave_gait_carries_more_than_the_tripod(searches):
    found = {}
    for name, (proc, out) in searches.items():
        assert proc.returncode == 0, proc.stderr
        found[name] = json.loads((out / "payload.json").read_text())
        assert found[name]["gait"]["name"] == name
    # Five feet share the weight instead of three: the stance torques grow more slowly with the mass.
    assert found["wave"]["payload_kg"] > found["tripod"]["payload_kg"] > 0


def test_the_docs_table_of_neglected_inertial_forces():
    # docs/hexapod.md quotes, per gait, the largest planned body and centre-of-mass accelerations over g.
    import re

    from conftest import ROOT
    from cosim.report.sections_hexapod import COMMAND, inertial_share

    text = (ROOT / "docs" / "hexapod.md").read_text(encoding="utf-8")
    share = inertial_share(ROBOT)
    for name, g in GAITS.items():
        row = re.search(rf"^\| {name} \| ([\d.]+) \| ([\d.]+) % \| ([\d.]+) % \|$", text, re.M)
        assert row, name
        T = plan_walk(ROBOT, g, COMMAND, STEP).cycle_time
        assert row.group(1) == f"{T:.3f}"
        # The body's peak: the sin^2 ramp's, v pi / T, in closed form.
        assert row.group(2) == f"{100 * COMMAND.speed * np.pi / T / loads.G:.2f}" == f"{100 * share[name][0]:.2f}"
        assert row.group(3) == f"{100 * share[name][1]:.2f}"


def test_a_body_parameter_set_for_the_run_is_the_weight_carried(dyn_fmu):
    """Start values given to the walk (as a sweep gives them) reach the weight the stance feet carry."""
    from cosim.hexapod.gait import GAITS, WalkCommand
    from cosim.hexapod.robot import load_robot
    from cosim.hexapod.walk import walk

    robot = load_robot()
    command = WalkCommand(cycle_time=1.0, cycles=1.0)
    base = walk(robot, GAITS["tripod"], command, dyn_fmu)
    heavy = walk(robot, GAITS["tripod"], command, dyn_fmu, start_values={"m_end_2": 0.1})
    added = 6 * (0.1 - 0.055)  # the ankle servo of every leg, 55 g by default
    assert heavy.meta["mass"]["legs_kg"] - base.meta["mass"]["legs_kg"] == pytest.approx(added, rel=1e-12)
    g = heavy.meta["mass"]["g_m_s2"]
    np.testing.assert_allclose(heavy.forces[:, :, 2].sum(axis=0), heavy.meta["mass"]["total_kg"] * g, rtol=1e-12)
