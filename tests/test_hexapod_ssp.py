"""The walking hexapod as one SSP 1.0 system (issue 15): the gait and closed-controller FMUs, the .ssp, Ecos.

The real FMUs built by `make fmu` and the .ssp `make ssp` writes, run through
real importers: fmpy (cosim.fmi.fmu) for the single FMUs, Ecos (ecospy, its own
FMI 3 loader and master) for the system. The independent computations: the
walk plan of cosim.hexapod.gait (for the gait FMU), cosim's resolved-rate law and
numpy's linear algebra (for the controller FMU), and our master's walk of the
same controllers with Ecos's one-step delay (for the system).
"""

import dataclasses
import functools
import json
import pathlib
import zipfile

import fmpy
import numpy as np
import pytest
from lxml import etree

from conftest import FMU_PATHS, ROOT, built, run_cli
from cosim import tables
from cosim.control.resolved_rate import ClosedParams, ResolvedRateController, closed_command
from cosim.exchange import ecos, ssp
from cosim.fmi.fmu import CoSimulationFMU
from cosim.hexapod import gait
from cosim.hexapod.robot import Mount, load_robot
from cosim.hexapod.walk import walk
from cosim.leg import kinematics as kin
from cosim.leg.description import STUDY_LEG, Leg

pytestmark = pytest.mark.fmu

FMUS = ROOT / "fmus"
GAIT = FMU_PATHS["HexapodLegGait"]
CLOSED = FMU_PATHS["HexapodLegClosedController"]
LEG = FMU_PATHS["HexapodLeg"]
TRIPOD_SSP = FMUS / "HexapodTripod.ssp"

POSITIONS = [f"leg{i}_foot_{a}_des" for i in range(1, 7) for a in "xyz"]
VELOCITIES = [f"leg{i}_foot_v{a}_des" for i in range(1, 7) for a in "xyz"]
#: The angle limits are left out of the controller FMU; limits this wide never act in the Python law.
NO_ANGLE_LIMITS = ((-100.0, 100.0),) * 3


def gait_fmu_run(robot, g, command, step, fmu=GAIT):
    """The gait FMU stepped through the plan's communication points: (plan, positions, velocities), (n+1, 18)."""
    plan = gait.plan_walk(robot, g, command, step)
    with CoSimulationFMU(built(fmu), start_values=ssp.gait_parameters(robot, plan, step)) as f:
        read, do_step = f.reader(POSITIONS + VELOCITIES), f.stepper()
        Y = [read()]
        for k in range(len(plan.time) - 1):
            do_step(plan.time[k], step)
            Y.append(read())
    Y = np.array(Y)
    return plan, Y[:, :18], Y[:, 18:]


def plan_columns(plan):
    """The plan's targets as the FMU's 18 + 18 columns (leg-major, x y z)."""
    return (np.concatenate(list(plan.foot_leg), axis=1), np.concatenate(list(plan.foot_leg_velocity), axis=1))


def other_robot():
    """The default robot with every mount and neutral foot position moved (and still walkable)."""
    robot = load_robot()
    legs = []
    for i, rl in enumerate(robot.legs):
        m = rl.mount
        mount = Mount(m.x + 0.004 * (i - 2.5), m.y - 0.003 * (i % 3), m.z + 0.002, m.yaw + 0.02 * (i - 3))
        legs.append(dataclasses.replace(rl, mount=mount, neutral=(rl.neutral[0] + 0.005, rl.neutral[1] - 0.004 * (i - 2))))
    return dataclasses.replace(robot, legs=tuple(legs))


CASES = {
    "tripod": (None, "tripod", gait.WalkCommand(), 1e-3),
    "tripod-turning-posed": (None, "tripod", gait.WalkCommand(yaw_rate=0.2, heading=0.5, roll=0.05, pitch=-0.04, yaw=0.1,
                                                              shift=(0.01, -0.005, 0.003), step_height=0.025), 2e-3),
    "ripple-by-distance": (None, "ripple", gait.WalkCommand(distance=0.12, speed=0.025), 2e-3),
    "wave-turning-right": (None, "wave", gait.WalkCommand(yaw_rate=-0.4, stride=0.03, body_height=0.095), 2e-3),
    # Offsets above the duty factor: legs 1 and 4 are in swing at t = 0 (start rule: 4 starts it, 1 skips it).
    "own-gait-start-rule": (None, gait.Gait("own", 0.6, (0.9, 0.1, 0.45, 0.7, 0.2, 0.55)),
                            gait.WalkCommand(cycles=2.3, cycle_time=1.9), 2e-3),
    "other-mounts-and-neutrals": ("other", "tripod", gait.WalkCommand(speed=0.02, cycles=3.5), 2e-3),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_gait_fmu_outputs_the_walk_plan_at_every_point(case):
    which, g, command, step = CASES[case]
    robot = other_robot() if which == "other" else load_robot()
    g = g if isinstance(g, gait.Gait) else gait.GAITS[g]
    plan, P, V = gait_fmu_run(robot, g, command, step)
    ref_p, ref_v = plan_columns(plan)
    np.testing.assert_allclose(P, ref_p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(V, ref_v, rtol=0, atol=1e-9)
    # The targets really move: every foot swings (lifts by most of the step height) and travels.
    lift = P[:, 2::3].max(axis=0) - P[0, 2::3]
    assert np.all(lift > 0.9 * command.step_height), lift
    travel = np.hypot(P[:, 0::3] - P[0, 0::3], P[:, 1::3] - P[0, 1::3]).max(axis=0)
    assert travel.min() > 5e-3, travel


def test_the_start_rule_case_exercises_both_branches():
    """In the own gait, leg 4 (offset 0.7) is in swing at t = 0 with most of it ahead: it lifts at once;
    leg 1 (offset 0.9) has less than half of it left: it stands until its next lift-off."""
    _, g, command, step = CASES["own-gait-start-rule"]
    plan = gait.plan_walk(load_robot(), g, command, step)
    T, swing = plan.cycle_time, (1 - g.duty) * plan.cycle_time
    assert (1 - 0.7) * T >= 0.5 * swing > (1 - 0.9) * T
    assert not plan.stance[1, 3] and plan.stance[1, 0]
    first_lift = np.flatnonzero(~plan.stance[:, 0])[0]
    # Stance is [touch-down, lift-off): the first swing point is the first at or after lift-off.
    assert -1e-12 <= plan.time[first_lift] - (1 + g.duty - 0.9) * T < step


def gait_samples(params, times=(0.9, 1.7, 3.3, 5.2, 7.95)):
    """The gait FMU's 36 outputs at a few times, with ``params`` set (steps of varying size)."""
    with CoSimulationFMU(built(GAIT), start_values=params) as f:
        read, do_step = f.reader(POSITIONS + VELOCITIES), f.stepper()
        out, t = [], 0.0
        for target in times:
            do_step(t, target - t)
            t = target
            out.append(read())
    return np.array(out)


def test_every_gait_parameter_changes_the_targets():
    md = fmpy.read_model_description(built(GAIT))
    params = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    assert len(params) == 1 + 6 + 15 + 6 * 6  # duty, offsets, walk and body, per-leg mount and neutral
    base = gait_samples({})
    unchanged = []
    for name, value in params.items():
        bump = {"duty": -0.05, "cycle_time": 0.1, "cycles": 0.5, "h": 1e-3}.get(name, 0.01)
        if name.endswith("_offset"):
            bump = 0.13
        if abs(np.abs(gait_samples({name: value + bump}) - base).max()) < 1e-7:
            unchanged.append(name)
    assert unchanged == []


# -- the closed controller FMU against the Python law -------------------------------------------------

CONTROLLER_IN = ["q_1", "q_2", "q_3", "foot_x", "foot_y", "foot_z", "foot_x_des", "foot_y_des", "foot_z_des",
                 "foot_vx_des", "foot_vy_des", "foot_vz_des"]
CONTROLLER_OUT = ["qdot_cmd_1", "qdot_cmd_2", "qdot_cmd_3", "sigma_min", "damping", "speed_scale"]


@functools.cache
def closed_fmu_defaults():
    """The closed controller FMU's parameters and their start values, as fmpy reads its modelDescription."""
    md = fmpy.read_model_description(built(CLOSED))
    return {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}


def test_closed_controller_fmu_defaults_are_the_table_and_the_study_leg():
    """What rumoca compiled from the generated Modelica: the lengths of the study's leg and the closed
    law's defaults of cosim.tables, which are also the Python law's and the SSP's."""
    expected = {**dict(zip(("L1", "L2", "L3"), STUDY_LEG.lengths)),
                **{fmu: getattr(tables.CLOSED, name) for name, fmu in tables.CLOSED_FMU_PARAMETERS.items()}}
    assert closed_fmu_defaults() == expected
    law = ResolvedRateController()
    assert (tuple(law.gain), law.sigma_0, law.lambda_max, tuple(law.speed_limit)) == (
        (tables.CLOSED.gain,) * 3, tables.CLOSED.sigma_0, tables.CLOSED.lambda_max, (tables.CLOSED.speed_limit,) * 3)
    assert ssp.CLOSED_CONTROLLER_DEFAULTS == {k: expected[k] for k in tables.CLOSED_FMU_PARAMETERS.values()}


def controller_fmu(inputs, params):
    with CoSimulationFMU(built(CLOSED), start_values=params) as f:
        f.writer(CONTROLLER_IN)(np.asarray(inputs, dtype=float))
        return np.array(f.get(CONTROLLER_OUT))


def test_closed_controller_fmu_is_the_python_law_and_the_damped_least_squares():
    rng = np.random.default_rng(15)
    limit = closed_fmu_defaults()["speed_limit"]  # not set below: the FMU's own default acts
    counts = {"exact": 0, "damped": 0, "speed_limited": 0}
    for n in range(240):
        L = rng.uniform(0.04, 0.15, size=3)
        K = rng.uniform(0.0, 60.0)
        q = rng.uniform(-np.pi, np.pi, size=3)
        if n % 4 == 0:
            q[2] = rng.uniform(-0.06, 0.06)  # nearly stretched: sigma_min below sigma_0, damping acts
        x = kin.foot_position(q, Leg(L))
        x_d = x + rng.normal(0.0, 0.01, size=3)
        xdot_d = rng.normal(0.0, 0.05, size=3)
        got = controller_fmu(np.r_[q, x, x_d, xdot_d], {"L1": L[0], "L2": L[1], "L3": L[2], "K": K})
        ref, diag = closed_command(q, x, x_d, xdot_d, ClosedParams(L, K, 1e-3, limit, NO_ANGLE_LIMITS))
        np.testing.assert_allclose(got[:3], ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(got[3:], diag[:3], rtol=1e-12, atol=1e-15)
        # numpy's own: J^T (J J^T + lambda^2 I)^-1 v, scaled to the speed limit.
        J = kin.linear_jacobian(q, Leg(L))
        v = xdot_d + K * (x_d - x)
        lam = got[4]
        qdot = J.T @ np.linalg.solve(J @ J.T + lam ** 2 * np.eye(3), v)
        qdot *= min(1.0, limit / np.abs(qdot).max())
        np.testing.assert_allclose(got[:3], qdot, rtol=1e-7, atol=1e-9)
        assert got[3] == pytest.approx(np.linalg.svd(J, compute_uv=False).min(), rel=1e-9, abs=1e-15)
        counts["damped" if lam > 0 else "speed_limited" if got[5] < 1 else "exact"] += 1
    assert min(counts.values()) >= 30, counts


@pytest.mark.parametrize("name, value", [("L1", 0.07), ("L2", 0.12), ("L3", 0.08), ("K", 40.0),
                                         ("sigma_0", 0.2), ("lambda_max", 0.009), ("speed_limit", 0.05)])
def test_each_closed_controller_parameter_takes_effect(name, value):
    q = np.array([1.2, 0.4, 0.3])
    x = kin.foot_position(q)
    inputs = np.r_[q, x, x + [0.004, -0.003, 0.002], [0.01, 0.02, -0.01]]
    defaults = closed_fmu_defaults()  # the table's (test_closed_controller_fmu_defaults_are_the_table_...)
    p = {**defaults, name: value}
    if name == "lambda_max":
        p["sigma_0"] = 0.2  # damping acts only below sigma_0
    got = controller_fmu(inputs, p)
    ref, _ = closed_command(q, x, inputs[6:9], inputs[9:], ClosedParams(
        (p["L1"], p["L2"], p["L3"]), p["K"], 1e-3, p["speed_limit"], NO_ANGLE_LIMITS, p["sigma_0"], p["lambda_max"]))
    np.testing.assert_allclose(got[:3], ref, rtol=1e-12, atol=1e-12)
    base = controller_fmu(inputs, {**defaults, "sigma_0": p["sigma_0"]} if name == "lambda_max" else defaults)
    assert np.abs(got[:3] - base[:3]).max() > 1e-4


# -- conformance of the two new FMUs ------------------------------------------------------------------

@pytest.mark.parametrize("path", [GAIT, CLOSED], ids=lambda p: p.stem)
def test_new_fmus_validate_and_have_scalar_interfaces_with_units_and_descriptions(path):
    from fmpy.validation import validate_fmu

    path = built(path)
    schema = etree.XMLSchema(file=str(pathlib.Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3ModelDescription.xsd"))
    assert schema.validate(etree.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))), schema.error_log
    assert validate_fmu(path) == []
    md = fmpy.read_model_description(path)
    assert md.coSimulation is not None  # rumoca drops it silently when a relation escapes noEvent
    shown = [v for v in md.modelVariables if v.causality in ("input", "output", "parameter")]
    assert len(shown) >= 20
    for v in shown:
        assert not v.dimensions, f"{v.name} is an array: Ecos reads FMI 3 arrays as 0"
        assert v.description and len(v.description) > 8, v.name
        assert v.unit or (v.declaredType is not None and v.declaredType.unit), f"{v.name} has no unit"


# -- the system file ----------------------------------------------------------------------------------

def tripod_ssp():
    if not TRIPOD_SSP.is_file():
        pytest.fail(f"{TRIPOD_SSP} is missing: run 'make ssp' (make test does it)")
    return str(TRIPOD_SSP)


def test_tripod_ssp_validates_against_the_ssp_schema_and_fmpy_reads_it():
    path = tripod_ssp()
    xsd = pathlib.Path(fmpy.__file__).parent / "ssp" / "schema" / "SystemStructureDescription.xsd"
    schema = etree.XMLSchema(file=str(xsd))
    archive = zipfile.ZipFile(path)
    doc = etree.fromstring(archive.read("SystemStructure.ssd"))
    assert schema.validate(doc), [str(e) for e in schema.error_log][:5]
    from fmpy.ssp.ssd import read_ssd

    system = read_ssd(path, validate=True).system
    names = sorted(c.name for c in system.elements)
    assert names == sorted(["gait"] + [f"{k}{i}" for k in ("controller", "leg") for i in range(1, 7)])
    assert len(system.connections) == 6 * 15
    # Three FMUs, each stored once.
    assert sorted(n for n in archive.namelist() if n.endswith(".fmu")) == sorted(ssp.HEXAPOD_SOURCES.values())


def test_tripod_ssp_carries_step_stop_time_and_every_parameter():
    s = ssp.read_ssp(tripod_ssp())
    robot, g = load_robot(), gait.GAITS["tripod"]
    plan = gait.plan_walk(robot, g, gait.WalkCommand(), 1e-3)
    assert (s.step, s.start, s.parameter_set) == (1e-3, 0.0, "walk")
    assert s.stop == plan.time[-1] and s.stop >= 3 * plan.cycle_time
    assert set(s.connections) == set(ssp.hexapod_connections())
    md = fmpy.read_model_description(built(GAIT))
    every = {v.name for v in md.modelVariables if v.causality == "parameter"}
    assert set(s.component("gait").parameters) == every
    assert s.component("gait").parameters == ssp.gait_parameters(robot, plan, 1e-3)
    for i, rl in enumerate(robot.legs, 1):
        leg = s.component(f"leg{i}").parameters
        np.testing.assert_array_equal([leg["hip.phi"], leg["knee.phi"], leg["ankle.phi"]], plan.q0[i - 1])
        ctrl = s.component(f"controller{i}").parameters
        assert [leg["L1"], leg["L2"], leg["L3"]] == [ctrl["L1"], ctrl["L2"], ctrl["L3"]] == list(rl.leg.lengths)
        # The law's defaults as the table has them and as the FMU was compiled with them (not the SSP
        # builder's own dict); the Ecos test below checks the walk they give against our master's.
        fmu_defaults = closed_fmu_defaults()
        for name, fmu_name in tables.CLOSED_FMU_PARAMETERS.items():
            assert ctrl[fmu_name] == getattr(tables.CLOSED, name) == fmu_defaults[fmu_name], fmu_name
        assert ctrl["K"] * s.step < 1.0  # stable under Ecos's one-step delay (hexapod_system's check)


# -- Ecos runs the file alone; our master with Ecos's delay draws the same feet ------------------------

def feet_and_angles(run):
    """Ecos's feet (world, via the plan's body pose, as cosim.hexapod.walk does) and angles: shapes (6, n+1, 3)."""
    return (np.stack([run.stack([f"leg{i}::foot_{a}" for a in "xyz"]) for i in range(1, 7)]),
            np.stack([run.stack([f"leg{i}::q_{j}" for j in (1, 2, 3)]) for i in range(1, 7)]))


def to_world(robot, plan, foot_leg):
    R, t = plan.body_T[:, :3, :3], plan.body_T[:, :3, 3]
    return np.stack([np.einsum("kij,kj->ki", R, robot.legs[i].leg_to_body(foot_leg[i])) + t for i in range(6)])


@functools.cache
def master_walk(step, delayed):
    """Our master's walk with the FMU's law (cosim's closed law, angle limits out of reach), Ecos's delay or none.

    The gain is the table's: the SSP must carry it for Ecos's walk to equal this one.
    """
    def make(leg, h):
        law = ResolvedRateController(leg.replace(qlim=NO_ANGLE_LIMITS), gain=tables.CLOSED.gain, step=h)
        return ecos.OneStepDelay(law) if delayed else law

    return walk(load_robot(), gait.GAITS["tripod"], gait.WalkCommand(), built(LEG), step=step, controller=make)


@functools.cache
def ecos_walk(step):
    """Ecos on the tripod system at ``step``: the built file at 1 ms, else one written for that step."""
    if step == 1e-3:
        path = tripod_ssp()
    else:
        import tempfile

        path = str(pathlib.Path(tempfile.mkdtemp(prefix="tripod-")) / f"tripod_{step:g}.ssp")
        structure, _ = ssp.hexapod_system(load_robot(), gait.GAITS["tripod"], gait.WalkCommand(), step=step)
        ssp.write_ssp(path, structure, ssp.hexapod_fmus(built(GAIT), built(CLOSED), built(LEG)))
    return ecos.run_ssp(path)


@pytest.mark.ecos
def test_ecos_runs_the_tripod_ssp_alone_and_equals_the_delayed_master():
    """13 instances of three FMUs, 8000 steps (three gait cycles): Ecos's feet are our master's with the
    one-step delay, for all six legs; the gait FMU's targets in Ecos are the plan's."""
    s = ssp.read_ssp(tripod_ssp())
    assert len(s.components) == 13 and len({c.source for c in s.components}) == 3
    run = ecos_walk(1e-3)
    robot = load_robot()
    ref = master_walk(1e-3, True)
    plan = gait.plan_walk(robot, gait.GAITS["tripod"], gait.WalkCommand(), 1e-3)
    assert len(run.time) == 8001 and run.time[-1] == pytest.approx(3 * plan.cycle_time)
    np.testing.assert_allclose(run.time, ref.time, rtol=0, atol=1e-12)
    targets_p, targets_v = plan_columns(plan)
    np.testing.assert_allclose(run.stack([f"gait::{n}" for n in POSITIONS]), targets_p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.stack([f"gait::{n}" for n in VELOCITIES]), targets_v, rtol=0, atol=1e-9)
    foot_leg, q = feet_and_angles(run)
    np.testing.assert_allclose(to_world(robot, plan, foot_leg), ref.foot, rtol=0, atol=1e-9)
    np.testing.assert_allclose(q, ref.q, rtol=0, atol=1e-9)
    # The robot walked: the feet tracked their targets to a few mm and the body moved 3 cycles of strides.
    assert np.abs(to_world(robot, plan, foot_leg) - ref.foot_des).max() < 5e-3
    assert np.ptp(ref.foot[:, :, 0], axis=1).min() > 0.1


@pytest.mark.ecos
def test_the_gap_to_the_undelayed_walk_is_the_delay_and_halves_with_the_step():
    gaps = {}
    for h in (2e-3, 1e-3):
        run = ecos_walk(h)
        robot = load_robot()
        plan = gait.plan_walk(robot, gait.GAITS["tripod"], gait.WalkCommand(), h)
        feet = to_world(robot, plan, feet_and_angles(run)[0])
        np.testing.assert_allclose(feet, master_walk(h, True).foot, rtol=0, atol=1e-9)
        gaps[h] = float(np.abs(feet - master_walk(h, False).foot).max())
    print(f"max |foot_Ecos - foot_walk| over the six legs: {1e6 * gaps[2e-3]:.2f} um at h = 2 ms, "
          f"{1e6 * gaps[1e-3]:.2f} um at h = 1 ms")
    assert 1e-7 < gaps[1e-3] < 1e-4, gaps
    assert gaps[2e-3] / gaps[1e-3] == pytest.approx(2.0, rel=0.1), gaps


@pytest.mark.ecos
def test_cosim_ssp_command_writes_every_connector_of_the_tripod(tmp_path):
    proc = run_cli("ssp", tripod_ssp(), "--stop", "0.5", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    import csv

    with open(tmp_path / "ssp_results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    s = ssp.read_ssp(tripod_ssp())
    outputs = [f"{c.name}::{n}" for c in s.components for n, kind in c.connectors.items() if kind == "output"]
    assert len(outputs) == 36 + 6 * 3 + 6 * 6
    assert list(rows[0]) == ["time"] + outputs and len(rows) == 501
    full = ecos_walk(1e-3)
    for name in ("leg4::foot_x", "controller2::qdot_cmd_3", "gait::leg6_foot_vz_des"):
        np.testing.assert_allclose([float(r[name]) for r in rows], full[name][:501], rtol=0, atol=1e-12)


@pytest.mark.parametrize("args, fragment", [
    (["--gait", "nope"], "unknown gait 'nope'"),
    (["--stride", "500"], "cannot reach its foot target"),
    (["--gain", "1500"], "unstable with the one-step delay"),
    (["--gait-fmu", "nope.fmu"], "FMU not found"),
], ids=["gait", "reach", "gain", "fmu"])
def test_build_ssp_tripod_with_bad_input_gets_one_line_and_writes_nothing(tmp_path, args, fragment):
    import subprocess
    import sys

    out = tmp_path / "x.ssp"
    proc = subprocess.run([sys.executable, str(FMUS / "build_ssp.py"), "--system", "tripod", "--out", str(out), *args],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "error: " in lines[0] and fragment in lines[0], proc.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.ecos
def test_the_ssp_summary_gives_the_walks_advance_from_the_file_and_from_the_feet(tmp_path):
    """summary.json of the tripod system: the advance planned from the gait component's parameters alone is the
    plan's body travel; the advance the stance feet give is the same within 0.5 mm; every foot is the run's."""
    from cosim.exchange.summary import ssp_summary

    run = ecos_walk(1e-3)
    s = ssp_summary(ssp.read_ssp(tripod_ssp()), run, tripod_ssp(), "Ecos")
    plan = gait.plan_walk(load_robot(), gait.GAITS["tripod"], gait.WalkCommand(), 1e-3)
    travel = plan.body[-1, :2] - plan.body[0, :2]
    np.testing.assert_allclose(s["walk"]["planned_advance_m"], travel, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s["walk"]["stance_advance_m"], travel, rtol=0, atol=5e-4)
    assert s["walk"]["planned_distance_m"] == pytest.approx(0.2, abs=1e-3)  # 3 cycles of 40 mm strides, less the ramps
    assert sorted(s["feet"]) == [f"leg{i}" for i in range(1, 7)]
    for name, foot in s["feet"].items():
        assert foot["end_m"] == [float(run[f"{name}::foot_{a}"][-1]) for a in "xyz"]
        assert foot["max_tracking_error_m"] < 5e-3
    proc = run_cli("ssp", tripod_ssp(), "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "summary.json").read_text())["walk"] == s["walk"]
    assert (tmp_path / "feet.png").stat().st_size > 10_000
    assert "advance planned 200.0 mm, from the stance feet 200.0 mm" in proc.stdout
