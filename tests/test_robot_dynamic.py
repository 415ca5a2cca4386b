"""The dynamic robot FMU (fmus/HexapodRobotDynamic.fmu) against Pinocchio, an independent rigid-body library.

Pinocchio reads the robot from our URDF (cosim.hexapod.urdf, the links' bodies read from the dynamic leg
FMU) with a free-flyer root. The FMU is run as it ships: Co-Simulation for the standing robot, Model
Exchange (its state derivatives, integrated here by scipy at a tight tolerance) where a check needs the
equations to more digits than the FMU's own step tolerance (1e-7) gives.
"""

import ctypes
import json
import shutil

import numpy as np
import pinocchio as pin
import pytest

from conftest import FMU_PATHS, built
from cosim import tables
from cosim.fmi.fmu import CoSimulationFMU, read_model_description, release, value_references
from cosim.hexapod import dynamic_body as db
from cosim.hexapod.robot import load_robot
from cosim.hexapod.urdf import link_inertials, urdf_text

pytestmark = pytest.mark.fmu

ROBOT = load_robot()
JOINT_NAMES = ("hip", "knee", "ankle")
STATE_NAMES = list(db.BODY_POSITION) + list(db.BODY_QUATERNION) + list(db.BODY_TWIST)
Q_NAMES, QD_NAMES, TAU_NAMES = (db.names(p) for p in ("leg{i}_q_{j}", "leg{i}_qd_{j}", "leg{i}_tau_{j}"))
F_NAMES = [f"leg{i}_f_{c}" for i in range(1, 7) for c in "xyz"]
COMMANDS = db.names(db.COMMAND)
#: Reflected rotor inertia J_rotor N^2 and viscous friction b per joint (the servo defaults of cosim.tables).
SERVO = {d.name: d.values for d in tables.SERVO}
ARMATURE = np.array([SERVO["J_rotor"][j] * SERVO["N"][j] ** 2 for j in range(3)] * 6)
FRICTION = np.array(list(SERVO["b"]) * 6)


@pytest.fixture(scope="module")
def robot_fmu():
    return built(FMU_PATHS["HexapodRobotDynamic"])


@pytest.fixture(scope="module")
def pinocchio_robot(dyn_fmu):
    model = pin.buildModelFromXML(urdf_text(ROBOT, link_inertials(dyn_fmu, ROBOT)), pin.JointModelFreeFlyer())
    model.gravity.linear = np.array([0.0, 0.0, -tables.GRAVITY])
    iq = np.array([model.joints[model.getJointId(f"leg{i}_{n}")].idx_q for i in range(1, 7) for n in JOINT_NAMES])
    iv = np.array([model.joints[model.getJointId(f"leg{i}_{n}")].idx_v for i in range(1, 7) for n in JOINT_NAMES])
    feet = [model.getFrameId(f"leg{i}_foot") for i in range(1, 7)]
    return model, iq, iv, feet


def pin_state(values, model, iq, iv):
    """Pinocchio's (q, v) of the FMU's outputs: free-flyer velocities are the body's, in body axes."""
    q = pin.neutral(model)
    q[:3] = [values[n] for n in db.BODY_POSITION]
    quat = np.array([values[n] for n in ("body_qx", "body_qy", "body_qz", "body_qw")])
    q[3:7] = quat / np.linalg.norm(quat)
    q[iq] = [values[n] for n in Q_NAMES]
    R = pin.Quaternion(q[3:7]).toRotationMatrix()
    v = np.zeros(model.nv)
    v[:3] = R.T @ [values[n] for n in ("body_vx", "body_vy", "body_vz")]
    v[3:6] = R.T @ [values[n] for n in ("body_wx", "body_wy", "body_wz")]
    v[iv] = [values[n] for n in QD_NAMES]
    return q, v


def contact_generalised_force(model, data, q, feet, forces):
    """sum_i J_i(q)^T f_i: the ground's forces on the feet (world frame) as generalised forces."""
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    out = np.zeros(model.nv)
    for fid, f in zip(feet, forces):
        out += pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3].T @ f
    return out


class ModelExchange:
    """The FMU through Model Exchange: state derivatives and outputs at any state and input."""

    def __init__(self, path, start_values=None):
        import fmpy
        from fmpy.fmi3 import FMU3Model

        md = read_model_description(path)
        self.states = [d.variable.derivative.name for d in md.derivatives]
        self.n = len(self.states)
        self._md, self._dir = md, fmpy.extract(path)
        self.fmu = FMU3Model(guid=md.guid, unzipDirectory=self._dir,
                             modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
        self.fmu.instantiate()
        start_values = dict(start_values or {})
        if start_values:
            self.fmu.setFloat64(value_references(md, list(start_values)), [float(v) for v in start_values.values()])
        self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()
        self.fmu.enterContinuousTimeMode()
        self._x, self._dx = (ctypes.c_double * self.n)(), (ctypes.c_double * self.n)()
        self._u = value_references(md, COMMANDS)

    def state(self):
        self.fmu.getContinuousStates(self._x, self.n)
        return np.array(self._x[:])

    def derivatives(self, x, u):
        self._x[:] = list(x)
        self.fmu.setContinuousStates(self._x, self.n)
        self.fmu.setFloat64(self._u, [float(c) for c in u])
        self.fmu.getContinuousStateDerivatives(self._dx, self.n)
        return np.array(self._dx[:])

    def get(self, names):
        return dict(zip(names, self.fmu.getFloat64(value_references(self._md, list(names)))))

    def close(self):
        self.fmu.terminate()
        release(self.fmu)
        shutil.rmtree(self._dir, ignore_errors=True)


def settle(path, seconds, start_values=None):
    """Every body, joint and foot output after ``seconds`` standing with zero commands (Co-Simulation, 1 ms)."""
    names = (STATE_NAMES + Q_NAMES + QD_NAMES + TAU_NAMES + F_NAMES + db.names("leg{i}_f_n") + ["m_total"]
             + [f"leg{i}_foot_{c}" for i in range(1, 7) for c in "xyz"])
    with CoSimulationFMU(path, start_values=start_values, instance_name="stand") as fmu:
        step, t = fmu.stepper(), 0.0
        for _ in range(round(seconds / 1e-3)):
            step(t, 1e-3)
            t += 1e-3
        return dict(zip(names, fmu.get(names)))


def test_standing_on_flat_ground_forces_carry_the_weight_and_torques_are_pinocchios(robot_fmu, pinocchio_robot):
    """Frictionless flat ground: the robot comes to rest, so tau = g(q) - J_v^T f exactly."""
    model, iq, iv, feet = pinocchio_robot
    # Without friction the only static state has every foot force normal; friction's equilibria are the
    # same states (the regularised friction force vanishes at rest) but creep there over seconds.
    values = settle(robot_fmu, 2.0, {"mu": 0.0})
    q, v = pin_state(values, model, iq, iv)
    assert np.abs(v).max() < 1e-9  # at rest
    data = model.createData()
    weight = pin.computeTotalMass(model) * tables.GRAVITY
    forces = np.array([[values[f"leg{i}_f_{c}"] for c in "xyz"] for i in range(1, 7)])
    assert forces[:, 2].sum() == pytest.approx(weight, rel=1e-9)
    assert np.abs(forces[:, :2]).max() < 1e-9 * weight
    # Six feet on a symmetric robot: each takes a sixth (the robot file's layout is symmetric about x and y).
    np.testing.assert_allclose(forces[:, 2], weight / 6, rtol=1e-6)
    expected = pin.computeGeneralizedGravity(model, data, q) - contact_generalised_force(model, data, q, feet, forces)
    assert np.abs(expected[:6]).max() < 1e-9 * weight  # the body is in equilibrium too
    tau = np.array([values[n] for n in TAU_NAMES])
    assert np.abs(tau - expected[iv]).max() <= 1e-6 * np.abs(expected[iv]).max()


def test_a_payload_off_centre_moves_the_centre_of_pressure_under_the_centre_of_mass(robot_fmu, pinocchio_robot):
    model, iq, iv, feet = pinocchio_robot
    payload, at = 0.5, np.array([0.03, -0.02, 0.05])
    values = settle(robot_fmu, 2.0, {"mu": 0.0, "m_payload": payload, "payload_x": at[0], "payload_y": at[1],
                                     "payload_z": at[2], "m_body": 1.0})
    q, _ = pin_state(values, model, iq, iv)
    data = model.createData()
    legs_and_body = pin.computeTotalMass(model)  # the URDF's body is the robot file's 0.8 kg
    com = pin.centerOfMass(model, data, q)
    R = pin.Quaternion(q[3:7]).toRotationMatrix()
    body_extra = 1.0 - ROBOT.body_mass  # the body made heavier by m_body, at its own centre of mass
    c_body = q[:3] + R @ np.array(ROBOT.body_com)
    c_pay = q[:3] + R @ at
    mass = legs_and_body + body_extra + payload
    com = (legs_and_body * com + body_extra * c_body + payload * c_pay) / mass
    forces = np.array([[values[f"leg{i}_f_{c}"] for c in "xyz"] for i in range(1, 7)])
    feet_at = np.array([[values[f"leg{i}_foot_{c}"] for c in "xyz"] for i in range(1, 7)])
    assert forces[:, 2].sum() == pytest.approx(mass * tables.GRAVITY, rel=1e-9)
    centre_of_pressure = (forces[:, 2, None] * feet_at[:, :2]).sum(axis=0) / forces[:, 2].sum()
    np.testing.assert_allclose(centre_of_pressure, com[:2], atol=1e-9)
    assert np.ptp(forces[:, 2]) > 0.5  # the feet nearer the payload carry more (N)


def test_standing_with_friction_settles_to_the_same_weight(robot_fmu):
    values = settle(robot_fmu, 1.5)
    weight = values["m_total"] * tables.GRAVITY
    fz = sum(values[f"leg{i}_f_z"] for i in range(1, 7))
    assert fz == pytest.approx(weight, rel=1e-3)


def random_state(rng, me, model, iq):
    """A random state of the robot (body pose and twist, joint angles and speeds, servo integrators)."""
    x = me.state()
    index = {name: k for k, name in enumerate(me.states)}
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    for name, value in zip(("qw_b", "qx_b", "qy_b", "qz_b"), quat):
        x[index[name]] = value
    for name in ("vx_b", "vy_b", "vz_b", "wx_b", "wy_b", "wz_b"):
        x[index[name]] = rng.uniform(-1, 1)
    for i in range(1, 7):
        rl = ROBOT.legs[i - 1]
        for j, n in enumerate(JOINT_NAMES):
            x[index[f"l{i}_{n}.phi"]] = rng.uniform(rl.leg.lower[j], rl.leg.upper[j])
            x[index[f"l{i}_{n}.w"]] = rng.uniform(-3, 3)
            x[index[f"l{i}_{n}_servo.tau_i"]] = rng.uniform(-0.5, 0.5)
    return x, index


def test_equations_of_motion_are_pinocchios_at_random_states(robot_fmu, pinocchio_robot):
    """M(q) a + h(q, v) = tau - b qd + J_v^T f at random states, inputs and contacts (Model Exchange)."""
    model, iq, iv, feet = pinocchio_robot
    data = model.createData()
    me = ModelExchange(robot_fmu, {"z_ground": -0.02, "slope_x": 0.1, "slope_y": -0.2})
    rng = np.random.default_rng(19)
    try:
        touching = 0
        for _ in range(20):
            x, index = random_state(rng, me, model, iq)
            x[index["z_b"]] = rng.uniform(0.0, 0.1)  # some feet below the ground plane, some above
            u = rng.uniform(-2, 2, size=18)
            dx = me.derivatives(x, u)
            values = me.get(STATE_NAMES + Q_NAMES + QD_NAMES + TAU_NAMES + F_NAMES)
            touching += sum(values[f"leg{i}_f_z"] != 0 for i in range(1, 7))
            q, v = pin_state(values, model, iq, iv)
            R = pin.Quaternion(q[3:7]).toRotationMatrix()
            a = np.zeros(model.nv)
            # Pinocchio's free-flyer acceleration is the rate of the body-axes twist.
            a[:3] = R.T @ dx[[index[n] for n in ("vx_b", "vy_b", "vz_b")]] - np.cross(v[3:6], v[:3])
            a[3:6] = R.T @ dx[[index[n] for n in ("wx_b", "wy_b", "wz_b")]]
            a[iv] = dx[[index[f"l{i}_{n}.w"] for i in range(1, 7) for n in JOINT_NAMES]]
            forces = np.array([[values[f"leg{i}_f_{c}"] for c in "xyz"] for i in range(1, 7)])
            lhs = pin.rnea(model, data, q, v, a) - contact_generalised_force(model, data, q, feet, forces)
            lhs[iv] += ARMATURE * a[iv]
            rhs = np.zeros(model.nv)
            rhs[iv] = np.array([values[n] for n in TAU_NAMES]) - FRICTION * v[iv]
            scale = np.abs(pin.rnea(model, data, q, v, a)).max()
            assert np.abs(lhs - rhs).max() < 1e-9 * scale
        assert touching >= 10  # the contact forces took part
    finally:
        me.close()


def test_contact_law_at_random_states(robot_fmu, pinocchio_robot):
    """Each foot's force, and the rate of its friction spring's stretch, are the stated law of its height, velocity
    and stretch over the inclined plane (Pinocchio kinematics), inside and outside the friction cone."""
    model, iq, iv, feet = pinocchio_robot
    data = model.createData()
    k, d, mu, v_eps, tau, z_g, sx, sy = 4000.0, 30.0, 0.6, 2e-3, 3e-3, -0.02, 0.1, -0.2
    me = ModelExchange(robot_fmu, {"k_contact": k, "d_contact": d, "mu": mu, "v_eps": v_eps, "tau_slip": tau,
                                   "z_ground": z_g, "slope_x": sx, "slope_y": sy})
    normal = pin.utils.rotate("y", sy) @ pin.utils.rotate("x", sx) @ np.array([0.0, 0.0, 1.0])
    rng = np.random.default_rng(7)
    try:
        pressed, stuck, sliding = 0, 0, 0
        for _ in range(20):
            x, index = random_state(rng, me, model, iq)
            x[index["z_b"]] = rng.uniform(0.0, 0.1)
            stretch = {}
            for i in range(1, 7):
                # Small (inside the cone) and large (outside) stretches alike, any direction.
                stretch[i] = rng.normal(size=3) * 10.0 ** rng.uniform(-6, -0.5)
                for c in range(3):
                    x[index[f"l{i}_dlt_{'xyz'[c]}"]] = stretch[i][c]
            xdot = me.derivatives(x, np.zeros(18))
            values = me.get(STATE_NAMES + Q_NAMES + QD_NAMES + F_NAMES + db.names("leg{i}_contact"))
            q, v = pin_state(values, model, iq, iv)
            pin.forwardKinematics(model, data, q, v)
            pin.updateFramePlacements(model, data)
            for i, fid in enumerate(feet, 1):
                p = data.oMf[fid].translation
                vel = pin.getFrameVelocity(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
                s, vn = normal @ (p - [0, 0, z_g]), normal @ vel
                fn = max(0.0, -k * s - d * vn) if s < 0 else 0.0
                vt = vel - vn * normal
                dlt = stretch[i]
                held = dlt * min(1.0, mu * fn / (k * np.linalg.norm(dlt)))
                spring = -k * held - d * vt
                ft = spring * min(1.0, mu * fn / np.linalg.norm(spring)) if fn > 0 else np.zeros(3)
                f = fn * normal + ft
                ours = np.array([values[f"leg{i}_f_{c}"] for c in "xyz"])
                np.testing.assert_allclose(ours, f, atol=1e-9 * max(1.0, np.abs(f).max()))
                assert values[f"leg{i}_contact"] == (1.0 if fn > 0 else 0.0)
                creep = k / max(mu * fn / v_eps, k * tau)
                rate = (vt if fn > 0 else 0.0) - (dlt - held) / tau - creep * held
                ours_rate = np.array([xdot[index[f"l{i}_dlt_{c}"]] for c in "xyz"])
                np.testing.assert_allclose(ours_rate, rate, atol=1e-9 * max(1.0, np.abs(rate).max()))
                pressed += fn > 0
                stuck += fn > 0 and np.linalg.norm(spring) < mu * fn
                sliding += fn > 0 and np.linalg.norm(spring) > mu * fn
        assert pressed >= 10 and stuck >= 3 and sliding >= 3  # every branch of the law took part
    finally:
        me.close()


def test_momentum_is_conserved_without_gravity_and_contact(robot_fmu, pinocchio_robot):
    """No gravity, no ground, servos driving the legs: the robot's linear and angular momentum stay (1 s)."""
    from scipy.integrate import solve_ivp

    model, iq, iv, feet = pinocchio_robot
    data = model.createData()
    me = ModelExchange(robot_fmu, {"g": 0.0, "z_ground": -10.0, "vx_b": 0.1, "wz_b": 0.5, "wx_b": -0.3,
                                   "l1_knee.w": 1.0, "l4_hip.w": -2.0, "l5_ankle.w": 1.5})
    phases = np.linspace(0, 2 * np.pi, 18, endpoint=False)

    def commands(t):
        return 2.0 * np.sin(2 * np.pi * 1.5 * t + phases)  # every joint moving, rad/s

    def momentum(x):
        me.derivatives(x, np.zeros(18))
        q, v = pin_state(me.get(STATE_NAMES + Q_NAMES + QD_NAMES), model, iq, iv)
        h = pin.computeCentroidalMomentum(model, data, q, v)
        return h.linear.copy(), h.angular.copy()

    try:
        x0 = me.state()
        sol = solve_ivp(lambda t, x: me.derivatives(x, commands(t)), (0.0, 1.0), x0, method="DOP853",
                        rtol=1e-12, atol=1e-12, t_eval=np.linspace(0, 1, 11))
        assert sol.success
        lin0, ang0 = momentum(sol.y[:, 0])
        index = {name: k for k, name in enumerate(me.states)}
        moved = np.abs(sol.y[[index[f"l{i}_{n}.phi"] for i in range(1, 7) for n in JOINT_NAMES], -1]
                       - sol.y[[index[f"l{i}_{n}.phi"] for i in range(1, 7) for n in JOINT_NAMES], 0])
        assert moved.max() > 0.2  # the legs did move (rad)
        for k in range(1, sol.y.shape[1]):
            lin, ang = momentum(sol.y[:, k])
            assert np.linalg.norm(lin - lin0) <= 1e-9 * np.linalg.norm(lin0)
            assert np.linalg.norm(ang - ang0) <= 1e-9 * np.linalg.norm(ang0)
    finally:
        me.close()


# -- walk --body dynamic: the command line ----------------------------------------------------------------------

@pytest.mark.parametrize("args, message", [
    (["--mu", "-0.1"], "--mu must be >= 0"),
    (["--contact-stiffness", "-5"], "--contact-stiffness must be a positive number of N/m"),
    (["--slope", "50", "0"], "a slope of 50 deg is beyond 45 deg"),
    (["--payload-kg", "0.5", "--payload-at", "400", "0", "0"], "--payload-at: the payload at 400 0 0 mm is outside"),
    (["--body", "wobbly"], "--body: invalid choice"),
    (["--posture", "maybe"], "--posture: invalid choice"),
])
def test_bad_dynamic_walk_input_gets_one_line_and_writes_nothing(tmp_path, args, message):
    from conftest import run_cli

    out = tmp_path / "walk"
    r = run_cli("walk", "--body", "dynamic", *args, "--out", out)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and message in r.stderr, r.stderr
    assert not out.exists()


def test_dynamic_options_need_the_dynamic_body(tmp_path):
    from conftest import run_cli

    r = run_cli("walk", "--mu", "0.5", "--out", tmp_path / "walk")
    assert r.returncode == 2 and "--mu needs --body dynamic" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_dynamic_spec_fields_reach_the_run():
    from cosim.jobs import specs

    spec = specs.from_user(specs.WalkSpec, {"body": "dynamic", "mu": 0.5, "slope": [5.0, -10.0],
                                            "contact_stiffness": 8000.0, "payload_kg": 0.3,
                                            "payload_at": [20.0, -10.0, 30.0], "posture": "off"})
    assert spec.slope == pytest.approx((np.radians(5.0), np.radians(-10.0)))
    assert spec.payload_at == pytest.approx((0.02, -0.01, 0.03))
    argv = specs.command_line(specs.WalkSpec, specs.to_user(spec))
    assert argv[argv.index("--slope") + 1:argv.index("--slope") + 3] == [repr(5.0), repr(-10.0)]


@pytest.mark.slow
def test_dynamic_tripod_walk_follows_its_plan(robot_fmu, tmp_path):
    """A short tripod walk on the real FMU: the body advances as planned, sags by the contact, stays level."""
    from cosim.hexapod import dynamic_walk, gait

    res = dynamic_walk.walk_dynamic(ROBOT, gait.GAITS["tripod"], gait.WalkCommand(cycles=2), robot_fmu)
    d = res.summary()["dynamic"]
    assert d["advance_vs_plan_percent"] == pytest.approx(100.0, abs=3.0)
    # The contact's static compression under a tripod (a third of the weight per foot), as a bound on the sag.
    weight = res.meta["mass"]["total_kg"] * tables.GRAVITY
    assert 0 < d["max_sag_m"] < 2 * weight / 3 / tables.CONTACT.stiffness
    # The posture loop's integral takes the steady sag away (without it the mean sag is the compression).
    assert abs(d["mean_sag_m"]) < 0.1 * weight / 3 / tables.CONTACT.stiffness
    assert d["max_roll_rad"] < np.radians(0.5) and d["max_pitch_rad"] < np.radians(0.5)
    assert d["time_below_three_feet_s"] == 0.0
    # The contact forces carry the weight on average over the steady cycles (the body neither rises nor sinks).
    rows = res.steady_rows()
    assert res.forces[:, rows, 2].sum(axis=0).mean() == pytest.approx(weight, rel=2e-3)
    names = res.columns
    assert {"body_actual_z", "leg1_contact_flag", "leg1_f_n", "posture_z"} <= set(names)
    assert res.table().shape == (len(res.time), len(names))


@pytest.mark.slow
@pytest.mark.parametrize("mu, holds", [(0.3, False), (0.5, True)])
def test_up_a_slope_steeper_than_the_friction_cone_the_robot_slides_back(robot_fmu, mu, holds):
    """20 deg up: tan 20 deg = 0.364. With mu 0.5 the feet hold and the robot climbs about as planned; with mu 0.3
    gravity along the slope beats friction on every foot and the robot slides back down, its advance along the
    plan's way negative, its stance feet far off their footholds."""
    from cosim.hexapod import dynamic_walk, gait, ground

    ground = ground.Ground(mu=mu, slope=(0.0, -np.radians(20.0)))
    res = dynamic_walk.walk_dynamic(ROBOT, gait.GAITS["tripod"], gait.WalkCommand(cycles=2), robot_fmu,
                                    ground=ground)
    d = res.summary()["dynamic"]
    if holds:
        assert d["advance_vs_plan_percent"] == pytest.approx(100.0, abs=10.0)
        assert d["max_stance_slip_m"] < 5e-3
    else:
        # Sliding from rest at g (sin a - mu cos a) over the steady cycles at least (a cycle is 2.67 s).
        a = tables.GRAVITY * (np.sin(np.radians(20.0)) - mu * np.cos(np.radians(20.0)))
        assert d["advance_per_cycle_m"] < -0.5 * a * (res.meta["cycle_time_s"]) ** 2 / 2
        assert d["max_stance_slip_m"] > 1.0


@pytest.mark.slow
def test_on_stiff_grippy_ground_the_dynamic_walk_approaches_the_quasi_static_one(robot_fmu, dyn_fmu):
    """Ten times the contact stiffness, mu 1.5: the body follows the plan within 1 mm and 0.1 deg, and away
    from the load swaps the servo torques are the quasi-static walk's (the kinematic walk with the dynamic leg
    FMU, vertical-only foot forces) but for the small horizontal forces the stuck stance feet share."""
    from cosim.hexapod import dynamic_walk, gait, ground, walk

    tripod, command = gait.GAITS["tripod"], gait.WalkCommand(cycles=2)
    ground = ground.Ground(mu=1.5, stiffness=10 * tables.CONTACT.stiffness)
    dyn = dynamic_walk.walk_dynamic(ROBOT, tripod, command, robot_fmu, ground=ground)
    qs = walk.walk(ROBOT, tripod, command, dyn_fmu, engine="compiled")
    assert np.array_equal(dyn.time, qs.time)
    assert np.linalg.norm(dyn.body_actual[:, :3] - dyn.body[:, :3], axis=1).max() < 1e-3
    assert np.abs(dyn.body_actual[:, 3:] - dyn.body[:, 3:]).max() < np.radians(0.1)
    # Away from the swaps: 0.1 s either side of any foot landing or lifting in either walk.
    swaps = np.flatnonzero(np.any(np.diff(dyn.contact.astype(int), axis=0) != 0, axis=1)
                           | np.any(np.diff(qs.stance.astype(int), axis=0) != 0, axis=1))
    away = np.ones(len(dyn.time), bool)
    for k in swaps:
        away[max(0, k - 100):k + 100] = False
    assert 0.3 < away.mean() < 0.9
    tau_d = np.stack([dyn.outputs[i][f"tau_{j}"] for i in range(6) for j in (1, 2, 3)], axis=1)[away]
    tau_q = np.stack([qs.outputs[i][f"tau_{j}"] for i in range(6) for j in (1, 2, 3)], axis=1)[away]
    stall = tables.SERVO[0].values[0]
    assert np.abs(tau_d - tau_q).max() < 0.1 * stall
    assert np.abs(tau_d - tau_q).mean() < 0.1 * np.abs(tau_q).mean()


def test_a_dynamic_payload_walks_at_least_three_cycles(tmp_path):
    from conftest import run_cli
    from cosim.jobs import specs

    r = run_cli("payload", "--body", "dynamic", "--cycles", "2", "--out", tmp_path / "p")
    assert r.returncode == 2 and "at least 3" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert specs.PayloadSpec(body="dynamic").walk_command().cycles == 3.0
    assert specs.PayloadSpec().walk_command().cycles == specs.PayloadSpec.DEFAULT_CYCLES


def test_longest_run_counts_samples():
    from cosim.hexapod.dynamic_results import longest_run

    assert longest_run([]) == 0 and longest_run([False, False]) == 0
    assert longest_run([True, False, True, True, True, False, True, True]) == 3
    assert longest_run([True] * 5) == 5


def test_posture_gains_put_the_crossover_where_asked():
    """|C(j w_c) P(j w_c)| = 1 for the PI C = kp + ki / s and the leg's lag P = K / (s + K), recomputed here."""
    from cosim.hexapod.posture import design_posture_gains

    for f_c in (0.5, 1.0, 2.0):
        g = design_posture_gains(25.0, 1e-3, f_c)
        s = 2j * np.pi * f_c
        assert abs((g.kp + g.ki / s) * 25.0 / (s + 25.0)) == pytest.approx(1.0, rel=1e-12)
        assert g.ki / g.kp == pytest.approx(2 * np.pi * f_c / 4)  # the PI's zero a quarter of the crossover below
        assert g.achieved_crossover_hz == pytest.approx(f_c, rel=0.02)  # the sampled loop (hold, delay) barely moves it
        assert g.achieved_phase_margin_deg >= 60.0


def test_posture_gains_from_the_disk_cache_are_the_designs(tmp_path, monkeypatch):
    """A fresh process reads the design from posture_gains.json; the entry is python-control's design, a
    corrupt file is designed again and rewritten whole, and another step is another entry."""
    from cosim.hexapod import posture

    monkeypatch.setenv("COSIM_NATIVE_CACHE", str(tmp_path))
    posture.design_posture_gains.cache_clear()
    first = posture.design_posture_gains(25.0, 1e-3)
    assert first == posture._design(25.0, 1e-3, 1.0, 60.0)
    path = tmp_path / "posture_gains.json"
    assert len(json.loads(path.read_text())) == 1
    posture.design_posture_gains.cache_clear()
    monkeypatch.setattr(posture, "_design", lambda *a: pytest.fail("designed again, not read from the cache"))
    assert posture.design_posture_gains(25.0, 1e-3) == first
    monkeypatch.undo()
    monkeypatch.setenv("COSIM_NATIVE_CACHE", str(tmp_path))
    path.write_text("{not json")
    posture.design_posture_gains.cache_clear()
    assert posture.design_posture_gains(25.0, 1e-3) == first
    posture.design_posture_gains(25.0, 2e-3)
    assert len(json.loads(path.read_text())) == 2
    assert not list(tmp_path.glob("*.partial"))
    posture.design_posture_gains.cache_clear()


def test_the_posture_loop_shifts_the_feet_against_the_error():
    """Body low: every foot target goes down (the feet push it up); rolled right: the left feet go down."""
    from cosim.hexapod.posture import PostureGains, PostureLoop

    loop = PostureLoop(PostureGains(1.0, 0.0, 1.0, 60.0, 1.0, 60.0, 10.0), 1e-3)
    feet = np.array([[0.1, 0.1, -0.1], [0.1, -0.1, -0.1], [-0.1, 0.1, -0.1]])
    loop.update((0.10, 0.0, 0.0), (0.099, 0.0, 0.0))
    np.testing.assert_allclose(loop.foot_shift(feet), -0.001)
    loop.update((0.10, 0.01, 0.0), (0.10, 0.0, 0.0))  # roll wanted more positive: lower the +y side's feet
    shift = loop.foot_shift(feet)
    assert shift[0] < 0 < shift[1]
    loop.update((0.10, 0.0, 0.01), (0.10, 0.0, 0.0))  # pitch wanted more positive (nose down): raise the front feet
    shift = loop.foot_shift(feet)
    assert shift[0] > 0 > shift[2]


# -- the integrator and the loop's speed-ups -----------------------------------------------------------------------

def test_the_shipped_integrator_matches_a_tight_reference_standing(robot_fmu):
    """Co-Simulation as shipped against the FMU's own equations integrated by scipy (DOP853, rtol 1e-10).

    Standing on friction from the start pose (the contact compresses, the servos take the load: the fastest
    part of standing). Required: the feet's forces within 1 % of a foot's share of the weight, the torques
    within 1 % of the largest, the body within 10 um.
    """
    from scipy.integrate import solve_ivp

    names = F_NAMES + TAU_NAMES + list(db.BODY_POSITION + db.BODY_ANGLES)
    n = 300  # 1 ms steps: the drop onto the contact and the load taken up, the stiffest part of standing
    me = ModelExchange(robot_fmu)
    try:
        sol = solve_ivp(lambda t, x: me.derivatives(x, np.zeros(18)), (0.0, n * 1e-3), me.state(), method="DOP853",
                        rtol=1e-10, atol=1e-12, t_eval=np.arange(1, n + 1) * 1e-3)
        assert sol.success
        ref = []
        for x in sol.y.T:
            me.derivatives(x, np.zeros(18))
            ref.append(list(me.get(names).values()))
    finally:
        me.close()
    ref = np.array(ref)
    with CoSimulationFMU(robot_fmu, instance_name="stand") as fmu:
        step, read, t, got = fmu.stepper(), fmu.reader(names), 0.0, []
        for _ in range(n):
            step(t, 1e-3)
            t += 1e-3
            got.append(read())
    got = np.array(got)
    forces, torques, pose = slice(0, 18), slice(18, 36), slice(36, 39)
    share = ref[-1, forces].reshape(6, 3)[:, 2].sum() / 6  # N, a foot's share of the weight at the end
    assert np.abs(got[:, forces] - ref[:, forces]).max() < 0.01 * share
    assert np.abs(got[:, torques] - ref[:, torques]).max() < 0.01 * np.abs(ref[:, torques]).max()
    assert np.abs(got[:, pose] - ref[:, pose]).max() < 1e-5  # m


def test_every_fmu_names_an_integrator_build_fmu_accepts():
    import subprocess
    import sys

    from conftest import ROOT

    sys.path.insert(0, str(ROOT / "fmus"))
    import build_fmu

    mk = (ROOT / "fmus" / "fmus.mk").read_text()
    for f in tables.FMUS:
        build_fmu.integrator_cflags(f.integrator)  # exits on a bad one
        assert f"INTEGRATOR.{f.path} := {f.integrator}\n" in mk
    assert build_fmu.integrator_cflags("rk45") == ""
    flags = build_fmu.integrator_cflags("rk4:0.00025").split()
    assert flags == ["-DRUMOCA_FMI3_COSIM_FIXED_RK4", "-DRUMOCA_FMI3_COSIM_RK4_MAX_STEP=0.00025"]
    for bad in ("rk4:0", "rk4:-1", "rk4:x", "euler", "rk4:inf"):
        proc = subprocess.run([sys.executable, str(ROOT / "fmus" / "build_fmu.py"), "--model", "HexapodLeg.Leg",
                               "--out", "unused.fmu", "--integrator", bad], capture_output=True, text=True)
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "--integrator" in proc.stderr


def test_the_loops_leg_kinematics_are_the_dh_chains():
    from cosim.leg import kinematics
    from cosim.leg.description import STUDY_LEG
    from cosim.leg.kinematics import feet_in_leg_frames, leg_frame_origins

    rng = np.random.default_rng(7)
    Q = rng.uniform(-2.5, 2.5, (40, 3))
    lengths = rng.uniform(0.03, 0.2, (40, 3))
    expected = np.array([kinematics.frame_origins(q, STUDY_LEG.replace(lengths=tuple(L)))
                         for q, L in zip(Q, lengths)])  # the 4x4 DH products
    np.testing.assert_allclose(leg_frame_origins(Q, lengths), expected, atol=1e-15)
    np.testing.assert_allclose(feet_in_leg_frames(Q, lengths), expected[:, 3], atol=1e-15)


class IntegratingPlant:
    """A stand-in robot: the joints integrate their commands, the body stands still at its start pose."""

    def __init__(self, start):
        from cosim.hexapod.robot_plant import READ

        self.col = {n: k for k, n in enumerate(READ)}
        self.y = np.zeros(len(READ))
        for n, c in zip(db.BODY_POSITION, "xyz"):
            self.y[self.col[n]] = start[f"{c}_b"]
        for n, (i, j) in zip(Q_NAMES, [(i, j) for i in range(1, 7) for j in JOINT_NAMES]):
            self.y[self.col[n]] = start[f"l{i}_{j}.phi"]
        self.iq = [self.col[n] for n in Q_NAMES]
        self.u = np.zeros(18)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def read(self):
        return self.y.copy()

    def write(self, commands):
        self.u = np.asarray(commands, dtype=float)

    def step(self, t, h):
        self.y[self.iq] += h * self.u

    def stall_torques(self):
        return [1.0, 1.0, 1.0]

    def total_mass(self):
        return 2.0


def test_the_compiled_law_gives_the_python_laws_commands(robot_fmu):
    """engine="compiled" (the C law, cosim/engine/native) and "python" command the same, bit for bit."""
    from cosim.hexapod import dynamic_walk, gait

    runs = {engine: dynamic_walk.walk_dynamic(ROBOT, gait.GAITS["tripod"], gait.WalkCommand(cycles=1), robot_fmu,
                                              settle=0.05, plant=IntegratingPlant, engine=engine)
            for engine in ("compiled", "python")}
    a, b = runs["compiled"], runs["python"]
    assert (a.meta["engine"], b.meta["engine"]) == ("compiled", "python")
    assert np.ptp(a.q, axis=1).max() > 0.1  # the legs walked (rad)
    assert np.array_equal(a.qdot_cmd, b.qdot_cmd)
    assert a.meta["controller_reports"] == b.meta["controller_reports"]
    for oa, ob in zip(a.outputs, b.outputs):
        for k in (k for k in ob if k.startswith("ctrl_")):
            np.testing.assert_allclose(oa[k], ob[k], rtol=0, atol=1e-15)  # C's hypot may round differently


def _reports_close(a, b):
    """The controllers' reports of two walks equal but for the last digit of C's hypot (sigma_min)."""
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        if ra is None or rb is None:  # a law without a report (the open one)
            assert ra is rb is None
            continue
        assert ra.keys() == rb.keys()
        for key, value in ra.items():
            assert value == (pytest.approx(rb[key], rel=1e-14, abs=0) if isinstance(value, float) else rb[key]), key


@pytest.mark.parametrize("setting", [
    {},
    {"payload_kg": 0.6, "payload_at": (0.03, -0.02, 0.04), "slope": (np.radians(4.0), np.radians(-6.0))},
    {"controller": "open"},
], ids=["tripod", "payload-slope", "open-law"])
def test_the_compiled_loop_walks_as_the_python_loop(robot_fmu, setting):
    """The whole loop in C (cosim/engine/native/robot_loop.c) against walk_dynamic's Python loop on the real FMU.

    The Python loop is numpy and the Python laws (cosim.control); the C loop its own arithmetic: the FMU's
    outputs, the commands, the shifted targets and the posture corrections agree bit for bit, with the closed
    law and with the open one (the loop takes any law of cosim.tables.LAWS, its state carried per leg).
    """
    from cosim.hexapod import dynamic_walk, gait, ground

    class Bar:
        """A progress display: the steps done, as the loops report them."""

        def __init__(self, total):
            self.total, self.done = total, []

        def update(self, k):
            self.done.append(k)

        def close(self):
            bars.append(self)

    setting, bars = dict(setting), []
    ground = ground.Ground(slope=setting.pop("slope", (0.0, 0.0)))
    runs = {engine: dynamic_walk.walk_dynamic(ROBOT, gait.GAITS["tripod"], gait.WalkCommand(cycles=1), robot_fmu,
                                              settle=0.05, engine=engine, ground=ground, progress=Bar, **setting)
            for engine in ("compiled", "python")}
    a, b = runs["compiled"], runs["python"]
    assert len(bars) == 2
    for bar in bars:  # both count the FMU's steps up to their number: 50 standing, then one per plan point but the last
        assert bar.total == 50 + len(a.time) - 1 and bar.done[-1] == bar.total and bar.done == sorted(bar.done)
    assert (a.meta["engine"], b.meta["engine"]) == ("compiled", "python")
    assert np.ptp(a.body_actual[:, 0]) > 0.5 * np.ptp(a.body[:, 0]) > 0  # it walked, as planned
    assert np.abs(a.posture).max() > 0  # the posture loop worked
    exact = [k for k, name in enumerate(b.columns) if "ctrl_" not in name]
    assert a.columns == b.columns and len(exact) > 150
    # Every output, command, target, force and correction; the laws' own diagnostics below.
    np.testing.assert_array_equal(a.table()[:, exact], b.table()[:, exact])
    _reports_close(a.meta["controller_reports"], b.meta["controller_reports"])
    for oa, ob in zip(a.outputs, b.outputs):
        for k in (k for k in ob if k.startswith("ctrl_")):
            np.testing.assert_allclose(oa[k], ob[k], rtol=0, atol=1e-15)  # C's hypot may round differently


def test_both_loops_stop_on_a_failing_step_with_the_same_line(robot_fmu):
    """A negative body mass: the FMU's step fails while standing; both loops say so in one line, at its time."""
    from cosim.errors import FMICallError
    from cosim.hexapod import dynamic_walk, gait

    lines = []
    for engine in ("compiled", "python"):
        with pytest.raises(FMICallError) as err:
            dynamic_walk.walk_dynamic(ROBOT, gait.GAITS["tripod"], gait.WalkCommand(cycles=1), robot_fmu,
                                      settle=0.05, engine=engine, start_values={"m_body": -1.0})
        lines.append(str(err.value))
    assert lines[0] == lines[1] and "\n" not in lines[0]
    assert "fmi3DoStep" in lines[0] and "'robot'" in lines[0]


class NaNPlant(IntegratingPlant):
    """The integrating stand-in whose body height turns NaN after ten steps."""

    steps = 0

    def step(self, t, h):
        super().step(t, h)
        self.steps += 1
        if self.steps == 10:
            self.y[self.col["body_z"]] = np.nan


def test_a_non_finite_output_stops_the_python_loop_in_one_line(robot_fmu):
    from cosim.errors import FMUError
    from cosim.hexapod import dynamic_walk, gait

    with pytest.raises(FMUError) as err:
        dynamic_walk.walk_dynamic(ROBOT, gait.GAITS["tripod"], gait.WalkCommand(cycles=1), robot_fmu, settle=0.05,
                                  plant=NaNPlant, engine="python")
    assert "body_z = nan" in str(err.value) and "t = 0.01 s" in str(err.value) and "\n" not in str(err.value)
