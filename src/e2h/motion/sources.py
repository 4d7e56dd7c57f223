"""Which human clips the workflow processes: synthetic library, AMASS subset or BVH folder.

:func:`motion_clips` is evaluated when Snakemake builds the DAG, so every clip name (the
``{clip}`` wildcard) is known from the config and the source folders alone.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from e2h.config import ConfigError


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
    vocabulary word's motion (``vocabulary.motion``) is one that source has."""
    clips = _source_clips(config, synth_dir)
    check_word_motions(config, clips)
    return clips


def check_word_motions(config: Mapping[str, Any], clips: Mapping[str, ClipSource]) -> None:
    """ConfigError naming the first vocabulary word whose motion the source cannot supply."""
    from e2h.config import word_motions

    source = (config.get("motion") or {}).get("source", "synthetic")
    if source == "synthetic":
        from e2h.synth.motion import GENERATORS

        known, what = set(GENERATORS), "the synthetic motion library knows"
    else:
        known, what = {c.keyword for c in clips.values()}, f"the {source} clips cover"
    for word, motion in word_motions(config).items():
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


def _source_clips(config: Mapping[str, Any], synth_dir: Path) -> dict[str, ClipSource]:
    motion = config.get("motion") or {}
    source = motion.get("source", "synthetic")
    if source == "synthetic":
        from e2h.settings import from_config
        from e2h.synth.motion import clip_names
        from e2h.synth.settings import MotionSynthSettings
        from e2h.vocabulary import VocabularySettings

        names = clip_names(from_config(MotionSynthSettings, config),
                           from_config(VocabularySettings, config))
        return {name: ClipSource(synth_dir / f"{name}.npz", name.rsplit("_", 1)[0], "amass")
                for name in names}
    if source == "amass":
        root = motion.get("amass_root")
        if not root:
            raise ConfigError("config key motion.amass_root: required when motion.source is amass")
        clips = {}
        for keyword, patterns in (motion.get("amass_keywords") or {}).items():
            for pattern in [patterns] if isinstance(patterns, str) else patterns:
                for path in sorted(Path(root).glob(pattern)):
                    clips[_safe(f"{keyword}__{path.stem}")] = ClipSource(path, keyword, "amass")
        if not clips:
            raise ConfigError(f"config key motion.amass_keywords: no files match under {root}")
        return clips
    if source == "bvh":
        root = motion.get("bvh_root")
        if not root:
            raise ConfigError("config key motion.bvh_root: required when motion.source is bvh")
        index = Path(motion.get("bvh_index") or Path(root) / "INDEX.tsv")
        if not index.is_file():
            raise ConfigError(f"config key motion.bvh_index: {index} does not exist")
        with open(index, newline="") as handle:
            rows = list(csv.DictReader(handle, delimiter="\t"))
        if not rows or not {"file", "keyword"} <= set(rows[0]):
            raise ConfigError(f"config key motion.bvh_index: {index} needs columns file, keyword")
        wanted = set(motion.get("keywords") or [])
        return {_safe(Path(r["file"]).stem): ClipSource(Path(root) / r["file"], r["keyword"], "bvh")
                for r in rows if not wanted or r["keyword"] in wanted}
    raise ConfigError(f"config key motion.source: unknown source {source!r}")
