"""The human motion clip: the common format every motion source is turned into.

Common clip (``results/motion/library/{clip}.npz``), all float64 unless stated:

* ``joints`` (T, 24, 3): SMPL joints (order :data:`e2h.formats.skeleton.SMPL_JOINTS`), metres,
  world frame z up (x, y horizontal);
* ``root_pos`` (T, 3): pelvis position, metres;
* ``root_quat`` (T, 4): pelvis orientation, quaternion **wxyz**, of a body frame with x forward,
  y left, z up (identity = standing upright facing +x);
* ``fps``: frame rate (30 after resampling); ``keyword``, ``name``, ``source`` (strings);
* ``provenance`` (optional): a JSON object of strings, where the clip came from (``source``
  name, ``kind`` synthetic/bvh/amass, ``file``, ``content``, ``style``) and its ``split``
  (``train``, ``heldout`` or ``""``: see :mod:`e2h.motion.sources`).

Also the AMASS npz writer (the synthetic motion library is written in that format).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from e2h.errors import E2HInputError
from e2h.formats.skeleton import SMPL_JOINTS
from e2h.io_utils import atomic_path


@dataclass
class MotionClip:
    """One human motion clip in the common format (see the module docstring for shapes)."""

    joints: np.ndarray
    root_pos: np.ndarray
    root_quat: np.ndarray
    fps: float
    keyword: str
    name: str
    source: str = ""
    provenance: dict[str, str] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return int(self.joints.shape[0])


def save_clip(clip: MotionClip, path: Path | str) -> None:
    """Write a clip npz atomically."""
    with atomic_path(path) as tmp:
        np.savez(tmp, joints=clip.joints, root_pos=clip.root_pos, root_quat=clip.root_quat,
                 fps=np.float64(clip.fps), keyword=np.str_(clip.keyword),
                 name=np.str_(clip.name), source=np.str_(clip.source),
                 provenance=np.str_(json.dumps(clip.provenance, sort_keys=True)))


def load_clip(path: Path | str) -> MotionClip:
    """Read a common-format clip npz; malformed files raise :class:`E2HInputError`."""
    data = load_npz(path)
    for key in ("joints", "root_pos", "root_quat", "fps", "keyword"):
        if key not in data:
            raise E2HInputError(path, key, "missing key in motion clip")
    joints = np.asarray(data["joints"], dtype=np.float64)
    if joints.ndim != 3 or joints.shape[1:] != (len(SMPL_JOINTS), 3):
        raise E2HInputError(path, "joints", f"expected shape (T, 24, 3), got {joints.shape}")
    return MotionClip(joints=joints, root_pos=np.asarray(data["root_pos"], dtype=np.float64),
                      root_quat=np.asarray(data["root_quat"], dtype=np.float64),
                      fps=float(data["fps"]), keyword=str(data["keyword"]),
                      name=str(data["name"]) if "name" in data else Path(path).stem,
                      source=str(data["source"]) if "source" in data else "",
                      provenance=_provenance(path, data))


def _provenance(path: Path | str, data: dict[str, np.ndarray]) -> dict[str, str]:
    if "provenance" not in data:
        return {}
    try:
        value = json.loads(str(data["provenance"]))
    except json.JSONDecodeError:
        value = None
    if not isinstance(value, dict):
        raise E2HInputError(path, "provenance", "not a JSON object")
    return {str(k): str(v) for k, v in value.items()}


def load_npz(path: Path | str) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as npz:
            return {k: npz[k] for k in npz.files}
    except FileNotFoundError:
        raise E2HInputError(path, "<file>", "does not exist") from None
    except (OSError, ValueError, EOFError) as err:
        raise E2HInputError(path, "<file>", f"not a readable npz archive ({err})") from None


def write_amass_npz(path: Path | str, poses: np.ndarray, trans: np.ndarray, fps: float,
                    betas: np.ndarray | None = None, gender: str = "neutral",
                    keyword: str | None = None) -> None:
    """Write an AMASS-format npz: ``poses`` (T, 156) axis-angle (SMPL+H layout; joints beyond the
    first 24 zero), ``trans`` (T, 3) m z-up, ``betas`` (16,), ``gender``, ``mocap_framerate``;
    ``keyword`` is an extra key (AMASS readers ignore unknown keys)."""
    poses = np.asarray(poses, dtype=np.float64).reshape(len(poses), -1)
    full = np.zeros((len(poses), 156))
    full[:, : poses.shape[1]] = poses
    extra = {"keyword": np.str_(keyword)} if keyword else {}
    with atomic_path(path) as tmp:
        np.savez(tmp, poses=full, trans=np.asarray(trans, dtype=np.float64),
                 betas=np.zeros(16) if betas is None else np.asarray(betas, dtype=np.float64),
                 gender=np.str_(gender), mocap_framerate=np.float64(fps), **extra)
