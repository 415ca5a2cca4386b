"""The URDF of the hexapod, read back by an independent reader (Pinocchio's URDF parser)."""

import numpy as np
import pinocchio as pin
import pytest

from conftest import run_cli
from cosim.hexapod.robot import load_robot
from cosim.hexapod.urdf import link_inertials, urdf_text
from cosim.leg import kinematics as kin

ROBOT = load_robot()


@pytest.fixture(scope="module")
def model(dyn_fmu):
    inertials = link_inertials(dyn_fmu, ROBOT)
    return pin.buildModelFromXML(urdf_text(ROBOT, inertials)), inertials


def test_all_six_feet_equal_our_kinematics_at_random_configurations(model):
    m, _ = model
    data = m.createData()
    rng = np.random.default_rng(11)
    for _ in range(30):
        q = pin.neutral(m)
        angles = []
        for i, rl in enumerate(ROBOT.legs, 1):
            lo, hi = np.array(rl.leg.lower), np.array(rl.leg.upper)
            qi = rng.uniform(lo, hi)
            angles.append(qi)
            for j, name in enumerate(("hip", "knee", "ankle")):
                q[m.joints[m.getJointId(f"leg{i}_{name}")].idx_q] = qi[j]
        pin.framesForwardKinematics(m, data, q)
        for i, rl in enumerate(ROBOT.legs, 1):
            ours = (rl.mount.transform() @ np.append(kin.foot_position(angles[i - 1], rl.leg), 1.0))[:3]
            theirs = data.oMf[m.getFrameId(f"leg{i}_foot")].translation
            assert np.abs(ours - theirs).max() < 1e-9


def test_joints_links_limits_and_masses(model):
    m, inertials = model
    names = set(m.names)
    for i, rl in enumerate(ROBOT.legs, 1):
        for j, name in enumerate(("hip", "knee", "ankle")):
            jid = m.getJointId(f"leg{i}_{name}")
            assert f"leg{i}_{name}" in names
            iq = m.joints[jid].idx_q
            assert m.lowerPositionLimit[iq] == pytest.approx(rl.leg.qlim[j][0])
            assert m.upperPositionLimit[iq] == pytest.approx(rl.leg.qlim[j][1])
            # The link a joint turns carries the dynamic leg's body of that link.
            mass, com, inertia = inertials[i - 1][j]
            assert m.inertias[jid].mass == pytest.approx(mass, rel=1e-12)
            np.testing.assert_allclose(m.inertias[jid].lever, com, atol=1e-12)
            np.testing.assert_allclose(m.inertias[jid].inertia, inertia, atol=1e-12)
        for link in ("coxa", "femur", "tibia", "foot"):
            assert m.existFrame(f"leg{i}_{link}")
    # Pinocchio keeps a fixed root link's inertia on the universe joint (0), outside computeTotalMass.
    assert m.inertias[0].mass == pytest.approx(ROBOT.body_mass, rel=1e-12)
    legs = sum(link[0] for leg in inertials for link in leg)
    assert pin.computeTotalMass(m) == pytest.approx(legs, rel=1e-12)


@pytest.mark.fmu
def test_urdf_command_writes_the_file(tmp_path):
    out = tmp_path / "hexapod.urdf"
    r = run_cli("urdf", "--out", out)
    assert r.returncode == 0, r.stderr
    pin.buildModelFromUrdf(str(out))  # parses
    r = run_cli("urdf", "--robot", tmp_path / "missing.toml", "--out", tmp_path / "x.urdf")
    assert r.returncode == 2 and "robot file not found" in r.stderr and not (tmp_path / "x.urdf").exists()
