"""The training set of the generation models and the judge (``results/motion/model/
training_clips.npz``): clips of SMPL joints with their keyword and name.

File layout: ``joints`` float32 (sum of T_i, 24, 3) m z-up 30 fps, all clips concatenated;
``lengths`` (N,) frames per clip; ``keywords`` (N,); ``names`` (N,). It is built by
:mod:`e2h.motion.generate.training_set` and read by the tokenizer, LM and judge trainings and the
generation evaluation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from e2h.errors import E2HInputError
from e2h.formats.motion_clip import load_npz
from e2h.io_utils import atomic_path


@dataclass
class Clip:
    """One training (or held-out) clip."""

    joints: np.ndarray   # (T, 24, 3) m z-up, 30 fps
    keyword: str
    name: str


def save_training_set(path: Path | str, clips: Sequence[Clip]) -> None:
    """Write the clips as one training-set npz (joints stored as float32), atomically."""
    with atomic_path(path) as tmp:
        np.savez(tmp, joints=np.concatenate([c.joints for c in clips]).astype(np.float32),
                 lengths=np.array([len(c.joints) for c in clips]),
                 keywords=np.array([c.keyword for c in clips]),
                 names=np.array([c.name for c in clips]))


def load_training_set(path: Path | str) -> list[Clip]:
    """Every clip of a training-set npz (joints as float64).

    Raises:
        E2HInputError: the file lacks one of its keys.
    """
    data = load_npz(path)
    for key in ("joints", "lengths", "keywords", "names"):
        if key not in data:
            raise E2HInputError(path, key, "missing key in motion training set")
    bounds = np.concatenate([[0], np.cumsum(data["lengths"])])
    return [Clip(data["joints"][a:b].astype(np.float64), str(k), str(n))
            for a, b, k, n in zip(bounds[:-1], bounds[1:], data["keywords"], data["names"],
                                  strict=True)]


def training_keywords(keywords: Sequence[str], clips: Sequence[Clip]) -> list[str]:
    """The models' keyword list: the generation keywords, then any other keyword of the clips
    (sorted)."""
    words = list(keywords)
    return words + sorted({c.keyword for c in clips} - set(words))
