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
* every parameter and start value a user may set changes the run;
* the ground's force on the foot (inputs ``f_foot_x/y/z``, base frame):
  accelerations equal Pinocchio's with that force applied at the foot point,
  and the torques that hold the leg at rest are ``g(q) - J_v(q)^T f``;
* the link bodies, computed in the FMU from a tube that scales with the link
  length and a fixed end body, equal Pinocchio's composition of the same two
  parts (parallel axis theorem), at the default and at other lengths.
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

from conftest import DYN_FMU, LEG_FMU  # test_draw and test_report_dynamics import DYN_FMU from here
from cosim.engine import master
from cosim.leg import kinematics as kin
from cosim.leg import trajectory

JOINTS = (1, 2, 3)
ANGLES = ["hip.phi", "knee.phi", "ankle.phi"]
SPEEDS = ["hip.w", "knee.w", "ankle.w"]
INTEGRATORS = ["hip_servo.tau_i", "knee_servo.tau_i", "ankle_servo.tau_i"]
COMMANDS = ["qdot_cmd_1", "qdot_cmd_2", "qdot_cmd_3"]
TORQUES = ["tau_1", "tau_2", "tau_3"]
SAT = ["sat_1", "sat_2", "sat_3"]
GRAVITY = ["tau_grav_1", "tau_grav_2", "tau_grav_3"]
FORCES = ["f_foot_x", "f_foot_y", "f_foot_z"]
INERTIA = ("xx", "yy", "zz", "xy", "xz", "yz")
#: The link bodies the FMU computes from their constituents (locals, read after initialisation).
BODY = [f"{key}_{j}{ax}" for j in JOINTS for key, axes in (("m", [""]), ("rc", [f"_{a}" for a in "xyz"]),
                                                           ("I", [f"_{c}" for c in INERTIA])) for ax in axes]
#: The bodies of the previous release (fixed parameters, the same shapes rounded to three digits).
PREVIOUS_BODIES = {"m_1": 0.075, "rc_1_x": 0.036, "I_1_xx": 1.02e-5, "I_1_yy": 1.68e-5, "I_1_zz": 2.35e-5,
                   "m_2": 0.085, "rc_2_x": 0.0759, "I_2_xx": 1.02e-5, "I_2_yy": 7.21e-5, "I_2_zz": 6.54e-5,
                   "m_3": 0.035, "rc_3_x": 0.0571, "I_3_xx": 1.0e-6, "I_3_yy": 3.57e-5, "I_3_zz": 3.57e-5}
LEG_OUTPUTS = ["q_1", "q_2", "q_3", "foot_x", "foot_y", "foot_z",
               "knee_x", "knee_y", "knee_z", "ankle_x", "ankle_y", "ankle_z"]
#: Parameters with no effect on the motion: link 1 only turns about the fixed,
#: vertical hip axis, so its inertia about other axes and its centre of mass
#: height along that axis load the hip bearing, not the joints; the twist of
#: link 3 only turns the foot frame about its own x axis (the foot is a point).
#: link1.alpha and link2.alpha do move the leg and are tested like the rest.
#: The constituents of link 1 that only reach those inert body properties: the tube's axial
#: inertia (I_1_xx), the end body's inertia but zz, and its height along the hip axis.
INERT = {"I_end_1_xx", "I_end_1_yy", "I_end_1_xy", "I_end_1_xz", "I_end_1_yz", "rc_end_1_z", "j_tube_1",
         "link3.alpha"}


@pytest.fixture(scope="module")
def md(dyn_fmu):
    return read_model_description(dyn_fmu)


def parameter_names(md):
    return [v.name for v in md.modelVariables if v.causality == "parameter"]


def default_parameters(md, fmu=DYN_FMU):
    """Every parameter's start value, from the modelDescription (SI units), and the link bodies.

    The bodies (``m_i``, ``rc_i_*``, ``I_i_*``) are computed by the FMU from its
    parameters, so they are read from an initialised instance of ``fmu`` (the
    FMU ``md`` describes).
    """
    from cosim.fmi.fmu import CoSimulationFMU

    P = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    with CoSimulationFMU(fmu) as instance:
        P.update(zip(BODY, instance.get(BODY)))
    return P


def read_parameters(md, get):
    """Parameters and computed link bodies of a running instance, ``get(names) -> values``."""
    names = parameter_names(md) + BODY
    return dict(zip(names, get(names)))


def link_bodies(P):
    """The link bodies by the documented rule, composed by Pinocchio from the constituents in ``P``.

    Link i is a uniform slender tube from x = 0 to x = L_i (mass rho_i L_i, inertia about its centre
    diag(j_tube_i L_i, m L_i^2/12, m L_i^2/12)) plus an end body of mass m_end_i at
    (L_i, 0, 0) + rc_end_i with inertia I_end_i about its own centre; ``pin.Inertia.__add__`` sums
    them about the common frame. Returns the ``BODY`` names with their values.
    """
    out = {}
    for j in JOINTS:
        L, rho = P[f"L{j}"], P[f"rho_{j}"]
        tube = pin.Inertia(rho * L, np.array([L / 2, 0.0, 0.0]),
                           np.diag([P[f"j_tube_{j}"] * L, rho * L ** 3 / 12, rho * L ** 3 / 12]))
        e = {c: P[f"I_end_{j}_{c}"] for c in INERTIA}
        end = pin.Inertia(P[f"m_end_{j}"], np.array([L + P[f"rc_end_{j}_{a}"] if a == "x" else P[f"rc_end_{j}_{a}"]
                                                     for a in "xyz"]),
                          np.array([[e["xx"], e["xy"], e["xz"]], [e["xy"], e["yy"], e["yz"]],
                                    [e["xz"], e["yz"], e["zz"]]]))
        body = tube + end
        out[f"m_{j}"] = body.mass
        out.update({f"rc_{j}_{a}": body.lever[k] for k, a in enumerate("xyz")})
        out.update({f"I_{j}_{c}": body.inertia[k, m] for c, (k, m) in zip(INERTIA, ((0, 0), (1, 1), (2, 2),
                                                                                  (0, 1), (0, 2), (1, 2)))})
    return out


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
    # The foot point (DH frame 3 origin): Trans_x(L3) in joint 3's frame.
    model.addFrame(pin.Frame("foot", jid, 0, pin.SE3(np.eye(3), np.array([P["L3"], 0.0, 0.0])),
                             pin.FrameType.OP_FRAME))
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

    def evaluate(self, q, qd, tau_i, cmd, f=(0.0, 0.0, 0.0)):
        """Derivatives of (q, qd, tau_i) and the instance's outputs at one state, foot force ``f`` (N, base frame)."""
        self.set({**dict(zip(COMMANDS, cmd)), **dict(zip(FORCES, f))})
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
    """Every constituent of the link bodies perturbed (end-body offsets and products of inertia non-zero),
    other servos, other lengths and other link twists. Only settable parameters: the bodies follow."""
    Q = {k: v for k, v in P.items() if k not in BODY}
    for j in JOINTS:
        Q[f"m_end_{j}"] = P[f"m_end_{j}"] * rng.uniform(0.5, 2.0) + 0.005
        Q[f"rho_{j}"] = P[f"rho_{j}"] * rng.uniform(0.5, 2.0)
        Q[f"j_tube_{j}"] = rng.uniform(0.0, 2e-5)
        for ax in "xyz":
            Q[f"rc_end_{j}_{ax}"] = P[f"rc_end_{j}_{ax}"] + rng.uniform(-0.02, 0.02)
        d = rng.uniform(1e-5, 8e-5, 3)
        off = rng.uniform(-0.3, 0.3, 3) * d.min()  # keeps the tensor positive definite
        Q.update({f"I_end_{j}_xx": d[0], f"I_end_{j}_yy": d[1], f"I_end_{j}_zz": d[2],
                  f"I_end_{j}_xy": off[0], f"I_end_{j}_xz": off[1], f"I_end_{j}_yz": off[2]})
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
    for name in FORCES:  # scalar, in N, 0 unless set: every run without a foot force is the free leg
        v = by_name[name]
        assert v.causality == "input" and not v.dimensions and float(v.start) == 0.0
        assert (v.unit or v.declaredType.unit) == "N" and "base frame" in v.description
    for name in BODY:  # computed from the constituents: no frozen start value to read by mistake
        assert by_name[name].causality == "local" and by_name[name].start is None, name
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
    P0 = default_parameters(md, dyn_fmu)
    me = ModelExchange(dyn_fmu, md, random_parameters(P0, rng) if randomised else None)
    try:
        # The reference is built from what the running FMU holds, read back from it.
        P = read_parameters(md, me.get)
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
        P = read_parameters(md, me.get)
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


def foot_jacobian(model, data, q):
    """Pinocchio's J_v(q) of the foot point, base-frame axes, shape (3, 3)."""
    return pin.computeFrameJacobian(model, data, q, model.getFrameId("foot"), pin.LOCAL_WORLD_ALIGNED)[:3]


def aba_with_foot_force(model, data, q, qd, tau, f):
    """Pinocchio's forward dynamics with the force ``f`` (N, base frame) acting at the foot point.

    The force is an external force on joint 3's body (``fext``, in that joint's local frame): the
    foot point sits at ``r`` in that frame, so the force ``R^T f`` brings the moment ``r x R^T f``.
    """
    pin.forwardKinematics(model, data, q)
    f_local = data.oMi[3].rotation.T @ f
    r = model.frames[model.getFrameId("foot")].placement.translation
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    fext[3] = pin.Force(f_local, np.cross(r, f_local))
    return pin.aba(model, data, q, qd, tau, fext)


def case_parameters(case, P0, rng):
    """Parameters set before initialisation for a named case (None: the defaults)."""
    return {"default-parameters": None, "L2-120mm": {"L2": 0.12},
            "random-parameters": random_parameters(P0, rng) if case == "random-parameters" else None}[case]


CASES = ["default-parameters", "L2-120mm", "random-parameters"]


@pytest.mark.parametrize("case", CASES)
def test_accelerations_under_a_foot_force_equal_pinocchio_with_the_force_at_the_foot(dyn_fmu, md, case):
    rng = np.random.default_rng(17)
    me = ModelExchange(dyn_fmu, md, case_parameters(case, default_parameters(md, dyn_fmu), rng))
    try:
        P = read_parameters(md, me.get)
        model = reference_model(P)
        data = model.createData()
        b = servo(P, "b")
        effect = []
        for q, qd, tau_i, cmd in random_points(rng, 60):
            f = rng.uniform(-10, 10, 3)  # a few times the share of a 2 kg robot's weight on one foot
            out = me.evaluate(q, qd, tau_i, cmd, f)
            qdd = aba_with_foot_force(model, data, q, qd, out["tau"] - b * qd, f)
            assert np.linalg.norm(out["qdd"] - qdd) <= 1e-9 * np.linalg.norm(qdd)
            # The same as generalised forces J_v^T f added to the joint torques.
            via_jacobian = pin.aba(model, data, q, qd, out["tau"] - b * qd + foot_jacobian(model, data, q).T @ f)
            assert np.linalg.norm(via_jacobian - qdd) <= 1e-9 * np.linalg.norm(qdd)
            free = pin.aba(model, data, q, qd, out["tau"] - b * qd)
            effect.append(np.linalg.norm(qdd - free) / np.linalg.norm(qdd))
        assert np.median(effect) > 0.1  # the force is not lost in the rest of the dynamics
    finally:
        me.close()


@pytest.mark.parametrize("case", CASES[:2])
def test_holding_torques_at_rest_are_gravity_less_the_foot_force(dyn_fmu, md, case):
    """Servos holding g(q) - J_v^T f keep the leg at rest under the foot force f (to 1e-9 N.m)."""
    rng = np.random.default_rng(23)
    params = dict(case_parameters(case, None, rng) or {}, **{f"tau_stall_{j}": 50.0 for j in JOINTS})
    me = ModelExchange(dyn_fmu, md, params)  # stall torques raised: the limit is not what is tested here
    try:
        P = read_parameters(md, me.get)
        model = reference_model(P)
        data = model.createData()
        largest = 0.0
        for _ in range(50):
            q, f = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-10, 10, 3)
            g_ref = pin.computeGeneralizedGravity(model, data, q)
            jtf = foot_jacobian(model, data, q).T @ f
            M = pin.crba(model, data, q)
            M = np.triu(M) + np.triu(M, 1).T  # rotor inertias (armature) included by crba
            held = me.evaluate(q, np.zeros(3), g_ref - jtf, np.zeros(3), f)
            np.testing.assert_allclose(held["tau"], g_ref - jtf, rtol=1e-12, atol=1e-15)
            # The torque still unbalanced, M qdd, is the FMU's holding torque less g - J^T f.
            assert np.abs(M @ held["qdd"]).max() <= 1e-9
            np.testing.assert_allclose(held["tau_grav"], g_ref, rtol=1e-9, atol=1e-12)  # gravity alone
            # Holding gravity alone leaves exactly the foot force's generalised forces unbalanced (its sign).
            sagging = me.evaluate(q, np.zeros(3), g_ref, np.zeros(3), f)
            np.testing.assert_allclose(M @ sagging["qdd"], jtf, rtol=0, atol=1e-9)
            largest = max(largest, np.abs(jtf).max())
        assert largest > 1.0  # up to 10 N at up to 0.25 m from the axes
    finally:
        me.close()


@pytest.mark.parametrize("case", CASES)
def test_link_bodies_follow_the_link_lengths_by_the_documented_rule(dyn_fmu, md, case):
    rng = np.random.default_rng(29)
    P0 = default_parameters(md, dyn_fmu)
    me = ModelExchange(dyn_fmu, md, case_parameters(case, P0, rng))
    try:
        P = read_parameters(md, me.get)
    finally:
        me.close()
    ref = link_bodies(P)
    for name in BODY:
        assert P[name] == pytest.approx(ref[name], rel=1e-12, abs=1e-19), name
    if case == "default-parameters":
        # The previous release's fixed bodies were these shapes rounded to three digits.
        for name, old in PREVIOUS_BODIES.items():
            assert abs(P[name] - old) <= 2.3e-3 * abs(old), (name, P[name], old)
        for name in BODY:
            if name not in PREVIOUS_BODIES:
                assert P[name] == 0.0, name  # offsets across the link and products of inertia
    if case == "L2-120mm":
        # 20 mm more femur tube; the ankle servo moves out with the ankle.
        assert P["m_2"] == pytest.approx(P0["m_2"] + P["rho_2"] * 0.02, rel=1e-14)
        assert P["rc_2_x"] > P0["rc_2_x"] + 0.01 and P["I_2_yy"] > 1.3 * P0["I_2_yy"]
        assert all(P[n] == P0[n] for n in BODY if n.split("_")[1] in ("1", "3"))  # links 1 and 3 as they were


@pytest.mark.parametrize("bad", [np.nan, np.inf], ids=["nan", "inf"])
def test_a_non_finite_foot_force_fails_the_step_instead_of_returning_numbers(dyn_fmu, md, bad):
    """rumoca's FMU flags a non-finite equation value: fmi3DoStep (Co-Simulation) and the derivatives
    (Model Exchange) return fmi3Error, which cosim.fmi.fmu turns into an FMICallError naming the call.
    Saying which foot force was bad is the job of the master that sets it."""
    from fmpy.fmi1 import FMICallException

    from cosim.errors import FMICallError
    from cosim.fmi.fmu import CoSimulationFMU, fmi_errors

    with CoSimulationFMU(dyn_fmu) as fmu:
        write, step = fmu.writer(FORCES), fmu.stepper()
        write([0.0, 1.0, 2.0])
        step(0.0, 0.01)  # a finite force steps
        write([0.0, 0.0, bad])
        with pytest.raises(FMICallError, match="fmi3DoStep") as err, fmi_errors(dyn_fmu):
            step(0.01, 0.01)
        assert err.value.status == 3  # fmi3Error
    me = ModelExchange(dyn_fmu, md)
    try:
        with pytest.raises(FMICallException, match="fmi3GetContinuousStateDerivatives"):
            me.evaluate(np.ones(3), np.zeros(3), np.zeros(3), np.zeros(3), (bad, 0.0, 0.0))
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
        P = read_parameters(md, lambda names: slave.getFloat64([vr[k] for k in names]))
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
    from cosim.fmi.fmu import CoSimulationFMU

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
    P = default_parameters(md, dyn_fmu)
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


def test_inert_parameters_are_inert_in_the_reference_too(md, dyn_fmu):
    """The parameters skipped above change nothing in Pinocchio either (so skipping them hides nothing)."""
    P = default_parameters(md, dyn_fmu)
    rng = np.random.default_rng(2)
    q, qd, tau = rng.uniform(-2, 2, 3), rng.uniform(-3, 3, 3), rng.uniform(-0.5, 0.5, 3)
    base = pin.aba(*(lambda m: (m, m.createData()))(reference_model({**P, **link_bodies(P)})), q, qd, tau)
    for name in INERT:
        Q = dict(P, **{name: P[name] * 1.3 + 1e-5})
        model = reference_model({**Q, **link_bodies(Q)})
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
    from cosim.fmi.fmu import CoSimulationFMU

    with CoSimulationFMU(dyn_fmu, start_values=dict(zip(ANGLES, q))) as fmu:
        y = fmu.get(LEG_OUTPUTS)
    np.testing.assert_allclose(y[:3], q, atol=1e-15)
    origins = kin.frame_origins(q)
    np.testing.assert_allclose(y[3:6], origins[3], atol=1e-12)
    np.testing.assert_allclose(y[6:9], origins[1], atol=1e-12)
    np.testing.assert_allclose(y[9:12], origins[2], atol=1e-12)
