"""The motion library: source clips (AMASS npz or BVH) → common clips
(``results/motion/library/{clip}.npz``, :mod:`e2h.formats.motion_clip`), one batch at a time."""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence

from e2h.formats.motion_clip import save_clip
from e2h.motion.io import read_source
from e2h.motion.settings import MotionSettings
from e2h.motion.sources import ClipSource
from e2h.paths import WorkflowPaths

log = logging.getLogger(__name__)


def import_clips(clips: Mapping[str, ClipSource], names: Sequence[str], motion: MotionSettings,
                 paths: WorkflowPaths) -> int:
    """Read the source clips ``names`` with the configured readers and write each as a library
    clip named after its clip name; returns the total number of frames (30 fps)."""
    frames = 0
    for name in names:
        source = clips[name]
        clip = read_source(source.path, source.kind, source.keyword, motion)
        clip.name = name
        save_clip(clip, paths.motion_library_clip(name))
        log.info("%s: %d frames at %.0f fps (%s)", name, clip.n_frames, clip.fps, clip.source)
        frames += clip.n_frames
    return frames
