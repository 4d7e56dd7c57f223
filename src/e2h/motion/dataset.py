"""The training set of the generation models and the judge (``results/motion/model/
training_clips.npz``): clips of SMPL joints with their keyword and name.

File layout: ``joints`` float32 (sum of T_i, 24, 3) m z-up 30 fps, all clips concatenated;
``lengths`` (N,) frames per clip; ``keywords`` (N,); ``names`` (N,); ``origins`` (N,):
``synthetic`` or the name of the recorded source the clip comes from (absent in older files:
all synthetic). It is built by
:mod:`e2h.motion.generate.training_set` and read by the tokenizer, LM and judge trainings and the
generation evaluation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from e2h.errors import E2HInputError
from e2h.formats.motion_clip import load_clip, load_npz
from e2h.io_utils import atomic_path

SYNTHETIC = "synthetic"
SEED_STREAM = 7919   # the generation stage's random streams (see e2h.motion.generate.seeds)


@dataclass
class Clip:
    """One training (or held-out) clip."""

    joints: np.ndarray   # (T, 24, 3) m z-up, 30 fps
    keyword: str
    name: str
    origin: str = SYNTHETIC

    @property
    def recorded(self) -> bool:
        return self.origin != SYNTHETIC


def save_training_set(path: Path | str, clips: Sequence[Clip]) -> None:
    """Write the clips as one training-set npz (joints stored as float32), atomically."""
    with atomic_path(path) as tmp:
        np.savez(tmp, joints=np.concatenate([c.joints for c in clips]).astype(np.float32),
                 lengths=np.array([len(c.joints) for c in clips]),
                 keywords=np.array([c.keyword for c in clips]),
                 names=np.array([c.name for c in clips]),
                 origins=np.array([c.origin for c in clips]))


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
    origins = data.get("origins", np.full(len(data["names"]), SYNTHETIC))
    return [Clip(data["joints"][a:b].astype(np.float64), str(k), str(n), str(o))
            for a, b, k, n, o in zip(bounds[:-1], bounds[1:], data["keywords"], data["names"],
                                     origins, strict=True)]


def split_library(paths: Sequence[Path | str], fraction: float, seed: int
                  ) -> tuple[list[Path], list[Path]]:
    """(training, held-out) library clip paths: a clip whose provenance split is ``train`` or
    ``heldout`` goes there (the split by take of :mod:`e2h.motion.sources`); of the others,
    ``fraction`` of each keyword's clips (a seeded draw by file name) train, the rest are held
    out."""
    by_keyword: dict[str, list[Path]] = {}
    train, held = [], []
    for path in sorted(Path(p) for p in paths):
        clip = load_clip(path)
        split = clip.provenance.get("split", "")
        if split == "train":
            train.append(path)
        elif split == "heldout":
            held.append(path)
        else:
            by_keyword.setdefault(clip.keyword, []).append(path)
    for index, (_, group) in enumerate(sorted(by_keyword.items())):
        order = np.random.default_rng([int(seed), SEED_STREAM + 1, index]).permutation(
            len(group))
        n_train = int(round(float(fraction) * len(group)))
        train += [group[i] for i in order[:n_train]]
        held += [group[i] for i in order[n_train:]]
    return sorted(train), sorted(held)


def library_clip(path: Path | str) -> Clip:
    """A library clip file as a :class:`Clip` (its origin: the recorded source, or
    ``synthetic``)."""
    clip = load_clip(path)
    kind = clip.provenance.get("kind", SYNTHETIC)
    origin = SYNTHETIC if kind == SYNTHETIC else clip.provenance.get("source", kind)
    return Clip(clip.joints, clip.keyword, clip.name, origin)


def generator_clips(clips: Sequence[Clip], synthetic: str) -> list[Clip]:
    """The clips the tokenizer and the LM train on: every clip (``synthetic`` = ``all``), or
    (``fill``) the synthetic ones only for keywords without a recorded clip."""
    if synthetic == "all":
        return list(clips)
    recorded = {c.keyword for c in clips if c.recorded}
    return [c for c in clips if c.recorded or c.keyword not in recorded]


def keyword_groups(keywords: Sequence[str]) -> list[np.ndarray]:
    """Indices of the items of each keyword (for drawing keyword-balanced batches)."""
    order: dict[str, list[int]] = {}
    for i, k in enumerate(keywords):
        order.setdefault(k, []).append(i)
    return [np.array(v) for v in order.values()]


def balanced_draw(groups: Sequence[np.ndarray], n: int, rng: np.random.Generator
                  ) -> np.ndarray:
    """``n`` item indices: a keyword uniformly, then one of its items uniformly."""
    which = rng.integers(0, len(groups), n)
    return np.array([groups[g][rng.integers(0, len(groups[g]))] for g in which])


def training_keywords(keywords: Sequence[str], clips: Sequence[Clip]) -> list[str]:
    """The models' keyword list: the generation keywords, then any other keyword of the clips
    (sorted)."""
    words = list(keywords)
    return words + sorted({c.keyword for c in clips} - set(words))
