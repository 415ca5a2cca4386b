"""The real FMU, built from modelica/ by rumoca, run through fmpy.

These tests are what catches a silent miscompilation: every output is
compared with the independent Python forward kinematics, and every start
value and parameter a user may set is shown to change the run.
"""

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from cosim.fmi.fmu import CoSimulationFMU
from cosim.leg import kinematics as kin
from cosim.leg.description import Leg

INPUTS = ["qdot_cmd_1", "qdot_cmd_2", "qdot_cmd_3"]
OUTPUTS = ["q_1", "q_2", "q_3", "foot_x", "foot_y", "foot_z",
           "knee_x", "knee_y", "knee_z", "ankle_x", "ankle_y", "ankle_z"]
PARAMETERS = ["L1", "L2", "L3"]
STARTS = ["hip.phi", "knee.phi", "ankle.phi"]


def grid_configurations():
    """27 configurations on a 3x3x3 grid spread over the joint space, plus 13 random ones."""
    axis = np.deg2rad([-150.0, 10.0, 135.0])
    grid = np.array(np.meshgrid(axis, axis + 0.3, axis - 0.2)).reshape(3, -1).T
    rng = np.random.default_rng(7)
    return np.vstack([grid, rng.uniform(-np.pi, np.pi, size=(13, 3))])


def test_fmu_passes_fmpy_validation(leg_fmu):
    assert validate_fmu(leg_fmu) == []


def test_fmu_has_both_interfaces_and_is_fmi3(leg_fmu):
    md = read_model_description(leg_fmu)
    assert md.fmiVersion.startswith("3.")
    assert md.coSimulation is not None and md.modelExchange is not None


def test_interface_variables_have_units_descriptions_and_causality(leg_fmu):
    md = read_model_description(leg_fmu)
    by_name = {v.name: v for v in md.modelVariables}
    units = {md_unit.name for md_unit in md.unitDefinitions}
    expected = {**{n: ("input", "rad/s") for n in INPUTS},
                **{n: ("output", "rad") for n in OUTPUTS[:3]},
                **{n: ("output", "m") for n in OUTPUTS[3:]},
                **{n: ("parameter", "m") for n in PARAMETERS}}
    for name, (causality, unit) in expected.items():
        v = by_name.get(name)
        assert v is not None, f"{name} missing"
        assert v.causality == causality, name
        assert v.type == "Float64" and v.dimensions == [], f"{name} must be a scalar Float64"
        assert (v.declaredType.unit if v.declaredType is not None and v.unit is None else v.unit) == unit, name
        assert v.description and len(v.description) > 10, name
    for name in STARTS:
        v = by_name[name]
        assert v.initial == "exact" and v.unit == "rad" and v.description, name
    assert {"m", "rad", "rad/s"} <= units


@pytest.mark.parametrize("q", grid_configurations().tolist())
def test_outputs_equal_python_forward_kinematics(leg_fmu, q):
    with CoSimulationFMU(leg_fmu, start_values=dict(zip(STARTS, q))) as fmu:
        y = fmu.get(OUTPUTS)
    origins = kin.frame_origins(q)
    np.testing.assert_allclose(y[0:3], q, atol=1e-15)
    np.testing.assert_allclose(y[3:6], origins[3], atol=1e-9)
    np.testing.assert_allclose(y[6:9], origins[1], atol=1e-9)
    np.testing.assert_allclose(y[9:12], origins[2], atol=1e-9)


def test_constant_joint_speeds_integrate_exactly_and_foot_follows(leg_fmu):
    q0 = np.array(kin.STUDY_LEG.q0)
    w = np.array([0.4, -0.3, 0.25])
    h, n = 1e-3, 500
    with CoSimulationFMU(leg_fmu) as fmu:
        fmu.writer(INPUTS)(w)
        step = fmu.stepper()
        for k in range(n):
            step(k * h, h)
        y = fmu.get(OUTPUTS)
    q = q0 + w * n * h
    np.testing.assert_allclose(y[0:3], q, atol=1e-12)
    np.testing.assert_allclose(y[3:6], kin.foot_position(q), atol=1e-9)


def test_default_start_values_are_the_studys_initial_configuration(leg_fmu):
    md = read_model_description(leg_fmu)
    by_name = {v.name: v for v in md.modelVariables}
    np.testing.assert_allclose([float(by_name[n].start) for n in STARTS], kin.STUDY_LEG.q0, atol=1e-15)
    np.testing.assert_allclose([float(by_name[n].start) for n in PARAMETERS], kin.STUDY_LEG.lengths, atol=1e-15)
    with CoSimulationFMU(leg_fmu) as fmu:
        np.testing.assert_allclose(fmu.get(OUTPUTS[3:6]), kin.foot_position(kin.STUDY_LEG.q0), atol=1e-9)


@pytest.mark.parametrize("index", range(3))
def test_each_initial_angle_start_value_changes_the_run(leg_fmu, index):
    q = np.array(kin.STUDY_LEG.q0)
    q[index] += 0.3
    with CoSimulationFMU(leg_fmu, start_values={STARTS[index]: q[index]}) as fmu:
        y = fmu.get(OUTPUTS)
    np.testing.assert_allclose(y[0:3], q, atol=1e-15)
    np.testing.assert_allclose(y[3:6], kin.foot_position(q), atol=1e-9)
    assert np.linalg.norm(y[3:6] - kin.foot_position(kin.STUDY_LEG.q0)) > 1e-3


@pytest.mark.parametrize("index", range(3))
def test_each_link_length_parameter_changes_the_run(leg_fmu, index):
    L = np.array(kin.STUDY_LEG.lengths)
    L[index] = 0.12 + 0.01 * index
    q = np.deg2rad([30.0, 20.0, 60.0])
    start = {PARAMETERS[index]: L[index], **dict(zip(STARTS, q))}
    with CoSimulationFMU(leg_fmu, start_values=start) as fmu:
        y = fmu.get(OUTPUTS)
    np.testing.assert_allclose(y[3:6], kin.foot_position(q, Leg(L)), atol=1e-9)
    assert np.linalg.norm(y[3:6] - kin.foot_position(q)) > 1e-3


def test_fmpy_simulate_fmu_runs_the_fmu_on_its_own(leg_fmu):
    """Another entry point of the importer (fmpy's own master) gives the same physics."""
    inputs = np.array([(0.0, 0.2, 0.0, -0.1), (1.0, 0.2, 0.0, -0.1)],
                      dtype=[("time", float), ("qdot_cmd_1", float), ("qdot_cmd_2", float), ("qdot_cmd_3", float)])
    res = simulate_fmu(leg_fmu, fmi_type="CoSimulation", stop_time=1.0, output_interval=0.01,
                       input=inputs, output=OUTPUTS)
    q_end = np.array(kin.STUDY_LEG.q0) + np.array([0.2, 0.0, -0.1])
    np.testing.assert_allclose([res["q_1"][-1], res["q_2"][-1], res["q_3"][-1]], q_end, atol=1e-9)
    np.testing.assert_allclose([res["foot_x"][-1], res["foot_y"][-1], res["foot_z"][-1]],
                               kin.foot_position(q_end), atol=1e-9)
