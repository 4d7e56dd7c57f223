"""The training set of the generation models and the judge (:mod:`e2h.motion.dataset`).

Synthetic keyword clips drawn for training (``motion.features.train_variations_per_keyword``
per keyword, from their own random stream of the config seed, so they never coincide with the
library's clips) plus the library's training clips (:func:`split_library`): those whose
provenance split is ``train`` (their source's ``held_out`` says so: whole takes) and, for clips
without one, ``motion.features.library_train_fraction`` of each keyword's clips. The other
library clips are held out: the evaluation's "real" set, never seen by the tokenizer, the LM or
the judge. Recorded training clips keep at most ``motion.features.max_still_s`` seconds of
stillness at each end (:func:`trim_still_ends`; null: whole). Library clips longer than
``motion.features.max_clip_s`` are cut into equal
consecutive segments (the LM's sequences have a length limit); every training clip records its
origin (``synthetic`` or the recorded source), so the generator can leave out the synthetic
clips of keywords that have recorded ones (``motion.features.generator_synthetic``).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from e2h.formats.skeleton import forward_kinematics
from e2h.motion.dataset import Clip, library_clip, save_training_set, split_library
from e2h.motion.generate.metrics import still_frames
from e2h.motion.generate.seeds import SEED_STREAM
from e2h.motion.settings import FeaturesSettings
from e2h.synth.motion import FPS, GENERATORS, Variation, make_clip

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


def segments(clip: Clip, max_frames: int) -> list[Clip]:
    """The clip cut into equal consecutive segments of at most ``max_frames`` frames."""
    n = int(np.ceil(len(clip.joints) / max(1, max_frames)))
    if n <= 1:
        return [clip]
    bounds = np.linspace(0, len(clip.joints), n + 1).round().astype(int)
    return [Clip(clip.joints[a:b], clip.keyword, f"{clip.name}_s{k}", clip.origin)
            for k, (a, b) in enumerate(zip(bounds[:-1], bounds[1:], strict=True))]


def trim_still_ends(clip: Clip, max_frames: int) -> Clip:
    """The clip with at most ``max_frames`` still frames left at each end (a frame is still when
    no joint moves faster than :data:`~e2h.motion.generate.metrics.STILL_SPEED_MPS`); a clip
    that is still throughout keeps its first ``2 · max_frames + 1`` frames."""
    moving = np.flatnonzero(~still_frames(clip.joints, FPS))
    if len(moving) == 0:
        begin, end = 0, min(len(clip.joints), 2 * max_frames + 1)
    else:
        begin = max(0, int(moving[0]) - max_frames)
        end = min(len(clip.joints), int(moving[-1]) + 2 + max_frames)
    if (begin, end) == (0, len(clip.joints)):
        return clip
    return Clip(clip.joints[begin:end], clip.keyword, clip.name, clip.origin)


def training_clips(keywords: Sequence[str], library: Sequence[Path | str],
                   features: FeaturesSettings, duration_s: float, seed: int) -> list[Clip]:
    """Synthetic training clips plus the training share of the library (see module doc).

    Raises:
        ValueError: neither source gives a clip.
    """
    clips = synthetic_training_clips(keywords, features.train_variations_per_keyword,
                                     duration_s, seed)
    train, _ = split_library(library, features.library_train_fraction, seed)
    max_frames = int(round(features.max_clip_s * FPS))
    recorded = [library_clip(p) for p in train]
    if features.max_still_s is not None:
        still = int(round(features.max_still_s * FPS))
        recorded = [trim_still_ends(c, still) if c.recorded else c for c in recorded]
    clips += [s for c in recorded for s in segments(c, max_frames)]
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
    n_recorded = sum(c.recorded for c in clips)
    log.info("%d training clips (%d recorded; %d frames) in %.1f s", len(clips), n_recorded,
             n_frames, seconds)
    return {"n_clips": len(clips), "n_recorded": n_recorded, "n_frames": n_frames,
            "seconds": seconds}
