"""The dynamic robot FMU against MuJoCo, an independent engine built from our URDF (tests/mujoco_robot.py).

Both run the same walk plan, the same leg controllers and the same posture loop
(cosim.hexapod.dynamic_walk, its plant swapped); what differs is the physics: MuJoCo's rigid-body
dynamics, its soft contact and elliptic friction cone, the servos' PI loops stepped with it.
"""

import numpy as np
import pytest

from conftest import FMU_PATHS, built
from cosim.hexapod import dynamic_walk, gait, robot_plant
from cosim.hexapod.gait import plan_walk
from cosim.hexapod.robot import load_robot

mujoco_robot = pytest.importorskip("mujoco_robot")

pytestmark = pytest.mark.fmu

ROBOT = load_robot()
TRIPOD = gait.GAITS["tripod"]


@pytest.fixture(scope="module")
def robot_fmu():
    return built(FMU_PATHS["HexapodRobotDynamic"])


@pytest.fixture(scope="module")
def mujoco_model(dyn_fmu):
    plan = plan_walk(ROBOT, TRIPOD, gait.WalkCommand(), 1e-3)
    impedance = mujoco_robot.calibrated_impedance(ROBOT, dyn_fmu, robot_plant.robot_start_values(ROBOT, plan))
    return mujoco_robot.build_model(ROBOT, dyn_fmu, impedance=impedance)


def stand(plant_factory, seconds=1.5):
    plan = plan_walk(ROBOT, TRIPOD, gait.WalkCommand(), 1e-3)
    with plant_factory(robot_plant.robot_start_values(ROBOT, plan)) as plant:
        for k in range(round(seconds / 1e-3)):
            plant.step(k * 1e-3, 1e-3)
        return dict(zip(robot_plant.READ, plant.read()))


def test_standing_forces_per_foot_agree_within_one_percent(robot_fmu, mujoco_model):
    ours = stand(lambda sv: robot_plant.FMUPlant(robot_fmu, sv))
    theirs = stand(lambda sv: mujoco_robot.MujocoPlant(mujoco_model, sv))
    f_ours = np.array([ours[f"leg{i}_f_z"] for i in range(1, 7)])
    f_theirs = np.array([theirs[f"leg{i}_f_z"] for i in range(1, 7)])
    np.testing.assert_allclose(f_ours, f_theirs, rtol=0.01)
    # The same compliance (MuJoCo's impedance calibrated to our stiffness): the same sag.
    assert ours["body_z"] == pytest.approx(theirs["body_z"], abs=5e-5)


@pytest.fixture(scope="module")
def tripod_walks(robot_fmu, mujoco_model):
    command = gait.WalkCommand(cycles=3)
    ours = dynamic_walk.walk_dynamic(ROBOT, TRIPOD, command, robot_fmu)
    theirs = dynamic_walk.walk_dynamic(ROBOT, TRIPOD, command, robot_fmu,
                                       plant=lambda sv: mujoco_robot.MujocoPlant(mujoco_model, sv))
    return ours.dynamic_summary(), theirs.dynamic_summary()


@pytest.mark.slow
def test_tripod_advance_per_cycle_agrees_within_three_percent(tripod_walks):
    ours, theirs = tripod_walks
    assert ours["advance_per_cycle_m"] == pytest.approx(theirs["advance_per_cycle_m"], rel=0.03)


@pytest.mark.slow
def test_tripod_peak_torques_agree(tripod_walks):
    """Peak servo torques per joint over a three-cycle tripod walk, ours against MuJoCo's: every joint within 10 %.

    The plan sets the swing feet straight down (its lift fraction): a foot that lands early, as the body sags,
    lands without sliding. A foot that lands while it still moves forward is stuck with a stretch the two
    friction laws keep differently (ours a spring that creeps back in about a second, MuJoCo's constraint
    without history); without the lift fraction the front knees differ by about 20 %.
    """
    ours, theirs = tripod_walks
    for a, b in zip(ours["joints"], theirs["joints"]):
        assert (a["leg"], a["joint"]) == (b["leg"], b["joint"])
        assert a["peak_torque_Nm"] == pytest.approx(b["peak_torque_Nm"], rel=0.10), a
