"""Retarget human clips (common format) to a robot: scaling, per-frame IK, contacts, ground.

Pipeline for one clip (all positions metres, world z up, ``fps`` of the clip):

1. **Scale** (:func:`scaled_targets`): the human is rebuilt in the robot's proportions. The hip
   centre moves with the human's, scaled by the ratio of leg lengths (robot / human, hip to
   sole); the torso orientation is the human's (pelvis-to-shoulders up axis, hip+shoulder left
   axis); rigid robot parts (pelvis, hips, shoulders) hang off that frame at the robot's rest
   offsets; limbs keep the human's bone *directions* with the robot's segment lengths. This is
   "the scaled human" that keypoint errors are measured against.
2. **Contacts** (:func:`contact_labels`): a foot is in contact when its sole is within
   ``contact_height_m`` of the ground and its horizontal speed below ``contact_speed_mps``
   (from the scaled human). Planted feet get IK targets on the floor (:func:`plant_feet`); with
   ``foot_lock`` they are also held at the segment's mean horizontal position, which removes
   skating inherited from the source.
3. **IK** (:class:`DlsIK`): damped least squares on MuJoCo site Jacobians, keypoint position
   tasks + a root orientation task + a weak posture prior; each iterate is clipped to the joint
   position limits intersected with the velocity limits around the previous frame, warm-started
   from the previous frame. Chosen over mink (QP per iteration) for throughput: see
   ``bench/retarget_throughput.py``.
4. **Smooth** joint angles and root position (Gaussian, ``smoothing_sigma_frames``), re-clip to
   position limits, enforce velocity limits by a forward clamp.
5. **Ground** (:func:`ground_offsets`): shift the root vertically so the lowest sole corner of a
   foot in contact touches z = 0, interpolated between contacts, never below the floor.

Output robot clip (``results/motion/robot/{clip}.npz``): ``qpos`` (T, 7+n) free-joint position,
quaternion wxyz, then joints in spec order (rad); ``qvel`` (T, 6+n) (MuJoCo convention: root
linear velocity in world, angular velocity in the root frame; joint rad/s); ``contacts`` (T, 2)
bool (left, right); ``fps``; ``keyword``; ``robot``; plus ``targets`` (T, K, 3), the scaled human
keypoints, and ``keypoints`` (K,) their SMPL names, for evaluation.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from scipy.ndimage import gaussian_filter1d

from e2h.formats.motion_clip import MotionClip
from e2h.formats.skeleton import (
    ANKLE_HEIGHT_M,
    FOOT_JOINT_HEIGHT_M,
    JOINT_INDEX,
    SMPL_REST_OFFSETS,
)
from e2h.robot.clip import RobotClip
from e2h.robot.model import SIDES, RobotModel

# Limb chains: (anchor, joint, joint, ...) in SMPL names; anchors are rigid on the robot torso.
LEG_CHAIN = ("hip", "knee", "ankle", "foot")
ARM_CHAIN = ("shoulder", "elbow", "wrist")

DEFAULTS: dict[str, Any] = {
    "ik_iterations": 4, "first_frame_iterations": 60, "damping": 1e-4,
    "position_weight": 1.0, "orientation_weight": 0.3, "posture_weight": 1e-3,
    "tolerance_m": 1e-4, "velocity_limit_scale": 1.0, "smoothing_sigma_frames": 1.0,
    "contact_height_m": 0.05, "contact_speed_mps": 0.5, "foot_lock": True,
    "ground_correction": True,
}


def retarget_settings(config: Mapping[str, Any]) -> dict[str, Any]:
    """``motion.retarget`` merged over :data:`DEFAULTS`."""
    return DEFAULTS | dict(((config.get("motion") or {}).get("retarget")) or {})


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


# --- 1. scaling -------------------------------------------------------------------------------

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


# --- 2. contacts ------------------------------------------------------------------------------

def contact_labels(soles: np.ndarray, targets: np.ndarray, keypoint_names: tuple[str, ...],
                   fps: float, height_m: float, speed_mps: float) -> np.ndarray:
    """(T, 2) bool foot contacts from sole heights (T, 2) and the scaled ankle/toe targets."""
    contacts = np.zeros(soles.shape, dtype=bool)
    for k, side in enumerate(SIDES):
        idx = [keypoint_names.index(f"{side}_{n}") for n in ("ankle", "foot")]
        foot = targets[:, idx, :2].mean(axis=1)
        speed = np.zeros(len(foot))
        if len(foot) > 1:
            step = np.linalg.norm(np.diff(foot, axis=0), axis=1) * fps
            speed[1:-1] = 0.5 * (step[1:] + step[:-1])
            speed[0], speed[-1] = step[0], step[-1]
        raw = (soles[:, k] < height_m) & (speed < speed_mps)
        # Drop one-frame blips either way (a 3-frame majority vote).
        padded = np.pad(raw.astype(int), 1, mode="edge")
        contacts[:, k] = (padded[:-2] + padded[1:-1] + padded[2:]) >= 2
    return contacts


def plant_feet(targets: np.ndarray, contacts: np.ndarray, keypoint_names: tuple[str, ...],
               sole_below: Mapping[str, float], lock_xy: bool = True) -> np.ndarray:
    """IK targets with planted feet on the floor (and, with ``lock_xy``, held still).

    In contact, a foot's ankle/toe targets move vertically so that the robot sole they imply
    (``sole_below[name]`` m under each keypoint, from the robot's rest geometry) touches z = 0;
    with ``lock_xy`` they are also held at the contact segment's mean x, y (no inherited skating).
    """
    planted = targets.copy()
    for k, side in enumerate(SIDES):
        idx = [keypoint_names.index(f"{side}_{n}") for n in ("ankle", "foot")]
        below = np.array([sole_below["ankle"], sole_below["foot"]])
        for start, stop in _segments(contacts[:, k]):
            segment = targets[start:stop][:, idx]
            sole = (segment[..., 2] - below).min(axis=1)
            planted[start:stop, idx, 2] = segment[..., 2] - sole[:, None]
            if lock_xy:
                planted[start:stop, idx, :2] = segment[..., :2].mean(axis=0)
    return planted


def _segments(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


# --- 3. IK ------------------------------------------------------------------------------------

class DlsIK:
    """Damped least-squares IK on MuJoCo Jacobians with box limits (position ∩ velocity)."""

    def __init__(self, robot: RobotModel, settings: Mapping[str, Any]):
        self.robot = robot
        self.settings = dict(settings)
        model = robot.model
        self.nv = model.nv
        self.n_sites = len(robot.keypoint_sites)
        self.jac_pos = np.zeros((3, self.nv))
        self.jac_rot = np.zeros((3, self.nv))
        self.jacobian = np.zeros((3 * self.n_sites + 3, self.nv))
        w_pos = float(settings["position_weight"])
        w_rot = float(settings["orientation_weight"])
        self.weights = np.concatenate([np.full(3 * self.n_sites, w_pos), np.full(3, w_rot)])
        self.posture = np.zeros(self.nv)
        self.posture[robot.joint_dof] = float(settings["posture_weight"])
        self.regulariser = np.diag(float(settings["damping"]) + self.posture)
        self.default_hinges = np.asarray(robot.spec.default_pose, dtype=np.float64)
        self.sites = [int(s) for s in robot.keypoint_sites]

    def solve_frame(self, qpos: np.ndarray, targets: np.ndarray, frame: np.ndarray,
                    lower: np.ndarray, upper: np.ndarray, iterations: int) -> np.ndarray:
        """Refine ``qpos`` (nq,) towards keypoint ``targets`` (K, 3) m and root orientation
        ``frame`` (3, 3); hinge angles stay inside [lower, upper] (n,). Returns the new qpos."""
        robot, model, data = self.robot, self.robot.model, self.robot.data
        jac = self.jacobian
        tol = float(self.settings["tolerance_m"])
        q = qpos.copy()
        error = np.empty(3 * self.n_sites + 3)
        for _ in range(iterations):
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            for k, site in enumerate(self.sites):
                mujoco.mj_jacSite(model, data, self.jac_pos, None, site)
                jac[3 * k:3 * k + 3] = self.jac_pos
            error[:-3] = (targets - data.site_xpos[self.sites]).ravel()
            mujoco.mj_jacBody(model, data, None, self.jac_rot, robot.root_body)
            jac[-3:] = self.jac_rot
            root_rot = data.xmat[robot.root_body].reshape(3, 3)
            error[-3:] = _rotation_log(frame @ root_rot.T)
            weighted = jac.T * self.weights
            hessian = weighted @ jac + self.regulariser
            gradient = weighted @ error
            gradient[robot.joint_dof] += self.posture[robot.joint_dof] * (
                self.default_hinges - q[robot.joint_qpos])
            step = np.linalg.solve(hessian, gradient)
            mujoco.mj_integratePos(model, q, step, 1.0)
            q[robot.joint_qpos] = np.clip(q[robot.joint_qpos], lower, upper)
            if np.abs(step).max() < tol:
                break
        return q

    def solve_clip(self, targets: np.ndarray, frames: np.ndarray, fps: float) -> np.ndarray:
        """qpos (T, nq) for keypoint targets (T, K, 3) and root frames (T, 3, 3)."""
        robot = self.robot
        n_frames = targets.shape[0]
        qpos = np.zeros((n_frames, robot.model.nq))
        q = robot.default_qpos()
        q[:3] = targets[0, robot.keypoint_names.index("pelvis")]
        q[3:7] = _matrix_to_wxyz(frames[0])
        max_step = robot.velocity_limit * float(self.settings["velocity_limit_scale"]) / fps
        iterations = int(self.settings["ik_iterations"])
        for t in range(n_frames):
            if t == 0:
                lower, upper = robot.joint_low, robot.joint_high
                n_iter = int(self.settings["first_frame_iterations"])
            else:
                hinges = q[robot.joint_qpos]
                lower = np.maximum(robot.joint_low, hinges - max_step)
                upper = np.minimum(robot.joint_high, hinges + max_step)
                n_iter = iterations
            q = self.solve_frame(q, targets[t], frames[t], lower, upper, n_iter)
            qpos[t] = q
        return qpos


def _rotation_log(rot: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of a rotation matrix (the orientation error, world frame)."""
    cos = np.clip(0.5 * (np.trace(rot) - 1.0), -1.0, 1.0)
    angle = np.arccos(cos)
    axis = np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    sin = np.sin(angle)
    if sin < 1e-6:
        return 0.5 * axis
    return axis * (angle / (2.0 * sin))


def _matrix_to_wxyz(rot: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot).ravel())
    return quat


# --- 4./5. smoothing, limits, ground ----------------------------------------------------------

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


def sole_heights(qpos: np.ndarray, robot: RobotModel) -> np.ndarray:
    """Lowest sole-corner height (T, 2) per foot (left, right), metres."""
    out = np.zeros((len(qpos), 2))
    for t, q in enumerate(qpos):
        robot.forward(q)
        for k, side in enumerate(SIDES):
            out[t, k] = robot.data.site_xpos[robot.sole_sites[side], 2].min()
    return out


def ground_offsets(soles: np.ndarray, contacts: np.ndarray) -> np.ndarray:
    """Vertical root shift (T,) m: planted feet touch z = 0 (interpolated between contact frames)
    and no sole goes below z = 0."""
    n_frames = len(soles)
    in_contact = contacts.any(axis=1)
    wanted = np.full(n_frames, np.nan)
    lowest_planted = np.where(contacts, soles, np.inf).min(axis=1)
    wanted[in_contact] = -lowest_planted[in_contact]
    if in_contact.any():
        t = np.arange(n_frames)
        offsets = np.interp(t, t[in_contact], wanted[in_contact])
    else:
        offsets = np.zeros(n_frames)
    return np.maximum(offsets, -soles.min(axis=1))


def velocities(qpos: np.ndarray, model: mujoco.MjModel, fps: float) -> np.ndarray:
    """qvel (T, nv) by forward differences (last frame repeated), MuJoCo velocity convention."""
    qvel = np.zeros((len(qpos), model.nv))
    for t in range(len(qpos) - 1):
        mujoco.mj_differentiatePos(model, qvel[t], 1.0 / fps, qpos[t], qpos[t + 1])
    if len(qpos) > 1:
        qvel[-1] = qvel[-2]
    return qvel


# --- the whole clip ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Retargeted:
    """A retargeted clip and the seconds its IK took."""

    clip: RobotClip
    ik_seconds: float


def retarget_clip(clip: MotionClip, robot: RobotModel, settings: Mapping[str, Any]
                  ) -> Retargeted:
    """Retarget one human clip to the robot (the five steps of the module docstring)."""
    scaled = scaled_targets(clip, robot)
    targets = scaled["targets"]
    contacts = contact_labels(scaled["soles"], targets, robot.keypoint_names, clip.fps,
                              float(settings["contact_height_m"]),
                              float(settings["contact_speed_mps"]))
    geometry = rest_geometry(robot)
    ik_targets = plant_feet(targets, contacts, robot.keypoint_names, geometry["sole_below"],
                            lock_xy=bool(settings["foot_lock"]))
    solver = DlsIK(robot, settings)
    start = time.perf_counter()
    qpos = solver.solve_clip(ik_targets, scaled["frames"], clip.fps)
    ik_seconds = time.perf_counter() - start
    qpos = smooth_and_limit(qpos, robot, clip.fps, float(settings["smoothing_sigma_frames"]),
                            float(settings["velocity_limit_scale"]))
    if settings["ground_correction"]:
        qpos[:, 2] += ground_offsets(sole_heights(qpos, robot), contacts)
    # Root quaternions in the w >= 0 hemisphere, as in the human clips.
    qpos[:, 3:7] *= np.where(qpos[:, 3:4] < 0, -1.0, 1.0)
    robot_clip = RobotClip(qpos=qpos, qvel=velocities(qpos, robot.model, clip.fps),
                           contacts=contacts, fps=clip.fps, keyword=clip.keyword,
                           robot=robot.spec.name, name=clip.name, targets=targets,
                           keypoints=robot.keypoint_names,
                           extras={"scale": np.float64(scaled["scale"])})
    return Retargeted(clip=robot_clip, ik_seconds=ik_seconds)
