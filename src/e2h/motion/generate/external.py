"""Plug-in point for an external text-to-motion model (e.g. a real MotionGPT run elsewhere).

Put its clips as joints ``.npy`` (T, 24, 3) m z-up SMPL order 30 fps, AMASS npz or
common-format npz per keyword; :func:`load_external_clip` turns them into common clips
(``source: external:<path>``), which retarget and judge like generated ones
(``e2h motion import-generated``).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from e2h.errors import E2HInputError
from e2h.formats.motion_clip import MotionClip, load_clip, load_npz, save_clip
from e2h.motion.generate.features import FPS, joints_to_clip
from e2h.motion.io import read_amass

log = logging.getLogger(__name__)


def load_external_clip(path: Path | str, keyword: str, name: str) -> MotionClip:
    """A clip of an external text-to-motion model: joints ``.npy`` (T, 24, 3) m z-up SMPL order
    at 30 fps, AMASS npz (poses, trans, mocap_framerate) or a common-format clip npz.

    Raises:
        E2HInputError: an unreadable file, a wrong shape or a non-finite joint.
    """
    path = Path(path)
    if path.suffix.lower() == ".npy":
        try:
            joints = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as err:
            raise E2HInputError(path, "<file>", f"not a readable .npy ({err})") from None
        if joints.ndim != 3 or joints.shape[1:] != (24, 3) or len(joints) < 2:
            raise E2HInputError(path, "joints", f"expected (T >= 2, 24, 3), got {joints.shape}")
        if not np.isfinite(joints).all():
            frame = int(np.argwhere(~np.isfinite(joints))[0][0])
            raise E2HInputError(path, f"joints frame {frame}", "non-finite value")
        return joints_to_clip(np.asarray(joints, dtype=np.float64), FPS, keyword, name,
                              source=f"external:{path}")
    if "poses" in load_npz(path):
        clip = read_amass(path, keyword=keyword)
    else:
        clip = load_clip(path)
        clip.keyword = keyword
    clip.name, clip.source = name, f"external:{path}"
    return clip


def import_external_clip(source: Path, keyword: str, name: str, out: Path) -> MotionClip:
    """Write the external clip ``source`` as the common clip ``out``."""
    clip = load_external_clip(source, keyword, name)
    save_clip(clip, out)
    log.info("%s: %d frames (%s)", name, clip.n_frames, clip.source)
    return clip
