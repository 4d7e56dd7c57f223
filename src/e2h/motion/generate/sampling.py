"""Generate the stage's clips: K per keyword (or K for one free text), as human clips and,
optionally, their retargeted robot clips (``{keyword}_{k}.npz`` in each folder)."""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from e2h.formats.motion_clip import save_clip
from e2h.motion.generate.generator import MotionGenerator, description, generated_clip
from e2h.motion.generate.seeds import keyword_seed
from e2h.motion.generate.vocabulary import UnknownTextError
from e2h.motion.retarget import retarget_clip
from e2h.motion.settings import GenerateSettings, RetargetSettings
from e2h.robot.model import RobotModel

log = logging.getLogger(__name__)

TEXT_SEED_INDEX = 10_000   # the keyword_seed index of a free-text prompt


def generation_jobs(generator: MotionGenerator, keywords: Sequence[str], seed: int,
                    text: str | None = None, lm_path: Path | str = "<lm>"
                    ) -> list[tuple[str, str, int]]:
    """(keyword, prompt, sampling seed) per prompt: each keyword's canonical description, or
    the one free ``text`` (its keyword matched by the LM's vocabulary).

    Raises:
        UnknownTextError: ``text`` matches no keyword (naming ``lm_path``).
    """
    if text:
        try:
            keyword = generator.vocab.match(text)
        except UnknownTextError as err:
            raise UnknownTextError(lm_path, err.field, err.problem) from None
        return [(keyword, text, keyword_seed(seed, TEXT_SEED_INDEX))]
    return [(k, description(k), keyword_seed(seed, i)) for i, k in enumerate(keywords)]


def generate_clips(generator: MotionGenerator, jobs: Sequence[tuple[str, str, int]],
                   options: GenerateSettings, out_dir: Path,
                   robot: RobotModel | None = None, retarget: RetargetSettings | None = None,
                   robot_out_dir: Path | None = None) -> dict[str, float]:
    """``options.clips_per_keyword`` clips per job into ``out_dir`` (and, with ``robot``, their
    robot clips into ``robot_out_dir``); returns the seconds spent sampling + decoding
    (``lm_decode_s``) and retargeting (``retarget_s``) and the clip count and lengths."""
    count = int(options.clips_per_keyword)
    timings = {"lm_decode_s": 0.0, "retarget_s": 0.0}
    frames = []
    for keyword, text, kw_seed in jobs:
        start = time.perf_counter()
        samples = generator.generate(text, count, kw_seed, options)
        timings["lm_decode_s"] += time.perf_counter() - start
        for k, joints in enumerate(samples):
            name = f"{keyword}_{k}"
            clip = generated_clip(joints, keyword, name, text)
            save_clip(clip, out_dir / f"{name}.npz")
            frames.append(clip.n_frames)
            if robot is not None:
                start = time.perf_counter()
                retarget_clip(clip, robot, retarget).clip.save(robot_out_dir / f"{name}.npz")
                timings["retarget_s"] += time.perf_counter() - start
    metrics = timings | {"n_clips": len(frames), "frames_mean": float(np.mean(frames)),
                         "frames_min": float(np.min(frames)), "frames_max": float(np.max(frames))}
    log.info("generated %d clips: %s", len(frames), metrics)
    return metrics


def generate_files(tokenizer_path: Path, lm_path: Path, keywords: Sequence[str], seed: int,
                   options: GenerateSettings, out_dir: Path, text: str | None = None,
                   robot: RobotModel | None = None, retarget: RetargetSettings | None = None,
                   robot_out_dir: Path | None = None) -> dict[str, float]:
    """The ``generate`` action: load the models, then :func:`generation_jobs` and
    :func:`generate_clips` (see there)."""
    generator = MotionGenerator.load(tokenizer_path, lm_path)
    jobs = generation_jobs(generator, keywords, seed, text, lm_path)
    return generate_clips(generator, jobs, options, out_dir, robot, retarget, robot_out_dir)
