"""The library from several sources: import keeps each clip's provenance and split, and
library_summary.tsv counts per keyword its recorded and synthetic clips."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from e2h.config import load_config
from e2h.formats.motion_clip import load_clip, write_amass_npz
from e2h.motion.library import import_clips, library_summary
from e2h.motion.settings import MotionSettings
from e2h.motion.sources import motion_clips
from e2h.paths import WorkflowPaths
from e2h.settings import from_config
from e2h_testing import SHARED_DATA

BANDAI = SHARED_DATA / "bandai_bvh"
ROWS = ["dataset-1_walk_happy_001.bvh\twalk\thappy\twalking",
        "dataset-1_walk_sad_001.bvh\twalk\tsad\twalking",
        "dataset-1_bow_sad_001.bvh\tbow\tsad\tbowing",
        "dataset-1_guide_sad_001.bvh\tguide\tsad\t"]


def _read(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle, delimiter="\t"))


def test_bandai_and_synthetic_library_keeps_provenance_and_is_summarised(tmp_path):
    if not BANDAI.is_dir():
        pytest.skip(f"Bandai BVH clips not available at {BANDAI}")
    index = tmp_path / "bandai_index.tsv"
    index.write_text("file\tcontent\tstyle\tkeyword\n" + "\n".join(ROWS) + "\n")
    config = load_config(overrides={
        "preset": "tiny", "results_dir": str(tmp_path / "results"),
        "resources_dir": str(tmp_path / "resources"),
        "vocabulary": {"words": ["walking", "bowing", "cowboy"],
                       "subset6": ["walking", "bowing", "cowboy"]},
        "motion": {"synth": {"keywords": None}, "sources": [
            {"kind": "bvh", "name": "bandai", "root": str(BANDAI), "index": str(index),
             "held_out": ["sad"]},
            {"kind": "synthetic"}]}})
    paths = WorkflowPaths.from_config(config)
    clips = motion_clips(config, paths.synth_motion_dir)
    assert sorted(clips) == ["bandai_dataset-1_bow_sad_001", "bandai_dataset-1_walk_happy_001",
                             "bandai_dataset-1_walk_sad_001", "cowboy_00"]
    poses = np.zeros((40, 72))
    write_amass_npz(clips["cowboy_00"].path, poses, np.zeros((40, 3)), 30.0, keyword="cowboy")
    import_clips(clips, sorted(clips), from_config(MotionSettings, config), paths)
    walk = load_clip(paths.motion_library_clip("bandai_dataset-1_walk_sad_001"))
    assert walk.keyword == "walking" and walk.fps == 30.0 and "convention=bandai" in walk.source
    assert walk.provenance == {"source": "bandai", "kind": "bvh",
                               "file": "dataset-1_walk_sad_001.bvh", "content": "walk",
                               "style": "sad", "split": "heldout"}
    assert load_clip(paths.motion_library_clip("cowboy_00")).provenance["kind"] == "synthetic"
    library = [paths.motion_library_clip(c) for c in clips]
    totals = library_summary(library, paths.library_summary, paths.library_clips_table)
    assert totals == {"n_clips": 4, "n_recorded": 3, "n_synthetic": 1, "n_heldout": 2}
    summary = {r["keyword"]: r for r in _read(paths.library_summary)}
    assert summary["walking"]["recorded"] == "2" and summary["walking"]["recorded_train"] == "1"
    assert summary["walking"]["recorded_heldout"] == "1" and summary["walking"]["synthetic"] == "0"
    assert summary["cowboy"]["recorded"] == "0" and summary["cowboy"]["synthetic"] == "1"
    assert summary["bowing"]["sources"] == "bandai"
    rows = {r["clip"]: r for r in _read(paths.library_clips_table)}
    assert rows["bandai_dataset-1_walk_happy_001"]["style"] == "happy"
    assert rows["bandai_dataset-1_walk_happy_001"]["split"] == "train"
