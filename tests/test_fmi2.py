"""The FMI 2.0 builds (fmus/fmi2/): rumoca's output repaired, checked by two importers, and the same numbers as FMI 3.

Each repair of fmus/fmi2_repair.py is shown to be needed (rumoca's raw output
breaks its rule) and sufficient (the built FMU keeps every rule, fmpy's
validation reports nothing, FMI Library as libcosim uses it logs no error).
The runs compare the two builds of one Modelica class through our driver
(fmpy's FMU3Slave and FMU2Slave): different generated C, different FMI
calls, the same numbers to 1e-12. That the FMI 3 numbers are right is
checked against independent computations elsewhere (test_exchange.py,
test_dynamics.py, test_controller.py).
"""

import importlib.util
import re
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from conftest import ROOT, run_cli
from cosim import tables
from cosim.control import InverseJacobianController
from cosim.engine import master
from cosim.exchange import ecos
from cosim.fmi import leg_fmu as leg_names
from cosim.fmi.fmu import CoSimulationFMU, read_model_description
from cosim.leg import trajectory

pytestmark = pytest.mark.fmu

FMUS2 = [f for f in tables.FMUS if f.fmi2]
H = 1e-3


def _repair_module():
    spec = importlib.util.spec_from_file_location("fmi2_repair", ROOT / "fmus" / "fmi2_repair.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


repair = _repair_module()


def built(rel):
    path = ROOT / rel
    if not path.is_file():
        pytest.fail(f"{rel} is missing: run 'make fmu' (make test does it)")
    return str(path)


def raw_model_description(model, tmp_path):
    """rumoca's own FMI 2 modelDescription.xml of ``model``, unrepaired."""
    rumoca = pytest.importorskip("rumoca")
    compiled = rumoca.Session().load(str(ROOT / "modelica" / "HexapodLeg" / "package.mo"), model=model)
    compiled.codegen("fmi2").save_all(str(tmp_path))
    return (tmp_path / "modelDescription.xml").read_text(encoding="utf-8")


# -- the repairs -----------------------------------------------------------------------------------

def test_the_table_names_an_fmi2_build_of_every_leg_model():
    assert {f.name for f in FMUS2} >= {"HexapodLeg", "HexapodLegController", "HexapodLegStrokeTrajectory",
                                       "HexapodLegDynamic", "HexapodLegGait", "HexapodLegClosedController"}
    assert all(f.path2 == f"fmus/fmi2/{f.name}.fmu" for f in FMUS2)
    mk = (ROOT / "fmus" / "fmus.mk").read_text()
    assert all(f"MODEL.{f.path2} := {f.model}" in mk for f in FMUS2)


@pytest.mark.parametrize("model,rules", [
    ("HexapodLeg.Leg", {"derivative", "no-start-on-calculated", "unit-definitions", "initial-unknowns"}),
    ("HexapodLeg.Controller", {"no-start-on-calculated", "unit-definitions", "initial-unknowns", "no-empty-lists"}),
])
def test_rumocas_raw_output_breaks_the_rules_the_repairs_restore(model, rules, tmp_path):
    raw = raw_model_description(model, tmp_path)
    broken = {p.split(":")[0] for p in repair.check_model_description(raw)}
    assert broken == rules
    assert broken <= {name for name, _ in repair.REPAIRS}
    assert repair.check_model_description(repair.repair_model_description(raw)) == []


def test_the_derivative_attribute_points_at_the_state(tmp_path):
    import xml.etree.ElementTree as ET

    root = ET.fromstring(repair.repair_model_description(raw_model_description("HexapodLeg.Leg", tmp_path)))
    variables = root.findall("ModelVariables/ScalarVariable")
    ders = [variables[int(u.get("index")) - 1] for u in root.findall("ModelStructure/Derivatives/Unknown")]
    assert [v.get("name") for v in ders] == ["der(hip.phi)", "der(knee.phi)", "der(ankle.phi)"]
    for v in ders:
        state = variables[int(v.find("Real").get("derivative")) - 1]
        assert f"der({state.get('name')})" == v.get("name")


def test_the_check_can_fail():
    text = (zipfile.ZipFile(built("fmus/fmi2/HexapodLeg.fmu")).read("modelDescription.xml").decode())
    assert repair.check_model_description(text) == []
    broken = re.sub(r'<Unit name="rad"\s*/>', "", text.replace(' derivative="', ' notderivative="', 1), count=1)
    problems = repair.check_model_description(broken)
    assert {p.split(":")[0] for p in problems} == {"derivative", "unit-definitions"}, problems


def test_the_forward_euler_step_is_replaced_by_the_fmi3_integrator(tmp_path):
    rumoca = pytest.importorskip("rumoca")
    compiled = rumoca.Session().load(str(ROOT / "modelica" / "HexapodLeg" / "package.mo"), model="HexapodLeg.Leg")
    compiled.codegen("fmi2").save_all(str(tmp_path / "2"))
    compiled.codegen("fmi3").save_all(str(tmp_path / "3"))
    c2 = next((tmp_path / "2" / "sources").glob("*.c")).read_text()
    c3 = next((tmp_path / "3" / "sources").glob("*.c")).read_text()
    out = repair.replace_do_step(c2, c3)
    assert "forward Euler" in c2 and "forward Euler" not in out.split("fmi2DoStep(")[-1].split("\n}\n")[0]
    assert "return rk45_integrate(m, currentCommunicationPoint" in out
    with pytest.raises(repair.RepairError, match="no forward-Euler fmi2DoStep"):
        repair.replace_do_step(out, c3)


@pytest.mark.parametrize("fmu", FMUS2, ids=lambda f: f.name)
def test_every_fmi2_build_validates_in_fmpy_and_loads_cleanly_in_fmi_library(fmu):
    from cosim.exchange.libcosim import fmil_errors

    path = built(fmu.path2)
    assert validate_fmu(path) == []
    md = read_model_description(path)
    assert md.fmiVersion == "2.0" and md.coSimulation is not None
    assert repair.check_model_description(zipfile.ZipFile(path).read("modelDescription.xml").decode()) == []
    assert fmil_errors(path) == []
    # Same interface as the FMI 3 build: every FMI 3 scalar variable is there under its name and causality.
    v3 = {v.name: v.causality for v in read_model_description(built(fmu.path)).modelVariables}
    v2 = {v.name: v.causality for v in md.modelVariables}
    assert {n: c for n, c in v3.items() if c in ("input", "output", "parameter")} \
        == {n: c for n, c in v2.items() if c in ("input", "output", "parameter")}


def test_fmi_library_logs_what_rumocas_raw_output_breaks(tmp_path):
    """The clean-log check can fail: the same model built without the repairs is refused."""
    from cosim.exchange.libcosim import fmil_errors

    raw_model_description("HexapodLeg.Leg", tmp_path)
    proc = subprocess.run(["sh", "build.sh"], cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    errors = fmil_errors(next(tmp_path.glob("*.fmu")))
    assert any("does not specify the state variable" in e for e in errors), errors
    assert any("initial='calculated'" in e for e in errors), errors


def test_a_built_fmu_that_breaks_a_rule_fails_the_build_in_one_line(tmp_path, capsys):
    """build_fmu's last check (check_fmi2) on rumoca's unrepaired leg: exit status 2, one line naming the rule."""
    spec = importlib.util.spec_from_file_location("build_fmu", ROOT / "fmus" / "build_fmu.py")
    build_fmu = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build_fmu)
    raw_model_description("HexapodLeg.Leg", tmp_path)
    subprocess.run(["sh", "build.sh"], cwd=tmp_path, check=True, capture_output=True)
    sys.path.insert(0, str(ROOT / "fmus"))
    try:
        with pytest.raises(SystemExit) as exit_:
            build_fmu.check_fmi2(str(next(tmp_path.glob("*.fmu"))), "HexapodLeg.Leg")
    finally:
        sys.path.remove(str(ROOT / "fmus"))
    assert exit_.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "HexapodLeg.Leg breaks a rule after the repairs: derivative:" in lines[0], lines


def test_build_fmu_fails_in_one_line_when_rumoca_cannot_emit_fmi2(tmp_path):
    """The UsersGuide's smallest model rumoca's FMI 2 target cannot emit: any use of time."""
    package = tmp_path / "P"
    package.mkdir()
    (package / "package.mo").write_text("package P\n  model Clock\n    output Real y;\n  equation\n    y = time;\n"
                                        "  end Clock;\nend P;\n")
    out = tmp_path / "Clock.fmu"
    proc = subprocess.run([sys.executable, str(ROOT / "fmus" / "build_fmu.py"), "--package", str(package / "package.mo"),
                           "--model", "P.Clock", "--fmi", "2", "--out", str(out)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "as FMI 2.0" in lines[0] and "`time`" in lines[0], proc.stderr
    assert not out.exists()


# -- the same numbers ------------------------------------------------------------------------------

def both(name):
    f = tables.fmu(name)
    return built(f.path), built(f.path2)


def free_run(path, names, n):
    """The outputs ``names`` of the FMU at ``path`` over ``n`` steps of H with no inputs set, shape (n + 1, len(names))."""
    with CoSimulationFMU(path) as fmu:
        read, step = fmu.reader(names), fmu.stepper()
        rows = [read()]
        for k in range(n):
            step(k * H, H)
            rows.append(read())
    return np.array(rows)


@pytest.mark.parametrize("scenario", ["stroke", "step"])
def test_the_kinematic_leg_gives_the_same_run_in_both_versions(scenario):
    make = {"stroke": lambda p0: trajectory.stroke(p0),
            "step": lambda p0: trajectory.step_cycle(p0)}[scenario]
    runs = [master.simulate(p, make, step=H, controller="closed") for p in both("HexapodLeg")]
    assert len(runs[0].time) > 1000
    for a in ("foot", "q", "qdot_cmd"):
        np.testing.assert_allclose(getattr(runs[1], a), getattr(runs[0], a), rtol=0, atol=1e-12)


def test_the_dynamic_legs_servo_run_is_the_same_in_both_versions():
    """The stroke on the dynamic leg (servos, torque limits, RK45 inside each step): FMI 2's step is FMI 3's."""
    runs = [master.simulate(p, lambda p0: trajectory.stroke(p0), step=H, controller="closed")
            for p in both("HexapodLegDynamic")]
    for a in ("foot", "q", "qdot_cmd"):
        np.testing.assert_allclose(getattr(runs[1], a), getattr(runs[0], a), rtol=0, atol=1e-12)
    # Not trivially equal: the run moves the foot the stroke's 40 mm, against gravity.
    assert np.linalg.norm(runs[0].foot[-1] - runs[0].foot[0]) == pytest.approx(0.04, abs=2e-3)


@pytest.mark.parametrize("name", ["HexapodLegController", "HexapodLegClosedController"])
def test_the_controller_fmus_give_the_same_commands_in_both_versions(name):
    paths = both(name)
    md = read_model_description(paths[0])
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    rng = np.random.default_rng(3)
    q = rng.uniform([-1.0, 0.2, 0.5], [1.0, 1.2, 2.5], size=(300, 3))
    X = np.column_stack([q, rng.uniform(-0.05, 0.05, size=(300, len(inputs) - 3))])
    assert inputs[:3] == ["q_1", "q_2", "q_3"]
    Y = []
    for p in paths:
        with CoSimulationFMU(p) as fmu:
            write, read, step = fmu.writer(inputs), fmu.reader(outputs), fmu.stepper()
            rows = []
            for k, x in enumerate(X):
                write(x)
                step(k * H, H)
                rows.append(read())
            Y.append(np.array(rows))
    assert np.abs(Y[0][:, :3]).max() > 0.1  # commands that move
    np.testing.assert_allclose(Y[1], Y[0], rtol=0, atol=1e-12)


def test_the_stroke_trajectory_is_the_same_in_both_versions_and_ends_on_the_stroke():
    paths = both("HexapodLegStrokeTrajectory")
    names = [f"foot_{a}_des" for a in "xyz"] + [f"foot_v{a}_des" for a in "xyz"]
    Y = [free_run(p, names, 2000) for p in paths]
    np.testing.assert_allclose(Y[1], Y[0], rtol=0, atol=1e-12)
    t = np.arange(2001) * H
    # The independent computation: 40 mm along +x at 20 mm/s, holding the end from t = 2 s.
    np.testing.assert_allclose(Y[0][:, 0] - Y[0][0, 0], np.minimum(0.02 * t, 0.04), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(Y[0][:, 3], np.where(t < 2.0 - 1e-9, 0.02, 0.0))


@pytest.mark.ecos
def test_ecos_runs_the_fmi2_stroke_ssp_as_it_runs_the_fmi3_one():
    ids = ["leg::foot_x", "leg::foot_y", "leg::foot_z", "leg::q_1", "leg::q_2", "leg::q_3"]
    r2 = ecos.run_ssp(built("fmus/fmi2/HexapodLegStroke.ssp"), identifiers=ids)
    r3 = ecos.run_ssp(built("fmus/HexapodLegStroke.ssp"), identifiers=ids)
    np.testing.assert_allclose(r2.stack(ids), r3.stack(ids), rtol=0, atol=1e-12)
    delayed = master.simulate(built("fmus/fmi2/HexapodLeg.fmu"), lambda p0: trajectory.stroke(p0), step=H,
                              controller=ecos.OneStepDelay(InverseJacobianController(leg_names.leg_from_fmu(
                                  built("fmus/fmi2/HexapodLeg.fmu")))))
    np.testing.assert_allclose(r2.stack(ids[:3]), delayed.foot, rtol=0, atol=1e-9)


@pytest.mark.ecos
def test_ecos_runs_the_fmi2_leg_fmus_as_our_driver_does():
    from test_exchange import command_profile

    U = command_profile(300)
    outputs = list(leg_names.JOINT_ANGLES + leg_names.FOOT)
    for name in ("HexapodLeg", "HexapodLegDynamic"):
        p2 = both(name)[1]
        run = ecos.run_fmu(p2, {c: U[:, i] for i, c in enumerate(leg_names.COMMANDS)}, outputs, H, len(U))
        with CoSimulationFMU(p2) as fmu:
            read, write, step = fmu.reader(outputs), fmu.writer(list(leg_names.COMMANDS)), fmu.stepper()
            Y = [read()]
            for k, u in enumerate(U):
                write(u)
                step(k * H, H)
                Y.append(read())
        np.testing.assert_allclose(run.stack(outputs), np.array(Y), rtol=0, atol=1e-9)


def test_simulate_runs_an_fmi2_leg_from_the_command_line(tmp_path):
    proc = run_cli("simulate", "--fmu", built("fmus/fmi2/HexapodLeg.fmu"), "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr


def test_the_gait_is_the_same_in_both_versions_over_the_default_walk():
    paths = both("HexapodLegGait")
    md = read_model_description(paths[0])
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    Y = [free_run(p, names, 8000) for p in paths]
    assert np.ptp(Y[0], axis=0).max() > 0.03  # the feet move their stride
    np.testing.assert_allclose(Y[1], Y[0], rtol=0, atol=1e-12)


@pytest.mark.ecos
@pytest.mark.slow
def test_ecos_runs_the_fmi2_tripod_ssp_as_it_runs_the_fmi3_one():
    structure = __import__("cosim.exchange.ssp", fromlist=["ssp"]).read_ssp(built("fmus/fmi2/HexapodTripod.ssp"))
    ids = [f"leg{i}::{n}" for i in range(1, 7) for n in leg_names.FOOT] + ["gait::leg1_foot_x_des"]
    r2 = ecos.run_ssp(built("fmus/fmi2/HexapodTripod.ssp"), identifiers=ids)
    r3 = ecos.run_ssp(built("fmus/HexapodTripod.ssp"), identifiers=ids)
    assert len(r2.time) == round(structure.stop / structure.step) + 1
    np.testing.assert_allclose(r2.stack(ids), r3.stack(ids), rtol=0, atol=1e-12)


def test_the_fmi2_model_exchange_interface_integrates_what_co_simulation_steps():
    """Model Exchange (fmpy's CVode, tight tolerance) and Co-Simulation (the FMU's RK45) of the FMI 2 dynamic
    leg sagging under gravity from rest with zero speed commands: the same motion to the CS tolerance."""
    import fmpy

    path = both("HexapodLegDynamic")[1]
    names = list(leg_names.JOINT_ANGLES)
    me = fmpy.simulate_fmu(path, fmi_type="ModelExchange", stop_time=0.5, output_interval=0.01, output=names,
                           relative_tolerance=1e-8)
    cs = fmpy.simulate_fmu(path, fmi_type="CoSimulation", stop_time=0.5, output_interval=0.01, output=names)
    assert abs(me["q_2"][-1] - me["q_2"][0]) > 1e-4  # it moves
    for n in names:
        np.testing.assert_allclose(me[n], cs[n], rtol=0, atol=1e-7)
