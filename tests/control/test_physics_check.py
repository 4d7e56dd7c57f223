"""Pinocchio from the MJCF: gravity torques equal MuJoCo's; per-clip reports on known motions."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from e2h.control.physics_check import PinocchioRobot, check_clip
from e2h.control.settings import PhysicsCheckSettings
from e2h.robot.model import RobotModel
from e2h.robot.spec import tienkung_lite


@pytest.fixture(scope="module")
def robots():
    spec = tienkung_lite()
    sim = RobotModel.load(spec, 0.005)
    return sim, PinocchioRobot(spec, sim)


def test_static_gravity_torques_match_mujoco_bias(robots):
    sim, pr = robots
    assert pr.mass == pytest.approx(float(sim.model.body_mass.sum()), rel=1e-9)
    data = mujoco.MjData(sim.model)
    rng = np.random.default_rng(0)
    for _ in range(3):
        data.qpos[:] = sim.default_qpos()
        data.qpos[2] = 0.83
        quat = rng.normal(size=4)
        data.qpos[3:7] = quat / np.linalg.norm(quat)
        data.qpos[sim.joint_qpos] += rng.uniform(-0.3, 0.3, sim.n_joints)
        data.qvel[:] = 0.0
        mujoco.mj_forward(sim.model, data)
        q = pr.configuration(data.qpos)
        zero = np.zeros(pr.model.nv)
        tau = pin.rnea(pr.model, pr.data, q, zero, zero)
        np.testing.assert_allclose(tau[pr.v_idx], data.qfrc_bias[sim.joint_dof], atol=1e-6)
        # the base wrench in the world frame carries the whole weight
        assert np.linalg.norm(tau[0:3]) == pytest.approx(pr.mass * 9.81, rel=1e-3)


def test_slow_stand_is_feasible_and_a_floating_clip_is_not(robots, tmp_path, clip_writer):
    _, pr = robots
    ok = check_clip(clip_writer(tmp_path / "wave_00.npz", seconds=2.0, arm_amplitude=0.4), pr,
                    PhysicsCheckSettings(friction=1.0))
    assert ok["peak_torque_ratio"] < 1.0
    assert ok["root_residual_over_weight"] < 0.05
    assert ok["zmp_outside_frac"] == 0.0
    assert ok["flight_frac"] == 0.0
    # the same motion 0.3 m in the air, labelled without contact: the root must be held up by
    # a non-physical force about the body weight
    air = check_clip(clip_writer(tmp_path / "air_00.npz", seconds=1.0, lift=0.3, contacts=False),
                     pr, PhysicsCheckSettings(friction=1.0))
    assert air["flight_frac"] == 1.0
    assert air["root_residual_mean_n"] == pytest.approx(pr.mass * 9.81, rel=0.05)
