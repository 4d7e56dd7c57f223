"""The judge on the held-out library clips: a verdict per clip (with its provenance) and the
top-1 per keyword, recorded and synthetic apart."""

from __future__ import annotations

import csv
import json

import numpy as np
import torch

from e2h.formats.motion_clip import MotionClip, save_clip
from e2h.formats.skeleton import JOINT_INDEX
from e2h.motion.generate.training_set import synthetic_training_clips
from e2h.motion.judge import JudgeSizes, JudgeTraining, judge_features, train_judge
from e2h.motion.judge.evaluation import judge_heldout

NAMES = ("pelvis", "left_knee", "right_knee", "left_ankle", "right_ankle", "left_foot",
         "right_foot", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
         "left_wrist", "right_wrist")
WORDS = ["walking", "jumping", "cowboy"]


def test_heldout_judge_table(tmp_path):
    torch.set_num_threads(1)
    clips = synthetic_training_clips(WORDS, count=3, duration_s=2.0, seed=5)
    idx = [JOINT_INDEX[n] for n in NAMES]
    data = [(c.joints[:, idx], c.keyword) for c in clips]
    sizes = JudgeSizes(judge_features(data[0][0][:3], NAMES).shape[1], len(WORDS), width=32,
                       embed_dim=8, n_layers=2)
    judge, _ = train_judge(data, NAMES, WORDS, sizes, JudgeTraining(
        steps=30, batch_size=16, lr=3e-3, augment_copies=0), seed=0)
    path = tmp_path / "judge.pt"
    torch.save(judge.state(JudgeTraining(steps=30, batch_size=16, lr=3e-3,
                                         augment_copies=0)), path)
    library = []
    held = synthetic_training_clips(WORDS, count=2, duration_s=2.0, seed=99)
    for k, c in enumerate(held):
        split, kind = ("heldout", "bvh") if k % 2 else ("train", "bvh")
        if c.keyword == "cowboy":
            split, kind = "", "synthetic"
        p = tmp_path / "library" / f"{c.name}.npz"
        save_clip(MotionClip(c.joints, c.joints[:, 0], np.tile([1.0, 0, 0, 0], (len(c.joints),
                                                                                1)),
                             30.0, c.keyword, c.name, "x",
                             {"source": "mocap" if kind == "bvh" else "synthetic", "kind": kind,
                              "style": "sad", "split": split}), p)
        library.append(p)
    out = tmp_path / "judge_eval.tsv"
    totals = judge_heldout(path, library, 0.0, 1, out)
    with open(out, newline="") as handle:
        rows = list(csv.DictReader(handle, delimiter="\t"))
    # the train takes are not judged; held-out recorded takes and every synthetic clip are
    assert sorted(r["clip"] for r in rows) == sorted(
        p.stem for k, p in enumerate(library) if k % 2 or "cowboy" in p.stem)
    assert {r["kind"] for r in rows} == {"recorded", "synthetic"}
    assert totals["recorded_clips"] == 2 and totals["synthetic_clips"] == 2
    assert totals["recorded_top1"] == np.mean([r["correct"] == "1" for r in rows
                                               if r["kind"] == "recorded"])
    table = json.loads(out.with_suffix(".json").read_text())
    assert set(table["per_keyword"]["recorded"]) == {"walking", "jumping"}
    assert "| **all** | 2 |" in out.with_suffix(".md").read_text()
