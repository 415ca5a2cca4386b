"""libcosim (the Open Simulation Platform's engine, PyPI libcosimpy) as a third engine beside fmpy and Ecos.

libcosim loads FMI 2.0 only: it runs the FMI 2 builds of fmus/fmi2/. Its
results are compared with two independent engines, Ecos (on the same SSP
file) and our master (with Ecos's and libcosim's one-step delay,
cosim.exchange.ecos.OneStepDelay), on whole runs.
"""

import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, run_cli
from cosim.control import InverseJacobianController
from cosim.engine import master
from cosim.exchange import ecos, libcosim, ssp
from cosim.fmi import leg_fmu as leg_names
from cosim.leg import trajectory
from cosim.leg.description import STUDY_LEG

pytestmark = pytest.mark.fmu

FMI2 = ROOT / "fmus" / "fmi2"
STROKE_SSP2 = FMI2 / "HexapodLegStroke.ssp"
H = 1e-3
FOOT = [f"leg::{n}" for n in leg_names.FOOT]
ANGLES = [f"leg::{n}" for n in leg_names.JOINT_ANGLES]
CMDS = [f"controller::{c}" for c in leg_names.COMMANDS]


def built(path):
    if not path.is_file():
        pytest.fail(f"{path} is missing: run 'make fmu' and 'make ssp' (make test does both)")
    return str(path)


def delayed_master(direction=(1.0, 0.0, 0.0), fmu=FMI2 / "HexapodLeg.fmu"):
    controller = ecos.OneStepDelay(InverseJacobianController(STUDY_LEG))
    return master.simulate(built(fmu), lambda p0: trajectory.stroke(p0, 0.04, 0.02, direction=direction),
                           step=H, leg=STUDY_LEG, controller=controller)


@pytest.mark.ecos
def test_libcosim_runs_the_fmi2_stroke_ssp_as_ecos_and_our_master_do():
    ids = FOOT + ANGLES + CMDS
    run = libcosim.run_ssp(built(STROKE_SSP2), identifiers=ids)
    other = ecos.run_ssp(built(STROKE_SSP2), identifiers=ids)
    ours = delayed_master()
    assert len(run.time) == 2001
    np.testing.assert_allclose(run.time, ours.time, rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.stack(FOOT + ANGLES), other.stack(FOOT + ANGLES), rtol=0, atol=1e-9)
    np.testing.assert_allclose(run.stack(FOOT), ours.foot, rtol=0, atol=1e-9)
    np.testing.assert_allclose(run.stack(ANGLES), ours.q, rtol=0, atol=1e-9)
    # libcosim samples the controller right after its step, before the connections pass on the leg's new
    # angles: its row k is the command applied over [t_k, t_k+1], Ecos's row k - 1 (Ecos reads after them).
    np.testing.assert_allclose(run.stack(CMDS)[1:], other.stack(CMDS)[:-1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(run.stack(CMDS)[:-1], ours.qdot_cmd[:-1], rtol=0, atol=1e-9)
    assert np.linalg.norm(run.stack(FOOT)[-1] - run.stack(FOOT)[0]) == pytest.approx(0.04, abs=1e-4)


def test_the_one_leg_closed_loop_connected_in_libcosim_is_our_masters():
    """Leg, controller and trajectory FMUs wired by libcosim's own connections (no SSP file), a slanted stroke."""
    direction = (1.0, 1.0, -0.5)
    structure = ssp.closed_loop(step=H, duration=2.0, direction=direction)
    fmus = {"leg": built(FMI2 / "HexapodLeg.fmu"), "controller": built(FMI2 / "HexapodLegController.fmu"),
            "trajectory": built(FMI2 / "HexapodLegStrokeTrajectory.fmu")}
    run = libcosim.run_system(structure, fmus, identifiers=FOOT + ANGLES)
    ours = delayed_master(direction)
    np.testing.assert_allclose(run.stack(FOOT), ours.foot, rtol=0, atol=1e-9)
    np.testing.assert_allclose(run.stack(ANGLES), ours.q, rtol=0, atol=1e-9)
    moved = run.stack(FOOT)[-1] - run.stack(FOOT)[0]
    np.testing.assert_allclose(moved / np.linalg.norm(moved), np.array(direction) / np.linalg.norm(direction),
                               atol=1e-3)


def test_the_ssp_command_runs_libcosim_and_writes_its_run(tmp_path):
    proc = run_cli("ssp", built(STROKE_SSP2), "--engine", "libcosim", "--stop", "0.5", "--out", tmp_path / "o")
    assert proc.returncode == 0, proc.stderr
    assert "in libcosim: 500 steps to t = 0.5 s" in proc.stdout
    data = np.genfromtxt(tmp_path / "o" / "ssp_results.csv", delimiter=",", names=True)
    run = libcosim.run_ssp(built(STROKE_SSP2), stop=0.5)
    np.testing.assert_array_equal(data["legfoot_x"], run["leg::foot_x"])


def test_an_fmi3_ssp_in_libcosim_is_one_line_naming_the_file_and_version():
    proc = run_cli("ssp", built(ROOT / "fmus" / "HexapodLegStroke.ssp"), "--engine", "libcosim", "--out",
                   "/nonexistent/never-written")
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert "HexapodLegStroke.ssp" in lines[0] and "FMI 3.0" in lines[0] and "FMI 1.0 and 2.0 only" in lines[0]


def test_a_failed_load_is_one_line_never_a_segfault(tmp_path):
    """rumoca's unrepaired FMI 2 leg: FMI Library refuses it, libcosimpy returns a NULL slave."""
    rumoca = pytest.importorskip("rumoca")
    compiled = rumoca.Session().load(str(ROOT / "modelica" / "HexapodLeg" / "package.mo"), model="HexapodLeg.Leg")
    src = tmp_path / "raw"
    compiled.codegen("fmi2").save_all(str(src))
    subprocess.run(["sh", "build.sh"], cwd=src, check=True, capture_output=True)
    raw = next(src.glob("*.fmu"))
    sspfile = tmp_path / "raw.ssp"
    ssp.write_ssp(sspfile, ssp.closed_loop(step=H, duration=0.01), {
        "leg": str(raw), "controller": built(FMI2 / "HexapodLegController.fmu"),
        "trajectory": built(FMI2 / "HexapodLegStrokeTrajectory.fmu")})
    proc = run_cli("ssp", sspfile, "--engine", "libcosim", "--out", tmp_path / "o")
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, (proc.returncode, proc.stderr)
    assert "cannot load" in lines[0] and "HexapodLeg" in lines[0], lines[0]
    # The same load in-process, beside a good one: an error, and the process goes on.
    code = ("from cosim.exchange import libcosim\n"
            "lib = libcosim.libcosimpy(); ex = lib.Execution.from_step_size(step_size=1000000)\n"
            f"print(libcosim.load_slave(ex, {built(FMI2 / 'HexapodLeg.fmu')!r}, 'good', lib))\n"
            "try:\n"
            f"    libcosim.load_slave(ex, {str(raw)!r}, 'bad', lib)\n"
            "except libcosim.LibcosimError as exc:\n"
            "    print('refused:', exc)\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[0] == "0" and proc.stdout.splitlines()[1].startswith("refused: libcosim cannot load")


def test_libcosim_refuses_an_fmi3_fmu_before_loading_it():
    with pytest.raises(libcosim.LibcosimError, match=r"HexapodLeg\.fmu is an FMI 3\.0 FMU; libcosim runs FMI 1\.0"):
        libcosim.check_fmi_version(built(ROOT / "fmus" / "HexapodLeg.fmu"))


@pytest.mark.ecos
@pytest.mark.slow
def test_libcosim_runs_the_fmi2_tripod_ssp_as_ecos_does():
    """13 instances of the gait, closed controller and leg FMUs; libcosim's feet are Ecos's."""
    ids = [f"leg{i}::{n}" for i in range(1, 7) for n in leg_names.FOOT]
    run = libcosim.run_ssp(built(FMI2 / "HexapodTripod.ssp"), identifiers=ids)
    other = ecos.run_ssp(built(FMI2 / "HexapodTripod.ssp"), identifiers=ids)
    assert len(run.time) == len(other.time) > 4000
    np.testing.assert_allclose(run.stack(ids), other.stack(ids), rtol=0, atol=1e-9)
    assert np.ptp(run.stack(ids), axis=0).max() > 0.03  # the feet walk


def test_libcosim_runs_the_dynamic_leg_in_the_stroke_loop_as_our_master_does():
    structure = ssp.closed_loop(step=H, duration=1.0)
    fmus = {"leg": built(FMI2 / "HexapodLegDynamic.fmu"), "controller": built(FMI2 / "HexapodLegController.fmu"),
            "trajectory": built(FMI2 / "HexapodLegStrokeTrajectory.fmu")}
    run = libcosim.run_system(structure, fmus, identifiers=FOOT + ANGLES)
    controller = ecos.OneStepDelay(InverseJacobianController(STUDY_LEG))
    ours = master.simulate(fmus["leg"], lambda p0: trajectory.stroke(p0, 0.04, 0.02), step=H, duration=1.0,
                           leg=STUDY_LEG, controller=controller)
    np.testing.assert_allclose(run.stack(FOOT), ours.foot, rtol=0, atol=1e-9)
    np.testing.assert_allclose(run.stack(ANGLES), ours.q, rtol=0, atol=1e-9)
