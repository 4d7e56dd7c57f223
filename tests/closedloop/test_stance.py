"""The robot's way back to its start stance: the reference, and its execution in MuJoCo."""

from __future__ import annotations

import numpy as np
import pytest

from e2h.closedloop.execute import StanceReturn
from e2h.closedloop.settings import ReturnStanceSettings
from e2h.closedloop.stance import return_duration, return_reference, stance_qpos
from e2h.control.env import TienKungEnv
from e2h.control.settings import ControlSettings
from e2h.robot.model import RobotModel
from e2h.robot.spec import tienkung_lite

DT = 0.02


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel.load(tienkung_lite(), ControlSettings().env.sim_dt)


def bent_pose(robot: RobotModel, offset_rad: float = 0.4) -> np.ndarray:
    """The stand moved 1.5 m, turned 90°, one joint ``offset_rad`` off."""
    qpos = stance_qpos(robot, robot.default_qpos())
    qpos[:2] += [1.5, -0.5]
    qpos[3:7] = [np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)]
    qpos[robot.joint_qpos[3]] += offset_rad
    return qpos


def test_the_way_back_ends_at_the_stand_where_the_robot_is(robot):
    start = bent_pose(robot)
    ref = return_reference(robot, start, DT, joint_speed_rad_s=0.5, settle_s=0.4, min_s=0.5)
    np.testing.assert_allclose(ref.qpos[0], start, atol=1e-9)
    end = ref.qpos[-1]
    np.testing.assert_allclose(end[robot.joint_qpos], robot.spec.default_pose, atol=1e-9)
    np.testing.assert_allclose(end[:2], start[:2])                 # where it stands
    np.testing.assert_allclose(np.abs(end[3:7] @ start[3:7]), 1.0, atol=1e-9)  # its heading
    # 0.4 rad at 0.5 rad/s = 0.8 s of motion, then 0.4 s still
    assert ref.duration == pytest.approx(0.8 + 0.4, abs=DT)
    assert np.abs(ref.qvel[-int(0.4 / DT):]).max() < 1e-9
    assert return_duration(robot, start, 10.0, min_s=0.5) == 0.5


def test_the_controller_executes_the_way_back_and_it_is_timed(robot):
    control = ControlSettings()

    def make_env(refs):
        return TienKungEnv(references=refs, settings=control, randomize=False,
                           random_start=False)

    stance = StanceReturn(robot, robot.sim_dt * int(control.env.decimation),
                          ReturnStanceSettings(), make_env)
    zero = np.zeros(robot.spec.n_joints, np.float32)
    start = bent_pose(robot, 0.3)
    done = stance.executed(stance.with_policy(lambda obs: zero), start, seed=0)  # targets = ref
    kinematic = stance.kinematic(start)
    assert not done["return_fell"]
    assert done["return_s"] == pytest.approx(kinematic["return_s"], abs=0.05)
    assert kinematic["return_s"] == pytest.approx(max(0.5, 0.3 / 1.0) + 0.5, abs=0.05)
