"""The robot's way back to its start stance after an attempt, as a reference the controller
executes (``closedloop.return_stance``).

After a clip the robot stands wherever the motion left it; before the next attempt it returns
to the nominal stand (the robot model's stand pose, upright, at the stand height) where it is,
keeping its heading. The way back is a minimum-jerk interpolation of every joint and of the
root height and tilt, as long as the largest joint change needs at ``joint_speed_rad_s`` (at
least ``min_s``), then ``settle_s`` of standing still, with both feet planted. The closed loop's
execution measurement runs this reference with the same controller that executed the clip
(:mod:`e2h.closedloop.execute`) and times it; the kinematic robot takes its duration.
"""

from __future__ import annotations

import mujoco
import numpy as np

from e2h.control.reference import Reference, annotate
from e2h.robot.model import RobotModel


def _yaw(quat: np.ndarray) -> float:
    w, x, y, z = quat
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def stance_qpos(robot: RobotModel, end_qpos: np.ndarray) -> np.ndarray:
    """The nominal stand (nq,) at the root position and heading of ``end_qpos`` (nq,)."""
    stance = robot.default_qpos()
    if robot.model.nkey:
        stance[2] = robot.model.key_qpos[0, 2]
    stance[:2] = end_qpos[:2]
    yaw = _yaw(end_qpos[3:7])
    stance[3:7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
    return stance


def return_duration(robot: RobotModel, end_qpos: np.ndarray, joint_speed_rad_s: float,
                    min_s: float) -> float:
    """Seconds of the way back: the largest joint change at ``joint_speed_rad_s``, ≥ ``min_s``."""
    change = np.abs(end_qpos[robot.joint_qpos] - robot.spec.default_pose).max()
    return max(float(min_s), float(change) / float(joint_speed_rad_s))


def minimum_jerk(n: int) -> np.ndarray:
    """The minimum-jerk profile from 0 to 1 at ``n`` evenly spaced times (n,)."""
    tau = np.linspace(0.0, 1.0, n)
    return 10 * tau**3 - 15 * tau**4 + 6 * tau**5


def return_reference(robot: RobotModel, end_qpos: np.ndarray, dt: float,
                     joint_speed_rad_s: float, settle_s: float, min_s: float,
                     name: str = "return") -> Reference:
    """The reference (at time step ``dt`` s) from ``end_qpos`` (nq,) back to the stance."""
    target = stance_qpos(robot, end_qpos)
    start = end_qpos.copy()
    if start[3:7] @ target[3:7] < 0:  # one hemisphere: the short way round
        start[3:7] = -start[3:7]
    moving = max(2, int(round(return_duration(robot, end_qpos, joint_speed_rad_s, min_s) / dt))
                 + 1)
    still = int(round(settle_s / dt))
    profile = np.concatenate([minimum_jerk(moving), np.ones(still)])[:, None]
    qpos = start + profile * (target - start)
    qpos[:, 3:7] /= np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
    qvel = np.zeros((len(qpos), robot.model.nv))
    for t in range(1, len(qpos)):
        mujoco.mj_differentiatePos(robot.model, qvel[t], dt, qpos[t - 1], qpos[t])
    keypoints, feats = annotate(robot, qpos, qvel)
    return Reference(name=name, keyword="stand", dt=dt, qpos=qpos, qvel=qvel,
                     contacts=np.ones((len(qpos), 2), bool), keypoints=keypoints, amp=feats,
                     source="return")

