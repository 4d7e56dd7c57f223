"""Step 1 of retargeting: the human rebuilt in the robot's proportions ("the scaled human").

The hip centre moves with the human's, scaled by the ratio of leg lengths (robot / human, hip
to sole); the torso orientation is the human's (pelvis-to-shoulders up axis, hip+shoulder left
axis); rigid robot parts (pelvis, hips, shoulders) hang off that frame at the robot's rest
offsets; limbs keep the human's bone *directions* with the robot's segment lengths. Keypoint
errors are measured against these targets. Positions in metres, world z up.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from e2h.formats.motion_clip import MotionClip
from e2h.formats.skeleton import (
    ANKLE_HEIGHT_M,
    FOOT_JOINT_HEIGHT_M,
    JOINT_INDEX,
    SMPL_REST_OFFSETS,
)
from e2h.robot.model import SIDES, RobotModel

# Limb chains: (anchor, joint, joint, ...) in SMPL names; anchors are rigid on the robot torso.
LEG_CHAIN = ("hip", "knee", "ankle", "foot")
ARM_CHAIN = ("shoulder", "elbow", "wrist")


# --- the robot's proportions ----------------------------------------------------------------

def rest_geometry(robot: RobotModel) -> dict[str, Any]:
    """Robot proportions at the default pose, root at the origin with identity orientation:
    rigid offsets of pelvis-fixed keypoints (root frame) and limb segment lengths."""
    qpos = robot.default_qpos()
    qpos[:3] = 0.0
    qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
    data = robot.forward(qpos)
    pos = {n: data.site_xpos[i].copy() for n, i in zip(robot.keypoint_names,
                                                            robot.keypoint_sites, strict=True)}
    for side in SIDES:
        pos[f"{side}_hip"] = data.site_xpos[robot.hip_sites[side]].copy()
    sole = np.concatenate([data.site_xpos[robot.sole_sites[s]] for s in SIDES])
    lengths = {}
    for side in SIDES:
        for chain in (LEG_CHAIN, ARM_CHAIN):
            for a, b in zip(chain[:-1], chain[1:], strict=True):
                lengths[f"{side}_{b}"] = float(np.linalg.norm(pos[f"{side}_{b}"]
                                                              - pos[f"{side}_{a}"]))
    hip_center = 0.5 * (pos["left_hip"] + pos["right_hip"])
    ankle_height = float(np.mean([pos[f"{s}_ankle"][2] for s in SIDES]) - sole[:, 2].min())
    leg = np.mean([lengths[f"{s}_knee"] + lengths[f"{s}_ankle"] for s in SIDES])
    sole_below = {n: float(np.mean([pos[f"{s}_{n}"][2] for s in SIDES]) - sole[:, 2].min())
                  for n in ("ankle", "foot")}
    return {"pos": pos, "lengths": lengths, "hip_center": hip_center,
            "ankle_height": ankle_height, "sole_below": sole_below,
            "leg_length": float(leg + ankle_height)}


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def torso_frames(joints: np.ndarray) -> np.ndarray:
    """Human torso orientation (T, 3, 3), columns (forward, left, up), from SMPL joints (T,24,3)."""
    j = {n: joints[:, i] for n, i in JOINT_INDEX.items()}
    hips = 0.5 * (j["left_hip"] + j["right_hip"])
    shoulders = 0.5 * (j["left_shoulder"] + j["right_shoulder"])
    up = _unit(shoulders - hips)
    left = (j["left_hip"] - j["right_hip"]) + (j["left_shoulder"] - j["right_shoulder"])
    left = _unit(left - np.sum(left * up, axis=-1, keepdims=True) * up)
    forward = np.cross(left, up)
    return np.stack([forward, left, up], axis=-1)


def human_sole_heights(joints: np.ndarray, size: float) -> np.ndarray:
    """Per-foot sole height (T, 2) above z = 0 (left, right): the lower of ankle and ball joint,
    less their rest heights above the sole (scaled by the body ``size`` relative to SMPL)."""
    out = []
    for side in SIDES:
        ankle = joints[:, JOINT_INDEX[f"{side}_ankle"], 2] - ANKLE_HEIGHT_M * size
        ball = joints[:, JOINT_INDEX[f"{side}_foot"], 2] - FOOT_JOINT_HEIGHT_M * size
        out.append(np.minimum(ankle, ball))
    return np.stack(out, axis=1)


def human_leg_length(joints: np.ndarray) -> float:
    """Mean hip→knee→ankle length over frames and sides (m) of a clip's joints (T, 24, 3)."""
    lengths = []
    for side in SIDES:
        hip, knee, ankle = (joints[:, JOINT_INDEX[f"{side}_{n}"]] for n in ("hip", "knee", "ankle"))
        lengths.append(np.linalg.norm(knee - hip, axis=-1) + np.linalg.norm(ankle - knee, axis=-1))
    return float(np.median(np.concatenate(lengths)))


SMPL_LEG_LENGTH = float(np.linalg.norm(SMPL_REST_OFFSETS[4]) + np.linalg.norm(SMPL_REST_OFFSETS[7]))


def scaled_targets(clip: MotionClip, robot: RobotModel) -> dict[str, np.ndarray]:
    """The scaled human: keypoint targets (T, K, 3) in robot proportions, torso frames (T, 3, 3),
    per-foot sole heights (T, 2) and the scale factor. The human ground (lowest sole level,
    2nd percentile over the clip) is moved to z = 0."""
    geometry = rest_geometry(robot)
    joints = clip.joints.copy()
    human_leg = human_leg_length(joints)
    size = human_leg / SMPL_LEG_LENGTH
    soles = human_sole_heights(joints, size)
    ground = np.percentile(soles.min(axis=1), 2)
    joints[..., 2] -= ground
    soles -= ground
    scale = geometry["leg_length"] / (human_leg + ANKLE_HEIGHT_M * size)
    frames = torso_frames(joints)
    j = {n: joints[:, i] for n, i in JOINT_INDEX.items()}
    hip_center = 0.5 * (j["left_hip"] + j["right_hip"]) * scale
    pos = geometry["pos"]
    rigid_origin = geometry["hip_center"]
    points: dict[str, np.ndarray] = {}

    def rigid(name: str) -> np.ndarray:
        return hip_center + np.einsum("tij,j->ti", frames, pos[name] - rigid_origin)

    points["pelvis"] = rigid("pelvis")
    for side in SIDES:
        for chain in (LEG_CHAIN, ARM_CHAIN):
            anchor = f"{side}_{chain[0]}"
            points[anchor] = rigid(anchor)
            for a, b in zip(chain[:-1], chain[1:], strict=True):
                direction = _unit(j[f"{side}_{b}"] - j[f"{side}_{a}"])
                points[f"{side}_{b}"] = (points[f"{side}_{a}"]
                                         + geometry["lengths"][f"{side}_{b}"] * direction)
    targets = np.stack([points[n] for n in robot.keypoint_names], axis=1)
    return {"targets": targets, "frames": frames, "soles": soles * scale, "scale": scale}
