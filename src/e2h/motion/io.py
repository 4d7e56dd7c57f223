"""Human motion readers (AMASS npz, BVH) into the common clip (:mod:`e2h.formats.motion_clip`).

BVH: any joint hierarchy and rotation channel order (e.g. CMU's ``Zrotation Yrotation
Xrotation``); rotations compose in channel order (intrinsic, as BVH specifies). Y-up files are
turned z-up. Lengths are converted to metres by inferring the scale from the skeleton's rest
stature (see :func:`e2h.motion.bvh.bvh_stature_units`), never from a fixed unit; the parser is
:mod:`e2h.motion.bvh`. The joint naming convention (CMU, Bandai, Mixamo) is chosen from the
file's joint names (:mod:`e2h.motion.conventions`); another skeleton passes its own map.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from e2h.errors import E2HInputError
from e2h.formats.motion_clip import MotionClip, load_npz
from e2h.formats.skeleton import (
    JOINT_INDEX,
    SMPL_JOINTS,
    SMPL_TO_ZUP,
    forward_kinematics,
    smpl_model_joints,
)
from e2h.motion.bvh import (
    bvh_forward_kinematics,
    bvh_stature_units,
    drop_reference_frame,
    parse_bvh,
)
from e2h.motion.conventions import AUTO, CMU, choose_convention
from e2h.motion.settings import MotionSettings, SourceSettings

TARGET_FPS = 30.0

# CMU (31-joint BVH) → SMPL joint (the ``cmu`` convention's map; kept importable here).
CMU_TO_SMPL: dict[str, str] = dict(CMU.joint_map)

# Y-up files (BVH, SMPL native) → z-up world; the same cyclic axis permutation as SMPL's.
YUP_TO_ZUP = SMPL_TO_ZUP


# --- AMASS ------------------------------------------------------------------------------------

def read_amass(path: Path | str, keyword: str | None = None, smpl_model_dir: Path | str | None
               = None, target_fps: float = TARGET_FPS) -> MotionClip:
    """Read an AMASS npz (keys poses, trans, betas, gender, mocap_framerate) into a clip.

    Joints come from the neutral SMPL skeleton (:func:`forward_kinematics`), or from smplx with
    the user's model files when ``smpl_model_dir`` is given. ``keyword`` defaults to the file's
    ``keyword`` entry.
    """
    data = load_npz(path)
    for key in ("poses", "trans", "mocap_framerate"):
        if key not in data:
            raise E2HInputError(path, key, "missing key in AMASS npz")
    poses = np.asarray(data["poses"], dtype=np.float64)
    trans = np.asarray(data["trans"], dtype=np.float64)
    if poses.ndim != 2 or poses.shape[1] < 72 or poses.shape[1] % 3:
        raise E2HInputError(path, "poses", f"expected (T, 72+) axis-angle, got {poses.shape}")
    if trans.shape != (poses.shape[0], 3):
        raise E2HInputError(path, "trans", f"expected ({poses.shape[0]}, 3), got {trans.shape}")
    if poses.shape[0] < 2:
        raise E2HInputError(path, "poses", "needs at least 2 frames")
    for key, values in (("poses", poses), ("trans", trans)):
        bad = np.argwhere(~np.isfinite(values))
        if len(bad):
            frame, column = (int(v) for v in bad[0])
            channel = (f"{SMPL_JOINTS[column // 3]} axis-angle {'xyz'[column % 3]}"
                       if key == "poses" and column < 3 * len(SMPL_JOINTS)
                       else f"column {column}" if key == "poses" else "xyz"[column])
            raise E2HInputError(path, f"{key} frame {frame} channel {column} ({channel})",
                                f"non-finite value {values[frame, column]} ({len(bad)} "
                                f"non-finite values; frames count from 0)")
    fps = float(np.asarray(data["mocap_framerate"]))
    if not np.isfinite(fps) or fps <= 0:
        raise E2HInputError(path, "mocap_framerate", f"must be > 0, got {fps}")
    if keyword is None:
        if "keyword" not in data:
            raise E2HInputError(path, "keyword", "no keyword given and none in the file")
        keyword = str(data["keyword"])
    if smpl_model_dir is not None:
        gender = str(data.get("gender", "neutral"))
        joints = smpl_model_joints(poses, trans, data.get("betas", np.zeros(10)), gender,
                                   smpl_model_dir)
    else:
        joints = forward_kinematics(poses[:, :72], trans)
    root_rot = Rotation.from_rotvec(poses[:, :3]) * Rotation.from_matrix(SMPL_TO_ZUP.T)
    clip = MotionClip(joints=joints, root_pos=joints[:, 0].copy(),
                      root_quat=_wxyz(root_rot), fps=fps, keyword=keyword,
                      name=Path(path).stem, source=f"amass:{path}")
    return resample(clip, target_fps)


# --- BVH --------------------------------------------------------------------------------------

def read_bvh(path: Path | str, keyword: str, joint_map: Mapping[str, str] | None = None,
             stature_m: float = 1.55, up_axis: str = "y",
             target_fps: float = TARGET_FPS, convention: str = AUTO) -> MotionClip:
    """Read a BVH into a clip: SMPL joints (metres, z-up) at ``target_fps``.

    Args:
        joint_map: BVH joint name → SMPL joint name; None: the ``convention``'s map.
        stature_m: the subject's stature (sole to the head top), metres; the length unit is
            inferred as ``stature_m · covers / stature`` from the skeleton's stature in file
            units (:func:`bvh_stature_units`) and the share of the stature its chain covers
            (:attr:`e2h.motion.conventions.Convention.stature_covers`).
            A leading reference (T-pose) frame is dropped (:func:`drop_reference_frame`).
            Spine, collar and hand joints the map leaves out, or maps to a joint on a zero-length
            bone, are put between their neighbours (:data:`FILLED_FROM_NEIGHBOURS`).
        up_axis: the file's up axis, "y" (turned z-up) or "z".
        convention: ``auto`` (chosen from the joint names, :func:`choose_convention`) or
            ``cmu``, ``bandai``, ``mixamo``, ``deepmimic``.

    Raises:
        E2HInputError: a malformed file, or a skeleton no convention (or the given one, or the
            joint map) matches, naming the file and the joints it lacks.
    """
    path = Path(path)
    skel = parse_bvh(path)
    chosen, mapping = choose_convention(path, skel.names, convention, joint_map)
    index = {name: j for j, name in enumerate(skel.names)}
    positions, rotations = bvh_forward_kinematics(skel)
    skip = drop_reference_frame(positions)
    positions, rotations = positions[skip:], rotations[skip:]
    mapping = _without_zero_bones(skel.parents, index, positions, mapping)
    ends = ([index[n] for n, s in mapping.items() if s.endswith(("_ankle", "_foot"))],
            [index[n] for n, s in mapping.items() if s == "head"])
    stature = bvh_stature_units(skel, up_axis=1 if up_axis == "y" else 2, ends=ends)
    if stature <= 0:
        raise E2HInputError(path, "OFFSET", "skeleton has zero height")
    scale = stature_m * chosen.stature_covers / stature
    to_world = YUP_TO_ZUP if up_axis == "y" else np.eye(3)
    joints = np.full((positions.shape[0], len(SMPL_JOINTS), 3), np.nan)
    for bvh_name, smpl_name in mapping.items():
        joints[:, JOINT_INDEX[smpl_name]] = positions[:, index[bvh_name]] @ to_world.T * scale
    _fill_unmapped(joints)
    if chosen.root_from == "joints":
        root_rot = pelvis_rotation(joints)
    else:
        root = index[next(n for n, s in mapping.items() if s == "pelvis")]
        # BVH rest frames face +z with y up and x to the body's left, like SMPL's: the same
        # permutation gives the robot-convention body frame (x forward, y left, z up).
        root_rot = Rotation.from_matrix(to_world @ rotations[:, root] @ to_world.T)
    clip = MotionClip(joints=joints, root_pos=joints[:, 0].copy(), root_quat=_wxyz(root_rot),
                      fps=1.0 / skel.frame_time, keyword=keyword, name=path.stem,
                      source=f"bvh:{path} convention={chosen.name} unit={scale:.5f}m")
    return resample(clip, target_fps)


def pelvis_rotation(joints: np.ndarray) -> Rotation:
    """The pelvis orientation of joints (T, 24, 3) z-up in the body frame convention (x forward,
    y left, z up): y along the hip line (right → left hip), z along pelvis → spine1 made
    orthogonal to it, x = y × z."""
    left = joints[:, JOINT_INDEX["left_hip"]] - joints[:, JOINT_INDEX["right_hip"]]
    up = joints[:, JOINT_INDEX["spine1"]] - joints[:, JOINT_INDEX["pelvis"]]
    y = left / np.maximum(np.linalg.norm(left, axis=1, keepdims=True), 1e-12)
    z = up - np.sum(up * y, axis=1, keepdims=True) * y
    z /= np.maximum(np.linalg.norm(z, axis=1, keepdims=True), 1e-12)
    x = np.cross(y, z)
    return Rotation.from_matrix(np.stack([x, y, z], axis=2))


# SMPL joints the reader can fill from their neighbours (_fill_unmapped), in fill order:
# joint → (from, towards, fraction): from + (towards - from) · fraction. The hand end lies 0.3
# forearm lengths beyond the wrist.
_FILLS: dict[str, tuple[str, str, float]] = {
    "spine1": ("pelvis", "spine2", 0.5), "spine3": ("spine2", "neck", 0.5),
    **{f"{side}_{joint}": fill for side in ("left", "right") for joint, fill in (
        ("collar", ("spine3", f"{side}_shoulder", 0.5)),
        ("hand", (f"{side}_wrist", f"{side}_elbow", -0.3)))},
}
FILLED_FROM_NEIGHBOURS = tuple(_FILLS)


def _without_zero_bones(parents: Sequence[int], index: Mapping[str, int],
                        positions: np.ndarray, mapping: Mapping[str, str]) -> dict[str, str]:
    """The joint map less the joints the reader fills in that sit on their file parent in every
    frame: a zero-length bone has no direction, so the SMPL joint would collapse onto its
    neighbour (CMU's ``Neck`` and ``Left/RightShoulder`` lie on ``Spine1``), leaving the
    bone-direction IK of spine3 and the collars nothing to fit.

    Args:
        parents: the file's parent of each joint (-1 for the root); index: joint name → index.
        positions: (T, J, 3) joint positions of the file, file units.
    """
    extent = float(np.ptp(positions.reshape(-1, 3), axis=0).max()) or 1.0
    out = dict(mapping)
    for name, smpl in mapping.items():
        parent = parents[index[name]]
        if smpl not in FILLED_FROM_NEIGHBOURS or parent < 0:
            continue
        gap = np.linalg.norm(positions[:, index[name]] - positions[:, parent], axis=-1)
        if float(gap.max()) < 1e-6 * extent:
            del out[name]
    return out


def _fill_unmapped(joints: np.ndarray) -> None:
    """Fill SMPL joints the source skeleton lacks, in place, from their neighbours."""
    j = {n: joints[:, i] for n, i in JOINT_INDEX.items()}
    for name, (start, towards, fraction) in _FILLS.items():
        if np.isnan(j[name]).any():
            joints[:, JOINT_INDEX[name]] = j[start] + (j[towards] - j[start]) * fraction
    if np.isnan(joints).any():
        missing = [SMPL_JOINTS[k] for k in range(joints.shape[1]) if np.isnan(joints[:, k]).any()]
        raise ValueError(f"joint map leaves SMPL joints {missing} undefined")


def read_configured_bvh(path: Path | str, keyword: str, motion: MotionSettings) -> MotionClip:
    """:func:`read_bvh` with the configured convention, joint map, stature and up axis
    (``motion.bvh_*``)."""
    return read_bvh(path, keyword=keyword, joint_map=motion.bvh_joint_map,
                    stature_m=float(motion.bvh_stature_m), up_axis=motion.bvh_up_axis,
                    convention=motion.bvh_convention)


def read_source(path: Path | str, kind: str, keyword: str, source: SourceSettings | None,
                motion: MotionSettings) -> MotionClip:
    """A source clip (``kind`` ``amass`` or ``bvh``, see :class:`e2h.motion.sources.ClipSource`)
    read with the readers of its ``source`` (None: the synthetic library, read as AMASS)."""
    if kind == "amass":
        return read_amass(path, keyword=keyword, smpl_model_dir=motion.smpl_model_dir)
    if source is None:
        return read_configured_bvh(path, keyword, motion)
    return read_bvh(path, keyword=keyword, joint_map=source.joint_map,
                    stature_m=float(source.stature_m), up_axis=source.up_axis,
                    convention=source.convention)


# --- resampling -------------------------------------------------------------------------------

def resample(clip: MotionClip, target_fps: float = TARGET_FPS) -> MotionClip:
    """Resample a clip to ``target_fps``: positions linearly, the root orientation by slerp."""
    if abs(clip.fps - target_fps) < 1e-9:
        return clip
    duration = (clip.n_frames - 1) / clip.fps
    n_out = int(np.floor(duration * target_fps + 1e-9)) + 1
    t_in = np.arange(clip.n_frames) / clip.fps
    t_out = np.arange(n_out) / target_fps
    flat = clip.joints.reshape(clip.n_frames, -1)
    joints = np.stack([np.interp(t_out, t_in, flat[:, k]) for k in range(flat.shape[1])],
                      axis=1).reshape(n_out, -1, 3)
    quat = clip.root_quat
    slerp = Slerp(t_in, Rotation.from_quat(quat, scalar_first=True))
    return MotionClip(joints=joints, root_pos=joints[:, 0].copy(),
                      root_quat=_wxyz(slerp(t_out)), fps=float(target_fps),
                      keyword=clip.keyword, name=clip.name, source=clip.source)


def _wxyz(rotation: Rotation) -> np.ndarray:
    quat = rotation.as_quat(scalar_first=True)
    # One hemisphere (w >= 0) so consecutive frames do not flip sign.
    return np.where(quat[:, :1] < 0, -quat, quat)
