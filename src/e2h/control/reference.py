"""Robot reference clips at the policy rate: validated, resampled, with keypoints and AMP features.

A robot clip (``results/motion/robot/{clip}.npz``, :mod:`e2h.robot.clip`) is resampled
from its ``fps`` to the control step ``dt`` (linear interpolation of positions and velocities,
normalised linear interpolation of the root quaternion). Forward kinematics then gives the world
positions of the keypoint sites and the AMP state features of every frame.
:func:`stand_reference` is the still default stand, the env's reference when no clip is given.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from e2h.control.state import amp_state
from e2h.errors import E2HInputError
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel


@dataclass
class Reference:
    name: str
    keyword: str
    dt: float
    qpos: np.ndarray        # (T, nq)
    qvel: np.ndarray        # (T, nv)
    contacts: np.ndarray    # (T, 2) bool
    keypoints: np.ndarray   # (T, K, 3) world positions of the keypoint sites
    amp: np.ndarray         # (T, F) AMP state features
    source: str = "kinematic"

    @property
    def n_frames(self) -> int:
        return len(self.qpos)

    @property
    def duration(self) -> float:
        return (self.n_frames - 1) * self.dt


def read_robot_clip(path: Path | str, robot: RobotModel) -> RobotClip:
    """A robot clip validated for control: qvel and contacts present, at least 2 frames, this
    robot's widths and name; errors name the file and field."""
    return RobotClip.load(path, robot, require=("qvel", "contacts", "keyword"), min_frames=2)


def resample(clip: RobotClip, dt: float) -> tuple[np.ndarray, ...]:
    """(qpos, qvel, contacts) of a clip at time step ``dt``."""
    qpos, qvel, fps = clip.qpos, clip.qvel, clip.fps
    src_t = np.arange(len(qpos)) / fps
    new_t = np.arange(0.0, src_t[-1] + 1e-9, dt)
    pos = np.stack([np.interp(new_t, src_t, qpos[:, j]) for j in range(qpos.shape[1])], axis=1)
    quat = qpos[:, 3:7].copy()
    for t in range(1, len(quat)):          # one hemisphere, so interpolation takes the short way
        if quat[t] @ quat[t - 1] < 0:
            quat[t] = -quat[t]
    pos[:, 3:7] = np.stack([np.interp(new_t, src_t, quat[:, j]) for j in range(4)], axis=1)
    pos[:, 3:7] /= np.linalg.norm(pos[:, 3:7], axis=1, keepdims=True)
    vel = np.stack([np.interp(new_t, src_t, qvel[:, j]) for j in range(qvel.shape[1])], axis=1)
    idx = np.clip(np.round(new_t * fps).astype(int), 0, len(qpos) - 1)
    contacts = clip.contacts[idx]
    return pos, vel, contacts


def annotate(robot: RobotModel, qpos: np.ndarray, qvel: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
    """Keypoint world positions (T, K, 3) and AMP features (T, F) of a trajectory."""
    data = mujoco.MjData(robot.model)
    keypoints, feats = [], []
    for q, v in zip(qpos, qvel, strict=True):
        data.qpos[:] = q
        data.qvel[:] = v
        mujoco.mj_kinematics(robot.model, data)
        keypoints.append(data.site_xpos[robot.keypoint_sites].copy())
        feats.append(amp_state(data, robot))
    return np.asarray(keypoints), np.asarray(feats)


def load_reference(path: Path | str, robot: RobotModel, dt: float) -> Reference:
    """The robot clip at ``path`` as a reference at time step ``dt`` s (resampled when its fps
    differs), with keypoints and AMP features; errors name the file and field."""
    clip = read_robot_clip(path, robot)
    if abs(clip.fps * dt - 1.0) < 1e-9:
        qpos, qvel, contacts = clip.qpos, clip.qvel, clip.contacts
    else:
        qpos, qvel, contacts = resample(clip, dt)
    if len(qpos) < 3:
        raise E2HInputError(path, "qpos", f"clip shorter than 3 control steps of {dt} s")
    keypoints, feats = annotate(robot, qpos, qvel)
    name = clip.name or Path(path).stem
    source = clip.source or "kinematic"
    return Reference(name=name, keyword=clip.keyword, dt=dt, qpos=qpos, qvel=qvel,
                     contacts=contacts, keypoints=keypoints, amp=feats, source=source)


def load_references(paths: Sequence[Path | str], robot: RobotModel, dt: float) -> list[Reference]:
    """:func:`load_reference` of every path (at least one)."""
    if not paths:
        raise ValueError("no reference clips given")
    return [load_reference(p, robot, dt) for p in paths]


def stand_reference(robot: RobotModel, dt: float, seconds: float = 4.0) -> Reference:
    """A still reference at the default stand (used when no clip is given), ``seconds`` long at
    time step ``dt`` s."""
    qpos = robot.default_qpos()
    qpos[2] = robot.model.key_qpos[0, 2] if robot.model.nkey else qpos[2]
    n = int(round(seconds / dt)) + 1
    qpos = np.repeat(qpos[None], n, axis=0)
    qvel = np.zeros((n, robot.model.nv))
    keypoints, feats = annotate(robot, qpos, qvel)
    return Reference(name="stand", keyword="stand", dt=dt, qpos=qpos, qvel=qvel,
                     contacts=np.ones((n, 2), bool), keypoints=keypoints, amp=feats)
