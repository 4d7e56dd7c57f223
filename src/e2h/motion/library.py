"""The motion library: source clips (AMASS npz or BVH) → common clips
(``results/motion/library/{clip}.npz``, :mod:`e2h.formats.motion_clip`), one batch at a time,
and its summary (``results/motion/library_summary.tsv``, ``library_clips.tsv``)."""

from __future__ import annotations

import csv
import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from e2h.formats.motion_clip import load_clip, save_clip
from e2h.io_utils import atomic_path
from e2h.motion.io import read_source
from e2h.motion.settings import MotionSettings
from e2h.motion.sources import ClipSource, source_of
from e2h.paths import WorkflowPaths

log = logging.getLogger(__name__)


def import_clips(clips: Mapping[str, ClipSource], names: Sequence[str], motion: MotionSettings,
                 paths: WorkflowPaths) -> int:
    """Read the source clips ``names`` with the configured readers and write each as a library
    clip named after its clip name, with its provenance; returns the total number of frames
    (30 fps)."""
    frames = 0
    for name in names:
        source = clips[name]
        clip = read_source(source.path, source.kind, source.keyword,
                           None if source.synthetic else source_of(motion, source), motion)
        clip.name = name
        clip.provenance = dict(source.provenance)
        save_clip(clip, paths.motion_library_clip(name))
        log.info("%s: %d frames at %.0f fps (%s)", name, clip.n_frames, clip.fps, clip.source)
        frames += clip.n_frames
    return frames


SUMMARY_COLUMNS = ("keyword", "recorded", "recorded_train", "recorded_heldout", "synthetic",
                   "recorded_seconds", "sources")
CLIP_COLUMNS = ("clip", "keyword", "source", "kind", "file", "content", "style", "split",
                "frames", "seconds")


def library_summary(paths: Sequence[Path | str], out: Path, clips_out: Path
                    ) -> dict[str, float]:
    """Write the library's per-keyword summary ``out`` (:data:`SUMMARY_COLUMNS`: recorded clips,
    of them trained on / held out, synthetic clips, recorded seconds, source names) and the
    per-clip provenance table ``clips_out`` (:data:`CLIP_COLUMNS`), from the library clip
    files; returns the totals (``n_clips``, ``n_recorded``, ``n_synthetic``, ``n_heldout``)."""
    rows = []
    for path in sorted(Path(p) for p in paths):
        clip = load_clip(path)
        prov = clip.provenance
        rows.append({"clip": clip.name, "keyword": clip.keyword,
                     "source": prov.get("source", "synthetic"),
                     "kind": prov.get("kind", "synthetic"), "file": prov.get("file", ""),
                     "content": prov.get("content", ""), "style": prov.get("style", ""),
                     "split": prov.get("split", ""), "frames": clip.n_frames,
                     "seconds": round(clip.n_frames / clip.fps, 3)})
    per_keyword: dict[str, dict[str, Any]] = {}
    for row in rows:
        entry = per_keyword.setdefault(row["keyword"], {
            "keyword": row["keyword"], "recorded": 0, "recorded_train": 0,
            "recorded_heldout": 0, "synthetic": 0, "recorded_seconds": 0.0, "sources": set()})
        entry["sources"].add(row["source"])
        if row["kind"] == "synthetic":
            entry["synthetic"] += 1
            continue
        entry["recorded"] += 1
        entry["recorded_seconds"] += row["seconds"]
        entry["recorded_train"] += row["split"] == "train"
        entry["recorded_heldout"] += row["split"] == "heldout"
    summary = []
    for keyword in sorted(per_keyword):
        entry = per_keyword[keyword]
        summary.append(entry | {"sources": ",".join(sorted(entry["sources"])),
                                "recorded_seconds": round(entry["recorded_seconds"], 1)})
    write_tsv(out, SUMMARY_COLUMNS, summary)
    write_tsv(clips_out, CLIP_COLUMNS, rows)
    totals = {"n_clips": len(rows), "n_recorded": sum(r["kind"] != "synthetic" for r in rows),
              "n_synthetic": sum(r["kind"] == "synthetic" for r in rows),
              "n_heldout": sum(r["split"] == "heldout" for r in rows)}
    log.info("library: %s", totals)
    return totals


def write_tsv(path: Path, columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> None:
    """Rows as a TSV with ``columns``, atomically."""
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, delimiter="\t", lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([row.get(c, "") for c in columns])
