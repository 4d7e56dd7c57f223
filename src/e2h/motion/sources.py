"""Which human clips the workflow processes, from which sources, and the generated clip names.

The library comes from ``motion.sources``: a list of sources, each the synthetic generator
(``kind: synthetic``), a BVH folder or an AMASS root (``kind: bvh | amass``) with an index TSV
(columns ``file``, ``keyword``; optionally ``content`` → keyword through ``content_keywords``,
``style``). Recorded clips are used for every keyword they have; the synthetic generator, when
listed, fills only the keywords no recorded source has. Without ``motion.sources`` the single
source of ``motion.source`` (+ its ``amass_*`` / ``bvh_*`` keys) is used as before.

Every clip keeps its provenance (source name, kind, file, content, style) and its split:
``train`` or ``heldout`` from its source's ``held_out`` (whole takes: index values of the
``held_out_by`` column, e.g. Bandai styles, or ``all``/``none``), or ``""`` where the source has
no ``held_out`` (then ``motion.features.library_train_fraction`` decides, see
:func:`e2h.motion.generate.training_set.split_library`).

:func:`motion_clips` and :func:`generated_names` are evaluated when Snakemake builds the DAG,
so every clip name (the ``{clip}`` wildcard, the generated ``{keyword}_{k}``) is known from the
config and the source folders alone. Light on purpose: nothing here loads torch, mujoco or mne.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from e2h.config import ConfigError
from e2h.errors import E2HInputError
from e2h.motion.settings import GenerateSettings, MotionSettings, SourceSettings
from e2h.settings import from_config
from e2h.synth.motion import GENERATORS, clip_names, library_keywords
from e2h.synth.settings import MotionSynthSettings
from e2h.vocabulary import VocabularySettings

SYNTHETIC = "synthetic"
SPLITS = ("train", "heldout", "")


@dataclass(frozen=True)
class ClipSource:
    """One source clip: its file, keyword, reader (``amass`` or ``bvh``), the source it comes
    from (a name of :func:`resolved_sources`) and its provenance (source, kind, file, content,
    style, split)."""

    path: Path
    keyword: str
    kind: str
    source: str = SYNTHETIC
    provenance: Mapping[str, str] = field(default_factory=dict)

    @property
    def synthetic(self) -> bool:
        return self.provenance.get("kind", SYNTHETIC) == SYNTHETIC


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", name)


def resolved_sources(motion: MotionSettings) -> list[SourceSettings]:
    """``motion.sources`` with every name filled in (``synthetic``, else the root folder's
    name), or the one source that ``motion.source`` and its keys describe.

    Raises:
        ConfigError: two sources with one name, or a recorded source without its root.
    """
    if motion.sources is None:
        if motion.source == SYNTHETIC:
            return [SourceSettings(kind=SYNTHETIC, name=SYNTHETIC)]
        root = motion.amass_root if motion.source == "amass" else motion.bvh_root
        if not root:
            raise ConfigError(f"config key motion.{motion.source}_root: required when "
                              f"motion.source is {motion.source}")
        return [SourceSettings(
            kind=motion.source, name=Path(root).name, root=root,
            index=motion.bvh_index if motion.source == "bvh" else None,
            globs=dict(motion.amass_keywords), convention=motion.bvh_convention,
            joint_map=motion.bvh_joint_map, stature_m=motion.bvh_stature_m,
            up_axis=motion.bvh_up_axis)]
    out = []
    for k, source in enumerate(motion.sources):
        if source.kind != SYNTHETIC and not source.root:
            raise ConfigError(f"config key motion.sources[{k}].root: required for a "
                              f"{source.kind} source")
        name = source.name or (SYNTHETIC if source.kind == SYNTHETIC else Path(source.root).name)
        out.append(replace(source, name=name))
    names = [s.name for s in out]
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup:
        raise ConfigError(f"config key motion.sources: two sources named {dup!r} (set name)")
    return out


def motion_clips(config: Mapping[str, Any], synth_dir: Path) -> dict[str, ClipSource]:
    """Clip name → source for the configured sources, after checking that every vocabulary
    word's motion (``vocabulary.motion``) is one the sources have.

    Raises:
        ConfigError: a source without its folder or files, a bad index row (naming the index
            file, row and field), or a word without a motion.
    """
    motion = from_config(MotionSettings, config)
    vocabulary = from_config(VocabularySettings, config)
    needed = generation_keywords(config)
    known = set(GENERATORS) | set(vocabulary.words) | set(vocabulary.word_motions().values())
    legacy = motion.sources is None
    clips: dict[str, ClipSource] = {}
    synthetic_listed = False
    for source in resolved_sources(motion):
        if source.kind == SYNTHETIC:
            synthetic_listed = True
            continue
        for name, clip in recorded_clips(source, known, legacy).items():
            wanted = (not motion.keywords or clip.keyword in motion.keywords) and (
                legacy or clip.keyword in needed)
            if not wanted:
                continue
            if name in clips:
                raise ConfigError(f"config key motion.sources: clip name {name!r} twice "
                                  f"({clips[name].path} and {clip.path})")
            clips[name] = clip
    if synthetic_listed:
        real = {c.keyword for c in clips.values()}
        names = [n for n in clip_names(motion.synth, vocabulary)
                 if n.rsplit("_", 1)[0] not in real]
        clips |= synthetic_clips(names, synth_dir)
    covers = {c.keyword for c in clips.values() if not c.synthetic}
    what = "the motion sources cover"
    if synthetic_listed:
        covers |= set(GENERATORS)
        what = "the synthetic motion library knows" if legacy else what
    check_word_motions(vocabulary.word_motions(), covers, what)
    return dict(sorted(clips.items()))


def check_word_motions(word_motions: Mapping[str, str], known: set[str], what: str) -> None:
    """ConfigError naming the first vocabulary word (word → motion) whose motion is not among
    ``known`` (what the sources can supply, described by ``what``)."""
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
    out = {}
    for name in names:
        keyword = name.rsplit("_", 1)[0]
        out[name] = ClipSource(synth_dir / f"{name}.npz", keyword, "amass", SYNTHETIC, {
            "source": SYNTHETIC, "kind": SYNTHETIC, "file": f"{name}.npz", "content": keyword,
            "style": "", "split": ""})
    return out


def recorded_clips(source: SourceSettings, known: set[str] | None = None,
                   legacy: bool = True) -> dict[str, ClipSource]:
    """The clips of one AMASS or BVH source: its index rows (or, for AMASS without an index,
    its ``globs``), named ``{stem}`` (``{keyword}__{stem}`` for AMASS globs) and, outside the
    legacy single-source mode, prefixed with the source name.

    Args:
        known: the motion keywords an index row may name (None: any).

    Raises:
        ConfigError: the root or index is missing, or a row names a missing file or a keyword
            outside ``known`` (naming the index file, the row and the field).
    """
    root = Path(source.root)
    prefix = "" if legacy else f"{source.name}_"
    if source.kind == "amass" and not source.index:
        return _amass_globs(source, root, prefix)
    if source.kind not in ("amass", "bvh"):
        raise ConfigError(f"config key motion.sources: unknown kind {source.kind!r}")
    index = Path(source.index or root / "INDEX.tsv")
    key = "motion.bvh_index" if legacy else f"motion.sources[{source.name}].index"
    if not index.is_file():
        raise ConfigError(f"config key {key}: {index} does not exist")
    with open(index, newline="") as handle:
        rows = list(csv.DictReader(handle, delimiter="\t"))
    needs = {"file"} | ({source.keyword_column} if not source.content_keywords
                        else {source.content_column})
    if not rows or not needs <= set(rows[0]):
        raise ConfigError(f"config key {key}: {index} needs columns {', '.join(sorted(needs))}")
    clips = {}
    for number, row in enumerate(rows, start=2):       # line 1 is the header
        keyword = _row_keyword(source, row)
        if not keyword:
            continue        # a content without a keyword (e.g. Bandai's guide, call, respond)
        where = f"{index}: row {number}"
        if known is not None and keyword not in known:
            raise ConfigError(f"{where} keyword: {keyword!r} is no motion keyword of this "
                              f"vocabulary or the synthetic library")
        path = root / row["file"]
        if not path.is_file():
            raise ConfigError(f"{where} file: {path} does not exist")
        style = row.get(source.style_column, "") or ""
        split = held_out_split(source, row)
        name = _safe(prefix + Path(row["file"]).stem)
        clips[name] = ClipSource(path, keyword, source.kind, source.name, {
            "source": source.name, "kind": source.kind, "file": row["file"],
            "content": row.get(source.content_column, "") or "", "style": style,
            "split": split})
    return clips


def _row_keyword(source: SourceSettings, row: Mapping[str, str]) -> str:
    """A row's keyword: ``content_keywords`` of its content when given (a content it does not
    name has none), else its ``keyword_column``."""
    if source.content_keywords:
        return source.content_keywords.get(row.get(source.content_column, "") or "", "")
    return (row.get(source.keyword_column) or "").strip()


def held_out_split(source: SourceSettings, row: Mapping[str, str]) -> str:
    """``train`` or ``heldout`` by the source's ``held_out`` (``all``, ``none`` or values of
    the ``held_out_by`` column), ``""`` without one."""
    if source.held_out is None:
        return ""
    if source.held_out == "all":
        return "heldout"
    if source.held_out == "none":
        return "train"
    value = row.get(source.held_out_by)
    if value is None:
        raise ConfigError(f"config key motion.sources[{source.name}].held_out_by: the index has "
                          f"no column {source.held_out_by!r}")
    return "heldout" if value in set(source.held_out) else "train"


def _amass_globs(source: SourceSettings, root: Path, prefix: str) -> dict[str, ClipSource]:
    clips = {}
    for keyword, patterns in source.globs.items():
        for pattern in [patterns] if isinstance(patterns, str) else patterns:
            for path in sorted(root.glob(pattern)):
                rel = str(path.relative_to(root))
                row = {"file": rel, source.held_out_by: rel}
                clips[_safe(f"{prefix}{keyword}__{path.stem}")] = ClipSource(
                    path, keyword, "amass", source.name, {
                        "source": source.name, "kind": "amass", "file": rel, "content": "",
                        "style": "", "split": held_out_split(source, row)})
    if not clips:
        raise ConfigError(f"config key motion.amass_keywords: no files match under {root}")
    return clips


def source_of(motion: MotionSettings, clip: ClipSource) -> SourceSettings:
    """The settings of the source a clip comes from."""
    return next(s for s in resolved_sources(motion) if s.name == clip.source)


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
