"""The FMUs outside our master: in Ecos (an independent C++ engine), as an SSP, and against the FMI 3 schema.

Everything runs the real FMUs built by `make fmu` / `make ssp` through real
importers: fmpy (our driver cosim.fmi.fmu and fmpy's own simulate_fmu) and Ecos
(ecospy, its own FMI 3 loader and fixed-step master). Each comparison is with
an independent computation: another engine, the Python master, numpy's
linear solve, or an exact integral.
"""

import csv
import pathlib
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu
from lxml import etree

from conftest import ROOT, run_cli
from cosim.control import InverseJacobianController
from cosim.engine import master
from cosim.exchange import ecos, ssp
from cosim.fmi import interfaces
from cosim.fmi import leg_fmu as leg_names
from cosim.fmi.fmu import CoSimulationFMU
from cosim.leg import kinematics as kin
from cosim.leg import trajectory
from cosim.leg.description import STUDY_LEG, Leg

pytestmark = pytest.mark.fmu  # runs the built FMUs (through the command line or by path)

FMUS = ROOT / "fmus"
LEG = FMUS / "HexapodLeg.fmu"
DYNAMIC = FMUS / "HexapodLegDynamic.fmu"
CONTROLLER = FMUS / "HexapodLegController.fmu"
TRAJECTORY = FMUS / "HexapodLegStrokeTrajectory.fmu"
GAIT = FMUS / "HexapodLegGait.fmu"
CLOSED_CONTROLLER = FMUS / "HexapodLegClosedController.fmu"
STROKE_SSP = FMUS / "HexapodLegStroke.ssp"
INTERFACES_MD = FMUS / "INTERFACES.md"

REQUIRED = [LEG, CONTROLLER, TRAJECTORY, DYNAMIC, GAIT, CLOSED_CONTROLLER]  # every FMU `make fmu` builds
ALL_FMUS = REQUIRED
COMMANDS = list(leg_names.COMMANDS)
H = 1e-3


def fmu_path(path):
    """The FMU's path as a string; a missing FMU fails the test (never skips it)."""
    if path.is_file():
        return str(path)
    pytest.fail(f"{path} is missing: run 'make fmu' (make test does it)")


def scalar_outputs(md):
    return [v.name for v in md.modelVariables
            if v.causality == "output" and v.type == "Float64" and not v.dimensions]


def command_profile(n, seed=1):
    """Joint speed commands, a different value every step (rad/s), shape (n, 3)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * H
    smooth = 0.4 * np.sin(2 * np.pi * np.outer(t, [0.7, 1.1, 1.6]) + [0.0, 1.0, 2.0])
    return smooth + rng.uniform(-0.1, 0.1, size=(n, 3))


# -- the leg FMUs in Ecos and in fmpy ------------------------------------------------------

def run_our_driver(path, U, outputs, first_with_input=None):
    """Our master's way: read the outputs at t_k, set u_k, then fmi3DoStep(t_k, h).

    With a list as ``first_with_input``, the outputs read at t_0 right after u_0 is set are appended
    to it (what fmpy.simulate_fmu records at t_0).
    """
    with CoSimulationFMU(path) as fmu:
        read, write, step = fmu.reader(outputs), fmu.writer(COMMANDS), fmu.stepper()
        Y = [read()]
        for k, u in enumerate(U):
            write(u)
            if k == 0 and first_with_input is not None:
                first_with_input.append(read())
            step(k * H, H)
            Y.append(read())
    return np.array(Y)


def run_fmpy_simulate(path, U, outputs):
    """fmpy's own master: evaluates the input table at each communication point, holds it over the step."""
    n = len(U)
    signals = np.zeros(n, dtype=[("time", float)] + [(c, float) for c in COMMANDS])
    signals["time"] = np.arange(n) * H
    for i, c in enumerate(COMMANDS):
        signals[c] = U[:, i]
    res = fmpy.simulate_fmu(path, fmi_type="CoSimulation", stop_time=n * H, output_interval=H,
                            input=signals, output=outputs)
    return np.column_stack([res["time"]] + [res[o] for o in outputs])


@pytest.mark.parametrize("path", [LEG, DYNAMIC], ids=lambda p: p.stem)
@pytest.mark.ecos
def test_ecos_and_fmpy_give_the_same_outputs_on_the_same_grid(path):
    path = fmu_path(path)
    md = fmpy.read_model_description(path)
    outputs = scalar_outputs(md)
    n = 1000
    U = command_profile(n)
    y0_with_u0 = []
    ours = run_our_driver(path, U, outputs, y0_with_u0)
    theirs = ecos.run_fmu(path, dict(zip(COMMANDS, U.T)), outputs, H, n, instance="leg").stack(outputs)
    fm = run_fmpy_simulate(path, U, outputs)
    np.testing.assert_allclose(fm[:, 0], np.arange(n + 1) * H, rtol=0, atol=1e-12)
    np.testing.assert_allclose(theirs, ours, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fm[1:, 1:], ours[1:], rtol=0, atol=1e-9)
    # fmpy.simulate_fmu sets u_0 before it records t_0, Ecos and our master after: outputs that
    # depend on the input at once (the dynamic leg's torques) differ in that first row only.
    np.testing.assert_allclose(fm[0, 1:], y0_with_u0[0], rtol=0, atol=1e-9)
    # The run really moved the leg, so agreement means something.
    q = outputs.index("q_1")
    assert np.ptp(ours[:, q]) > 0.05


@pytest.mark.ecos
def test_all_three_hold_the_input_over_the_step_that_follows_it():
    """Kinematic leg: q(t_n) = q0 + h sum_k u_k exactly if u_k acts on [t_k, t_k+1]; any shift would show
    as h |u_k - u_k-1| ~ 1e-4 rad (the profile changes every step)."""
    path = fmu_path(LEG)
    n = 400
    U = command_profile(n, seed=5)
    exact = np.vstack([STUDY_LEG.q0, STUDY_LEG.q0 + H * np.cumsum(U, axis=0)])
    names = list(leg_names.JOINT_ANGLES)
    shifted = np.vstack([STUDY_LEG.q0, STUDY_LEG.q0 + H * np.cumsum(np.vstack([np.zeros(3), U[:-1]]), axis=0)])
    assert np.abs(shifted - exact).max() > 1e-5
    for got in (run_our_driver(path, U, names),
                ecos.run_fmu(path, dict(zip(COMMANDS, U.T)), names, H, n).stack(names),
                run_fmpy_simulate(path, U, names)[:, 1:]):
        np.testing.assert_allclose(got, exact, rtol=0, atol=1e-12)


@pytest.mark.ecos
def test_ecos_applies_state_start_values_in_initialization_mode():
    path = fmu_path(LEG)
    q0 = np.array([1.0, 0.4, 2.0])
    run = ecos.run_fmu(path, {}, ["q_1", "q_2", "q_3", "foot_x", "foot_y", "foot_z"], H, 1,
                       start_values=dict(zip(leg_names.INITIAL_ANGLES, q0)))
    np.testing.assert_allclose(run.stack(["q_1", "q_2", "q_3"])[0], q0, atol=1e-15)
    np.testing.assert_allclose(run.stack(["foot_x", "foot_y", "foot_z"])[0], kin.foot_position(q0), atol=1e-12)


# -- the controller and trajectory FMUs against independent Python -------------------------------

def test_controller_fmu_is_the_inverse_jacobian_solve():
    path = fmu_path(CONTROLLER)
    rng = np.random.default_rng(11)
    names_in = ["q_1", "q_2", "q_3", "foot_vx_des", "foot_vy_des", "foot_vz_des"]
    checked = 0
    for _ in range(50):
        L = rng.uniform(0.04, 0.15, size=3)
        q = rng.uniform(-np.pi, np.pi, size=3)
        if abs(kin.det_linear_jacobian(q, Leg(L))) < 1e-2 * L[1] * L[2] * L.sum():
            continue  # near a singular configuration the solve itself is ill-conditioned
        v = rng.uniform(-0.05, 0.05, size=3)
        with CoSimulationFMU(path, start_values=dict(zip(leg_names.LENGTHS, L))) as fmu:
            fmu.writer(names_in)(np.r_[q, v])
            qdot = fmu.get(COMMANDS)
            det = fmu.get(["det_Jv"])[0]
        Jv = kin.linear_jacobian(q, Leg(L))
        np.testing.assert_allclose(qdot, np.linalg.solve(Jv, v), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(Jv @ qdot, v, rtol=0, atol=1e-12)
        assert det == pytest.approx(np.linalg.det(Jv), rel=1e-9)
        checked += 1
    assert checked >= 40


@pytest.mark.parametrize("index", range(3))
def test_each_controller_length_changes_its_commands(index):
    path = fmu_path(CONTROLLER)
    q, v = np.array([0.3, 0.6, 1.8]), np.array([0.01, -0.02, 0.015])
    L = np.array(STUDY_LEG.lengths)
    L[index] += 0.03
    with CoSimulationFMU(path, start_values={**dict(zip(leg_names.LENGTHS, L)), **dict(zip(["q_1", "q_2", "q_3"], q)),
                                             "foot_vx_des": v[0], "foot_vy_des": v[1], "foot_vz_des": v[2]}) as fmu:
        qdot = fmu.get(COMMANDS)
    np.testing.assert_allclose(qdot, np.linalg.solve(kin.linear_jacobian(q, Leg(L)), v), rtol=1e-9)
    assert np.abs(qdot - np.linalg.solve(kin.linear_jacobian(q), v)).max() > 1e-3


TRAJ_OUT = ["foot_x_des", "foot_y_des", "foot_z_des", "foot_vx_des", "foot_vy_des", "foot_vz_des"]


@pytest.mark.parametrize("params", [
    {},
    {"speed": 0.03, "stroke": 0.025, "x_start": 0.01, "y_start": 0.05, "z_start": -0.12,
     "dir_x": 1.0, "dir_y": -2.0, "dir_z": 0.5},
], ids=["study", "every-parameter-changed"])
@pytest.mark.ecos
def test_trajectory_fmu_is_the_python_stroke(params):
    path = fmu_path(TRAJECTORY)
    defaults = {"speed": 0.02, "stroke": 0.04, "dir_x": 1.0, "dir_y": 0.0, "dir_z": 0.0,
                **dict(zip(("x_start", "y_start", "z_start"), kin.foot_position(STUDY_LEG.q0)))}
    p = {**defaults, **params}
    p0 = np.array([p["x_start"], p["y_start"], p["z_start"]])
    ref = trajectory.stroke(p0, p["stroke"], p["speed"], direction=(p["dir_x"], p["dir_y"], p["dir_z"]))
    n = int(round(1.5 * ref.duration / H))
    with CoSimulationFMU(path, start_values=params) as fmu:
        read, step = fmu.reader(TRAJ_OUT), fmu.stepper()
        Y = [read()]
        for k in range(n):
            step(k * H, H)
            Y.append(read())
    Y, t = np.array(Y), np.arange(n + 1) * H
    interior = np.abs(t - ref.duration) > 1e-9  # at the end instant itself the two may sit on either side
    np.testing.assert_allclose(Y[interior, :3], ref.position(t)[interior], rtol=0, atol=1e-12)
    np.testing.assert_allclose(Y[interior, 3:], ref.velocity(t)[interior], rtol=0, atol=1e-12)
    assert np.linalg.norm(Y[-1, :3] - p0) == pytest.approx(p["stroke"], abs=1e-12)


# -- the closed loop as an SSP, in Ecos, against the Python master -------------------------------

def stroke_ssp():
    if not STROKE_SSP.is_file():
        pytest.fail(f"{STROKE_SSP} is missing: run 'make ssp' (make test does it)")
    return str(STROKE_SSP)


def master_run(delayed, step=H, leg=STUDY_LEG, speed=0.02, stroke=0.04, direction=(1.0, 0.0, 0.0)):
    """The Python master on the stroke with the study's open-loop controller, optionally one step late (Ecos's scheme)."""
    controller = InverseJacobianController(leg)
    if delayed:
        controller = ecos.OneStepDelay(controller)
    return master.simulate(fmu_path(LEG), lambda p0: trajectory.stroke(p0, stroke, speed, direction=direction),
                           step=step, leg=leg, controller=controller)


FOOT = ["leg::foot_x", "leg::foot_y", "leg::foot_z"]
ANGLES = ["leg::q_1", "leg::q_2", "leg::q_3"]


def test_ssp_validates_against_the_ssp_schema_and_fmpy_reads_it():
    path = stroke_ssp()
    xsd = pathlib.Path(fmpy.__file__).parent / "ssp" / "schema" / "SystemStructureDescription.xsd"
    schema = etree.XMLSchema(file=str(xsd))
    doc = etree.fromstring(zipfile.ZipFile(path).read("SystemStructure.ssd"))
    assert schema.validate(doc), [str(e) for e in schema.error_log]
    from fmpy.ssp.ssd import read_ssd
    system = read_ssd(path, validate=True).system
    assert sorted(c.name for c in system.elements) == ["controller", "leg", "trajectory"]
    assert len(system.connections) == 9


def test_ssp_says_step_size_stop_time_and_parameters():
    s = ssp.read_ssp(stroke_ssp())
    assert (s.step, s.start, s.stop, s.parameter_set) == (1e-3, 0.0, 2.0, "stroke")
    assert set(s.connections) == set(ssp.CLOSED_LOOP_CONNECTIONS)
    traj = s.component("trajectory").parameters
    np.testing.assert_allclose([traj["x_start"], traj["y_start"], traj["z_start"]],
                               kin.foot_position(STUDY_LEG.q0), atol=0)
    assert s.component("leg").parameters["knee.phi"] == STUDY_LEG.q0[1]
    assert s.component("controller").parameters["L2"] == STUDY_LEG.lengths[1]


@pytest.mark.ecos
def test_ecos_runs_the_ssp_alone_and_draws_the_masters_foot_path():
    """Ecos from the .ssp alone equals our master run with Ecos's one-step delay (OneStepDelay), on the
    whole 2000-step stroke; the plain master (no delay) differs by the delay's effect, a few 10 um."""
    run = ecos.run_ssp(stroke_ssp(), identifiers=FOOT + ANGLES + [f"leg::{c}" for c in COMMANDS])
    delayed, plain = master_run(delayed=True), master_run(delayed=False)
    np.testing.assert_allclose(run.time, delayed.time, rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.stack(FOOT), delayed.foot, rtol=0, atol=1e-9)  # the brief asks 1e-6 m
    np.testing.assert_allclose(run.stack(ANGLES), delayed.q, rtol=0, atol=1e-9)
    # The leg's input at t_k is what the delayed master applies over [t_k, t_k+1].
    np.testing.assert_allclose(run.stack([f"leg::{c}" for c in COMMANDS])[:-1], delayed.qdot_cmd[:-1], rtol=0, atol=1e-9)
    gap = np.abs(run.stack(FOOT) - plain.foot).max()
    assert 1e-6 < gap < 1e-4, gap
    assert np.linalg.norm(run.stack(FOOT)[-1] - run.stack(FOOT)[0]) == pytest.approx(0.04, abs=1e-4)


@pytest.mark.ecos
def test_the_gap_to_the_undelayed_master_is_the_delay_first_order_in_the_step(tmp_path):
    gaps = []
    for h in (2e-3, 4e-3):
        path = tmp_path / f"stroke_{h:g}.ssp"
        ssp.write_ssp(path, ssp.closed_loop(step=h, duration=2.0), {
            "leg": fmu_path(LEG), "controller": fmu_path(CONTROLLER), "trajectory": fmu_path(TRAJECTORY)})
        run = ecos.run_ssp(str(path), identifiers=FOOT)
        np.testing.assert_allclose(run.stack(FOOT), master_run(True, step=h).foot, rtol=0, atol=1e-9)
        gaps.append(np.abs(run.stack(FOOT) - master_run(False, step=h).foot).max())
    assert gaps[1] / gaps[0] == pytest.approx(2.0, rel=0.1), gaps


@pytest.mark.ecos
def test_ssp_parameters_take_effect_in_ecos(tmp_path):
    """Initial angles, speed, stroke and direction written into the SSD change the Ecos run as they change the master's."""
    q0 = np.deg2rad([80.0, 40.0, 100.0])
    kw = dict(leg=STUDY_LEG.replace(q0=q0), speed=0.03, stroke=0.03, direction=(0.6, 0.8, -0.3))
    path = tmp_path / "other.ssp"
    ssp.write_ssp(path, ssp.closed_loop(step=H, duration=1.0, **kw), {
        "leg": fmu_path(LEG), "controller": fmu_path(CONTROLLER), "trajectory": fmu_path(TRAJECTORY)})
    run = ecos.run_ssp(str(path), identifiers=FOOT + ANGLES)
    ref = master_run(True, **kw)
    np.testing.assert_allclose(run.stack(ANGLES)[0], q0, atol=1e-15)
    np.testing.assert_allclose(run.stack(FOOT), ref.foot, rtol=0, atol=1e-9)
    assert np.abs(run.stack(FOOT)[-1] - master_run(True).foot[1000]).max() > 1e-3


@pytest.mark.ecos
def test_ssp_link_lengths_take_effect_in_ecos(tmp_path):
    """Lengths in the SSD reach both the leg and the controller (Ecos sets them in Initialization Mode)."""
    L = Leg((0.06, 0.12, 0.09))
    path = tmp_path / "lengths.ssp"
    ssp.write_ssp(path, ssp.closed_loop(step=H, duration=0.5, leg=L), {
        "leg": fmu_path(LEG), "controller": fmu_path(CONTROLLER), "trajectory": fmu_path(TRAJECTORY)})
    run = ecos.run_ssp(str(path), identifiers=FOOT)
    np.testing.assert_allclose(run.stack(FOOT)[0], kin.foot_position(STUDY_LEG.q0, L), atol=1e-12)
    np.testing.assert_allclose(run.stack(FOOT), master_run(True, leg=L).foot[:501], rtol=0, atol=1e-9)


@pytest.mark.ecos
def test_ecos_reset_repeats_the_ssp_run_bit_for_bit():
    """Ecos's own reset path (fmi3Reset of all three FMUs, then init again) gives the same run twice."""
    mod = ecos.ecospy()
    with ecos.quiet_stdio():
        sim = mod.EcosSimulation(step_size=H, ssp_path=stroke_ssp())
    runs = []
    try:
        for _ in range(2):
            with ecos.quiet_stdio():
                assert sim.init(0.0, "stroke")
            Y = [[sim.get_real(i) for i in FOOT + ANGLES]]
            for _ in range(300):
                sim.step()
                Y.append([sim.get_real(i) for i in FOOT + ANGLES])
            runs.append(np.array(Y))
            sim.reset()
    finally:
        sim.free()
    assert np.ptp(runs[0][:, 0]) > 1e-3
    np.testing.assert_array_equal(runs[1], runs[0])


# -- conformance of every FMU ----------------------------------------------------------------------

def fmi3_schema():
    return etree.XMLSchema(file=str(pathlib.Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3ModelDescription.xsd"))


@pytest.mark.parametrize("path", ALL_FMUS, ids=lambda p: p.stem)
def test_model_description_validates_against_the_fmi3_schema(path):
    path = fmu_path(path)
    schema = fmi3_schema()
    doc = etree.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
    assert schema.validate(doc), [str(e) for e in schema.error_log][:5]
    assert validate_fmu(path) == []


def test_the_schema_check_can_fail():
    schema = fmi3_schema()
    doc = etree.fromstring(zipfile.ZipFile(fmu_path(LEG)).read("modelDescription.xml"))
    doc.find("ModelVariables")[0].set("causality", "sideways")
    assert not schema.validate(doc)


@pytest.mark.parametrize("path", ALL_FMUS, ids=lambda p: p.stem)
def test_interface_is_scalar_with_units_and_descriptions(path):
    md = fmpy.read_model_description(fmu_path(path))
    shown = [v for v in md.modelVariables if v.causality in ("input", "output", "parameter")]
    assert shown
    for v in shown:
        assert not v.dimensions, f"{v.name} is an array: Ecos reads FMI 3 arrays as 0, keep interfaces scalar"
        assert v.description and len(v.description) > 5, v.name
        if v.type == "Float64":
            assert v.unit or (v.declaredType is not None and v.declaredType.unit), f"{v.name} has no unit"


class Instance:
    """A bare fmpy FMU3Slave on an already unpacked FMU, so several share one loaded binary."""

    def __init__(self, md, unzipdir, name):
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate()

    def start(self, values):
        if values:
            self.slave.setFloat64([self.vr[n] for n in values], list(map(float, values.values())))
        self.slave.enterInitializationMode(startTime=0.0)
        self.slave.exitInitializationMode()

    def step(self, k, inputs, outputs):
        if inputs:
            self.slave.setFloat64([self.vr[n] for n in inputs], list(map(float, inputs.values())))
        self.slave.doStep(k * H, H)
        return self.slave.getFloat64([self.vr[n] for n in outputs])


def profiles(md, seed, n):
    """A per-step input profile for every scalar Float64 input (around its start value), and start values.

    FMUs without inputs (the trajectory) get different parameters instead.
    """
    rng = np.random.default_rng(seed)
    scale = {"rad": 0.3, "rad/s": 0.5, "m/s": 0.02}
    inputs = [v for v in md.modelVariables if v.causality == "input" and v.type == "Float64"]
    t = np.arange(n) * H
    series = {v.name: float(v.start or 0.0) + scale.get(v.unit, 0.1) * np.sin(2 * np.pi * rng.uniform(0.5, 3) * t
                                                                                 + rng.uniform(0, 6))
              for v in inputs}
    starts = {} if inputs else {"speed": 0.02 + 0.01 * seed}
    return series, starts


def run_instance(inst, series, starts, outputs, n):
    inst.start(starts)
    return np.array([inst.step(k, {name: s[k] for name, s in series.items()}, outputs) for k in range(n)])


def unpacked(path, tmp_path):
    """The FMU's model description, scalar outputs and one unpacked copy (instances share its binary)."""
    path = fmu_path(path)
    md = fmpy.read_model_description(path)
    return md, scalar_outputs(md), fmpy.extract(path, unzipdir=str(tmp_path / "unzipped"))


@pytest.mark.parametrize("path", ALL_FMUS, ids=lambda p: p.stem)
def test_two_instances_in_one_process_stay_independent(path, tmp_path):
    md, outputs, unzipdir = unpacked(path, tmp_path)
    n = 300
    (sa, pa), (sb, pb) = profiles(md, 1, n), profiles(md, 2, n)
    alone_a = run_instance(Instance(md, unzipdir, "alone_a"), sa, pa, outputs, n)
    alone_b = run_instance(Instance(md, unzipdir, "alone_b"), sb, pb, outputs, n)
    a, b = Instance(md, unzipdir, "a"), Instance(md, unzipdir, "b")
    a.start(pa)
    b.start(pb)
    both_a, both_b = [], []
    for k in range(n):  # interleaved: any state shared through the binary would mix the two runs
        both_a.append(a.step(k, {name: s[k] for name, s in sa.items()}, outputs))
        both_b.append(b.step(k, {name: s[k] for name, s in sb.items()}, outputs))
    np.testing.assert_array_equal(np.array(both_a), alone_a)
    np.testing.assert_array_equal(np.array(both_b), alone_b)
    assert np.abs(alone_a - alone_b).max() > 1e-6


@pytest.mark.parametrize("path", ALL_FMUS, ids=lambda p: p.stem)
def test_reset_and_reinstantiation_repeat_the_run_bit_for_bit(path, tmp_path):
    md, outputs, unzipdir = unpacked(path, tmp_path)
    n = 300
    series, starts = profiles(md, 3, n)
    inst = Instance(md, unzipdir, "x")
    first = run_instance(inst, series, starts, outputs, n)
    inst.slave.reset()
    again = run_instance(inst, series, starts, outputs, n)
    inst.slave.terminate()
    inst.slave.freeInstance()
    fresh = run_instance(Instance(md, unzipdir, "y"), series, starts, outputs, n)
    assert np.ptp(first, axis=0).max() > 1e-6  # the run does something
    np.testing.assert_array_equal(again, first)
    np.testing.assert_array_equal(fresh, first)


# -- generated interface tables ---------------------------------------------------------------------

def test_committed_interface_tables_match_the_built_fmus():
    text = INTERFACES_MD.read_text()
    listed = interfaces.listed_fmus(text)
    expected = {f"fmus/{p.name}" for p in REQUIRED}
    assert expected <= set(listed), f"fmus/INTERFACES.md lacks {sorted(expected - set(listed))}: run 'make interfaces'"
    generated = interfaces.document([str(ROOT / p) for p in listed], labels=listed)
    assert generated == text, "fmus/INTERFACES.md is stale: run 'make interfaces'"


def test_interface_table_shows_what_the_model_description_says():
    md = fmpy.read_model_description(fmu_path(CONTROLLER))
    rows = {r[0].strip("`"): r for r in interfaces.rows(md)}
    assert rows["q_2"][1:4] == ("input", "rad", "0.872664626")
    assert rows["qdot_cmd_1"][1:3] == ("output", "rad/s")
    assert rows["det_Jv"][2] == "m3"
    assert rows["L3"][1:4] == ("parameter", "m", "0.1")
    assert set(rows) == {v.name for v in md.modelVariables if v.causality in ("input", "output", "parameter")}


def test_interfaces_check_mode_catches_a_stale_file(tmp_path):
    stale = tmp_path / "INTERFACES.md"
    stale.write_text(INTERFACES_MD.read_text().replace("Sensed knee joint angle", "Knee angle"))
    proc = run_cli("interfaces", "--check", "--out", stale, *[ROOT / p for p in interfaces.listed_fmus(stale.read_text())])
    assert proc.returncode == 1 and "make interfaces" in proc.stderr


# -- one clear line for broken files -------------------------------------------------------------------

def assert_one_line_error(proc, *fragments):
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: ") and "Traceback" not in proc.stderr + proc.stdout
    for frag in fragments:
        assert frag in lines[0], lines[0]


def broken_fmus(tmp_path):
    """A truncated FMU, a zip that is not an FMU, and an FMU whose binary is garbage."""
    data = pathlib.Path(fmu_path(LEG)).read_bytes()
    truncated = tmp_path / "truncated.fmu"
    truncated.write_bytes(data[: len(data) // 3])
    not_fmu = tmp_path / "empty.fmu"
    with zipfile.ZipFile(not_fmu, "w") as z:
        z.writestr("readme.txt", "no modelDescription.xml here")
    garbage = tmp_path / "garbage_binary.fmu"
    with zipfile.ZipFile(fmu_path(LEG)) as src, zipfile.ZipFile(garbage, "w") as dst:
        for item in src.infolist():
            body = src.read(item)
            dst.writestr(item, b"\0" * 64 if item.filename.endswith(".so") else body)
    return {"truncated": truncated, "not an FMU": not_fmu, "garbage binary": garbage}


def test_broken_fmus_get_one_line_from_simulate_and_interfaces(tmp_path):
    for kind, bad in broken_fmus(tmp_path).items():
        out = tmp_path / f"out_{kind.replace(' ', '_')}"
        proc = run_cli("simulate", "--fmu", bad, "--out", out, "--quiet")
        assert_one_line_error(proc, bad.name)
        assert not out.exists() or list(out.iterdir()) == []
        if kind != "garbage binary":  # the interface tables read only the model description
            assert_one_line_error(run_cli("interfaces", bad), bad.name)


def rewrite_ssp(src, dst, drop=None, replace=None):
    with zipfile.ZipFile(src) as a, zipfile.ZipFile(dst, "w") as b:
        for item in a.infolist():
            if item.filename == drop:
                continue
            body = a.read(item)
            if replace and item.filename in replace:
                body = replace[item.filename]
            b.writestr(item, body)
    return dst


def test_ssp_pointing_at_a_missing_fmu_gets_one_line(tmp_path):
    bad = rewrite_ssp(stroke_ssp(), tmp_path / "missing.ssp", drop="resources/HexapodLegController.fmu")
    out = tmp_path / "out"
    proc = run_cli("ssp", bad, "--out", out)
    assert_one_line_error(proc, "'controller'", "resources/HexapodLegController.fmu", "does not hold")
    assert not out.exists() or list(out.iterdir()) == []


def test_broken_ssp_files_get_one_line(tmp_path):
    data = pathlib.Path(stroke_ssp()).read_bytes()
    truncated = tmp_path / "truncated.ssp"
    truncated.write_bytes(data[: len(data) // 2])
    corrupt_fmu = rewrite_ssp(stroke_ssp(), tmp_path / "corrupt_fmu.ssp",
                              replace={"resources/HexapodLeg.fmu": b"not a zip at all"})
    no_step = rewrite_ssp(stroke_ssp(), tmp_path / "no_step.ssp", replace={
        "SystemStructure.ssd": zipfile.ZipFile(stroke_ssp()).read("SystemStructure.ssd").replace(b"baseStepSize", b"x")})
    cases = {truncated: "not an SSP file", corrupt_fmu: "not an FMU", no_step: "step size",
             tmp_path / "nope.ssp": "SSP file not found"}
    for bad, fragment in cases.items():
        assert_one_line_error(run_cli("ssp", bad, "--out", tmp_path / "out"), fragment)


def test_ssp_command_writes_the_ecos_run(tmp_path):
    out = tmp_path / "out"
    proc = run_cli("ssp", stroke_ssp(), "--out", out, "--stop", "0.5")
    assert proc.returncode == 0, proc.stderr
    assert "Loading FMI" not in proc.stdout  # Ecos's loader chatter is kept out of our output
    with open(out / "ssp_results.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 501 and float(rows[-1]["time"]) == pytest.approx(0.5)
    ref = master_run(True)
    np.testing.assert_allclose([float(r["leg::foot_x"]) for r in rows], ref.foot[:501, 0], rtol=0, atol=1e-12)


def test_build_ssp_with_a_missing_fmu_gets_one_line_and_writes_nothing(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "x.ssp"
    proc = subprocess.run([sys.executable, str(FMUS / "build_ssp.py"), "--out", str(out),
                           "--controller", str(tmp_path / "nope.fmu")], capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "FMU not found" in lines[0] and "nope.fmu" in lines[0], proc.stderr
    assert list(tmp_path.iterdir()) == []
