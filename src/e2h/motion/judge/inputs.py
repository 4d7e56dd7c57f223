"""The judge's inputs: keypoints (T, J, 3) m at 30 fps of human clips (common npz, AMASS npz,
BVH, joints ``.npy``) and of robot clips (MuJoCo forward kinematics of ``qpos`` at the keypoint
sites, read through :class:`e2h.robot.clip.RobotClip`)."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from e2h.errors import E2HInputError
from e2h.formats.motion_clip import load_clip, load_npz
from e2h.formats.skeleton import JOINT_INDEX, SMPL_JOINTS
from e2h.motion.io import read_amass, read_configured_bvh
from e2h.motion.judge.features import FPS, MIN_FRAMES
from e2h.motion.settings import MotionSettings
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel


@dataclass
class JudgedClip:
    """Keypoints of one clip for the judge: ``points`` (T, J, 3) m at 30 fps."""

    path: Path
    points: np.ndarray
    keyword: str


def _bvh_keyword(path: Path) -> str:
    index = path.parent / "INDEX.tsv"
    if index.is_file():
        with open(index, newline="") as handle:
            for row in csv.DictReader(handle, delimiter="\t"):
                if row.get("file") == path.name:
                    return row.get("keyword", "")
    return ""


def load_human_points(path: Path | str, names: Sequence[str],
                      motion: MotionSettings | None = None) -> JudgedClip:
    """Keypoints of a human clip: common-format npz, AMASS npz, BVH or joints ``.npy``.

    ``.npy`` (the plug-in format for clips of an external text-to-motion model): joints
    (T, 24, 3) in metres, z up, SMPL order, 30 fps. BVH and AMASS files are read with the
    readers' settings of ``motion`` (None: the schema defaults); a BVH's keyword comes from
    the ``INDEX.tsv`` beside it, if any.
    """
    path = Path(path)
    motion = MotionSettings() if motion is None else motion
    keyword = ""
    if path.suffix.lower() == ".bvh":
        keyword = _bvh_keyword(path)
        joints = read_configured_bvh(path, keyword, motion).joints
    elif path.suffix.lower() == ".npy":
        try:
            joints = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as err:
            raise E2HInputError(path, "<file>", f"not a readable .npy ({err})") from None
        if joints.ndim != 3 or joints.shape[1:] != (len(SMPL_JOINTS), 3):
            raise E2HInputError(path, "joints", f"expected (T, 24, 3), got {joints.shape}")
        if not np.isfinite(joints).all():
            frame = int(np.argwhere(~np.isfinite(joints))[0][0])
            raise E2HInputError(path, f"joints frame {frame}", "non-finite value")
    else:
        files = set(load_npz(path))
        if "joints" in files:
            clip = load_clip(path)
        elif "poses" in files:
            clip = read_amass(path, keyword="", smpl_model_dir=motion.smpl_model_dir)
        else:
            raise E2HInputError(path, "joints", "neither a motion clip (joints) nor AMASS "
                                "(poses); robot clips need --robot")
        joints, keyword = clip.joints, clip.keyword
    if len(joints) < MIN_FRAMES:
        raise E2HInputError(path, "joints", f"{len(joints)} frames; the judge needs "
                            f"{MIN_FRAMES}")
    return JudgedClip(path, np.asarray(joints)[:, [JOINT_INDEX[n] for n in names]], keyword)


def robot_points(qpos: np.ndarray, robot: RobotModel, names: Sequence[str]) -> np.ndarray:
    """Robot keypoint positions (T, J, 3) m for ``qpos`` (T, nq), in the judge's joint order."""
    index = {n: k for k, n in enumerate(robot.keypoint_names)}
    missing = [n for n in names if n not in index]
    if missing:
        raise ValueError(f"robot has no keypoints {missing}")
    out = np.zeros((len(qpos), len(names), 3))
    sites = robot.keypoint_sites[[index[n] for n in names]]
    for t, q in enumerate(qpos):
        robot.forward(q)
        out[t] = robot.data.site_xpos[sites]
    return out


def load_robot_points(path: Path | str, names: Sequence[str], robot: RobotModel) -> JudgedClip:
    """Keypoints of a robot clip npz (``qpos``, ``fps``, ``keyword``) via forward kinematics."""
    clip = RobotClip.load(path, robot)
    qpos, fps = clip.qpos, clip.fps
    points = robot_points(qpos, robot, names)
    if abs(fps - FPS) > 1e-6:
        t_in = np.arange(len(points)) / fps
        t_out = np.arange(int(np.floor(t_in[-1] * FPS)) + 1) / FPS
        flat = points.reshape(len(points), -1)
        points = np.stack([np.interp(t_out, t_in, flat[:, k]) for k in range(flat.shape[1])],
                          1).reshape(len(t_out), len(names), 3)
    if len(points) < MIN_FRAMES:
        raise E2HInputError(path, "qpos", f"{len(points)} frames; the judge needs {MIN_FRAMES}")
    return JudgedClip(path, points, clip.keyword)
