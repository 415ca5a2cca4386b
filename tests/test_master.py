"""The co-simulation master on the real FMU, against a Python reference loop."""

import numpy as np
import pytest

from cosim import figures
from cosim.control import InverseJacobianController
from cosim.engine import master, results
from cosim.errors import SingularityError, UnreachableError
from cosim.fmi.leg_fmu import leg_from_fmu
from cosim.leg import kinematics as kin
from cosim.leg import trajectory
from cosim.leg.description import STUDY_LEG, Leg


def stroke(p0):
    return trajectory.stroke(p0, 0.04, 0.02)


@pytest.fixture(scope="module")
def stroke_run(leg_fmu):
    # The study's open-loop controller: the reference loop below reproduces it.
    return master.simulate(leg_fmu, stroke, step=1e-3, controller=InverseJacobianController(STUDY_LEG))


def python_reference(q0, traj, step, n, leg=STUDY_LEG):
    """The same loop with the leg integrated in Python: ideal joints, held speeds, q += h qdot."""
    ctrl = InverseJacobianController(leg)
    t = np.arange(n + 1) * step
    p = traj.position(t)
    v = np.diff(p, axis=0) / step
    q = np.array(q0, dtype=float)
    Q = [q.copy()]
    for k in range(n):
        q = q + step * ctrl(t[k], q, None, p[k], v[k])
        Q.append(q.copy())
    return np.array(Q)


def test_study_stroke_is_tracked_within_0_02_mm(stroke_run):
    r = stroke_run
    assert len(r.time) == 2001 and r.time[-1] == pytest.approx(2.0)
    assert r.error.max() < 0.02e-3
    np.testing.assert_allclose(r.foot[-1] - r.foot[0], [0.04, 0.0, 0.0], atol=0.02e-3)
    # strictly forward: y and z stay where they were
    assert np.abs(r.foot[:, 1:] - r.foot[0, 1:]).max() < 0.02e-3


def test_master_output_equals_python_reference_loop(leg_fmu, stroke_run):
    traj = stroke(kin.foot_position(STUDY_LEG.q0))
    Q = python_reference(STUDY_LEG.q0, traj, 1e-3, 2000)
    np.testing.assert_allclose(stroke_run.q, Q, atol=1e-9)
    np.testing.assert_allclose(stroke_run.foot, [kin.foot_position(q) for q in Q], atol=1e-9)


def test_commands_solve_the_jacobian_system(stroke_run):
    r = stroke_run
    v = np.diff(r.foot_des, axis=0) / 1e-3
    for k in range(0, 2000, 97):
        np.testing.assert_allclose(kin.linear_jacobian(r.q[k]) @ r.qdot_cmd[k], v[k], atol=1e-12)
    # det J_v of the angles in the same row, by numpy's LU determinant (master.simulate uses the
    # closed form kin.det_linear_jacobian: comparing with that call again could not fail).
    assert np.abs(r.det_Jv).min() > 1e-4  # |det| ~ 3.8e-4 m3 here: the tolerance below is tight
    np.testing.assert_allclose(r.det_Jv, [np.linalg.det(kin.linear_jacobian(q)) for q in r.q], rtol=1e-12, atol=0)


def test_step_cycle_closes_and_lifts(leg_fmu):
    r = master.simulate(leg_fmu, lambda p0: trajectory.step_cycle(p0, 0.04, 0.02, 0.02, 1.0, cycles=2))
    assert r.time[-1] == pytest.approx(6.0)
    assert r.error.max() < 0.05e-3
    np.testing.assert_allclose(r.foot[-1], r.foot[0], atol=0.05e-3)
    assert r.foot[:, 2].max() - r.foot[0, 2] == pytest.approx(0.02, abs=1e-4)
    assert r.foot[:, 0].min() - r.foot[0, 0] == pytest.approx(-0.04, abs=1e-4)


def test_initial_angles_and_lengths_reach_the_fmu(leg_fmu):
    q0 = np.deg2rad([60.0, 30.0, 100.0])
    L = Leg((0.05, 0.12, 0.10))
    r = master.simulate(leg_fmu, stroke, q0=q0, leg=leg_from_fmu(leg_fmu, lengths=L.lengths), duration=0.5)
    np.testing.assert_allclose(r.q[0], q0, atol=1e-15)
    np.testing.assert_allclose(r.foot[0], kin.foot_position(q0, L), atol=1e-9)
    assert r.error.max() < 0.02e-3


def test_waypoint_file_is_followed(leg_fmu, tmp_path):
    f = tmp_path / "square.toml"
    p0 = 1e3 * kin.foot_position(STUDY_LEG.q0)
    pts = [p0 + d for d in ([20, 0, 0], [20, 0, 20], [0, 0, 20], [0, 0, 0])]
    f.write_text('units = "mm"\nspeed = 20.0\npoints = ' + str([list(map(float, p)) for p in pts]) + "\n")
    r = master.simulate(leg_fmu, lambda p: trajectory.from_toml(f, p))
    assert r.time[-1] == pytest.approx(4.0)
    for i, p in enumerate(pts):
        k = int(round(1000 * (i + 1)))
        np.testing.assert_allclose(1e3 * r.foot[k], p, atol=0.02)


def test_unreachable_waypoint_is_refused_before_the_run(leg_fmu, tmp_path):
    f = tmp_path / "far.toml"
    f.write_text('units = "mm"\nspeed = 20\npoints = [[0, 60, -140], [0, 300, -140]]\n')
    with pytest.raises(UnreachableError, match="waypoint 2"):
        master.simulate(leg_fmu, lambda p: trajectory.from_toml(f, p))


def test_path_across_the_hip_axis_raises_singularity(leg_fmu):
    # Along -y from (0, 37.67, -140.88) the foot crosses the hip axis z_0 at
    # y = 0, where det J_v (proportional to the foot's distance from the axis)
    # vanishes. (A path into the stretched leg, theta_3 -> 0, does not do:
    # the open controller lags 0.05 mm behind it and never gets within its
    # guard of the singular configuration; see tests/test_controller.py.)
    with pytest.raises(SingularityError, match="singular configuration"):
        master.simulate(leg_fmu, lambda p: trajectory.Trajectory(
            [trajectory.Line(p, p - np.array([0, 0.06, 0]), 0.0, 3.0, "across")], "across"),
            controller=InverseJacobianController(STUDY_LEG))


def test_results_csv_round_trips_the_fmu_outputs(stroke_run, tmp_path):
    written = results.write_results(stroke_run, tmp_path, writers=figures.run_writers(plot=True))
    assert sorted(p.split("/")[-1] for p in written) == ["foot_path.png", "foot_path.svg", "results.csv", "summary.json"]
    data = results.read_csv(tmp_path / "results.csv")
    assert tuple(data) == results.CSV_COLUMNS + ("knee_x", "knee_y", "knee_z", "ankle_x", "ankle_y", "ankle_z")
    np.testing.assert_array_equal(data["ankle_z"], stroke_run.ankle[:, 2])
    np.testing.assert_array_equal(data["foot_x"], stroke_run.foot[:, 0])
    np.testing.assert_array_equal(data["q_3"], stroke_run.q[:, 2])
    np.testing.assert_array_equal(data["qdot_cmd_2"], stroke_run.qdot_cmd[:, 1])
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
