"""The closed-loop controller: its algebra against second formulations, and on the real FMU
the issue's three cases (drift over 100 cycles, a path through a singular configuration, a
waypoint out of reach) against the study's open-loop controller."""

import json

import numpy as np
import pytest

from conftest import run_cli
from cosim.control import DEFAULT_SPEED_LIMIT, InverseJacobianController, ResolvedRateController
from cosim.engine import master, results
from cosim.errors import ConfigError, UnreachableError
from cosim.leg import kinematics as kin
from cosim.leg import trajectory
from cosim.leg.description import STUDY_LEG, Leg

P0 = kin.foot_position(STUDY_LEG.q0)


def stretched_path(p0):
    """Straight down from p0 until the leg is stretched (theta_3 = 0), then back up: 2 s each way."""
    return trajectory.stretched_path(p0, STUDY_LEG)


# -- the algebra, against second formulations -------------------------------------------

def test_exact_inverse_away_from_singularities():
    ctrl = ResolvedRateController(gain=0.0)
    rng = np.random.default_rng(1)
    tried = 0
    while tried < 50:
        q = np.deg2rad([90, 50, 90]) + rng.uniform(-0.3, 0.3, 3)
        v = rng.normal(scale=0.01, size=3)
        if kin.smallest_singular_value(q) <= ctrl.sigma_0:
            continue
        tried += 1
        np.testing.assert_allclose(ctrl(0.0, q, P0, P0, v), np.linalg.solve(kin.linear_jacobian(q), v),
                                   rtol=1e-10, atol=1e-14)
    assert max(ctrl.log["damping"]) == 0.0


def test_damped_least_squares_matches_normal_equations_and_is_bounded():
    ctrl = ResolvedRateController(gain=0.0, speed_limit=1e9)
    for t3 in np.deg2rad([0.0, 0.5, 2.0, 5.0]):
        q = np.array([np.pi / 2, 0.3, t3])
        J = kin.linear_jacobian(q)
        lam = ctrl.damping(kin.smallest_singular_value(q))
        assert lam > 0
        v = np.array([0.0, 0.01, -0.02])
        # second formulation: J^T (J J^T + lambda^2 I)^-1 v
        ref = J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(3), v)
        np.testing.assert_allclose(ctrl(0.0, q, P0, P0, v), ref, rtol=1e-9, atol=1e-12)
        bound = 1.0 / (2 * ctrl.lambda_max * np.sqrt(1 - (ctrl.lambda_max / ctrl.sigma_0) ** 2))
        assert np.linalg.norm(ref) <= bound * np.linalg.norm(v) * (1 + 1e-12)
    # continuous at the threshold: no damping exactly at sigma_0
    assert ctrl.damping(ctrl.sigma_0) == 0.0 and ctrl.damping(0.999999 * ctrl.sigma_0) < 1e-5


def test_speed_limit_scales_the_whole_command():
    ctrl = ResolvedRateController(gain=0.0)
    q = np.array(STUDY_LEG.q0)
    v = np.array([0.3, -0.2, 0.1])  # far too fast
    qdot = ctrl(0.0, q, P0, P0, v)
    free = np.linalg.solve(kin.linear_jacobian(q), v)
    assert np.max(np.abs(qdot)) == pytest.approx(DEFAULT_SPEED_LIMIT, rel=1e-12)
    np.testing.assert_allclose(qdot / np.linalg.norm(qdot), free / np.linalg.norm(free), atol=1e-12)
    assert ctrl.log["speed_scale"][-1] < 1.0


def test_joint_limit_is_reached_not_crossed():
    h = 1e-3
    ctrl = ResolvedRateController(gain=0.0, step=h)
    hi3 = STUDY_LEG.qlim[2][1]
    q = np.array([np.pi / 2, -0.5, hi3 - 1e-4])
    assert kin.smallest_singular_value(q) > ctrl.sigma_0  # undamped here
    J = kin.linear_jacobian(q)
    v = J @ np.array([0.1, 0.2, 1.0])  # ankle towards its upper limit at 1 rad/s
    qdot = ctrl(0.0, q, P0, P0, v)
    assert q[2] + h * qdot[2] == pytest.approx(hi3, abs=1e-15)  # on the limit, not past it
    # hip and knee give the best foot velocity left: the residual is orthogonal to their columns
    res = v - J @ qdot
    np.testing.assert_allclose(J[:, :2].T @ res, 0.0, atol=1e-15)
    np.testing.assert_allclose(qdot[:2], np.linalg.lstsq(J[:, :2], v - J[:, 2] * qdot[2], rcond=None)[0], rtol=1e-9)
    assert ctrl.log["limit_blocked"][-1] == 1


def reference_command(ctrl, q, x, x_d, xdot_d):
    """The closed controller's algorithm in a second formulation: numpy's 3x3 SVD and solves.

    Returns qdot (rad/s), sigma_min (m/rad), lambda (m/rad), s_speed, joints blocked and |J_v qdot - v| (m/s).
    """
    v = xdot_d + ctrl.gain * (x_d - x)
    J = kin.linear_jacobian(q, ctrl.leg)
    U, S, Vt = np.linalg.svd(J)
    lam = ctrl.damping(S[-1])
    qdot = Vt.T @ ((S / (S * S + lam * lam)) * (U.T @ v))
    h, lo, hi = ctrl.step, ctrl.joint_limits[:, 0], ctrl.joint_limits[:, 1]
    blocked = np.zeros(3, dtype=bool)
    for _ in range(3):
        after = q + h * qdot
        crossing = ~blocked & (((after > hi) & (qdot > 0)) | ((after < lo) & (qdot < 0)))
        if not crossing.any():
            break
        blocked |= crossing
        qdot[blocked] = (np.clip(q[blocked] + h * qdot[blocked], lo[blocked], hi[blocked]) - q[blocked]) / h
        free = ~blocked
        if free.any():
            Jf, r = J[:, free], v - J[:, blocked] @ qdot[blocked]
            qdot[free] = np.linalg.solve(Jf.T @ Jf + (lam * lam + 1e-30) * np.eye(int(free.sum())), Jf.T @ r)
    peak = np.max(np.abs(qdot) / ctrl.speed_limit)
    s = 1.0 if peak <= 1.0 else 1.0 / peak
    qdot = s * qdot
    return qdot, S[-1], lam, s, int(blocked.sum()), np.linalg.norm(J @ qdot - v), S[0]


def test_closed_form_command_equals_the_svd_formulation_near_singularities_and_limits():
    # The controller's scalar closed forms (J_v = R B) against numpy's SVD, on random states:
    # generic, near the stretched leg (theta_3 ~ 0), near the hip axis (reach ~ 0), both at once,
    # on and past the joint limits, and too fast for the servos.
    rng = np.random.default_rng(7)
    h = 2e-3
    ctrl = ResolvedRateController(step=h)
    lo, hi = ctrl.joint_limits[:, 0], ctrl.joint_limits[:, 1]
    seen = {"damped": 0, "blocked": 0, "scaled": 0, "exact": 0}
    for k in range(3000):
        kind = k % 5
        q = rng.uniform(lo, hi)
        if kind == 1:
            q[2] = rng.choice([0.0, 1e-9, 1e-4, 1e-2, 0.05])
        elif kind in (2, 3):  # theta_2 putting the foot on the hip axis: L2 c2 + L3 c23 = -L1
            q[2] = 0.0 if kind == 3 else rng.uniform(0.5, 2.5)
            R = abs(0.1 + 0.1 * np.exp(1j * q[2]))
            q[1] = np.angle(0.1 + 0.1 * np.exp(1j * q[2])) + np.arccos(-0.05 / R) + rng.choice([0.0, 1e-8, 1e-3])
        elif kind == 4:
            j = rng.integers(3)
            q[j] = rng.choice([lo[j], hi[j]]) + rng.choice([-1e-3, -1e-6, 0.0, 1e-6, 1e-3])
        x = kin.foot_position(q)
        x_d = x + rng.normal(scale=1e-4, size=3)
        v = kin.linear_jacobian(q) @ rng.normal(scale=rng.choice([0.1, 1.0, 10.0]), size=3)
        qdot = ctrl(k * h, q, x, x_d, v)
        ref, sigma, lam, s, n_blocked, deficit, sigma_max = reference_command(ctrl, q, x, x_d, v)
        log = {name: column[-1] for name, column in ctrl.log.items()}
        # Differences are rounding of J's entries amplified by the (damped) condition number.
        kappa = sigma_max / max(sigma, lam)
        vv = np.linalg.norm(v + ctrl.gain * (x_d - x))
        scale = max(np.abs(ref).max(), vv / max(sigma, 2 * lam))
        assert np.abs(qdot - ref).max() <= 1e-14 * kappa**2 * scale + 1e-300
        assert log["sigma_min"] == pytest.approx(sigma, abs=1e-14 * sigma_max)
        assert log["damping"] == pytest.approx(lam, abs=1e-12 * ctrl.lambda_max)
        assert log["limit_blocked"] == n_blocked
        assert log["speed_scale"] == pytest.approx(s, rel=1e-14 * kappa**2)
        assert log["velocity_deficit"] == pytest.approx(deficit, abs=1e-14 * kappa**2 * (vv + sigma_max * scale))
        seen["damped"] += lam > 0
        seen["blocked"] += n_blocked > 0
        seen["scaled"] += s < 1
        seen["exact"] += log["velocity_deficit"] == 0.0
    assert min(seen.values()) > 100, seen  # every branch was exercised
    assert len(ctrl.log["t"]) == 3000 and ctrl.log["t"][-1] == 2999 * h


def test_log_is_arrays_sized_by_reset_and_growing_beyond():
    ctrl = ResolvedRateController(gain=0.0)
    ctrl.reset(n_calls=3)
    q = np.array(STUDY_LEG.q0)
    for k in range(10):  # past the announced number of calls: the log grows
        ctrl(None if k == 0 else 0.001 * k, q, P0, P0, np.array([0.01 * k, 0.0, 0.0]))
    log = ctrl.log
    assert all(isinstance(c, np.ndarray) and c.shape == (10,) for c in log.values())
    assert np.isnan(log["t"][0]) and log["t"][9] == 0.001 * 9
    np.testing.assert_allclose(log["sigma_min"], kin.smallest_singular_value(q), rtol=1e-12)  # the same q every call
    sig = ctrl.signals()
    np.testing.assert_array_equal(sig["ctrl_speed_scale"], log["speed_scale"])
    assert sig["ctrl_damping"].flags["C_CONTIGUOUS"] and sig["ctrl_limit_blocked"].dtype == float
    ctrl.reset()
    assert all(c.shape == (0,) for c in ctrl.log.values()) and sig["ctrl_speed_scale"].shape == (10,)


def test_bad_parameters_are_refused():
    with pytest.raises(ConfigError, match="joint limits"):
        ResolvedRateController(Leg(qlim=[(0, 1), (1, 0), (0, 1)]))
    with pytest.raises(ConfigError, match="speed limit"):
        ResolvedRateController(speed_limit=-1.0)
    with pytest.raises(ConfigError, match="lambda_max"):
        ResolvedRateController(sigma_0=0.001, lambda_max=0.01)


def test_inverse_kinematics_round_trip():
    rng = np.random.default_rng(2)
    for _ in range(300):
        q = rng.uniform(-np.pi, np.pi, 3)
        sols = kin.inverse_kinematics(kin.foot_position(q))
        assert len(sols) in (2, 4)
        for s in sols:
            np.testing.assert_allclose(kin.foot_position(s), kin.foot_position(q), atol=1e-12)
        # one of them is q itself (up to whole turns)
        d = np.min(np.max(np.abs(np.angle(np.exp(1j * (sols - q)))), axis=1))
        assert d < 1e-6
    assert len(kin.inverse_kinematics([0.0, 0.3, -0.1])) == 0  # beyond L1 + L2 + L3


# -- on the real FMU ---------------------------------------------------------------------

def test_closed_controller_tracks_the_study_stroke_within_0_02_mm(leg_fmu):
    r = master.simulate(leg_fmu, lambda p: trajectory.stroke(p, 0.04, 0.02))
    assert r.meta["controller"] == "closed"
    assert r.error.max() < 0.02e-3
    np.testing.assert_allclose(r.foot[-1] - r.foot[0], [0.04, 0.0, 0.0], atol=0.02e-3)
    # closed loop against a second, independent reading of the run: the commands are J_v^-1 (v + K e)
    ctrl = ResolvedRateController()
    v = np.diff(r.foot_des, axis=0) / 1e-3
    for k in range(0, 2000, 211):
        e = r.foot_des[k] - r.foot[k]
        np.testing.assert_allclose(kin.linear_jacobian(r.q[k]) @ r.qdot_cmd[k], v[k] + ctrl.gain * e, atol=1e-12)


# 100 cycles of 3 s are 300 000 steps per controller at 1 ms (about 25 s for the open and 40 s for
# the closed controller on this machine); the suite runs them at 2 ms. bench/drift.py gives
# the 1 ms figures.
DRIFT_STEP = 2e-3


def test_drift_over_100_step_cycles_open_vs_closed(leg_fmu, capsys):
    runs = {name: master.simulate(leg_fmu, lambda p: trajectory.step_cycle(p, cycles=100), step=DRIFT_STEP,
                                  controller=name) for name in ("open", "closed")}
    drift = {name: float(np.linalg.norm(r.foot[-1] - r.foot[0])) for name, r in runs.items()}
    # the drift read against the desired path too: after 100 closed cycles the target is p0 again
    for r in runs.values():
        np.testing.assert_allclose(r.foot_des[-1], r.foot[0], atol=1e-15)
        assert len(r.time) == 150_001
    with capsys.disabled():
        print(f"\n  foot drift after 100 step cycles (h = {1e3 * DRIFT_STEP:g} ms): "
              f"open {1e3 * drift['open']:.4f} mm | closed {1e3 * drift['closed']:.6f} mm")
    assert drift["closed"] < 0.05e-3
    assert drift["open"] > 10 * drift["closed"]  # the open loop does drift: the test could fail the other way
    assert runs["closed"].error.max() < 0.05e-3


def test_path_through_the_stretched_leg_open_vs_closed(leg_fmu, capsys):
    # The study's controller with its guard off (singular_tol = 0), as the study ran it: inv(J) v.
    open_run = master.simulate(leg_fmu, stretched_path, controller=InverseJacobianController(singular_tol=0.0))
    closed_run = master.simulate(leg_fmu, stretched_path)
    peak_open = np.abs(open_run.qdot_cmd).max()
    peak_closed = np.abs(closed_run.qdot_cmd).max()
    with capsys.disabled():
        print(f"\n  peak joint speed on the path into the stretched leg: open {peak_open:.2f} rad/s | "
              f"closed {peak_closed:.2f} rad/s (limit {DEFAULT_SPEED_LIMIT:g} rad/s)")
    assert peak_closed <= DEFAULT_SPEED_LIMIT * (1 + 1e-12)
    assert peak_open > DEFAULT_SPEED_LIMIT  # the open loop exceeds the servo's speed
    # the leg got close to stretched, and the summary says where damping acted and what it cost
    assert np.rad2deg(closed_run.q[:, 2].min()) < 10.0
    s = closed_run.summary()
    assert s["damped_steps"] > 0
    assert any(a <= 2.0 <= b for a, b in s["damped_intervals_s"])  # around the turn at full stretch
    assert s["velocity_deficit_integral_m"] > 0
    assert s["max_error_while_damped_m"] == pytest.approx(closed_run.error.max())
    assert "damping active" in closed_run.summary_text() and "tracking cost" in closed_run.summary_text()
    # away from the singular configuration the closed loop is back on the path
    assert closed_run.error[-1] < 1e-6


def test_feedback_overshoot_does_not_cross_a_joint_limit(leg_fmu):
    # Kh = 1.5 overshoots a step of the target by half of it, alternately; the target puts the
    # ankle exactly at its upper limit, so every overshoot would cross it.
    h = 1e-3
    lim = np.array(STUDY_LEG.qlim)
    lim[2, 1] = np.deg2rad(95.0)
    target = kin.foot_position(np.deg2rad([90.0, 50.0, 95.0]))

    def make(p0):
        return trajectory.Trajectory([trajectory.Line(target, target, 0.0, 0.2, "hold")], "limit", [("target", target)])

    def run(limits):
        ctrl = ResolvedRateController(STUDY_LEG.replace(qlim=limits), gain=1.5 / h, step=h, speed_limit=100.0)
        return master.simulate(leg_fmu, make, step=h, controller=ctrl)

    free = run(STUDY_LEG.qlim)
    assert free.q[:, 2].max() > lim[2, 1] + 1e-3  # without the limit the ankle overshoots it
    held = run(lim)
    assert held.q[:, 2].max() <= lim[2, 1] + 1e-12
    assert held.summary()["angle_limited_steps"] > 0
    assert held.error[-1] < 1e-6  # and the foot still gets there


def test_master_sizes_the_log_once_for_the_run(leg_fmu):
    ctrl = ResolvedRateController()
    r = master.simulate(leg_fmu, lambda p: trajectory.stroke(p, 0.04, 0.02), duration=0.3, controller=ctrl)
    assert len(ctrl._log) == ctrl._log.capacity == len(r.time) == 301  # allocated at its final size
    np.testing.assert_array_equal(r.outputs["ctrl_sigma_min_Jv"], ctrl.log["sigma_min"])
    np.testing.assert_array_equal(ctrl.log["t"], r.time)


def test_waypoint_beyond_the_joint_limits_is_refused_before_the_run(leg_fmu, tmp_path):
    # (0, 50, -15) mm is inside the workspace (15 mm from the knee) but needs the ankle folded to 171 deg.
    f = tmp_path / "fold.toml"
    f.write_text('units = "mm"\nspeed = 20\npoints = [[0, 40, -100], [0, 50, -15], [0, 40, -100]]\n')
    with pytest.raises(UnreachableError, match=r"waypoint 2 at \(0.00, 50.00, -15.00\) mm is out of the leg's joint limits"):
        master.simulate(leg_fmu, lambda p: trajectory.from_toml(f, p))
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", leg_fmu, "--trajectory", f, "--out", out)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "waypoint 2" in proc.stderr and "ankle = 171.4 deg" in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists() or list(out.iterdir()) == []
    # the open controller has no joint limits: the same path runs
    r = master.simulate(leg_fmu, lambda p: trajectory.from_toml(f, p), controller="open", step=2e-3)
    assert r.meta["controller"] == "open"


def test_waypoint_out_of_the_workspace_is_refused_before_the_run(leg_fmu, tmp_path):
    f = tmp_path / "far.toml"
    f.write_text('units = "mm"\nspeed = 20\npoints = [[0, 60, -140], [0, 100, -140], [0, 300, -140]]\n')
    with pytest.raises(UnreachableError, match="waypoint 3 at .* is out of the leg's reach"):
        master.simulate(leg_fmu, lambda p: trajectory.from_toml(f, p))


def test_path_leaving_the_joint_limits_between_waypoints_is_refused(leg_fmu):
    # A hip range of 60..120 deg: a 40 mm stroke along +x needs the hip at 43 deg.
    lim = np.array(STUDY_LEG.qlim)
    lim[0] = np.deg2rad([60.0, 120.0])
    with pytest.raises(UnreachableError, match=r"stroke segment leaves the hip's limits \[60.0, 120.0\] deg"):
        master.simulate(leg_fmu, lambda p: trajectory.Trajectory(
            [trajectory.Line(p, p + [0.04, 0, 0], 0.0, 2.0, "stroke")], "stroke"),
            controller=ResolvedRateController(STUDY_LEG.replace(qlim=lim)))


def test_controller_step_must_be_the_runs(leg_fmu):
    with pytest.raises(ConfigError, match="0.002 s step but the run uses 0.001 s"):
        master.simulate(leg_fmu, lambda p: trajectory.stroke(p), controller=ResolvedRateController(step=2e-3))


@pytest.mark.parametrize("name", ["open", "closed"])
def test_cli_says_which_controller_ran(leg_fmu, tmp_path, name):
    out = tmp_path / name
    proc = run_cli("simulate", "--fmu", leg_fmu, "--out", out, "--quiet", "--no-plot", "--controller", name,
                   "--duration", "0.5")
    assert proc.returncode == 0, proc.stderr
    assert f"controller {name}:" in proc.stdout
    doc = json.loads((out / "summary.json").read_text())
    assert doc["summary"]["controller"] == name and doc["meta"]["controller"] == name
    data = results.read_csv(out / "results.csv")
    ctrl_cols = [c for c in data if c.startswith("ctrl_")]
    if name == "closed":
        assert ctrl_cols == ["ctrl_sigma_min_Jv", "ctrl_damping", "ctrl_speed_scale", "ctrl_limit_blocked"]
        assert doc["meta"]["controller_report"]["gain_1_s"] == [25.0, 25.0, 25.0]
        # the logged sigma_min is that of J_v at the angles in the same row
        for k in (0, 250, 500):
            q = [data["q_1"][k], data["q_2"][k], data["q_3"][k]]
            assert data["ctrl_sigma_min_Jv"][k] == pytest.approx(kin.smallest_singular_value(q), rel=1e-12)
        assert "damping active" in proc.stdout
    else:
        assert ctrl_cols == [] and "controller_report" not in doc["meta"]


def test_cli_default_controller_is_closed_and_bad_name_is_refused(leg_fmu, tmp_path):
    proc = run_cli("simulate", "--fmu", leg_fmu, "--out", tmp_path / "a", "--quiet", "--no-plot", "--duration", "0.1")
    assert proc.returncode == 0 and "controller closed:" in proc.stdout
    proc = run_cli("simulate", "--fmu", leg_fmu, "--out", tmp_path / "b", "--controller", "pid")
    assert proc.returncode == 2 and "invalid choice" in proc.stderr and proc.stderr.count("\n") == 1
