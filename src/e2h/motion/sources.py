"""Which human clips the workflow processes (synthetic library, AMASS subset or BVH folder),
and the names of the generated clips.

:func:`motion_clips` and :func:`generated_names` are evaluated when Snakemake builds the DAG,
so every clip name (the ``{clip}`` wildcard, the generated ``{keyword}_{k}``) is known from the
config and the source folders alone. Light on purpose: nothing here loads torch, mujoco or mne.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from e2h.config import ConfigError
from e2h.errors import E2HInputError
from e2h.motion.settings import GenerateSettings, MotionSettings
from e2h.settings import from_config
from e2h.synth.motion import GENERATORS, clip_names, library_keywords
from e2h.synth.settings import MotionSynthSettings
from e2h.vocabulary import VocabularySettings


@dataclass(frozen=True)
class ClipSource:
    """One source clip: its file, keyword and reader (``amass`` or ``bvh``)."""

    path: Path
    keyword: str
    kind: str


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", name)


def motion_clips(config: Mapping[str, Any], synth_dir: Path) -> dict[str, ClipSource]:
    """Clip name → source for the configured ``motion.source``, after checking that every
    vocabulary word's motion (``vocabulary.motion``) is one that source has.

    Raises:
        ConfigError: a source without its folder or files, or a word without a motion.
    """
    motion = from_config(MotionSettings, config)
    if motion.source == "synthetic":
        clips = synthetic_clips(clip_names(motion.synth, from_config(VocabularySettings, config)),
                                synth_dir)
    else:
        clips = recorded_clips(motion)
    check_word_motions(motion.source, from_config(VocabularySettings, config).word_motions(),
                       clips)
    return clips


def check_word_motions(source: str, word_motions: Mapping[str, str],
                       clips: Mapping[str, ClipSource]) -> None:
    """ConfigError naming the first vocabulary word (word → motion) whose motion the source
    cannot supply."""
    if source == "synthetic":
        known, what = set(GENERATORS), "the synthetic motion library knows"
    else:
        known, what = {c.keyword for c in clips.values()}, f"the {source} clips cover"
    for word, motion in word_motions.items():
        if motion not in known:
            named = "" if motion == word else f" (mapped to {motion!r})"
            raise ConfigError(
                f"config key vocabulary.motion: word {word!r}{named} has no motion; "
                f"{what}: {', '.join(sorted(known))} (map it to one of them in "
                f"vocabulary.motion, e.g. {{{word}: <motion>}})")


def clip_batches(clips: Sequence[str], batch_size: int) -> dict[str, list[str]]:
    """Batch label (``b000``, ...) → clip names, ``batch_size`` clips each, in sorted order."""
    names = sorted(clips)
    return {f"b{i // batch_size:03d}": names[i:i + batch_size]
            for i in range(0, len(names), batch_size)}


def batch_clips(clips: Sequence[str], batch_size: int, label: str, where: Path) -> list[str]:
    """The clip names of batch ``label`` of :func:`clip_batches` (the batching the DAG uses).

    Raises:
        E2HInputError: ``label`` is not a batch of these clips (``where`` names the folder).
    """
    batches = clip_batches(clips, batch_size)
    if label not in batches:
        raise E2HInputError(where, "--batch",
                            f"{label!r} is not a batch of this config ({', '.join(batches)})")
    return batches[label]


def synthetic_clips(names: Sequence[str], synth_dir: Path) -> dict[str, ClipSource]:
    """The synthetic library's clips ``{keyword}_{k:02d}`` as AMASS files in ``synth_dir``."""
    return {name: ClipSource(synth_dir / f"{name}.npz", name.rsplit("_", 1)[0], "amass")
            for name in names}


def recorded_clips(motion: MotionSettings) -> dict[str, ClipSource]:
    """The AMASS (``amass_root`` + ``amass_keywords`` globs) or BVH (``bvh_root`` + its index
    TSV with columns file, keyword) clips of ``motion.source``."""
    if motion.source == "amass":
        return _amass_clips(motion)
    if motion.source == "bvh":
        return _bvh_clips(motion)
    raise ConfigError(f"config key motion.source: unknown source {motion.source!r}")


def _amass_clips(motion: MotionSettings) -> dict[str, ClipSource]:
    root = motion.amass_root
    if not root:
        raise ConfigError("config key motion.amass_root: required when motion.source is amass")
    clips = {}
    for keyword, patterns in motion.amass_keywords.items():
        for pattern in [patterns] if isinstance(patterns, str) else patterns:
            for path in sorted(Path(root).glob(pattern)):
                clips[_safe(f"{keyword}__{path.stem}")] = ClipSource(path, keyword, "amass")
    if not clips:
        raise ConfigError(f"config key motion.amass_keywords: no files match under {root}")
    return clips


def _bvh_clips(motion: MotionSettings) -> dict[str, ClipSource]:
    root = motion.bvh_root
    if not root:
        raise ConfigError("config key motion.bvh_root: required when motion.source is bvh")
    index = Path(motion.bvh_index or Path(root) / "INDEX.tsv")
    if not index.is_file():
        raise ConfigError(f"config key motion.bvh_index: {index} does not exist")
    with open(index, newline="") as handle:
        rows = list(csv.DictReader(handle, delimiter="\t"))
    if not rows or not {"file", "keyword"} <= set(rows[0]):
        raise ConfigError(f"config key motion.bvh_index: {index} needs columns file, keyword")
    wanted = set(motion.keywords or [])
    return {_safe(Path(r["file"]).stem): ClipSource(Path(root) / r["file"], r["keyword"], "bvh")
            for r in rows if not wanted or r["keyword"] in wanted}


# --- generated clips ---------------------------------------------------------------------------

def generation_keywords(config: Mapping[str, Any]) -> list[str]:
    """The keywords motion is generated for: ``motion.synth.keywords``, else the motions the
    vocabulary's words map to (``vocabulary.motion``), as for the synthetic library."""
    return library_keywords(from_config(MotionSynthSettings, config),
                            from_config(VocabularySettings, config))


def generated_names(config: Mapping[str, Any]) -> list[str]:
    """``{keyword}_{k}`` names of the generated clips (known at DAG build)."""
    count = from_config(GenerateSettings, config).clips_per_keyword
    return [f"{w}_{k}" for w in generation_keywords(config) for k in range(count)]
