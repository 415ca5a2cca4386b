"""The dynamic leg FMU (HexapodLeg.LegDynamic) against an independent rigid-body library.

Pinocchio (PyPI ``pin``) is the reference: its model is built from the
parameters read from the FMU itself (modelDescription start values, or the
values read back from a running instance), never retyped. The checks:

* joint accelerations, the FMU's state derivatives through its Model
  Exchange interface, equal Pinocchio's forward dynamics (ABA) under the
  FMU's own reported actuator torques less the modelled friction, at random
  states and commands, for the default and for randomised parameters;
* the servo law (speed loop, torque limit, anti-windup, saturation flag)
  equals its formula at the same points;
* the gravity torque outputs equal Pinocchio's generalised gravity, and a leg
  whose servos hold exactly those torques stays at rest;
* a 2 s Co-Simulation run under a fixed command profile (partly saturating)
  equals scipy's integration of Pinocchio's dynamics with the same servo law;
* every parameter and start value a user may set changes the run.
"""

import ctypes
import shutil

import fmpy
import numpy as np
import pinocchio as pin
import pytest
from fmpy import read_model_description
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from cosim import kinematics as kin
from cosim import master, trajectory
from conftest import DYN_FMU, LEG_FMU  # test_draw and test_report_dynamics import DYN_FMU from here

JOINTS = (1, 2, 3)
ANGLES = ["hip.phi", "knee.phi", "ankle.phi"]
SPEEDS = ["hip.w", "knee.w", "ankle.w"]
INTEGRATORS = ["hip_servo.tau_i", "knee_servo.tau_i", "ankle_servo.tau_i"]
COMMANDS = ["qdot_cmd_1", "qdot_cmd_2", "qdot_cmd_3"]
TORQUES = ["tau_1", "tau_2", "tau_3"]
SAT = ["sat_1", "sat_2", "sat_3"]
GRAVITY = ["tau_grav_1", "tau_grav_2", "tau_grav_3"]
LEG_OUTPUTS = ["q_1", "q_2", "q_3", "foot_x", "foot_y", "foot_z",
               "knee_x", "knee_y", "knee_z", "ankle_x", "ankle_y", "ankle_z"]
#: Parameters with no effect on the motion: link 1 only turns about the fixed,
#: vertical hip axis, so its inertia about other axes and its centre of mass
#: height along that axis load the hip bearing, not the joints; the twist of
#: link 3 only turns the foot frame about its own x axis (the foot is a point).
#: link1.alpha and link2.alpha do move the leg and are tested like the rest.
INERT = {"I_1_xx", "I_1_yy", "I_1_xy", "I_1_xz", "I_1_yz", "rc_1_z", "link3.alpha"}


@pytest.fixture(scope="module")
def md(dyn_fmu):
    return read_model_description(dyn_fmu)


def parameter_names(md):
    return [v.name for v in md.modelVariables if v.causality == "parameter"]


def default_parameters(md):
    """Every parameter's start value, from the modelDescription (SI units)."""
    return {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}


def reference_model(P):
    """Pinocchio model of the leg from a parameter dict named as in the FMU.

    Joint i turns about z of its DH frame i-1 (JointModelRZ); body i is fixed
    in the frame after that rotation (the link's joint frame, where the FMU
    gives its centre of mass and inertia); the next joint sits at
    Trans_x(a_i) Rot_x(alpha_i). Rotor inertias J_rotor N^2 are Pinocchio's
    armature; gravity is -g along z of the base (universe) frame.
    """
    model = pin.Model()
    dh = [(P["L1"], P["link1.alpha"]), (P["L2"], P["link2.alpha"]), (P["L3"], P["link3.alpha"])]
    parent, placement = 0, pin.SE3.Identity()
    for j in JOINTS:
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{j}")
        inertia = np.array([[P[f"I_{j}_xx"], P[f"I_{j}_xy"], P[f"I_{j}_xz"]],
                            [P[f"I_{j}_xy"], P[f"I_{j}_yy"], P[f"I_{j}_yz"]],
                            [P[f"I_{j}_xz"], P[f"I_{j}_yz"], P[f"I_{j}_zz"]]])
        com = np.array([P[f"rc_{j}_x"], P[f"rc_{j}_y"], P[f"rc_{j}_z"]])
        model.appendBodyToJoint(jid, pin.Inertia(P[f"m_{j}"], com, inertia), pin.SE3.Identity())
        a, alpha = dh[j - 1]
        ca, sa = np.cos(alpha), np.sin(alpha)
        placement = pin.SE3(np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]]), np.array([a, 0.0, 0.0]))
        parent = jid
    model.gravity = pin.Motion(np.array([0.0, 0.0, -P["g"]]), np.zeros(3))
    model.armature = np.array([P[f"J_rotor_{j}"] * P[f"N_{j}"] ** 2 for j in JOINTS])
    return model


def servo(P, key):
    return np.array([P[f"{key}_{j}"] for j in JOINTS])


def servo_law(P, cmd, qd, tau_i):
    """Torque demand, limited torque and integrator rate of the three servos (the model's law)."""
    err = cmd - qd
    demand = servo(P, "Kp") * err + tau_i
    stall = servo(P, "tau_stall")
    tau = np.clip(demand, -stall, stall)
    return demand, tau, servo(P, "Ki") * err + (tau - demand) / servo(P, "Taw")


class ModelExchange:
    """The FMU through its Model Exchange interface: set states and inputs, read derivatives and outputs."""

    def __init__(self, path, md, parameters=None):
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.states = [d.variable.derivative.name for d in md.derivatives]
        self.nx = len(self.states)
        self.unzipdir = fmpy.extract(path)
        self.fmu = FMU3Model(guid=md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
        self.fmu.instantiate()
        if parameters:
            self.set(parameters)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.fmu.enterContinuousTimeMode()
        self._x = (ctypes.c_double * self.nx)()
        self._dx = (ctypes.c_double * self.nx)()

    def set(self, values):
        self.fmu.setFloat64([self.vr[n] for n in values], [float(v) for v in values.values()])

    def get(self, names):
        return np.array(self.fmu.getFloat64([self.vr[n] for n in names]))

    def evaluate(self, q, qd, tau_i, cmd):
        """Derivatives of (q, qd, tau_i) and the instance's outputs at one state."""
        self.set(dict(zip(COMMANDS, cmd)))
        state = {**dict(zip(ANGLES, q)), **dict(zip(SPEEDS, qd)), **dict(zip(INTEGRATORS, tau_i))}
        for i, name in enumerate(self.states):
            self._x[i] = state[name]
        self.fmu.setContinuousStates(self._x, self.nx)
        self.fmu.getContinuousStateDerivatives(self._dx, self.nx)
        dx = {name: self._dx[i] for i, name in enumerate(self.states)}
        return {
            "qdot": np.array([dx[n] for n in ANGLES]),
            "qdd": np.array([dx[n] for n in SPEEDS]),
            "dtau_i": np.array([dx[n] for n in INTEGRATORS]),
            "tau": self.get(TORQUES), "sat": self.get(SAT), "tau_grav": self.get(GRAVITY),
        }

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        self.fmu.freeLibrary()
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def random_points(rng, n):
    """n random (q, qd, tau_i, cmd): speeds up to 5 rad/s, speed errors up to 4 rad/s, so some servos saturate."""
    for _ in range(n):
        qd = rng.uniform(-5, 5, 3)
        yield rng.uniform(-np.pi, np.pi, 3), qd, rng.uniform(-0.5, 0.5, 3), qd + rng.uniform(-4, 4, 3)


def random_parameters(P, rng):
    """Every mass property perturbed, centre-of-mass offsets and products of inertia non-zero, other servos
    and other link twists."""
    Q = dict(P)
    for j in JOINTS:
        Q[f"m_{j}"] = P[f"m_{j}"] * rng.uniform(0.5, 2.0)
        for ax in "xyz":
            Q[f"rc_{j}_{ax}"] = P[f"rc_{j}_{ax}"] + rng.uniform(-0.02, 0.02)
        d = rng.uniform(1e-5, 8e-5, 3)
        off = rng.uniform(-0.3, 0.3, 3) * d.min()  # keeps the tensor positive definite
        Q.update({f"I_{j}_xx": d[0], f"I_{j}_yy": d[1], f"I_{j}_zz": d[2],
                  f"I_{j}_xy": off[0], f"I_{j}_xz": off[1], f"I_{j}_yz": off[2]})
        for key, lo, hi in (("tau_stall", 0.3, 2.0), ("Kp", 0.2, 1.0), ("Ki", 10, 60), ("Taw", 0.01, 0.05),
                            ("b", 0.05, 0.3), ("J_rotor", 1e-8, 1e-7), ("N", 100, 300)):
            Q[f"{key}_{j}"] = rng.uniform(lo, hi)
    Q.update(L1=0.06, L2=0.09, L3=0.12, g=9.7)
    Q.update({"link1.alpha": P["link1.alpha"] + 0.25, "link2.alpha": P["link2.alpha"] - 0.2})
    return Q


def test_dynamic_fmu_validates_and_keeps_the_leg_interface(dyn_fmu, md):
    assert validate_fmu(dyn_fmu) == []
    assert md.coSimulation is not None and md.modelExchange is not None
    by_name = {v.name: v for v in md.modelVariables}
    for name in LEG_OUTPUTS + ["qd_1", "qd_2", "qd_3"] + TORQUES + SAT + GRAVITY:
        v = by_name[name]
        assert v.causality == "output" and v.type == "Float64" and not v.dimensions
    for name in COMMANDS:
        assert by_name[name].causality == "input"
    for name in ANGLES + SPEEDS + INTEGRATORS:
        assert by_name[name].initial == "exact"
    # Every interface variable carries a unit and a description.
    for v in md.modelVariables:
        if v.causality in ("input", "output", "parameter"):
            assert v.description, v.name
            assert v.unit or (v.declaredType is not None and v.declaredType.unit), v.name


@pytest.mark.parametrize("randomised", [False, True], ids=["default-parameters", "random-parameters"])
def test_accelerations_equal_pinocchio_forward_dynamics(dyn_fmu, md, randomised):
    rng = np.random.default_rng(11 if randomised else 5)
    P0 = default_parameters(md)
    me = ModelExchange(dyn_fmu, md, random_parameters(P0, rng) if randomised else None)
    try:
        # The reference is built from what the running FMU holds, read back from it.
        P = dict(zip(parameter_names(md), me.get(parameter_names(md))))
        if randomised:
            assert P["m_2"] != P0["m_2"] and P["I_3_xy"] != 0.0 and P["link2.alpha"] != P0["link2.alpha"]
        model = reference_model(P)
        data = model.createData()
        b = servo(P, "b")
        saturated = 0
        for q, qd, tau_i, cmd in random_points(rng, 60):
            out = me.evaluate(q, qd, tau_i, cmd)
            qdd = pin.aba(model, data, q, qd, out["tau"] - b * qd)
            assert np.linalg.norm(out["qdd"] - qdd) <= 1e-9 * np.linalg.norm(qdd)
            np.testing.assert_array_equal(out["qdot"], qd)
            # The servo law, from its formula at the same point.
            demand, tau, dtau_i = servo_law(P, cmd, qd, tau_i)
            np.testing.assert_allclose(out["tau"], tau, rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(out["dtau_i"], dtau_i, rtol=1e-12, atol=1e-12)
            np.testing.assert_array_equal(out["sat"], (np.abs(demand) > servo(P, "tau_stall")).astype(float))
            saturated += int(out["sat"].sum())
        # Both branches of the torque limit were exercised (180 servo evaluations).
        assert 30 <= saturated <= 150
    finally:
        me.close()


def test_gravity_torques_equal_pinocchio_and_hold_the_leg_still(dyn_fmu, md):
    rng = np.random.default_rng(3)
    me = ModelExchange(dyn_fmu, md)
    try:
        P = dict(zip(parameter_names(md), me.get(parameter_names(md))))
        model = reference_model(P)
        data = model.createData()
        largest = 0.0
        for _ in range(50):
            q = rng.uniform(-np.pi, np.pi, 3)
            out = me.evaluate(q, np.zeros(3), np.zeros(3), np.zeros(3))
            g_ref = pin.computeGeneralizedGravity(model, data, q)
            np.testing.assert_allclose(out["tau_grav"], g_ref, rtol=1e-9, atol=1e-12 * np.abs(g_ref).max())
            largest = max(largest, np.abs(g_ref).max())
            # Servos at rest whose integrators hold exactly g(q): no acceleration.
            held = me.evaluate(q, np.zeros(3), g_ref, np.zeros(3))
            np.testing.assert_allclose(held["tau"], g_ref, rtol=1e-12)
            assert np.abs(held["qdd"]).max() < 1e-9
        assert largest > 0.1  # the knee carries about 0.13 N.m with the leg stretched out
    finally:
        me.close()


def command_profile(t):
    """Fixed joint speed commands (rad/s): sines, with a 0.2 s burst beyond the servos' 7.5 rad/s."""
    c = np.array([1.5 * np.sin(2 * np.pi * 0.7 * t), -2.0 * np.cos(2 * np.pi * 0.5 * t),
                  3.0 * np.sin(2 * np.pi * 1.1 * t)])
    if 0.8 <= t < 1.0:
        c += np.array([0.0, 12.0, -12.0])
    return c


def test_two_second_cosimulation_matches_integrated_pinocchio_dynamics(dyn_fmu, md):
    h, n = 0.01, 200
    t = np.arange(n + 1) * h
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = fmpy.extract(dyn_fmu)
    slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="cs")
    try:
        slave.instantiate()
        # The FMU's own RK45 at a tight tolerance (its default, 1e-5, gives about 2e-6 rad here).
        slave.enterInitializationMode(tolerance=1e-8)
        slave.exitInitializationMode()
        names = parameter_names(md)
        P = dict(zip(names, slave.getFloat64([vr[k] for k in names])))
        x0 = np.concatenate([slave.getFloat64([vr[k] for k in ANGLES]), np.zeros(6)])
        Q, S = [slave.getFloat64([vr[k] for k in LEG_OUTPUTS[:3]])], []
        for k in range(n):
            slave.setFloat64([vr[c] for c in COMMANDS], list(command_profile(t[k])))
            slave.doStep(t[k], h)
            Q.append(slave.getFloat64([vr[c] for c in LEG_OUTPUTS[:3]]))
            S.append(slave.getFloat64([vr[c] for c in SAT]))
        slave.terminate()
        slave.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    Q, S = np.array(Q), np.array(S)

    model = reference_model(P)
    data = model.createData()
    b = servo(P, "b")

    def rhs(_, x, cmd):
        q, qd, tau_i = x[0:3], x[3:6], x[6:9]
        _, tau, dtau_i = servo_law(P, cmd, qd, tau_i)
        return np.concatenate([qd, pin.aba(model, data, q, qd, tau - b * qd), dtau_i])

    x, ref = x0, [x0[:3]]
    for k in range(n):  # commands are held over each communication step, as the FMU sees them
        sol = solve_ivp(rhs, (t[k], t[k + 1]), x, args=(command_profile(t[k]),), method="DOP853",
                        rtol=1e-12, atol=1e-12)
        x = sol.y[:, -1]
        ref.append(x[:3])
    ref = np.array(ref)
    assert np.abs(Q - ref).max() < 1e-6
    assert np.ptp(Q, axis=0).min() > 0.5  # every joint moved
    assert S[:, 1].any() and S[:, 2].any() and not S[:, 1].all()  # the burst saturated knee and ankle


def short_run(path, start):
    """0.3 s of Co-Simulation under a partly saturating command; the final states and torques."""
    from cosim.fmu import CoSimulationFMU

    with CoSimulationFMU(path, start_values=start) as fmu:
        write, step = fmu.writer(COMMANDS), fmu.stepper()
        read = fmu.reader(LEG_OUTPUTS + ["qd_1", "qd_2", "qd_3"] + TORQUES + GRAVITY)
        for k in range(30):
            write([6.0 if k < 10 else -1.0, 9.0 if k < 5 else 1.0, -9.0 if k < 5 else 2.0])
            step(k * 0.01, 0.01)
        return read()


@pytest.fixture(scope="module")
def baseline(dyn_fmu):
    return short_run(dyn_fmu, {})


def test_every_parameter_and_start_value_changes_the_run(dyn_fmu, md, baseline):
    P = default_parameters(md)
    names = [n for n in parameter_names(md) if n not in INERT] + ANGLES + SPEEDS + INTEGRATORS
    unchanged = []
    for name in names:
        value = P.get(name, 0.0)
        if name in ANGLES + SPEEDS + INTEGRATORS:
            new = 0.2
        elif name.startswith("I_"):  # products of inertia: small enough to keep the tensor positive definite
            new = value * 1.3 if value != 0.0 else 2e-6
        else:
            new = value * 1.3 if value != 0.0 else 0.01
        y = short_run(dyn_fmu, {name: new})
        # A frozen binding leaves the run bit-identical; any real effect shows far above 1e-9.
        if np.abs(y - baseline).max() < 1e-9:
            unchanged.append(name)
    assert unchanged == []


def test_inert_parameters_are_inert_in_the_reference_too(md):
    """The parameters skipped above change nothing in Pinocchio either (so skipping them hides nothing)."""
    P = default_parameters(md)
    rng = np.random.default_rng(2)
    q, qd, tau = rng.uniform(-2, 2, 3), rng.uniform(-3, 3, 3), rng.uniform(-0.5, 0.5, 3)
    base = pin.aba(*(lambda m: (m, m.createData()))(reference_model(P)), q, qd, tau)
    for name in INERT:
        Q = dict(P, **{name: P[name] * 1.3 + 1e-5})
        model = reference_model(Q)
        np.testing.assert_allclose(pin.aba(model, model.createData(), q, qd, tau), base, rtol=1e-12, atol=1e-12)


def test_master_runs_the_dynamic_fmu_and_reports_torques(dyn_fmu):
    def stroke(p0):
        return trajectory.stroke(p0, 0.02, 0.02)

    r = master.simulate(dyn_fmu, stroke, step=1e-3)
    for name in ("qd_1", "qd_2", "qd_3", "tau_1", "tau_2", "tau_3", "sat_1", "tau_grav_2"):
        assert name in r.outputs and r.outputs[name].shape == r.time.shape
    # The servos lag the ideal leg, but follow it: sub-millimetre error at 20 mm/s.
    assert 1e-6 < r.error.max() < 1e-3
    s = r.summary()
    assert s["peak_torque_N_m"] == pytest.approx([np.abs(r.outputs[f"tau_{j}"]).max() for j in JOINTS])
    assert s["time_at_torque_limit"] == [0.0, 0.0, 0.0]
    text = r.summary_text()
    assert "peak torque" in text and "at the limit" in text


def test_a_command_beyond_the_servo_saturates_and_reports_the_tracking_error(dyn_fmu):
    # 40 mm at 1 m/s asks the joints for more than the servos' 7.5 rad/s.
    def fast(p0):
        return trajectory.stroke(p0, 0.04, 1.0)

    # The study's open-loop controller passes the path's demand straight to the servos.
    r = master.simulate(dyn_fmu, fast, step=1e-3, duration=0.1, controller="open")
    s = r.summary()
    assert max(s["time_at_torque_limit"]) > 0.1
    assert s["max_error_m"] > 1e-3  # the foot falls behind the path ...
    assert s["max_joint_speed_error_rad_s"] > 1.0
    assert "saturated" in r.summary_text()  # ... and the summary says so instead of failing
    # The ideal leg follows the same command exactly: the error is the servo's.
    ideal = master.simulate(str(LEG_FMU), fast, step=1e-3, duration=0.1, controller="open")
    assert ideal.error.max() < 0.2 * s["max_error_m"]
    assert "peak torque" not in ideal.summary_text()


def test_the_ideal_and_dynamic_leg_agree_on_kinematics(dyn_fmu):
    """Same angles in, same frames out: the dynamic FMU's positions follow the Python kinematics."""
    q = np.deg2rad([20.0, -30.0, 70.0])
    from cosim.fmu import CoSimulationFMU

    with CoSimulationFMU(dyn_fmu, start_values=dict(zip(ANGLES, q))) as fmu:
        y = fmu.get(LEG_OUTPUTS)
    np.testing.assert_allclose(y[:3], q, atol=1e-15)
    origins = kin.frame_origins(q)
    np.testing.assert_allclose(y[3:6], origins[3], atol=1e-12)
    np.testing.assert_allclose(y[6:9], origins[1], atol=1e-12)
    np.testing.assert_allclose(y[9:12], origins[2], atol=1e-12)
