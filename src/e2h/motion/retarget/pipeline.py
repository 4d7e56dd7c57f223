"""Retarget one human clip (common format) to a robot: scaling, contacts, IK, smoothing, ground.

Pipeline for one clip (all positions metres, world z up, ``fps`` of the clip):

1. **Scale** (:func:`~e2h.motion.retarget.scaling.scaled_targets`): the human rebuilt in the
   robot's proportions ("the scaled human" that keypoint errors are measured against).
2. **Contacts** (:func:`~e2h.motion.retarget.contacts.contact_labels`): a foot is in contact
   when its sole is within ``contact_height_m`` of the ground and its horizontal speed below
   ``contact_speed_mps``; planted feet get IK targets on the floor
   (:func:`~e2h.motion.retarget.contacts.plant_feet`), held still with ``foot_lock``.
3. **IK** (:class:`~e2h.motion.retarget.ik.DlsIK`): damped least squares on MuJoCo site
   Jacobians within the joint position ∩ velocity limits, warm-started frame to frame.
4. **Smooth** joint angles and root position (Gaussian, ``smoothing_sigma_frames``), re-clip to
   position limits, enforce velocity limits by a forward clamp
   (:func:`~e2h.motion.retarget.smoothing.smooth_and_limit`).
5. **Ground** (:func:`~e2h.motion.retarget.grounding.ground_offsets`): shift the root vertically
   so the lowest sole corner of a foot in contact touches z = 0, interpolated between contacts,
   never below the floor.

Output robot clip (:class:`e2h.robot.clip.RobotClip`, ``results/motion/robot/{clip}.npz``):
``qpos`` (T, 7+n) free-joint position, quaternion wxyz, then joints in spec order (rad); ``qvel``
(T, 6+n) (MuJoCo convention: root linear velocity in world, angular velocity in the root frame;
joint rad/s); ``contacts`` (T, 2) bool (left, right); ``fps``; ``keyword``; ``robot``; plus
``targets`` (T, K, 3), the scaled human keypoints, and ``keypoints`` (K,) their SMPL names, for
evaluation.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from e2h.formats.motion_clip import MotionClip
from e2h.motion.retarget.contacts import contact_labels, plant_feet
from e2h.motion.retarget.grounding import ground_offsets, sole_heights
from e2h.motion.retarget.ik import DlsIK
from e2h.motion.retarget.scaling import rest_geometry, scaled_targets
from e2h.motion.retarget.smoothing import smooth_and_limit, velocities
from e2h.motion.settings import RetargetSettings
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel


@dataclass(frozen=True)
class Retargeted:
    """A retargeted clip and the seconds its IK took."""

    clip: RobotClip
    ik_seconds: float


def retarget_clip(clip: MotionClip, robot: RobotModel, settings: RetargetSettings
                  ) -> Retargeted:
    """Retarget one human clip to the robot (the five steps of the module docstring)."""
    scaled = scaled_targets(clip, robot)
    targets = scaled["targets"]
    contacts = contact_labels(scaled["soles"], targets, robot.keypoint_names, clip.fps,
                              float(settings.contact_height_m),
                              float(settings.contact_speed_mps))
    geometry = rest_geometry(robot)
    ik_targets = plant_feet(targets, contacts, robot.keypoint_names, geometry["sole_below"],
                            lock_xy=bool(settings.foot_lock))
    solver = DlsIK(robot, settings)
    start = time.perf_counter()
    qpos = solver.solve_clip(ik_targets, scaled["frames"], clip.fps)
    ik_seconds = time.perf_counter() - start
    qpos = smooth_and_limit(qpos, robot, clip.fps, float(settings.smoothing_sigma_frames),
                            float(settings.velocity_limit_scale))
    if settings.ground_correction:
        qpos[:, 2] += ground_offsets(sole_heights(qpos, robot), contacts)
    # Root quaternions in the w >= 0 hemisphere, as in the human clips.
    qpos[:, 3:7] *= np.where(qpos[:, 3:4] < 0, -1.0, 1.0)
    robot_clip = RobotClip(qpos=qpos, qvel=velocities(qpos, robot.model, clip.fps),
                           contacts=contacts, fps=clip.fps, keyword=clip.keyword,
                           robot=robot.spec.name, name=clip.name, targets=targets,
                           keypoints=robot.keypoint_names,
                           extras={"scale": np.float64(scaled["scale"])})
    return Retargeted(clip=robot_clip, ik_seconds=ik_seconds)
