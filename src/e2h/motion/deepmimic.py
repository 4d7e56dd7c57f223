"""DeepMimic motion files → BVH: the motion capture clips that DeepMimic (Peng et al. 2018)
retargeted to its 3-D humanoid, as shipped in ``pybullet_data/data/motions``.

A DeepMimic motion file is JSON, ``{"Loop": ..., "Frames": [[...], ...]}``, each frame 44
numbers: the frame's duration (s), the root position (3, y up), then local joint rotations in
the humanoid's joint order, quaternions ``w x y z`` for the spherical joints and one angle
(rad, about the joint's z axis) for the knees and elbows (:data:`FRAME_LAYOUT`). The skeleton
is not in the file: it is the humanoid's URDF (``pybullet_data/humanoid/humanoid.urdf``), whose
joint origins are in units of 4 m (the DeepMimic environment loads it at ``globalScaling``
0.25, :data:`URDF_SCALE`). It has no toe and no head joint: the toe is put at the front of the
foot box, 3/4 of the way from its centre to its tip on the sole, and the head at the centre of
the head sphere (End Sites at the box's tip and the sphere's top), so that the BVH reader
(:func:`e2h.motion.io.read_bvh`, convention ``deepmimic``) can map every joint the robot needs.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from e2h.errors import E2HInputError
from e2h.motion.bvh import BvhSkeleton

URDF_SCALE = 0.25
FRAME_WIDTH = 44
# (joint, number of values) after the duration, root position and root quaternion.
FRAME_LAYOUT: tuple[tuple[str, int], ...] = (
    ("chest", 4), ("neck", 4), ("right_hip", 4), ("right_knee", 1), ("right_ankle", 4),
    ("right_shoulder", 4), ("right_elbow", 1), ("left_hip", 4), ("left_knee", 1),
    ("left_ankle", 4), ("left_shoulder", 4), ("left_elbow", 1),
)
# The BVH's joints (parents first) and the parent of each; toes and head are the added ones.
BVH_JOINTS: tuple[tuple[str, str | None], ...] = (
    ("root", None), ("chest", "root"), ("neck", "chest"), ("head", "neck"),
    ("right_shoulder", "chest"), ("right_elbow", "right_shoulder"),
    ("right_wrist", "right_elbow"), ("left_shoulder", "chest"), ("left_elbow", "left_shoulder"),
    ("left_wrist", "left_elbow"), ("right_hip", "root"), ("right_knee", "right_hip"),
    ("right_ankle", "right_knee"), ("right_toe", "right_ankle"), ("left_hip", "root"),
    ("left_knee", "left_hip"), ("left_ankle", "left_knee"), ("left_toe", "left_ankle"),
)
ADDED_JOINTS = ("head", "right_toe", "left_toe")   # not in the URDF: from its collision shapes
ROTATION_CHANNELS = ["Zrotation", "Yrotation", "Xrotation"]
TOE_FRACTION = 0.75


@dataclass(frozen=True)
class DeepMimicBody:
    """The humanoid's rest skeleton in metres, y up, facing +x (its right along +z).

    Attributes:
        offsets: BVH joint name → offset from its parent joint (3,).
        end_sites: joint name → End Site offset (the head top, the toe tips).
    """

    offsets: dict[str, np.ndarray]
    end_sites: dict[str, np.ndarray]


def _floats(text: str | None, path: Path, field: str) -> np.ndarray:
    try:
        values = np.array([float(v) for v in (text or "").split()])
    except ValueError:
        raise E2HInputError(path, field, f"not numbers: {text!r}") from None
    if values.shape != (3,):
        raise E2HInputError(path, field, f"needs 3 numbers, got {text!r}")
    return values


def read_humanoid_urdf(path: Path | str) -> DeepMimicBody:
    """The rest skeleton of DeepMimic's ``humanoid.urdf`` (scaled by :data:`URDF_SCALE`).

    Raises:
        E2HInputError: the file is not XML, or lacks a joint, the foot box or the head sphere.
    """
    path = Path(path)
    try:
        # pybullet_data's copy ends in a NUL byte after </robot>, which XML parsers refuse.
        root = ET.fromstring(path.read_bytes().rstrip(b"\x00"))
    except (OSError, ET.ParseError) as err:
        raise E2HInputError(path, "<file>", f"cannot read as URDF ({err})") from None
    origins = {}
    for joint in root.iter("joint"):
        origin = joint.find("origin")
        origins[joint.get("name")] = _floats(origin.get("xyz") if origin is not None else None,
                                             path, f"joint {joint.get('name')} origin xyz")
    links = {link.get("name"): link for link in root.iter("link")}

    def collision(link: str, shape: str) -> tuple[np.ndarray, ET.Element]:
        element = links.get(link)
        found = element.find(f"collision/geometry/{shape}") if element is not None else None
        origin = element.find("collision/origin") if element is not None else None
        if found is None or origin is None:
            raise E2HInputError(path, f"link {link} collision", f"needs a {shape} with an origin")
        return _floats(origin.get("xyz"), path, f"link {link} collision origin xyz"), found

    offsets = {}
    for name, parent in BVH_JOINTS:
        if name in ADDED_JOINTS:
            continue
        if name not in origins:
            raise E2HInputError(path, f"joint {name}", "missing (not DeepMimic's humanoid?)")
        offsets[name] = origins[name] * URDF_SCALE if parent else np.zeros(3)
    head_centre, sphere = collision("neck", "sphere")
    try:
        radius = float(sphere.get("radius", ""))
    except ValueError:
        raise E2HInputError(path, "link neck collision sphere radius",
                            f"not a number: {sphere.get('radius')!r}") from None
    offsets["head"] = head_centre * URDF_SCALE
    end_sites = {"head": np.array([0.0, radius, 0.0]) * URDF_SCALE}
    for side in ("right", "left"):
        centre, box = collision(f"{side}_ankle", "box")
        size = _floats(box.get("size"), path, f"link {side}_ankle box size")
        sole = centre - np.array([0.0, size[1] / 2, 0.0])
        tip = sole + np.array([size[0] / 2, 0.0, 0.0])
        toe = sole + np.array([size[0] / 2 * TOE_FRACTION, 0.0, 0.0])
        offsets[f"{side}_toe"] = toe * URDF_SCALE
        end_sites[f"{side}_toe"] = (tip - toe) * URDF_SCALE
    return DeepMimicBody(offsets=offsets, end_sites=end_sites)


def read_motion_frames(path: Path | str) -> tuple[np.ndarray, float]:
    """The frames (T, 44) of a DeepMimic motion file and its frame duration (s).

    Raises:
        E2HInputError: not JSON, no ``Frames``, a frame of another width, non-finite values,
            or frame durations that differ.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
        frames = np.asarray(data["Frames"], dtype=float)
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise E2HInputError(path, "Frames", f"not a DeepMimic motion file ({err})") from None
    if frames.ndim != 2 or frames.shape[1] != FRAME_WIDTH or len(frames) < 2:
        raise E2HInputError(path, "Frames", f"needs >= 2 frames of {FRAME_WIDTH} numbers, got "
                            f"shape {frames.shape}")
    bad = np.argwhere(~np.isfinite(frames))
    if len(bad):
        raise E2HInputError(path, f"Frames[{bad[0][0]}][{bad[0][1]}]", "non-finite value")
    durations = frames[:-1, 0]
    if np.any(durations <= 0) or np.ptp(durations) > 1e-6:
        raise E2HInputError(path, "Frames[*][0]", "frame durations must be equal and > 0, got "
                            f"{durations.min():.6f}…{durations.max():.6f} s")
    return frames, float(durations[0])


def _zyx_degrees(quat_wxyz: np.ndarray) -> np.ndarray:
    rot = Rotation.from_quat(quat_wxyz[:, [1, 2, 3, 0]])
    return rot.as_euler("ZYX", degrees=True)


def deepmimic_bvh(frames: np.ndarray, frame_time: float, body: DeepMimicBody) -> BvhSkeleton:
    """A BVH skeleton with the motion of DeepMimic ``frames`` (T, 44), metres, y up.

    Every joint gets ``Zrotation Yrotation Xrotation`` channels (intrinsic ZYX, as
    :func:`e2h.motion.bvh.bvh_forward_kinematics` composes them), the root also its position;
    knees and elbows are rotations about z; wrists, toes and head have zero rotations.
    """
    n = len(frames)
    local: dict[str, np.ndarray] = {"root": _zyx_degrees(frames[:, 4:8])}
    column = 8
    for name, width in FRAME_LAYOUT:
        values = frames[:, column:column + width]
        column += width
        if width == 4:
            local[name] = _zyx_degrees(values)
        else:
            local[name] = np.stack([np.degrees(values[:, 0]), np.zeros(n), np.zeros(n)], axis=1)
    names = [name for name, _ in BVH_JOINTS]
    columns = [frames[:, 1:4]]
    for name in names:
        columns.append(local.get(name, np.zeros((n, 3))))
    return BvhSkeleton(
        names=names,
        parents=[-1 if p is None else names.index(p) for _, p in BVH_JOINTS],
        offsets=np.stack([body.offsets[name] for name in names]),
        channels=[(["Xposition", "Yposition", "Zposition"] if p is None else [])
                  + ROTATION_CHANNELS for _, p in BVH_JOINTS],
        end_sites={names.index(k): v for k, v in body.end_sites.items()},
        motion=np.concatenate(columns, axis=1),
        frame_time=frame_time,
    )
