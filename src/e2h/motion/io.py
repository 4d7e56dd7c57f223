"""Human motion readers (AMASS npz, BVH) into the common clip (:mod:`e2h.formats.motion_clip`).

BVH: any joint hierarchy and rotation channel order (e.g. CMU's ``Zrotation Yrotation
Xrotation``); rotations compose in channel order (intrinsic, as BVH specifies). Y-up files are
turned z-up. Lengths are converted to metres by inferring the scale from the skeleton's rest
stature (see :func:`bvh_stature_units`), never from a fixed unit. :data:`CMU_TO_SMPL` maps CMU
joint names to SMPL joints; another skeleton passes its own map.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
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

TARGET_FPS = 30.0

# CMU (31-joint BVH) → SMPL joint. SMPL joints without a CMU counterpart are filled in by
# :func:`_fill_unmapped` (hands: extrapolated from forearms when there is no finger joint).
CMU_TO_SMPL: dict[str, str] = {
    "Hips": "pelvis", "LeftUpLeg": "left_hip", "RightUpLeg": "right_hip",
    "LeftLeg": "left_knee", "RightLeg": "right_knee", "LeftFoot": "left_ankle",
    "RightFoot": "right_ankle", "LeftToeBase": "left_foot", "RightToeBase": "right_foot",
    "Spine": "spine1", "Spine1": "spine2", "Neck": "spine3", "Neck1": "neck", "Head": "head",
    "LeftShoulder": "left_collar", "RightShoulder": "right_collar", "LeftArm": "left_shoulder",
    "RightArm": "right_shoulder", "LeftForeArm": "left_elbow", "RightForeArm": "right_elbow",
    "LeftHand": "left_wrist", "RightHand": "right_wrist", "LeftHandIndex1": "left_hand",
    "RightHandIndex1": "right_hand",
}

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

@dataclass
class BvhSkeleton:
    """A parsed BVH: joint names, parents, rest offsets (file units), channels, frames."""

    names: list[str]
    parents: list[int]
    offsets: np.ndarray             # (J, 3) parent-relative rest offsets, file units
    channels: list[list[str]]       # per joint, e.g. ["Xposition", ..., "Zrotation"]
    end_sites: dict[int, np.ndarray]  # joint index → End Site offset
    motion: np.ndarray              # (T, n_channels) raw channel values (degrees, file units)
    frame_time: float


_AXES = {"X": 0, "Y": 1, "Z": 2}


def parse_bvh(path: Path | str) -> BvhSkeleton:
    """Parse a BVH file (HIERARCHY + MOTION) of any joint tree and channel order.

    Raises:
        E2HInputError: naming the file and the offending field (line number included).
    """
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise E2HInputError(path, "<file>", f"cannot read ({err})") from None
    lines = text.splitlines()
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[list[str]] = []
    end_sites: dict[int, np.ndarray] = {}
    stack: list[int] = []
    in_end_site = False
    pending: int | None = None  # joint opened by ROOT/JOINT whose '{' is awaited
    i = 0
    if not lines or lines[0].strip() != "HIERARCHY":
        raise E2HInputError(path, "HIERARCHY", "file must start with HIERARCHY")
    for i in range(1, len(lines)):
        tokens = lines[i].split()
        if not tokens:
            continue
        head = tokens[0]
        where = f"line {i + 1}"
        if head in ("ROOT", "JOINT"):
            if len(tokens) < 2:
                raise E2HInputError(path, f"{head} ({where})", "missing joint name")
            if head == "ROOT" and names:
                raise E2HInputError(path, f"ROOT ({where})", "only one ROOT is supported")
            names.append(tokens[1])
            parents.append(stack[-1] if stack else -1)
            offsets.append([0.0, 0.0, 0.0])
            channels.append([])
            pending = len(names) - 1
        elif head == "End":
            in_end_site = True
        elif head == "{":
            if in_end_site:
                continue
            if pending is None:
                raise E2HInputError(path, f"hierarchy ({where})", "unexpected '{'")
            stack.append(pending)
            pending = None
        elif head == "}":
            if in_end_site:
                in_end_site = False
            elif stack:
                stack.pop()
            else:
                raise E2HInputError(path, f"hierarchy ({where})", "unbalanced '}'")
        elif head == "OFFSET":
            try:
                values = [float(v) for v in tokens[1:4]]
            except ValueError:
                raise E2HInputError(path, f"OFFSET ({where})", "non-numeric value") from None
            if len(values) != 3:
                raise E2HInputError(path, f"OFFSET ({where})", "needs 3 numbers")
            if in_end_site:
                end_sites[stack[-1]] = np.array(values)
            elif pending is not None or stack:
                offsets[pending if pending is not None else stack[-1]] = values
        elif head == "CHANNELS":
            joint = stack[-1] if stack else None
            try:
                count = int(tokens[1])
            except (IndexError, ValueError):
                raise E2HInputError(path, f"CHANNELS ({where})", "missing channel count") from None
            names_here = tokens[2:]
            bad = [c for c in names_here
                   if not re.fullmatch(r"[XYZ](position|rotation)", c)]
            if joint is None or len(names_here) != count or bad:
                raise E2HInputError(path, f"CHANNELS ({where})",
                                    f"expected {count} of [XYZ]position/rotation, got "
                                    f"{names_here}")
            channels[joint] = names_here
        elif head == "MOTION":
            break
        else:
            raise E2HInputError(path, f"hierarchy ({where})", f"unknown keyword {head!r}")
    else:
        raise E2HInputError(path, "MOTION", "section missing")
    if stack or not names:
        raise E2HInputError(path, "HIERARCHY", "unbalanced braces or no joints")
    try:
        n_frames = int(lines[i + 1].split(":")[1])
        frame_time = float(lines[i + 2].split(":")[1])
    except (IndexError, ValueError):
        raise E2HInputError(path, "MOTION Frames/Frame Time", "missing or not a number") from None
    if frame_time <= 0:
        raise E2HInputError(path, "MOTION Frame Time", f"must be > 0, got {frame_time}")
    n_channels = sum(len(c) for c in channels)
    rows = [ln for ln in lines[i + 3:] if ln.strip()]
    if len(rows) < n_frames:
        raise E2HInputError(path, "MOTION Frames", f"header says {n_frames} frames, file has "
                            f"{len(rows)}")
    try:
        motion = np.array([[float(v) for v in row.split()] for row in rows[:n_frames]])
    except ValueError:
        raise E2HInputError(path, "MOTION", "non-numeric channel value") from None
    if motion.ndim != 2 or motion.shape[1] != n_channels:
        widths = sorted({len(r.split()) for r in rows[:n_frames]})
        raise E2HInputError(path, "MOTION", f"each frame needs {n_channels} values (from the "
                            f"CHANNELS lines), found {widths}")
    if n_frames < 2:
        raise E2HInputError(path, "MOTION Frames", "needs at least 2 frames")
    bad = np.argwhere(~np.isfinite(motion))
    if len(bad):
        frame, column = (int(v) for v in bad[0])
        labels = [f"{name} {chan}" for name, chans in zip(names, channels, strict=True)
                  for chan in chans]
        raise E2HInputError(path, f"MOTION frame {frame} channel {labels[column]}",
                            f"non-finite value {motion[frame, column]} ({len(bad)} non-finite "
                            f"values in {len(np.unique(bad[:, 0]))} frames; frames count from 0)")
    return BvhSkeleton(names=names, parents=parents, offsets=np.array(offsets),
                       channels=channels, end_sites=end_sites, motion=motion,
                       frame_time=frame_time)


def bvh_forward_kinematics(skel: BvhSkeleton) -> tuple[np.ndarray, np.ndarray]:
    """Global joint positions (T, J, 3) and rotations (T, J, 3, 3), file units and axes.

    Rotation channels of a joint compose in the order listed (``Zrotation Yrotation Xrotation``
    → R = Rz · Ry · Rx, i.e. intrinsic ZYX); position channels replace the rest offset.
    """
    n_frames = skel.motion.shape[0]
    n_joints = len(skel.names)
    positions = np.zeros((n_frames, n_joints, 3))
    rotations = np.zeros((n_frames, n_joints, 3, 3))
    column = 0
    for j in range(n_joints):
        chans = skel.channels[j]
        values = skel.motion[:, column:column + len(chans)]
        column += len(chans)
        local_pos = np.broadcast_to(skel.offsets[j], (n_frames, 3)).copy()
        rot_axes = ""
        rot_cols = []
        for k, name in enumerate(chans):
            if name.endswith("position"):
                local_pos[:, _AXES[name[0]]] = values[:, k]
            else:
                rot_axes += name[0]
                rot_cols.append(k)
        if rot_axes:
            local_rot = Rotation.from_euler(rot_axes.upper(), values[:, rot_cols],
                                            degrees=True).as_matrix()
        else:
            local_rot = np.broadcast_to(np.eye(3), (n_frames, 3, 3))
        parent = skel.parents[j]
        if parent < 0:
            positions[:, j] = local_pos
            rotations[:, j] = local_rot
        else:
            positions[:, j] = positions[:, parent] + np.einsum(
                "tij,tj->ti", rotations[:, parent], local_pos)
            rotations[:, j] = rotations[:, parent] @ local_rot
    return positions, rotations


def bvh_stature_units(skel: BvhSkeleton, up_axis: int = 1) -> float:
    """Rest stature in file units: the straightened length of the leg chain plus the head chain.

    The leg chain runs from the root to the lowest rest-pose End Site (the toe), the head chain to
    the highest (the head). Bones are counted with their full length when they point mostly up or
    down in the rest pose (so splayed rest legs, like CMU's 20-degree ones, do not shorten the
    estimate) and skipped when mostly horizontal (the foot). scale = ``stature_m / stature``.
    """
    rest = BvhSkeleton(skel.names, skel.parents, skel.offsets, skel.channels, skel.end_sites,
                       np.zeros((1, skel.motion.shape[1])), skel.frame_time)
    positions, rotations = bvh_forward_kinematics(rest)
    if not rest.end_sites:
        raise ValueError("skeleton has no End Site")
    tips = {j: positions[0, j] + rotations[0, j] @ off for j, off in rest.end_sites.items()}
    lowest = min(tips, key=lambda j: tips[j][up_axis])
    highest = max(tips, key=lambda j: tips[j][up_axis])

    def vertical_length(joint: int, tip_offset: np.ndarray) -> float:
        bones = [tip_offset]
        while joint > 0:
            bones.append(skel.offsets[joint])
            joint = skel.parents[joint]
        lengths = [np.linalg.norm(b) for b in bones]
        return float(sum(n for b, n in zip(bones, lengths, strict=True)
                         if n > 0 and abs(b[up_axis]) >= 0.5 * n))

    return (vertical_length(lowest, rest.end_sites[lowest])
            + vertical_length(highest, rest.end_sites[highest]))


def drop_reference_frame(positions: np.ndarray, factor: float = 5.0) -> int:
    """Number of leading frames to drop (0 or 1): a rest/T-pose reference frame that some BVH
    conversions (e.g. CMU's) put first is discontinuous with the motion that follows.

    Args:
        positions: (T, J, 3) global joint positions.
    """
    if positions.shape[0] < 4:
        return 0
    steps = np.abs(np.diff(positions, axis=0)).max(axis=(1, 2))
    typical = np.percentile(steps[1:], 99)
    return int(steps[0] > factor * max(typical, 1e-9))


def read_bvh(path: Path | str, keyword: str, joint_map: Mapping[str, str] | None = None,
             stature_m: float = 1.55, up_axis: str = "y",
             target_fps: float = TARGET_FPS) -> MotionClip:
    """Read a BVH into a clip: SMPL joints (metres, z-up) at ``target_fps``.

    Args:
        joint_map: BVH joint name → SMPL joint name (default :data:`CMU_TO_SMPL`).
        stature_m: the subject's stature as :func:`bvh_stature_units` measures it (sole to the
            head End Site), metres; the length unit is inferred as ``stature_m / stature``.
            A leading reference (T-pose) frame is dropped (:func:`drop_reference_frame`).
        up_axis: the file's up axis, "y" (turned z-up) or "z".
    """
    path = Path(path)
    skel = parse_bvh(path)
    joint_map = dict(joint_map or CMU_TO_SMPL)
    index = {name: j for j, name in enumerate(skel.names)}
    missing = [n for n, smpl in joint_map.items()
               if n not in index and smpl not in ("left_hand", "right_hand")]
    if missing:
        raise E2HInputError(path, "HIERARCHY", f"joints {missing} of the joint map not in file")
    positions, rotations = bvh_forward_kinematics(skel)
    skip = drop_reference_frame(positions)
    positions, rotations = positions[skip:], rotations[skip:]
    stature = bvh_stature_units(skel, up_axis=1 if up_axis == "y" else 2)
    if stature <= 0:
        raise E2HInputError(path, "OFFSET", "skeleton has zero height")
    scale = stature_m / stature
    to_world = YUP_TO_ZUP if up_axis == "y" else np.eye(3)
    joints = np.full((positions.shape[0], len(SMPL_JOINTS), 3), np.nan)
    for bvh_name, smpl_name in joint_map.items():
        if bvh_name in index:
            joints[:, JOINT_INDEX[smpl_name]] = positions[:, index[bvh_name]] @ to_world.T * scale
    _fill_unmapped(joints)
    root = index[next(n for n, s in joint_map.items() if s == "pelvis")]
    # BVH rest frames face +z with y up and x to the body's left, like SMPL's: the same
    # permutation gives the robot-convention body frame (x forward, y left, z up).
    root_rot = Rotation.from_matrix(to_world @ rotations[:, root] @ to_world.T)
    clip = MotionClip(joints=joints, root_pos=joints[:, 0].copy(), root_quat=_wxyz(root_rot),
                      fps=1.0 / skel.frame_time, keyword=keyword, name=path.stem,
                      source=f"bvh:{path} unit={scale:.5f}m")
    return resample(clip, target_fps)


def _fill_unmapped(joints: np.ndarray) -> None:
    """Fill SMPL joints the source skeleton lacks, in place, from their neighbours."""
    def fill(name: str, value: np.ndarray) -> None:
        k = JOINT_INDEX[name]
        if np.isnan(joints[:, k]).any():
            joints[:, k] = value

    j = {n: joints[:, i] for n, i in JOINT_INDEX.items()}
    fill("spine1", j["pelvis"] + (j["spine2"] - j["pelvis"]) * 0.5)
    fill("spine3", j["spine2"] + (j["neck"] - j["spine2"]) * 0.5)
    for side in ("left", "right"):
        fill(f"{side}_collar", j["spine3"] + (j[f"{side}_shoulder"] - j["spine3"]) * 0.5)
        forearm = j[f"{side}_wrist"] - j[f"{side}_elbow"]
        fill(f"{side}_hand", j[f"{side}_wrist"] + 0.3 * forearm)
    if np.isnan(joints).any():
        missing = [SMPL_JOINTS[k] for k in range(joints.shape[1]) if np.isnan(joints[:, k]).any()]
        raise ValueError(f"joint map leaves SMPL joints {missing} undefined")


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
