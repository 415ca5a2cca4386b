"""Drawing the leg (cosim.figures.leg) and the servo torques (cosim.figures.torques) from real FMU runs."""

import pathlib

import numpy as np
import pinocchio as pin
import pytest
from PIL import Image
from test_dynamics import DYN_FMU, default_parameters, reference_model

from conftest import run_cli
from cosim import figures
from cosim.engine import master, results
from cosim.figures import leg as draw
from cosim.fmi import params as fmu_params
from cosim.leg import trajectory
from cosim.leg.description import Leg

pytestmark = pytest.mark.fmu  # draws runs of the built FMUs


@pytest.fixture(scope="module")
def dyn_run():
    if not DYN_FMU.is_file():
        pytest.fail(f"{DYN_FMU} is missing: run 'make fmu' (make test does it)")
    return master.simulate(str(DYN_FMU), lambda p0: trajectory.step_cycle(p0, 0.04, 0.04, 0.02, 0.3, 1), step=2e-3)


def test_centres_of_mass_drawn_where_pinocchio_puts_them(dyn_run):
    from fmpy import read_model_description

    md = read_model_description(str(DYN_FMU))
    P = default_parameters(md)
    coms = fmu_params.body_coms(str(DYN_FMU))
    np.testing.assert_array_equal(coms[1], [P["rc_2_x"], P["rc_2_y"], P["rc_2_z"]])
    model = reference_model(dict(P, rc_1_y=0.01, rc_2_z=-0.008, rc_3_y=0.005))
    coms = np.array([[model.inertias[j].lever[k] for k in range(3)] for j in (1, 2, 3)])
    data = model.createData()
    for q in np.random.default_rng(4).uniform(-np.pi, np.pi, (20, 3)):
        pin.forwardKinematics(model, data, q)
        ref = np.array([data.oMi[j].act(model.inertias[j].lever) for j in (1, 2, 3)])
        np.testing.assert_allclose(fmu_params.com_positions(q, Leg((P["L1"], P["L2"], P["L3"])), coms), ref, atol=1e-15)


def test_body_coms_is_none_for_the_kinematic_leg(leg_fmu):
    assert fmu_params.body_coms(leg_fmu) is None


def test_leg_figures_and_animation_are_written_from_the_run(dyn_run, tmp_path):
    written = results.write_results(dyn_run, tmp_path, writers=figures.run_writers(plot=True, draw_leg=True))
    names = sorted(pathlib.Path(p).name for p in written)
    assert names == ["foot_path.png", "foot_path.svg", "leg.gif", "leg.html", "leg_stills.png", "results.csv",
                     "summary.json", "torques.png"]
    gif = Image.open(tmp_path / "leg.gif")
    assert gif.n_frames == len(draw.instants(dyn_run, 30)) and gif.info["loop"] == 0
    first = np.asarray(gif.convert("RGB"))
    gif.seek(gif.n_frames // 2)
    middle = np.asarray(gif.convert("RGB"))
    assert np.mean(np.any(first != middle, axis=-1)) > 0.005  # the leg moves between frames
    stills = Image.open(tmp_path / "leg_stills.png")
    assert stills.size[0] > 1000
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_draw_leg_puts_the_links_between_the_fmu_joint_origins(dyn_run):
    import matplotlib.pyplot as plt

    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    k = len(dyn_run.time) // 2
    pts = np.array([np.zeros(3), dyn_run.knee[k], dyn_run.ankle[k], dyn_run.foot[k]])
    draw.draw_leg(ax, dyn_run.q[k], Leg(dyn_run.meta["lengths_m"]), frames=True, points=pts, base=False)
    # Joint markers (3) and the foot marker sit on the FMU's joint origins, in mm.
    markers = np.array([c._offsets3d for c in ax.collections if hasattr(c, "_offsets3d")])[:4, :, 0]
    np.testing.assert_allclose(markers, 1e3 * pts, atol=1e-9)
    # Lines: three joint axes, then the triads of frames 0..3 (x, y, z each). Frame 3's
    # x axis points along link 3, from the ankle to the foot, as DH puts it.
    x3 = np.array(ax.lines[3 + 9].get_data_3d()).T
    along = (x3[1] - x3[0]) / np.linalg.norm(x3[1] - x3[0])
    link3 = (pts[3] - pts[2]) / np.linalg.norm(pts[3] - pts[2])
    np.testing.assert_allclose(along, link3, atol=1e-9)
    np.testing.assert_allclose(x3[0], 1e3 * pts[3], atol=1e-9)
    plt.close(fig)


def test_torque_figure_only_for_a_dynamic_run(leg_fmu, tmp_path):
    ideal = master.simulate(leg_fmu, lambda p0: trajectory.stroke(p0, 0.01, 0.02), step=1e-3)
    assert not results.has_torques(ideal)
    written = results.write_results(ideal, tmp_path, writers=figures.run_writers(plot=True))
    assert "torques.png" not in [pathlib.Path(p).name for p in written]
    # The servo's datasheet (MG996R: 11 kgf cm at 6 V, i.e. 11 * 9.80665e-2 N m), which the model rounds to
    # 10 mN m; and the FMU's start values as fmpy reads them, not through fmu_params.
    from fmpy import read_model_description

    starts = {v.name: float(v.start) for v in read_model_description(str(DYN_FMU)).modelVariables if v.start}
    stall = fmu_params.stall_torques(str(DYN_FMU))
    np.testing.assert_array_equal(stall, [starts[f"tau_stall_{j}"] for j in (1, 2, 3)])
    np.testing.assert_allclose(stall, 11 * 9.80665e-2, atol=5e-3)


def test_cli_draws_the_leg_of_the_dynamic_fmu(tmp_path):
    out = tmp_path / "out"
    proc = run_cli("simulate", "--fmu", DYN_FMU, "--scenario", "stroke", "--stroke", 10, "--out", out,
                   "--quiet", "--draw-leg")
    assert proc.returncode == 0, proc.stderr
    assert "peak torque" in proc.stdout and "time at the limit" in proc.stdout
    assert {"leg.gif", "leg_stills.png", "torques.png"} <= {p.name for p in out.iterdir()}
