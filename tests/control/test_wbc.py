"""The whole-body controller: its contact forces hold the robot's weight, it keeps the robot up
where the open-loop replay falls, it tracks a motion MuJoCo itself executed, and it runs as a
controller of the closed loop."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from e2h.closedloop.execute import OpenLoop, rollout_qpos, wbc_executor
from e2h.control.env import TienKungEnv
from e2h.control.reference import Reference, annotate, stand_reference
from e2h.control.settings import ControlSettings
from e2h.control.validation import servo_trajectory
from e2h.control.wbc import WholeBodyController, leg_joints, wbc_settings
from e2h.robot.model import SIDES, RobotModel
from e2h.robot.spec import tienkung_lite

SETTINGS = ControlSettings()


@pytest.fixture(scope="module")
def robot():
    return RobotModel.load(tienkung_lite(), SETTINGS.env.sim_dt)


def reference_from(robot: RobotModel, qpos: np.ndarray, contacts: np.ndarray, dt: float,
                   name: str) -> Reference:
    qvel = np.zeros((len(qpos), robot.model.nv))
    keypoints, feats = annotate(robot, qpos, qvel)
    return Reference(name=name, keyword="waving", dt=dt, qpos=qpos, qvel=qvel,
                     contacts=contacts, keypoints=keypoints, amp=feats)


def run(robot, ref, policy, settings=SETTINGS, randomize=False, seed=0):
    env = TienKungEnv(references=[ref], settings=settings, spec=robot.spec,
                      randomize=randomize, random_start=False)
    try:
        act = (lambda obs: policy.action(env)) if isinstance(policy, WholeBodyController) \
            else (lambda obs: policy.predict(obs)[0])
        return rollout_qpos(env, act, 0, seed)
    finally:
        env.close()


def test_leg_chains_are_the_hip_knee_and_ankle_of_each_side(robot):
    names = robot.spec.joints
    left, right = ([names[i] for i in leg] for leg in leg_joints(robot))
    assert len(left) == len(right) == 6
    assert all("_l_" in n and n.split("_")[0] in ("hip", "knee", "ankle") for n in left)
    assert all("_r_" in n for n in right)


def test_standing_torques_carry_the_weight_through_the_feet(robot):
    """At the stand with no motion asked for, the contact forces carry the body weight (the
    base dynamics rows) and the joints need far less than their limits."""
    wbc = WholeBodyController(robot, SETTINGS)
    ref = stand_reference(robot, 0.02, seconds=0.2)
    qpos = ref.qpos[0]
    zero = np.zeros(robot.model.nv)
    wbc.idyn.generalized_forces(qpos, zero, zero)
    heights = wbc.idyn.soles().corners[:, :, 2]
    tau = wbc.torques(qpos, zero, zero, np.array([True, True]), np.array([True, True]),
                      wbc.track(ref).com[0], np.zeros(3))
    assert np.abs(heights).max() < 0.01               # the stand's soles are on the floor
    assert np.all(np.abs(tau) < 0.5 * robot.effort)
    # the feet push up with the body weight and no net horizontal force
    assert wbc.contact_force[2] == pytest.approx(wbc.idyn.weight, rel=0.02)
    assert np.abs(wbc.contact_force[0:2]).max() < 0.02 * wbc.idyn.weight


def leaning_reference(robot: RobotModel, dt: float, roll: float) -> Reference:
    """The stand with both hips rolled by ``roll`` (rad, ankles the opposite, ramped in over
    1 s), the root placed so the feet stay where they stood: the pelvis moves sideways over
    the planted feet."""
    stand = stand_reference(robot, dt, seconds=3.0)
    joints = list(robot.spec.joints)
    qpos = stand.qpos.copy()
    data = mujoco.MjData(robot.model)

    def feet(q: np.ndarray) -> np.ndarray:
        data.qpos[:] = q
        mujoco.mj_kinematics(robot.model, data)
        return np.mean([data.site_xpos[robot.sole_sites[s]].mean(axis=0) for s in SIDES],
                       axis=0)

    home = feet(qpos[0])
    for t, q in enumerate(qpos):
        a = roll * min(1.0, t * dt / 1.0)
        for side in "lr":
            q[7 + joints.index(f"hip_roll_{side}_joint")] += a
            q[7 + joints.index(f"ankle_roll_{side}_joint")] -= a
        q[0:3] += home - feet(q)
    return reference_from(robot, qpos, stand.contacts, dt, "lean")


def test_it_stays_up_on_a_lean_that_the_replay_falls_on(robot):
    """A reference that leans the pelvis ~15 cm sideways over the planted feet (its centre of
    mass leaves them): the replay follows the joints and falls; the whole-body controller keeps
    the centre of mass over the feet and stays up."""
    ref = leaning_reference(robot, SETTINGS.env.policy_dt, roll=0.2)
    _, replay_fell = run(robot, ref, OpenLoop(robot.n_joints))
    tracked, wbc_fell = run(robot, ref, WholeBodyController(robot, SETTINGS),
                            wbc_settings(SETTINGS))
    assert replay_fell
    assert not wbc_fell
    assert len(tracked) == ref.n_frames


def test_it_tracks_the_simulators_own_squat_and_weight_shift(robot):
    """MuJoCo's own servo execution of stand → squat → weight shift (a feasible motion) as the
    reference, with the evaluation's randomisation on: no fall, root within 5 cm."""
    recorded = servo_trajectory(robot)
    step = int(round(SETTINGS.env.policy_dt * recorded.fps))
    qpos = recorded.qpos[::step]
    ref = reference_from(robot, qpos, recorded.contacts[::step], SETTINGS.env.policy_dt, "squat")
    tracked, fell = run(robot, ref, WholeBodyController(robot, SETTINGS),
                        wbc_settings(SETTINGS), randomize=True)
    assert not fell
    assert len(tracked) == len(qpos)
    assert np.linalg.norm(tracked[:, 0:3] - qpos[:, 0:3], axis=1).max() < 0.05


def test_the_closed_loop_executor_is_deterministic_per_seed(robot):
    """``wbc_executor`` (the closed loop's ``control.controller: wbc``) gives the same
    trajectory for the same seed under randomisation."""
    ref = stand_reference(robot, SETTINGS.env.policy_dt, seconds=1.0)
    settings = wbc_settings(dataclasses.replace(SETTINGS))

    def make_env(refs):
        return TienKungEnv(references=refs, settings=settings, spec=robot.spec,
                           randomize=True, random_start=False)

    execute = wbc_executor(WholeBodyController(robot, SETTINGS), make_env)
    first, fell = execute(ref, 3)
    again, _ = execute(ref, 3)
    assert not fell
    np.testing.assert_array_equal(first, again)
