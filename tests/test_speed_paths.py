"""The per-point work around the loop, done on all rows at once, equals the per-row reference functions (issue 23).

Each vectorised path is held to the scalar function that stays its
documented reference, computed here row by row: the determinant of J_v,
the reach and joint-limit checks of a foot path, the stability margin, the
weight on the stance feet (and the dynamic leg's share of it in its own
frame), the body transforms and the links' centres of mass, on the stroke,
the step cycle, a tripod walk and a dynamic walk; the walk plan's stance
and foot targets sample by sample, in three gaits; and
the summaries built from the reference rows equal the runs' own to 1e-12.
The model-description and SHA-256 caches are checked against re-reading
the file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import shutil

import numpy as np
import pytest

from cosim.engine import compiled, master
from cosim.errors import UnreachableError
from cosim.fmi import fmu as fmu_mod
from cosim.hexapod import gait, loads, stability
from cosim.hexapod import walk as walk_mod
from cosim.hexapod.frames import body_transform, body_transforms
from cosim.jobs import specs
from cosim.jobs.runs import simulate_run, walk_robot, walk_run
from cosim.leg import kinematics as kin
from cosim.leg import trajectory as tr
from cosim.leg.description import STUDY_LEG

TOL = 1e-12


def close(a, b, what):
    """``a`` equals ``b`` to 1e-12 of the reference's scale (numbers, arrays, nested dicts and lists)."""
    if isinstance(b, dict):
        assert a.keys() == b.keys(), what
        for k in b:
            close(a[k], b[k], f"{what}.{k}")
    elif isinstance(b, (list, tuple)) and not (b and all(isinstance(x, (int, float)) for x in b)):
        assert len(a) == len(b), what
        for i, (x, y) in enumerate(zip(a, b)):
            close(x, y, f"{what}[{i}]")
    elif isinstance(b, (str, bool, type(None))):
        assert a == b, what
    else:
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        assert a.shape == b.shape, what
        scale = max(1.0, float(np.max(np.abs(b[np.isfinite(b)]), initial=0.0)))
        fin = np.isfinite(b)
        assert np.array_equal(np.isfinite(a), fin) and np.array_equal(a[~fin], b[~fin], equal_nan=True), what
        assert np.all(np.abs(a[fin] - b[fin]) <= TOL * scale), (what, float(np.max(np.abs(a[fin] - b[fin]))))


# -- one leg: the stroke and the step cycle ---------------------------------------------------------

@pytest.mark.parametrize("scenario", ["stroke", "step"])
def test_simulate_results_equal_the_per_row_reference(leg_fmu, scenario):
    res = simulate_run(specs.SimulateSpec(fmu=leg_fmu, scenario=scenario, engine="compiled"))
    leg = STUDY_LEG.replace(lengths=tuple(res.meta["lengths_m"]), q0=tuple(res.meta["q0_rad"]))
    det = np.array([kin.det_linear_jacobian(q, leg) for q in res.q])
    # Against the factors too: J_v = R B with det R = det [e_t e_r e_z] = -1, so det J_v = -reach det A.
    factors = [kin.linear_jacobian_factors(q, leg) for q in res.q]
    det_f = np.array([-r * (A[0][0] * A[1][1] - A[0][1] * A[1][0]) for _, _, r, A in factors])
    scale = float(np.abs(det).max())
    assert np.abs(res.det_Jv - det).max() <= TOL * scale
    assert np.abs(res.det_Jv - det_f).max() <= 1e-9 * scale
    reference = master.Results(**{**vars(res), "det_Jv": det})
    close(res.summary(), reference.summary(), "summary")


@pytest.mark.parametrize("build", [lambda p0: tr.stroke(p0), lambda p0: tr.step_cycle(p0, cycles=2)])
def test_path_checks_equal_the_per_sample_reference(build):
    leg = STUDY_LEG
    p0 = kin.foot_position(np.array(leg.q0), leg)
    traj = build(p0)
    for _, _, P in traj.samples(1e-4):
        assert np.array_equal(kin.reachable_all(P, leg), [kin.reachable(p, leg) for p in P])
    Q = np.concatenate([kin.inverse_kinematics_all(P, leg) for _, _, P in traj.samples(5e-4)])
    assert np.array_equal(tr.nearest_branch_path_all(leg.q0, Q), tr.nearest_branch_path(leg.q0, Q))
    traj.check_reach(leg)
    traj.check_limits(leg)


def test_reach_is_decided_point_by_point_as_the_reference_near_the_boundary():
    leg = STUDY_LEG
    rng = np.random.default_rng(3)
    # Points at the workspace's outer and inner radii and around them, in all directions.
    d = rng.normal(size=(4000, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    P = d * rng.uniform(0.0, 1.2 * sum(leg.lengths), (4000, 1))
    assert np.array_equal(kin.reachable_all(P, leg), [kin.reachable(p, leg) for p in P])


def test_the_branch_followed_equals_the_reference_through_switches_and_gaps():
    leg = STUDY_LEG
    rng = np.random.default_rng(7)
    for trial in range(24):
        n = int(rng.integers(1, 400))
        # Joint paths that wander far (several turns, branch changes) or stay close; some samples out of reach.
        q = np.cumsum(rng.normal(0.0, 0.5 if trial % 2 else 0.03, (n, 3)), axis=0) + leg.q0
        P = np.array([kin.foot_position(x, leg) for x in q])
        Q = kin.inverse_kinematics_all(P, leg)
        Q[rng.random(n) < 0.1] = np.nan
        q0 = np.asarray(leg.q0) + rng.normal(0.0, 2.0, 3)
        assert np.array_equal(tr.nearest_branch_path_all(q0, Q), tr.nearest_branch_path(q0, Q)), trial


def test_a_path_leaving_the_limits_is_named_at_the_sample_the_reference_finds():
    leg = STUDY_LEG.replace(qlim=((0.0, math.radians(130.0)),) + tuple(STUDY_LEG.qlim[1:]))
    p0 = kin.foot_position(np.array(leg.q0), leg)
    # The hip turns past 130 deg during the stance; without waypoints, the path's own check names it.
    traj = tr.Trajectory(tr.step_cycle(p0, length=0.06, lift=0.03).segments, "step")
    pieces = traj.samples(5e-4)
    Q = np.concatenate([kin.inverse_kinematics_all(P, leg) for _, _, P in pieces])
    path = tr.nearest_branch_path(leg.q0, Q)
    lo, hi = np.array(leg.qlim).T
    bad = np.flatnonzero(((path < lo - 1e-9) | (path > hi + 1e-9)).any(axis=1) & np.isfinite(Q[:, :, 0]).any(axis=1))
    assert len(bad)
    t = np.concatenate([ts for _, ts, _ in pieces])[bad[0]]
    with pytest.raises(UnreachableError, match=rf"stance segment leaves the hip's limits .* at t = {t:.3f} s"):
        traj.check_limits(leg)


# -- the hexapod: a tripod walk and a dynamic walk --------------------------------------------------

def _link_coms_reference(Q, leg, rc):
    """Each link's centre of mass from the 4x4 DH transforms, one configuration at a time."""
    out = np.empty((len(Q), 3, 3))
    for k, q in enumerate(Q):
        frames = kin.frame_transforms(q, leg)
        for i in range(3):
            J = frames[i] @ kin.dh_transform(kin.DHRow(a=0.0, alpha=0.0), q[i])  # frame i-1 turned by theta_i
            out[k, i] = J[:3, :3] @ rc[i] + J[:3, 3]
    return out


@pytest.mark.parametrize("which", ["tripod", "dynamic"])
def test_walk_results_equal_the_per_point_reference(leg_fmu, dyn_fmu, which, monkeypatch):
    fmu = leg_fmu if which == "tripod" else dyn_fmu
    spec = specs.WalkSpec(fmu=fmu, gait="tripod", cycles=1.0, engine="compiled")
    seen, coms = {}, []
    forces_of, com_of, results_of = walk_mod.stance_forces, walk_mod.robot_com, walk_mod.walk_results

    def recorded_forces(foot_world, stance, com, weight):
        seen.update(foot_world=foot_world, stance=stance, com=com, weight=weight)
        return forces_of(foot_world, stance, com, weight)

    def recorded_com(robot, body_T, Q, mass, **kw):
        coms.append((robot, body_T, Q, mass, com_of(robot, body_T, Q, mass, **kw)))
        # numpy's and the compiled library's sums, each against the reference below.
        coms.append((robot, body_T, Q, mass, com_of(robot, body_T, Q, mass, native=not kw.get("native"))))
        return coms[-2][-1]

    def recorded_results(robot, plan, channels, *args, **kw):
        seen.update(robot=robot, plan=plan, channels=channels)
        return results_of(robot, plan, channels, *args, **kw)

    monkeypatch.setattr(walk_mod, "stance_forces", recorded_forces)
    monkeypatch.setattr(walk_mod, "robot_com", recorded_com)
    monkeypatch.setattr(walk_mod, "walk_results", recorded_results)
    res = walk_run(spec)
    n1 = len(res.time)

    # Every 40th point by the 4x4 transforms: the feet and joints in the world, the centres of mass.
    rows = np.arange(0, n1, 40)
    robot, plan = seen["robot"], seen["plan"]
    joints = np.empty((6, len(rows), 4, 3))
    for i, (rl, ch) in enumerate(zip(robot.legs, seen["channels"])):
        M = rl.mount.transform()
        for n, k in enumerate(rows):
            for m, p in enumerate((np.zeros(3), ch.Y[k, 6:9], ch.Y[k, 9:12], ch.Y[k, 3:6])):
                joints[i, n, m] = (plan.body_T[k] @ M @ np.append(p, 1.0))[:3]
    close(res.joints[:, rows], joints, "joints")
    close(res.foot[:, rows], joints[:, :, 3], "foot")
    assert len(coms) == 4  # the planned legs' (for the forces) and the sensed legs' (the results), both ways
    for robot, body_T, Q, mass, com in coms:
        ref = np.empty((len(rows), 3))
        for n, k in enumerate(rows):
            total = mass.body * (body_T[k] @ np.append(robot.body_com, 1.0))[:3]
            for i, rl in enumerate(robot.legs):
                P = _link_coms_reference(Q[i][k:k + 1], rl.leg, mass.coms[i])[0]
                for j in range(3):
                    total += mass.links[i, j] * (body_T[k] @ rl.mount.transform() @ np.append(P[j], 1.0))[:3]
            ref[n] = total / mass.total
        close(com[rows], ref, "centre of mass")

    margin = np.array([stability.stability_margin(res.foot[res.stance[k], k], res.com[k]) for k in range(n1)])
    close(res.margin, margin, "margin")
    forces = np.zeros_like(res.forces)
    for k in range(n1):
        s = seen["stance"][k]
        forces[s, k, 2] = loads.distribute_weight(seen["foot_world"][s, k], seen["com"][k], seen["weight"])
    close(res.forces, forces, "forces")
    # The weight is carried and balanced: an independent check of the reference itself.
    assert np.allclose(forces[:, :, 2].sum(axis=0), seen["weight"], rtol=1e-12)
    for i, (rl, ch) in enumerate(zip(robot.legs, seen["channels"])):
        if which == "dynamic":  # the forces the dynamic leg is given, in its base frame
            f_leg = np.array([(plan.body_T[k] @ rl.mount.transform())[:3, :3].T @ res.forces[i, k] for k in rows])
            close(ch.schedule_values[rows], f_leg, f"foot force in leg {i + 1}'s frame")
        else:
            assert ch.schedule_values is None

    r = walk_robot(spec)
    plan = gait.plan_walk(r, gait.gait(spec.gait, r), spec.walk_command(), spec.step)
    native = gait.plan_walk(r, gait.gait(spec.gait, r), spec.walk_command(), spec.step, native=True)
    close(body_transforms(plan.body), np.array([body_transform(*row) for row in plan.body]), "body_T")
    close(plan.body_T, np.array([body_transform(*row) for row in plan.body]), "plan.body_T")
    for i, rl in enumerate(r.legs):  # the planned angles: the standing pose's branch of all four
        Q = kin.inverse_kinematics_all(plan.foot_leg[i], rl.leg)
        b = int(np.nanargmin(np.sum((Q[0] - np.asarray(rl.leg.q0)) ** 2, axis=1)))
        close(plan.q_path[i], Q[:, b], f"q_path[{i}]")
        close(native.q_path[i], Q[:, b], f"q_path[{i}], compiled")
    rc = np.array([[0.4 * L, 0.01, -0.005] for L in r.legs[0].leg.lengths])
    close(kin.link_com_positions(res.q[0, ::50], r.legs[0].leg, rc),
          _link_coms_reference(res.q[0, ::50], r.legs[0].leg, rc), "link centres of mass")

    fields = {f.name: getattr(res, f.name) for f in dataclasses.fields(res)}
    reference = walk_mod.WalkResults(**{**fields, "margin": margin, "forces": forces})
    close(res.summary(), reference.summary(), "summary")


def _plan_reference(robot, g, command, step, plan):
    """The walk plan's stance and foot targets sample by sample, from gait.py's rules (its module docstring)."""
    T, T_walk, duty = plan.cycle_time, plan.walk_time, g.duty
    eps = 1e-9 * step

    def neutral(i, t):
        x, y, psi = (float(np.reshape(v, -1)[0]) for v in gait.walking_frame(np.array([t]), command, T_walk, T))
        nx, ny = robot.legs[i].neutral
        return np.array([x + math.cos(psi) * nx - math.sin(psi) * ny, y + math.sin(psi) * nx + math.cos(psi) * ny, 0.0])

    stance = np.ones((len(plan.time), 6), dtype=bool)
    foot = np.empty((6, len(plan.time), 3))
    for i, off in enumerate(g.offsets):
        swings = []  # (lift-off, touch-down, leaving from, landing on)
        for k in range(-1, int(T_walk / T) + 3):
            lift, touch = (k + duty - off) * T, (k + 1 - off) * T
            if touch <= 0 or lift >= T_walk - 1e-12 or (lift < 0 and touch < 0.5 * (1 - duty) * T):
                continue
            start = swings[-1][3] if swings else neutral(i, 0.0)
            swings.append((max(lift, 0.0), touch, start, neutral(i, min(touch + 0.5 * duty * T, T_walk))))
        for n, t in enumerate(plan.time):
            foot[i, n] = neutral(i, 0.0)
            for lift, touch, p, q in swings:
                if lift - eps <= t < touch - eps:
                    u = (t - lift) / (touch - lift)
                    f = command.lift_fraction  # straight up and down over f of the swing at each end
                    w = min(max((u - f) / (1 - 2 * f), 0.0), 1.0)
                    m = w ** 3 * (10 - 15 * w + 6 * w ** 2)
                    foot[i, n] = [p[0] + m * (q[0] - p[0]), p[1] + m * (q[1] - p[1]),
                                  command.step_height * 64 * u ** 3 * (1 - u) ** 3]
                    stance[n, i] = False
                elif t >= touch - eps:
                    foot[i, n] = q
    foot_leg = np.array([[(np.linalg.inv(plan.body_T[n] @ rl.mount.transform()) @ np.append(foot[i, n], 1.0))[:3]
                          for n in range(len(plan.time))] for i, rl in enumerate(robot.legs)])
    return stance, foot, foot_leg


@pytest.mark.parametrize("name, command", [
    ("tripod", gait.WalkCommand(cycles=2.0)),
    ("ripple", gait.WalkCommand(cycles=1.5, yaw_rate=0.1, heading=0.3, shift=(0.004, -0.002, 0.003), yaw=0.05)),
    ("wave", gait.WalkCommand(distance=0.05, roll=0.02, pitch=-0.03)),
])
def test_the_plan_equals_the_per_sample_reference(name, command):
    r = walk_robot(specs.WalkSpec())
    g = gait.gait(name, r)
    plan = gait.plan_walk(r, g, command, 2e-3)
    stance, foot, foot_leg = _plan_reference(r, g, command, 2e-3, plan)
    assert np.array_equal(plan.stance, stance)
    assert (~stance).any(axis=0).all()  # every leg swings
    close(plan.foot_world, foot, "foot targets, world")
    close(plan.foot_leg, foot_leg, "foot targets, leg frames")
    chord = np.concatenate([np.diff(foot_leg, axis=1) / 2e-3, np.zeros((6, 1, 3))], axis=1)
    close(plan.foot_leg_velocity, chord, "foot target velocity")


def test_margins_and_forces_equal_the_reference_on_awkward_stances():
    rng = np.random.default_rng(11)
    N = 600
    feet = rng.uniform(-0.2, 0.2, (6, N, 3))
    feet[:, 200:260] = feet[:, 200:201]  # a stretch of one stance: one polygon checked many times
    feet[0:3, 300:320, 1] = 0.05  # three feet on one line
    feet[0:3, 300:320, 0] = np.linspace(-0.1, 0.1, 3)[:, None]
    stance = rng.random((N, 6)) < 0.6
    stance[200:260] = [True, True, False, True, True, True]
    stance[300:320] = [True, True, True, False, False, False]
    stance[400:410] = False  # none down
    stance[410:420] = [True, False, False, True, False, False]  # two
    com = rng.uniform(-0.25, 0.25, (N, 3))  # inside and outside the polygons
    m = stability.stability_margins(feet, stance, com)
    close(m, np.array([stability.stability_margin(feet[stance[k], k], com[k]) for k in range(N)]), "margins")
    F = loads.distribute_weight_all(feet, stance, com, 42.0)
    ref = np.zeros((6, N))
    for k in range(N):
        ref[stance[k], k] = loads.distribute_weight(feet[stance[k], k], com[k], 42.0)
    close(F, ref, "forces")


# -- the compiled library's kinematics (cosim/engine/native/kinematics.c) ---------------------------

compiled_only = pytest.mark.skipif(not compiled.available()[0], reason="no compiled library (no C compiler)")


def _wandering_path(rng, n, leg, wide):
    """Foot positions of joint paths that wander far (several turns, branch changes) or stay close."""
    q = np.cumsum(rng.normal(0.0, 0.5 if wide else 0.03, (n, 3)), axis=0) + leg.q0
    return np.array([kin.foot_position(x, leg) for x in q])


@compiled_only
def test_compiled_inverse_kinematics_equals_the_per_point_reference():
    leg = STUDY_LEG.replace(lengths=(0.04, 0.11, 0.09))
    rng = np.random.default_rng(5)
    # In and out of reach, on and near the hip axis, at the workspace's radii.
    P = rng.uniform(-1.1, 1.1, (3000, 3)) * sum(leg.lengths)
    P[:20, :2] = 0.0
    P[20:40] = _wandering_path(rng, 20, leg, wide=True)
    Q = compiled.inverse_kinematics_all(P, leg)
    for k, p in enumerate(P):
        ref = kin.inverse_kinematics(p, leg)  # the finite branches, in order
        got = Q[k][np.all(np.isfinite(Q[k]), axis=1)]
        assert got.shape == ref.shape, k
        close(got, ref, f"branches at {k}")
    for b in range(4):
        close(compiled.inverse_kinematics_branch(P, leg, b), Q[:, b], f"branch {b}")
    # Rows a stride apart (a channel's Y[:, 3:6]) give the same values.
    wide = np.zeros((len(P), 7))
    wide[:, 2:5] = P
    close(compiled.inverse_kinematics_all(wide[:, 2:5], leg), Q, "strided rows")


@compiled_only
def test_compiled_branch_path_equals_the_per_sample_reference():
    leg = STUDY_LEG
    rng = np.random.default_rng(9)
    for trial in range(24):
        n = int(rng.integers(1, 400))
        Q = kin.inverse_kinematics_all(_wandering_path(rng, n, leg, wide=trial % 2), leg)
        Q[rng.random(n) < 0.1] = np.nan
        q0 = np.asarray(leg.q0) + rng.normal(0.0, 2.0, 3)
        close(compiled.nearest_branch_path(q0, Q), tr.nearest_branch_path(q0, Q), f"trial {trial}")


@compiled_only
@pytest.mark.parametrize("build", [lambda p0: tr.stroke(p0), lambda p0: tr.step_cycle(p0, cycles=2)])
def test_path_checks_with_the_compiled_kernels_equal_numpys(build):
    leg = STUDY_LEG
    traj = build(kin.foot_position(np.array(leg.q0), leg))
    traj.check_limits(leg, kernels=compiled.PATH_KERNELS)
    # Hip limits the path leaves (the stroke below 60 deg, the step above 120): named alike with either set.
    tight = leg.replace(qlim=((math.radians(60.0), math.radians(120.0)),) + tuple(leg.qlim[1:]))
    messages = []
    for kernels in (None, compiled.PATH_KERNELS):
        with pytest.raises(UnreachableError) as err:
            traj.check_limits(tight, kernels=kernels)
        messages.append(str(err.value))
    assert messages[0] == messages[1] and "hip" in messages[0]
    # Without waypoints, the path's own check: the sample where it leaves the limits.
    bare = tr.Trajectory(traj.segments, traj.name)
    messages = []
    for kernels in (None, compiled.PATH_KERNELS):
        with pytest.raises(UnreachableError, match="leaves the hip's limits") as err:
            bare.check_limits(tight, kernels=kernels)
        messages.append(str(err.value))
    assert messages[0] == messages[1]


@compiled_only
def test_compiled_leg_mass_moment_equals_the_4x4_reference():
    leg = STUDY_LEG.replace(lengths=(0.045, 0.105, 0.095))
    rng = np.random.default_rng(13)
    Q = rng.uniform(-4.0, 4.0, (200, 3))
    rc = np.array([[0.4 * L, 0.01, -0.005] for L in leg.lengths])
    masses = np.array([0.05, 0.12, 0.09])
    yaw = 0.7
    mount = np.array([[math.cos(yaw), -math.sin(yaw), 0.0, 0.06], [math.sin(yaw), math.cos(yaw), 0.0, -0.03],
                      [0.0, 0.0, 1.0, 0.01], [0.0, 0.0, 0.0, 1.0]])
    acc = np.full((len(Q), 3), 0.25)
    compiled.leg_mass_moment(Q, leg, rc, masses, mount, acc)
    coms = _link_coms_reference(Q, leg, rc)  # (n, 3 links, 3), leg base frame
    ref = 0.25 + np.array([sum(m * (mount @ np.append(c, 1.0))[:3] for m, c in zip(masses, P)) for P in coms])
    close(acc, ref, "mass moment in the body")
    close(kin.link_mass_moment(Q, leg, rc, masses), [sum(m * c for m, c in zip(masses, P)) for P in coms],
          "numpy's mass moment")


# -- small fast paths -------------------------------------------------------------------------------

def test_stance_slip_equals_the_per_stance_reference():
    rng = np.random.default_rng(17)
    for trial in range(12):
        N = 300
        stance = rng.random((N, 6)) < 0.7
        stance[:, 2] = trial % 3 != 0  # a leg that never stands, or always does
        foot = rng.normal(size=(6, N, 3))
        res = walk_mod.WalkResults(np.arange(N) * 1e-3, None, None, None, stance, foot=foot)
        ref = np.zeros(6)
        for i in range(6):
            for a, b in res.stance_intervals(i):
                ref[i] = max(ref[i], max(math.dist(foot[i, k], foot[i, a]) for k in range(a, b + 1)))
        close(res.stance_slip(), ref, f"trial {trial}")


def test_a_trajectory_is_evaluated_as_each_segment_would_at_each_time():
    traj = tr.step_cycle(kin.foot_position(np.array(STUDY_LEG.q0), STUDY_LEG), cycles=2)
    t = np.concatenate([np.linspace(-0.5, traj.duration + 0.5, 997), [traj.segments[1].t0, traj.duration]])
    for times in (np.sort(t), np.random.default_rng(1).permutation(t), t[-1:]):
        for what in ("position", "velocity"):
            ref = []
            for x in times:
                seg = next((s for s in traj.segments if s.t0 <= x < s.t1), None)
                if seg is None and x < traj.segments[0].t0:
                    seg = traj.segments[0]  # before the start: the first segment's formula, as _evaluate
                if seg is None:
                    ref.append(traj.end if what == "position" else np.zeros(3))
                else:
                    ref.append(getattr(seg, what)(np.array([x]))[0])
            close(getattr(traj, what)(times), np.array(ref), what)


def test_row_norms_are_numpys_norms():
    D = np.random.default_rng(3).normal(size=(4, 50, 3)) * np.logspace(-8, 8, 50)[None, :, None]
    assert np.array_equal(kin.row_norms(D), np.linalg.norm(D, axis=-1))


def test_a_leg_given_tuples_of_floats_is_still_checked():
    for bad in [dict(lengths=(0.05, float("nan"), 0.1)), dict(lengths=(0.05, -0.1, 0.1)),
                dict(qlim=((0.0, 1.0), (1.0, 0.5), (0.0, 1.0))), dict(qlim=((0.0, float("inf")),) * 3),
                dict(q0=(0.1, float("nan"), 0.2))]:
        with pytest.raises(ValueError):
            STUDY_LEG.replace(**bad)
    leg = STUDY_LEG.replace(lengths=(np.float64(0.05), 0.1, 0.1), q0=np.array([1.0, 0.5, 1.0]))
    assert all(type(x) is float for x in leg.lengths + leg.q0)


# -- parsed and hashed once per file ----------------------------------------------------------------

def test_model_description_and_hash_are_read_once_per_file_and_again_when_it_changes(leg_fmu, dyn_fmu, tmp_path):
    path = str(tmp_path / "leg.fmu")
    shutil.copyfile(leg_fmu, path)
    first = fmu_mod.read_model_description(path)
    assert fmu_mod.read_model_description(path) is first
    from cosim.engine.results import file_sha256

    assert file_sha256(path) == hashlib.sha256(open(leg_fmu, "rb").read()).hexdigest()
    # Replaced the way make fmu does it (a new file renamed over the old): read and hashed anew.
    shutil.copyfile(dyn_fmu, path + ".partial")
    os.replace(path + ".partial", path)
    again = fmu_mod.read_model_description(path)
    assert again is not first
    assert again.modelName == fmu_mod._read_model_description(dyn_fmu).modelName != first.modelName
    assert file_sha256(path) == hashlib.sha256(open(dyn_fmu, "rb").read()).hexdigest()
    os.remove(path)
    with pytest.raises(fmu_mod.FMUError, match="FMU not found"):
        fmu_mod.read_model_description(path)


def test_a_robot_file_is_read_once_and_again_when_it_changes(tmp_path):
    from cosim.hexapod.robot import DEFAULT_ROBOT, load_robot

    path = tmp_path / "robot.toml"
    text = open(DEFAULT_ROBOT, encoding="utf-8").read()
    path.write_text(text, encoding="utf-8")
    first = load_robot(str(path))
    assert load_robot(str(path)) is first
    # Another body mass, written as a new file renamed over the old one.
    import tomllib

    mass = tomllib.loads(text)["body"]["mass"]
    changed = text.replace(f"mass = {mass}", f"mass = {mass + 1.25}", 1)
    assert changed != text
    (tmp_path / "new.toml").write_text(changed, encoding="utf-8")
    os.replace(tmp_path / "new.toml", path)
    assert load_robot(str(path)).body_mass == pytest.approx(first.body_mass + 1.25, abs=1e-12)
