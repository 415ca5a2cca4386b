"""The compiled engine (cosim/engine/compiled.py, cosim/engine/native/): its command functions against the Python
controllers, and its loop on the real FMU against a Python loop driving the same FMU with the Python
controllers, one instance and many, plus its failure statuses and its build cache."""

import math
import os

import numpy as np
import pytest

from cosim.control import (
    InverseJacobianController,
    OpenParams,
    ResolvedRateController,
    closed_command,
    open_command,
)
from cosim.engine import compiled, master
from cosim.errors import FMICallError, SingularityError
from cosim.fmi import leg_fmu as iface
from cosim.fmi.fmu import CoSimulationFMU
from cosim.leg import kinematics as kin
from cosim.leg import trajectory
from cosim.leg.description import STUDY_LEG, Leg

H = 1e-3
TOL = 1e-12
LIMITS = np.asarray(STUDY_LEG.qlim)


@pytest.fixture(scope="module", autouse=True)
def engine():
    ok, reason = compiled.available()
    if not ok:
        pytest.fail(f"the compiled engine must build here: {reason}")


# -- the command functions, against the Python controllers --------------------------------

def python_closed(ctrl, q, x, x_d, v):
    """The Python law's command and diagnostics (the pure function; the controller's log agrees)."""
    args = [np.asarray(a, dtype=float) for a in (q, x, x_d, v)]
    qdot, diag = closed_command(*args, ctrl.params)
    ctrl.reset()
    np.testing.assert_array_equal(ctrl(0.0, *args), qdot)
    np.testing.assert_array_equal([ctrl.log[name][0] for name in compiled.CLOSED_DIAGNOSTICS], diag)
    return np.array(qdot), np.array(diag)


def random_closed_cases(rng, n):
    """(controller, q, x, x_d, v): random states, near-singular ones, on the joint limits, speed-limited."""
    study = Leg((0.05, 0.10, 0.10))
    ctrls = [ResolvedRateController(study), ResolvedRateController(study, gain=(10.0, 25.0, 40.0)),
             ResolvedRateController(study, speed_limit=(0.5, 1.0, 2.0)),
             ResolvedRateController(Leg((0.04, 0.12, 0.09)), gain=0.0, speed_limit=1e9, step=5e-3)]
    cases = []
    for j in range(n):
        ctrl = ctrls[j % len(ctrls)]
        kind = j % 5
        q = rng.uniform(LIMITS[:, 0], LIMITS[:, 1])
        if kind == 1:      # near the stretched leg (theta_3 -> 0) or folded flat
            q[2] = rng.choice([0.0, np.pi]) + rng.normal(scale=1e-3)
        elif kind == 2:    # near the hip axis: reach -> 0
            t2 = q[1]
            L1, L2, L3 = ctrl.leg.lengths
            c23 = np.clip(-(L1 + L2 * np.cos(t2)) / L3, -1.0, 1.0)
            q[2] = np.arccos(c23) - t2 + rng.normal(scale=1e-4)
        elif kind == 3:    # exactly on a joint limit
            i = rng.integers(3)
            q[i] = LIMITS[i, rng.integers(2)]
        x = kin.foot_position(q, ctrl.leg)
        x_d = x + rng.normal(scale=rng.choice([1e-4, 1e-2]), size=3)
        v = rng.normal(scale=rng.choice([1e-3, 0.05, 2.0]), size=3)
        if kind == 4:      # a large command: speed limit and angle limits active
            v *= 20.0
        cases.append((ctrl, q, x, x_d, v))
    return cases


def test_closed_command_equals_the_python_controller_at_random_states():
    rng = np.random.default_rng(14)
    hits = {"damped": 0, "blocked1": 0, "blocked2": 0, "blocked3": 0, "speed": 0, "plain": 0}
    for ctrl, q, x, x_d, v in random_closed_cases(rng, 4000):
        ref, ref_diag = python_closed(ctrl, q, x, x_d, v)
        qdot, diag = compiled.closed_command(q, x, x_d, v, compiled.controller_spec(ctrl)[1])
        np.testing.assert_allclose(qdot, ref, rtol=TOL, atol=TOL * max(1.0, np.abs(ref).max()))
        np.testing.assert_allclose(diag, ref_diag, rtol=TOL, atol=1e-15)
        hits["damped"] += diag[1] > 0
        hits["speed"] += diag[2] < 1
        if diag[3]:
            hits[f"blocked{int(diag[3])}"] += 1
        hits["plain"] += diag[1] == 0 and diag[2] == 1 and diag[3] == 0
    # Every branch of the controller was exercised, so the comparison means something.
    assert all(count >= 10 for count in hits.values()), hits


def test_the_parameter_vector_is_the_controllers_own():
    other = Leg((0.04, 0.12, 0.09), qlim=[(-1, 1), (-2, 2), (-3, 3)])
    ctrl = ResolvedRateController(other, gain=(10.0, 20.0, 30.0), step=2e-3, speed_limit=(1, 2, 3),
                                  sigma_0=0.02, lambda_max=0.01)
    kind, params = compiled.controller_spec(ctrl)
    assert kind == "closed" and params.shape == (compiled.N_CLOSED_PARAMS,)
    np.testing.assert_array_equal(params, ctrl.params.vector())
    kind, params = compiled.controller_spec(InverseJacobianController(other, 2e-3))
    assert kind == "open"
    np.testing.assert_array_equal(params, [0.04, 0.12, 0.09, 2e-3])


def test_closed_command_at_the_singular_configurations_and_limits_exactly():
    ctrl = ResolvedRateController()
    params = compiled.controller_spec(ctrl)[1]
    p = kin.foot_position(STUDY_LEG.q0)
    for q in ([np.pi / 2, 0.3, 0.0], [np.pi / 2, 0.3, np.pi * 160 / 180], [0.0, -np.pi / 2, 0.0],
              [np.pi, 2.0, 1.0], [np.pi / 2, 0.5, 1e-12]):
        for v in ([0.0, 0.0, -0.3], [0.02, -0.01, 0.0], [0.0, 0.0, 0.0]):
            ref, ref_diag = python_closed(ctrl, q, p, p, v)
            qdot, diag = compiled.closed_command(q, p, p, v, params)
            np.testing.assert_allclose(qdot, ref, rtol=TOL, atol=1e-15)
            np.testing.assert_allclose(diag, ref_diag, rtol=TOL, atol=1e-15)


def python_open(q, v, lengths, tol, det_sign):
    """The Python open law (cosim.control.open_command) and the controller's singularity test."""
    qdot, det = open_command(np.asarray(q, float), np.asarray(v, float), OpenParams(lengths, tol))
    sign = 1.0 if det > 0 else (-1.0 if det < 0 else det)
    singular = abs(det) < tol or (det_sign != 0 and sign != det_sign) or not math.isfinite(det)
    return np.array(qdot), det, singular, (det_sign if singular else sign)


def test_open_command_equals_the_closed_form_and_solves_the_jacobian():
    rng = np.random.default_rng(3)
    lengths, tol = (0.05, 0.10, 0.10), 1e-3
    params = compiled.open_params(lengths, tol)
    ctrl = InverseJacobianController(Leg(lengths), tol)
    singular_seen = 0
    for j in range(3000):
        q = rng.uniform(-np.pi, np.pi, 3)
        if j % 4 == 1:
            q[2] = rng.normal(scale=1e-3)
        v = rng.normal(scale=0.05, size=3)
        sign = float(rng.choice([0.0, 1.0, -1.0]))
        qdot, diag, singular, new_sign = compiled.open_command(q, v, params, sign)
        ref, det, ref_singular, ref_sign = python_open(q, v, lengths, tol, sign)
        np.testing.assert_allclose(qdot, ref, rtol=TOL, atol=0)
        assert diag[0] == pytest.approx(det, rel=TOL, abs=0)
        assert (singular, new_sign) == (ref_singular, ref_sign)
        # Independently: det J_v of the kinematics, and J_v qdot = v where well-conditioned.
        assert diag[0] == pytest.approx(ctrl.normalised_det(q), rel=1e-9, abs=1e-15)
        if abs(diag[0]) > 0.05:
            np.testing.assert_allclose(kin.linear_jacobian(q, ctrl.leg) @ qdot, v, rtol=1e-9, atol=1e-12)
        singular_seen += singular
    assert 100 < singular_seen < 2900
    # A NaN angle is singular, and a sign change is caught even with a large |det|.
    assert compiled.open_command([0.1, 0.1, np.nan], [0, 0, 0.01], params)[2]
    q = np.array([np.pi / 2, 0.3, 1.0])
    assert compiled.open_command(q, [0, 0, 0.01], params, det_sign=-np.sign(ctrl.normalised_det(q)))[2]


# -- the loop on the real FMU, against a Python loop ----------------------------------------

def output_names(fmu):
    fixed = iface.STANDARD_OUTPUTS
    extra = tuple(v.name for v in fmu.model_description.modelVariables
                  if v.causality == "output" and v.type == "Float64" and not v.dimensions and v.name not in fixed)
    return fixed + extra


def leg(fmu_path, q0=None, name="leg"):
    """The leg FMU with the master's start values (the FMU's lengths; q0 or its initial angles), and its Leg."""
    lengths, default_q0 = iface.fmu_defaults(fmu_path)
    q0 = default_q0 if q0 is None else tuple(q0)
    start = {**dict(zip(iface.LENGTHS, lengths)), **dict(zip(iface.INITIAL_ANGLES, q0))}
    return CoSimulationFMU(fmu_path, start_values=start, instance_name=name), Leg(lengths, q0=q0)


def desired(traj, n):
    """Desired positions and chord velocities at t_k = k h, as the master computes them."""
    t = np.arange(n + 1) * H
    p = traj.position(t)
    return p, np.vstack([np.diff(p, axis=0) / H, traj.velocity(t[-1:])])


def steps_of(traj):
    return max(1, int(math.ceil(traj.duration / H * (1.0 - 1e-12))))


def python_loop(fmu_path, make_traj, make_ctrl, q0=None, n=None):
    """The master's loop in Python (reader, writer, stepper of CoSimulationFMU) with a Python controller.

    Returns Y, U, D (diagnostics of the closed controller's log, or the open one's normalised det)
    and, if the open controller stopped, the index k where it raised.
    """
    fmu, description = leg(fmu_path, q0)
    with fmu:
        names = output_names(fmu)
        read, write, do_step = fmu.reader(names), fmu.writer(iface.COMMANDS), fmu.stepper()
        y = read()
        traj = make_traj(y[3:6].copy())
        n = steps_of(traj) if n is None else n
        p_des, v_des = desired(traj, n)
        ctrl = make_ctrl(description)
        ctrl.reset(n + 1)
        Y, U = np.full((n + 1, len(names)), np.nan), np.full((n + 1, 3), np.nan)
        stopped = None
        for k in range(n + 1):
            Y[k] = y
            try:
                U[k] = ctrl(k * H, y[0:3], y[3:6], p_des[k], v_des[k])
            except SingularityError:
                stopped = k
                break
            if k == n:
                break
            write(U[k])
            do_step(k * H, H)
            y = read()
            assert np.all(np.isfinite(y))
    if isinstance(ctrl, ResolvedRateController):
        D = np.column_stack([ctrl.log[name] for name in compiled.CLOSED_DIAGNOSTICS])
    else:
        D = np.array([ctrl.normalised_det(q) if np.all(np.isfinite(q)) else np.nan for q in Y[:, 0:3]])[:, None]
    return Y, U, D, stopped


class CompiledRun:
    """Open one leg FMU per spec, build a compiled Instance for each, run them in one call."""

    def __init__(self, fmu_path, specs, n=None):
        self.fmu_path, self.specs, self.n = fmu_path, specs, n

    def run(self, chunk=65536):
        fmus = [leg(self.fmu_path, s.get("q0"), name=f"leg{i}") for i, s in enumerate(self.specs)]
        opened = []
        try:
            for fmu, _ in fmus:
                fmu.open()
                opened.append(fmu)
            instances, trajs = [], []
            for (fmu, _), spec in zip(fmus, self.specs):
                names = output_names(fmu)
                y = fmu.get(names)
                trajs.append(spec["traj"](y[3:6].copy()))
            n = self.n or max(steps_of(t) for t in trajs)
            for (fmu, description), spec, traj in zip(fmus, self.specs, trajs):
                names = output_names(fmu)
                md = fmu.model_description
                p_des, v_des = desired(traj, n)
                kind, params = compiled.controller_spec(spec["ctrl"](description))
                refs = {v.name: v.valueReference for v in md.modelVariables}
                instances.append(compiled.Instance(
                    slave=fmu.slave, out_refs=[refs[x] for x in names], cmd_refs=[refs[x] for x in iface.COMMANDS],
                    kind=kind, params=params, p_des=p_des, v_des=v_des, Y=np.full((n + 1, len(names)), np.nan),
                    U=np.full((n + 1, 3), np.nan), D=np.full((n + 1, compiled.N_DIAG), np.nan)))
            outcome = compiled.run_loop(compiled.Plan(n_steps=n, step=H, instances=instances), chunk=chunk)
        finally:
            for fmu in opened:
                fmu.close()
        return outcome, instances


def closed(description):
    return ResolvedRateController(description, step=H)


def stretched_path(p0):
    """Straight down from p0 until the leg is stretched (theta_3 = 0), then back up: 2 s each way."""
    knee = kin.frame_origins(STUDY_LEG.q0)[1]
    dz = np.sqrt(0.2**2 - (p0[1] - knee[1]) ** 2) + p0[2] - knee[2]
    low = p0 - np.array([0.0, 0.0, dz])
    return trajectory.Trajectory([trajectory.Line(p0, low, 0.0, 2.0, "down"), trajectory.Line(low, p0, 2.0, 4.0, "up")],
                                 "stretch", [("stretched", low)])


PATHS = {
    "stroke": lambda p0: trajectory.stroke(p0, 0.04, 0.02),
    "step_cycle": lambda p0: trajectory.step_cycle(p0),
    "stretched": stretched_path,
}


def assert_same(inst, Y, U, D):
    np.testing.assert_allclose(inst.Y[:, 0:3], Y[:, 0:3], rtol=0, atol=TOL)        # q, rad
    np.testing.assert_allclose(inst.Y[:, 3:6], Y[:, 3:6], rtol=0, atol=TOL)        # foot, m
    np.testing.assert_allclose(inst.Y, Y, rtol=0, atol=TOL)                         # every output
    np.testing.assert_allclose(inst.U, U, rtol=TOL, atol=TOL)                       # rad/s
    np.testing.assert_allclose(inst.D[:, :D.shape[1]], D, rtol=TOL, atol=1e-15)


@pytest.mark.parametrize("path", PATHS)
def test_compiled_loop_equals_the_python_loop_with_the_closed_controller(leg_fmu, path):
    Y, U, D, stopped = python_loop(leg_fmu, PATHS[path], closed)
    assert stopped is None
    outcome, (inst,) = CompiledRun(leg_fmu, [{"traj": PATHS[path], "ctrl": closed}]).run(chunk=777)
    assert outcome.ok and outcome.k == len(Y) and outcome.error(H) is None
    assert_same(inst, Y, U, D)
    # The run did move the leg along the path (a comparison of two idle runs would prove nothing).
    assert np.linalg.norm(inst.Y[:, 3:6] - inst.Y[0, 3:6], axis=1).max() > 0.019
    if path == "stretched":
        # Through the singular configuration: damping was active.
        assert inst.D[:, 1].max() > 0.004 and inst.D[:, 0].min() < 0.005  # sigma_min well below sigma_0


def test_compiled_loop_equals_the_python_loop_with_the_open_controller(leg_fmu):
    def ctrl(description):
        return InverseJacobianController(description)

    Y, U, D, stopped = python_loop(leg_fmu, PATHS["step_cycle"], ctrl)
    outcome, (inst,) = CompiledRun(leg_fmu, [{"traj": PATHS["step_cycle"], "ctrl": ctrl}]).run()
    assert stopped is None and outcome.ok
    assert_same(inst, Y, U, D)
    np.testing.assert_allclose(inst.D[:, 2], 1.0)


def test_open_controller_stops_where_the_python_one_raises(leg_fmu):
    def across(p):
        return trajectory.Trajectory([trajectory.Line(p, p - np.array([0, 0.06, 0]), 0.0, 3.0, "across")], "across")

    def ctrl(description):
        return InverseJacobianController(description)

    Y, U, D, stopped = python_loop(leg_fmu, across, ctrl)
    assert stopped is not None and stopped > 100
    outcome, (inst,) = CompiledRun(leg_fmu, [{"traj": across, "ctrl": ctrl}]).run(chunk=500)
    assert (outcome.status, outcome.instance, outcome.k) == ("singular", 0, stopped)
    assert abs(outcome.value) < 1e-3 or np.sign(outcome.value) != np.sign(inst.D[stopped - 1, 0])
    np.testing.assert_allclose(inst.Y[:stopped + 1], Y[:stopped + 1], rtol=0, atol=TOL)
    np.testing.assert_allclose(inst.U[:stopped], U[:stopped], rtol=TOL, atol=TOL)
    err = outcome.error(H)
    assert isinstance(err, SingularityError) and f"t = {stopped * H:.3f} s" in str(err)


def multi_specs():
    """Six legs with different paths, start angles and controllers."""
    def rotated(angle, length, speed):
        d = np.array([np.cos(angle), np.sin(angle), 0.0])
        return lambda p0: trajectory.stroke(p0, length, speed, direction=d)

    def gain(K):
        return lambda description: ResolvedRateController(description, gain=K, step=H)

    return [
        {"traj": rotated(0.0, 0.04, 0.02), "ctrl": closed},
        {"traj": rotated(np.pi / 3, 0.03, 0.03), "ctrl": gain(10.0), "q0": np.deg2rad([80.0, 40.0, 100.0])},
        {"traj": PATHS["step_cycle"], "ctrl": lambda description: InverseJacobianController(description)},
        {"traj": rotated(np.pi, 0.02, 0.02), "ctrl": gain((5.0, 30.0, 60.0)), "q0": np.deg2rad([100.0, 60.0, 80.0])},
        {"traj": stretched_path, "ctrl": closed},
        {"traj": rotated(-np.pi / 2, 0.025, 0.05), "ctrl": lambda description: ResolvedRateController(
            description, step=H, speed_limit=0.2)},
    ]


@pytest.mark.parametrize("count", [2, 6])
def test_many_instances_in_one_call_equal_single_runs(leg_fmu, count):
    specs = multi_specs()[:count]
    n = 2500
    outcome, together = CompiledRun(leg_fmu, specs, n=n).run(chunk=1000)
    assert outcome.ok
    for spec, inst in zip(specs, together):
        single_outcome, (single,) = CompiledRun(leg_fmu, [spec], n=n).run()
        assert single_outcome.ok
        for name in ("Y", "U", "D"):
            np.testing.assert_array_equal(getattr(inst, name), getattr(single, name))
    # The instances did different things.
    finals = np.array([inst.Y[-1, 3:6] for inst in together])
    assert np.min([np.linalg.norm(a - b) for i, a in enumerate(finals) for b in finals[i + 1:]]) > 1e-3
    if count == 6:
        assert together[5].D[:, 2].min() < 1.0  # the slow servo's speed limit was active


def test_one_of_the_six_against_the_python_loop(leg_fmu):
    # The speed-limited leg of the six: the compiled run against the Python one, step for step.
    spec = multi_specs()[5]
    Y, U, D, _ = python_loop(leg_fmu, spec["traj"], spec["ctrl"], n=800)
    outcome, (inst,) = CompiledRun(leg_fmu, [spec], n=800).run()
    assert outcome.ok and inst.D[:, 2].min() < 1.0
    assert_same(inst, Y, U, D)


# -- failures -----------------------------------------------------------------------------

def test_a_nan_command_makes_the_fmu_fail_its_step_and_stops_the_run(leg_fmu):
    # The FMU's fmi3DoStep refuses to integrate a NaN input (fmpy raises there in the Python loop).
    fmu, description = leg(leg_fmu)
    with fmu:
        names = output_names(fmu)
        md = fmu.model_description
        refs = {v.name: v.valueReference for v in md.modelVariables}
        n = 50
        p_des, v_des = desired(trajectory.stroke(fmu.get(names)[3:6], 0.04, 0.02), n)
        p_des[10:] = np.nan  # a broken desired path: NaN commands from point 10 on
        inst = compiled.Instance(slave=fmu.slave, out_refs=[refs[x] for x in names],
                                 cmd_refs=[refs[x] for x in iface.COMMANDS], kind="closed",
                                 params=compiled.controller_spec(closed(description))[1], p_des=p_des, v_des=v_des,
                                 Y=np.empty((n + 1, len(names))), U=np.empty((n + 1, 3)), D=np.empty((n + 1, 5)))
        outcome = compiled.run_loop(compiled.Plan(n, H, [inst]))
    assert (outcome.status, outcome.function, outcome.instance, outcome.k) == ("fmi_error", "fmi3DoStep", 0, 10)
    assert np.all(np.isfinite(inst.U[:10])) and np.all(np.isnan(inst.U[10]))
    err = outcome.error(H)
    assert isinstance(err, FMICallError) and err.function == "fmi3DoStep" and "t = 0.01 s" in str(err)


def test_an_fmi_error_names_the_function_and_the_instance(leg_fmu):
    fmu, description = leg(leg_fmu)
    with fmu:
        names = output_names(fmu)
        refs = {v.name: v.valueReference for v in fmu.model_description.modelVariables}
        n = 5
        p = np.zeros((n + 1, 3))
        inst = compiled.Instance(slave=fmu.slave, out_refs=[refs[x] for x in names] + [10**9],
                                 cmd_refs=[refs[x] for x in iface.COMMANDS], kind="closed",
                                 params=compiled.controller_spec(closed(description))[1], p_des=p, v_des=p,
                                 Y=np.empty((n + 1, len(names) + 1)), U=np.empty((n + 1, 3)), D=np.empty((n + 1, 5)))
        outcome = compiled.run_loop(compiled.Plan(n, H, [inst]))
    assert (outcome.status, outcome.function, outcome.k) == ("fmi_error", "fmi3GetFloat64", 0)
    assert outcome.fmi_status >= 3
    assert isinstance(outcome.error(H), FMICallError) and "fmi3GetFloat64" in str(outcome.error(H))


def test_a_plan_with_wrong_shapes_is_refused(leg_fmu):
    fmu, description = leg(leg_fmu)
    with fmu:
        names = output_names(fmu)
        n = 5
        good = dict(slave=fmu.slave, out_refs=list(range(len(names))), cmd_refs=[0, 1, 2], kind="closed",
                    params=compiled.controller_spec(closed(description))[1], p_des=np.zeros((n + 1, 3)),
                    v_des=np.zeros((n + 1, 3)), Y=np.empty((n + 1, len(names))), U=np.empty((n + 1, 3)),
                    D=np.empty((n + 1, 5)))
        for change, message in (({"U": np.empty((n, 3))}, "U must have shape"),
                                ({"kind": "pid"}, "controller kind"),
                                ({"params": np.zeros(4)}, "closed params"),
                                ({"Y": np.empty((n + 1, len(names)), order="F")}, "contiguous rows"),
                                ({"sched_refs": [7]}, "sched_refs given without S")):
            with pytest.raises(compiled.NativeError, match=message):
                compiled.run_loop(compiled.Plan(n, H, [compiled.Instance(**{**good, **change})]))


# -- the build cache ----------------------------------------------------------------------

def test_the_library_is_cached_by_the_hash_of_its_sources():
    path = compiled.library_path()
    assert compiled.build_key()[:20] in path and path.startswith(compiled.cache_dir())
    assert compiled.load() is compiled.load()
    assert os.path.isfile(path)


def test_no_compiler_gives_a_one_line_reason(tmp_path, monkeypatch):
    monkeypatch.setenv("COSIM_NATIVE_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "no-such-cc")
    ok, reason = compiled.available()
    assert not ok and reason.startswith("no C compiler") and "\n" not in reason
    monkeypatch.delenv("CC")
    ok, reason = compiled.available()  # a fresh cache directory: compiles once
    assert ok, reason
    assert [p.name for p in (tmp_path / "cache").iterdir()] == [os.path.basename(compiled.library_path())]


# -- through the master and the walk: engine="compiled" against engine="python" -----------

def assert_same_results(a, b):
    for name in ("q", "qdot_cmd", "foot", "foot_des", "knee", "ankle", "det_Jv"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=TOL, atol=TOL, err_msg=name)
    assert sorted(a.outputs) == sorted(b.outputs)
    for name in a.outputs:
        np.testing.assert_allclose(a.outputs[name], b.outputs[name], rtol=TOL, atol=1e-15, err_msg=name)


@pytest.fixture
def compiled_calls(monkeypatch):
    """How many compiled runs were made (the real run_loop, counted), so a silent fallback cannot pass."""
    calls = []
    real = compiled.run_loop

    def counted(plan, *args, **kwargs):
        calls.append(len(plan.instances))
        return real(plan, *args, **kwargs)

    monkeypatch.setattr(compiled, "run_loop", counted)
    return calls


@pytest.mark.parametrize("path", PATHS)
def test_master_compiled_engine_equals_its_python_engine(leg_fmu, path, compiled_calls):
    runs = {e: master.simulate(leg_fmu, PATHS[path], engine=e) for e in ("python", "compiled")}
    assert compiled_calls == [1]
    assert_same_results(runs["compiled"], runs["python"])
    assert "ctrl_damping" in runs["compiled"].outputs
    rep_c, rep_p = (runs[e].meta["controller_report"] for e in ("compiled", "python"))
    assert rep_c.keys() == rep_p.keys()
    for key in rep_c:
        np.testing.assert_allclose(np.asarray(rep_c[key], dtype=float), np.asarray(rep_p[key], dtype=float),
                                   rtol=1e-9, atol=1e-15, err_msg=key)


def test_master_compiled_engine_raises_the_python_engines_singularity(leg_fmu, compiled_calls):
    def across(p):
        return trajectory.Trajectory([trajectory.Line(p, p - np.array([0, 0.06, 0]), 0.0, 3.0, "across")], "across")

    messages = {}
    for engine in ("python", "compiled"):
        with pytest.raises(SingularityError) as info:
            master.simulate(leg_fmu, across, controller="open", engine=engine)
        messages[engine] = str(info.value)
    assert messages["compiled"] == messages["python"] and compiled_calls == [1]


def test_a_python_only_controller_falls_back_with_one_note(leg_fmu):
    notes = []

    def law(t, q, x, x_d, xdot_d):
        return np.zeros(3)

    from cosim.control import CallableController
    ch = master.Channel(None, leg_fmu_outputs(), CallableController(law), np.zeros((3, 3)), np.zeros((3, 3)))
    assert compiled.run_channels(np.arange(3) * H, H, [ch], note=notes.append) is False
    assert len(notes) == 1 and "no compiled version" in notes[0] and "\n" not in notes[0]


def leg_fmu_outputs():
    return iface.STANDARD_OUTPUTS


def test_tripod_walk_compiled_equals_python(leg_fmu, compiled_calls):
    from cosim.hexapod.gait import GAITS, WalkCommand
    from cosim.hexapod.robot import load_robot
    from cosim.hexapod.walk import walk

    robot = load_robot()
    runs = {e: walk(robot, GAITS["tripod"], WalkCommand(cycles=1.0), leg_fmu, engine=e) for e in ("python", "compiled")}
    assert compiled_calls == [6]  # one compiled loop over the six legs
    a, b = runs["compiled"], runs["python"]
    for name in ("q", "qdot_cmd", "foot", "body", "com", "margin"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=TOL, atol=TOL, err_msg=name)
    for oa, ob in zip(a.outputs, b.outputs):
        assert oa.keys() == ob.keys()
        for name in oa:
            np.testing.assert_allclose(oa[name], ob[name], rtol=TOL, atol=1e-15, err_msg=name)
    assert np.ptp(a.body[:, 0]) > 0.01  # the robot walked


def test_scheduled_foot_forces_on_the_dynamic_leg_compiled_equal_python(dyn_fmu, compiled_calls):
    # The dynamic leg with ground forces on the foot as scheduled inputs, through the master's run_loop.
    leg = iface.leg_from_fmu(dyn_fmu)
    n = 1500
    time = np.arange(n + 1) * H
    force = np.column_stack([2.0 * np.sin(6.0 * time), np.zeros(n + 1), -5.0 * (time > 0.5)])  # N
    runs = {}
    for engine in ("python", "compiled"):
        with CoSimulationFMU(dyn_fmu, start_values=iface.start_values(leg)) as fmu:
            outputs = iface.STANDARD_OUTPUTS + master.extra_outputs(fmu)
            p0 = fmu.get(outputs[3:6])
            p_des, v_des = master.sampled_path(trajectory.stroke(p0, 0.02, 0.02), time, H)
            ch = master.Channel(fmu, outputs, ResolvedRateController(leg, step=H), p_des, v_des,
                                schedule=("f_foot_x", "f_foot_y", "f_foot_z"), schedule_values=force)
            master.run_loop(time, H, [ch], engine=engine)
            runs[engine] = ch
    assert compiled_calls == [1]
    a, b = runs["compiled"], runs["python"]
    np.testing.assert_allclose(a.Y, b.Y, rtol=TOL, atol=TOL)
    np.testing.assert_allclose(a.U, b.U, rtol=TOL, atol=TOL)
    for name, values in a.controller.log.items():
        np.testing.assert_allclose(values, b.controller.log[name], rtol=TOL, atol=1e-15, err_msg=name)
    # The forces reached the FMU: a run without them ends elsewhere.
    with CoSimulationFMU(dyn_fmu, start_values=iface.start_values(leg)) as fmu:
        ch = master.Channel(fmu, a.outputs, ResolvedRateController(leg, step=H), a.p_des, a.v_des)
        master.run_loop(time, H, [ch], engine="compiled")
    assert np.abs(ch.Y[-1] - a.Y[-1]).max() > 1e-6


def test_a_changed_source_gets_a_new_cache_entry(tmp_path, monkeypatch):
    import shutil

    copy = tmp_path / "native"
    shutil.copytree(compiled.NATIVE_DIR, copy)
    monkeypatch.setattr(compiled, "NATIVE_DIR", str(copy))
    before = compiled.build_key()
    assert before == compiled.build_key()  # deterministic
    with open(copy / "loop.c", "a") as fh:
        fh.write("/* changed */\n")
    assert compiled.build_key() != before
