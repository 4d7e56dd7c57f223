"""Per-clip retargeting metrics.

Metrics (all from the saved robot clip and the robot model):

* ``kp_err_mean_cm`` / ``kp_err_max_cm``: distance between the robot keypoint sites and the scaled
  human keypoints (``targets``; see :func:`e2h.motion.retarget.scaling.scaled_targets`), cm;
* ``joint_limit_violations``: frames × joints outside the MJCF joint range (tolerance 1e-6 rad);
* ``velocity_limit_violations``: frames × joints whose |qvel| exceeds the joint velocity limit
  by more than 1 %;
* ``skating_cm``: mean horizontal displacement of a foot (centre of its sole corners) between
  consecutive frames in which that foot is labelled in contact, cm per contact frame;
* ``penetration_max_cm`` / ``penetration_mean_cm``: depth of the lowest sole corner below z = 0
  (max over frames; mean over frames with any penetration counted as 0 otherwise), cm;
* ``float_contact_cm``: mean height of the lowest sole corner of feet in contact (0 = touching);
* ``throughput_fps``: IK frames per second (single thread), measured while retargeting.
"""

from __future__ import annotations

import numpy as np

from e2h.robot.clip import RobotClip
from e2h.robot.model import SIDES, RobotModel

VELOCITY_TOLERANCE = 1.01
LIMIT_TOLERANCE_RAD = 1e-6


def clip_metrics(robot_clip: RobotClip, robot: RobotModel) -> dict[str, float]:
    """Metrics of one retargeted clip (it needs ``qvel``, ``contacts`` and ``targets``)."""
    qpos = robot_clip.qpos
    qvel = robot_clip.qvel
    contacts = robot_clip.contacts
    targets = np.asarray(robot_clip.targets)
    n_frames = len(qpos)
    keypoints = np.zeros_like(targets)
    soles = np.zeros((n_frames, 2, 4, 3))
    for t in range(n_frames):
        robot.forward(qpos[t])
        keypoints[t] = robot.data.site_xpos[robot.keypoint_sites]
        for k, side in enumerate(SIDES):
            soles[t, k] = robot.data.site_xpos[robot.sole_sites[side]]
    errors = np.linalg.norm(keypoints - targets, axis=-1)
    hinges = qpos[:, robot.joint_qpos]
    violations = int(((hinges < robot.joint_low - LIMIT_TOLERANCE_RAD)
                      | (hinges > robot.joint_high + LIMIT_TOLERANCE_RAD)).sum())
    speed = np.abs(qvel[:, robot.joint_dof])
    fast = int((speed > robot.velocity_limit * VELOCITY_TOLERANCE).sum())
    centres = soles.mean(axis=2)                       # (T, 2, 3)
    steps = np.linalg.norm(np.diff(centres[..., :2], axis=0), axis=-1)  # (T-1, 2)
    both = contacts[1:] & contacts[:-1]
    skating = float(steps[both].mean()) if both.any() else 0.0
    lowest = soles[..., 2].min(axis=2)                 # (T, 2)
    depth = np.maximum(0.0, -lowest.min(axis=1))
    floating = float(np.maximum(lowest[contacts], 0).mean()) if contacts.any() else 0.0
    return {
        "n_frames": float(n_frames),
        "kp_err_mean_cm": float(errors.mean() * 100),
        "kp_err_max_cm": float(errors.max() * 100),
        "joint_limit_violations": float(violations),
        "velocity_limit_violations": float(fast),
        "skating_cm": skating * 100,
        "penetration_max_cm": float(depth.max() * 100),
        "penetration_mean_cm": float(depth.mean() * 100),
        "float_contact_cm": floating * 100,
        "contact_fraction": float(contacts.mean()),
    }
