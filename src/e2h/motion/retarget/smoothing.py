"""Step 4 of retargeting: smoothing and joint limits of the solved trajectory, velocities."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.ndimage import gaussian_filter1d

from e2h.robot.model import RobotModel


def smooth_and_limit(qpos: np.ndarray, robot: RobotModel, fps: float, sigma: float,
                     velocity_scale: float = 1.0) -> np.ndarray:
    """Gaussian-smooth hinge angles and root position, re-clip to position limits and enforce
    the velocity limits with a forward clamp. Root quaternions are smoothed component-wise and
    renormalised (consecutive frames are kept in one hemisphere first)."""
    out = qpos.copy()
    quats = out[:, 3:7]
    for t in range(1, len(quats)):
        if np.dot(quats[t], quats[t - 1]) < 0:
            quats[t] *= -1
    if sigma > 0 and len(out) > 2:
        columns = np.r_[0:7, robot.joint_qpos]
        out[:, columns] = gaussian_filter1d(out[:, columns], sigma, axis=0, mode="nearest")
        out[:, 3:7] /= np.linalg.norm(out[:, 3:7], axis=1, keepdims=True)
    hinges = np.clip(out[:, robot.joint_qpos], robot.joint_low, robot.joint_high)
    max_step = robot.velocity_limit * velocity_scale / fps
    for t in range(1, len(hinges)):
        hinges[t] = np.clip(hinges[t], hinges[t - 1] - max_step, hinges[t - 1] + max_step)
    out[:, robot.joint_qpos] = hinges
    return out


def velocities(qpos: np.ndarray, model: mujoco.MjModel, fps: float) -> np.ndarray:
    """qvel (T, nv) by forward differences (last frame repeated), MuJoCo velocity convention."""
    qvel = np.zeros((len(qpos), model.nv))
    for t in range(len(qpos) - 1):
        mujoco.mj_differentiatePos(model, qvel[t], 1.0 / fps, qpos[t], qpos[t + 1])
    if len(qpos) > 1:
        qvel[-1] = qvel[-2]
    return qvel
