"""The policy's observation: its layout and spec (what a release must match), and the per-frame
reference rows the env reads on every step.

Layout of one observation (float32, see :mod:`e2h.control.env`): root linear velocity in the
base frame (3), its average over ``velocity_window`` steps (3), root angular velocity (3),
gravity in the base frame (3), joint positions minus the default pose (n), joint velocities ×0.1
(n), foot contacts (2), the previous action (n); then per offset of ``ref_horizon`` a block of
n + 12: the reference joints minus the default pose (n), its root relative to the robot's in the
robot's heading frame (3), its gravity in its base frame (3), its heading relative to the robot's
as (sin, cos) (2), its root velocity in its heading frame (3) and its root height (1).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from e2h.control.reference import Reference
from e2h.control.settings import EnvSettings
from e2h.robot.model import RobotModel

OBS_VERSION = "tienkung-track-v1"   # bump when the observation layout changes (releases check it)


def observation_dim(n_joints: int, horizon: Sequence[int]) -> int:
    """Length of one observation for ``n_joints`` joints and the reference offsets ``horizon``."""
    return 3 + 3 + 3 + 3 + n_joints + n_joints + 2 + n_joints + len(horizon) * (n_joints + 12)


def observation_spec(env: EnvSettings, robot_name: str, n_joints: int) -> dict[str, Any]:
    """What a policy's input and output mean; a release must match it to be used."""
    return {"version": OBS_VERSION, "robot": robot_name, "n_joints": n_joints,
            "ref_horizon": list(env.ref_horizon), "velocity_window": env.velocity_window,
            "action_mode": env.action_mode, "action_scale": env.action_scale,
            "policy_hz": 1.0 / (env.sim_dt * env.decimation),
            "obs_dim": observation_dim(n_joints, env.ref_horizon)}


@dataclass
class ReferenceRows:
    """One reference's rows as contiguous arrays (T frames): joint angles (T, n) rad and
    velocities (T, n) rad/s, root position (T, 3) m, quaternion (T, 4) wxyz, base up axis (T, 3)
    in the world, keypoints relative to the root (T, K, 3) m, the static observation rows and
    headings (rad), and the per-frame observation template."""

    ref: Reference
    n: int
    q: np.ndarray
    qd: np.ndarray
    root: np.ndarray
    quat: np.ndarray
    up: np.ndarray
    kp_local: np.ndarray
    kp_flat: np.ndarray     # (T, 3K) kp_local flattened
    static: np.ndarray
    yaw: np.ndarray
    block: np.ndarray       # (T, n + 12) the reference part of an observation row, robot-
                            # relative columns (root position, heading sin/cos) left zero


def reference_static(ref: Reference, robot: RobotModel, default_pose: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame observation parts that depend on the reference alone: joints minus the default
    pose, gravity in its base frame, root velocity in its heading frame, root height, as (T, n + 7);
    and its heading angle (T,) rad."""
    rot = np.empty((ref.n_frames, 9))
    for k in range(ref.n_frames):
        mujoco.mju_quat2Mat(rot[k], ref.qpos[k, 3:7])
    rot = rot.reshape(-1, 3, 3)
    yaw = np.arctan2(rot[:, 1, 0], rot[:, 0, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    vel = ref.qvel[:, 0:3]
    heading_vel = np.stack([c * vel[:, 0] + s * vel[:, 1], -s * vel[:, 0] + c * vel[:, 1],
                            vel[:, 2]], axis=1)
    gravity = -rot[:, 2, :]          # R^T (0, 0, -1) = minus the third row of R
    static = np.concatenate([ref.qpos[:, robot.joint_qpos] - default_pose, gravity,
                             heading_vel, ref.qpos[:, 2:3]], axis=1)
    return static, yaw


def reference_rows(ref: Reference, robot: RobotModel, default_pose: np.ndarray) -> ReferenceRows:
    """The per-frame reference rows the env's step reads (the env caches them per reference)."""
    static, yaw = reference_static(ref, robot, default_pose)
    rot = np.empty((ref.n_frames, 9))
    for k in range(ref.n_frames):
        mujoco.mju_quat2Mat(rot[k], ref.qpos[k, 3:7])
    root = np.ascontiguousarray(ref.qpos[:, 0:3])
    n = robot.n_joints
    block = np.zeros((ref.n_frames, n + 12))
    block[:, :n] = static[:, :n]
    block[:, n + 3:n + 6] = static[:, n:n + 3]
    block[:, n + 8:] = static[:, n + 3:]
    return ReferenceRows(
        ref=ref, n=ref.n_frames, q=np.ascontiguousarray(ref.qpos[:, robot.joint_qpos]),
        qd=np.ascontiguousarray(ref.qvel[:, robot.joint_dof]), root=root,
        quat=np.ascontiguousarray(ref.qpos[:, 3:7]),
        up=np.ascontiguousarray(rot.reshape(-1, 3, 3)[:, :, 2]),
        kp_local=np.ascontiguousarray(ref.keypoints - root[:, None, :]),
        kp_flat=np.ascontiguousarray(ref.keypoints - root[:, None, :]).reshape(
            ref.n_frames, -1),
        static=static, yaw=yaw, block=block)
