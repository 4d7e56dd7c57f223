"""The Tien Kung env: gymnasium's checker, reference-state init, open-loop replay, falls, errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from e2h.control.env import ENV_ID, TienKungEnv
from e2h.control.observation import observation_dim
from e2h.control.settings import ControlSettings, EnvSettings
from e2h.errors import E2HInputError


def test_registered_env_passes_gymnasium_checker(wave_clips):
    env = gym.make(ENV_ID, clip_paths=[str(p) for p in wave_clips])
    check_env(env.unwrapped, skip_render_check=True)
    assert env.unwrapped.dt == pytest.approx(0.02)  # 50 Hz policy over 4 × 5 ms physics
    assert env.observation_space.shape == (observation_dim(20, (1, 2, 5)),)
    env.close()


def test_reference_state_init_puts_the_robot_on_the_reference_frame(wave_clips):
    env = TienKungEnv(clip_paths=wave_clips)
    _, info = env.reset(seed=3, options={"clip": 0, "frame": 20, "init_noise": 0.0})
    assert info["frame"] == 20
    np.testing.assert_allclose(env.data.qpos, env.references[0].qpos[20])
    starts = {env.reset(seed=s)[1]["frame"] for s in range(8)}
    assert len(starts) > 1, "random start frames expected"


def test_zero_residual_replays_the_clip_without_falling(wave_clips):
    env = TienKungEnv(clip_paths=wave_clips, random_start=False)
    env.reset(seed=0, options={"clip": 0, "init_noise": 0.0})
    shoulder = env.robot.joint_qpos[12]
    errors = []
    while True:
        _, reward, terminated, truncated, info = env.step(np.zeros(20))
        errors.append(abs(env.data.qpos[shoulder] - env.ref.qpos[env.t, shoulder]))
        if terminated or truncated:
            break
    assert truncated and not terminated
    assert env.t == env.ref.n_frames - 1
    assert np.mean(errors) < 0.1          # the arm follows its PD targets
    assert 0.0 < reward < 1.0


def test_lying_robot_terminates(wave_clips):
    env = TienKungEnv(clip_paths=wave_clips)
    env.reset(seed=0)
    env.data.qpos[2] = 0.3                # base far below the fall height
    _, _, terminated, _, info = env.step(np.zeros(20))
    assert terminated and info["fell"]


def test_residual_and_absolute_actions(wave_clips):
    env = TienKungEnv(clip_paths=wave_clips,
                      settings=ControlSettings(env=EnvSettings(action_mode="absolute")))
    env.reset(seed=0)
    target = env._targets(np.ones(20))
    np.testing.assert_allclose(target, env.robot.ctrl_high)
    residual = TienKungEnv(clip_paths=wave_clips)
    residual.reset(seed=0, options={"frame": 5})
    expected = residual.ref.qpos[6, residual.robot.joint_qpos] + 0.25 * 0.1
    np.testing.assert_allclose(residual._targets(np.full(20, 0.1)),
                               np.clip(expected, residual.robot.ctrl_low,
                                       residual.robot.ctrl_high))


def test_bad_clip_names_file_and_field(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, qpos=np.zeros((10, 5)), qvel=np.zeros((10, 26)), contacts=np.zeros((10, 2)),
             fps=30.0, keyword="x")
    with pytest.raises(E2HInputError, match=r"bad\.npz: qpos: shape \(10, 5\)"):
        TienKungEnv(clip_paths=[bad])
    missing = tmp_path / "nofps.npz"
    np.savez(missing, qpos=np.zeros((10, 27)), qvel=np.zeros((10, 26)),
             contacts=np.zeros((10, 2)), keyword="x")
    with pytest.raises(E2HInputError, match="nofps.npz: fps: missing"):
        TienKungEnv(clip_paths=[missing])


def test_step_terms_and_fall_match_the_library_functions(wave_clips):
    """The env's step computes rewards and falls on cached reference rows; they must equal
    rewards.tracking_terms / regulariser_terms / weighted_sum and falls.is_fall on the same
    state."""
    from e2h.control import rewards as R
    from e2h.control.falls import is_fall
    from e2h.control.state import amp_state

    env = TienKungEnv(clip_paths=wave_clips, randomize=True)
    env.reset(seed=2)
    rng = np.random.default_rng(0)
    robot, falls = env.robot, 0
    env.data.qvel[3] = 6.0              # a roll kick: this episode falls
    for _ in range(200):
        prev_action, prev_qd = env.prev_action.copy(), env.prev_qd.copy()
        action = rng.uniform(-1, 1, 20)
        _, reward, terminated, truncated, info = env.step(action)
        d, ref, t = env.data, env.ref, env.t
        qd = d.qvel[robot.joint_dof]
        terms = R.tracking_terms(d.qpos[robot.joint_qpos], ref.qpos[t, robot.joint_qpos], qd,
                                 ref.qvel[t, robot.joint_dof], d.site_xpos[robot.keypoint_sites],
                                 ref.keypoints[t], d.qpos[0:3], ref.qpos[t, 0:3], d.qpos[3:7],
                                 ref.qpos[t, 3:7], env.rewards.scales)
        terms |= R.regulariser_terms(action, prev_action, qd, (qd - prev_qd) / env.dt,
                                     info["torque"], env.effort, env.rewards.scales)
        assert info["terms"] == pytest.approx(terms, rel=1e-12, abs=1e-12)
        assert reward == pytest.approx(R.weighted_sum(terms, env.rewards.weights),
                                       rel=1e-12)
        assert terminated == is_fall(d, robot, ref.qpos[t], env.env_settings)
        np.testing.assert_array_equal(info["amp_obs"][len(info["amp_obs"]) // 2:],
                                      amp_state(d, robot))
        falls += terminated
        if terminated or truncated:
            env.reset()
    assert falls > 0                  # the fall branch was exercised
