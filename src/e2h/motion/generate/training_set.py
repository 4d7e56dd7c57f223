"""The training set of the generation models and the judge (:mod:`e2h.motion.dataset`).

Synthetic keyword clips drawn for training (``motion.features.train_variations_per_keyword``
per keyword, from their own random stream of the config seed, so they never coincide with the
library's clips) plus, when ``motion.features.library_train_fraction`` > 0, that fraction of
the library clips per keyword (AMASS/BVH data). The other library clips are held out
(:func:`split_library`): the evaluation's "real" set, never seen by the tokenizer, the LM or the
judge.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from e2h.formats.motion_clip import load_clip
from e2h.formats.skeleton import forward_kinematics
from e2h.motion.dataset import Clip, save_training_set
from e2h.motion.generate.seeds import SEED_STREAM
from e2h.motion.settings import FeaturesSettings
from e2h.synth.motion import GENERATORS, Variation, make_clip

log = logging.getLogger(__name__)


def synthetic_training_clips(keywords: Sequence[str], count: int, duration_s: float, seed: int
                             ) -> list[Clip]:
    """``count`` synthetic clips per keyword (own seed stream), about ``duration_s`` long
    (stretched by 0.9–1.1); keywords the synthetic library does not know are skipped."""
    out = []
    for index, word in enumerate(keywords):
        if word not in GENERATORS:
            continue
        rng = np.random.default_rng([int(seed), SEED_STREAM, index])
        for k in range(int(count)):
            speed, amplitude, stretch = rng.uniform([0.8, 0.8, 0.9], [1.25, 1.15, 1.1])
            variation = Variation(speed=float(speed), amplitude=float(amplitude), style=k % 2,
                                  mirror=(k // 2) % 2 == 1,
                                  duration_s=float(duration_s) * float(stretch))
            poses, trans = make_clip(word, variation)
            out.append(Clip(forward_kinematics(poses, trans), word, f"train_{word}_{k:02d}"))
    return out


def split_library(paths: Sequence[Path | str], fraction: float, seed: int
                  ) -> tuple[list[Path], list[Path]]:
    """(training, held-out) library clip paths: ``fraction`` of each keyword's clips (a seeded
    draw by file name) train, the rest are held out."""
    by_keyword: dict[str, list[Path]] = {}
    for path in sorted(Path(p) for p in paths):
        by_keyword.setdefault(load_clip(path).keyword, []).append(path)
    train, held = [], []
    for index, (_, group) in enumerate(sorted(by_keyword.items())):
        order = np.random.default_rng([int(seed), SEED_STREAM + 1, index]).permutation(
            len(group))
        n_train = int(round(float(fraction) * len(group)))
        train += [group[i] for i in order[:n_train]]
        held += [group[i] for i in order[n_train:]]
    return train, held


def library_clip(path: Path | str) -> Clip:
    """A library clip file as a :class:`Clip`."""
    clip = load_clip(path)
    return Clip(clip.joints, clip.keyword, clip.name)


def training_clips(keywords: Sequence[str], library: Sequence[Path | str],
                   features: FeaturesSettings, duration_s: float, seed: int) -> list[Clip]:
    """Synthetic training clips plus the training share of the library (see module doc).

    Raises:
        ValueError: neither source gives a clip.
    """
    clips = synthetic_training_clips(keywords, features.train_variations_per_keyword,
                                     duration_s, seed)
    train, _ = split_library(library, features.library_train_fraction, seed)
    clips += [library_clip(p) for p in train]
    if not clips:
        raise ValueError("no training clips: set motion.features.train_variations_per_keyword "
                         "> 0 or library_train_fraction > 0")
    return clips


def build_training_set(keywords: Sequence[str], library: Sequence[Path | str],
                       features: FeaturesSettings, duration_s: float, seed: int, out: Path
                       ) -> dict[str, float]:
    """Write the training set ``out``; returns its ``n_clips``, ``n_frames`` and ``seconds``."""
    start = time.perf_counter()
    clips = training_clips(keywords, library, features, duration_s, seed)
    save_training_set(out, clips)
    seconds = time.perf_counter() - start
    n_frames = sum(len(c.joints) for c in clips)
    log.info("%d training clips (%d frames) in %.1f s", len(clips), n_frames, seconds)
    return {"n_clips": len(clips), "n_frames": n_frames, "seconds": seconds}
