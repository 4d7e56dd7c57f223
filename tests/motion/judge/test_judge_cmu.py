"""The judge on real motion it never trained on: the seven CMU BVH clips (skipped when absent)."""

from __future__ import annotations

import csv
import io
import subprocess
import sys

import numpy as np
import pytest
import torch

from e2h.config import load_config
from e2h.formats.skeleton import JOINT_INDEX
from e2h.motion.generate.training_set import synthetic_training_clips
from e2h.motion.judge import (
    JudgeSizes,
    JudgeTraining,
    judge_features,
    judge_joint_names,
    load_human_points,
    train_judge,
)
from e2h.motion.settings import JudgeSettings
from e2h.robot.spec import TIENKUNG_KEYPOINTS
from e2h_testing import CMU_BVH_ROOT

EXPECTED = {"09_01_running.bvh": "running", "16_41_turning.bvh": "turning",
            "16_27_walking.bvh": "walking", "111_37_waving.bvh": "waving",
            "74_06_kicking.bvh": "kicking", "13_32_jumping.bvh": "jumping",
            "115_06_squatting.bvh": "squatting"}


@pytest.fixture(scope="module")
def cmu_root():
    if not all((CMU_BVH_ROOT / f).is_file() for f in EXPECTED):
        pytest.skip(f"CMU BVH clips not available at {CMU_BVH_ROOT}")
    return CMU_BVH_ROOT


def test_judge_cli_on_cmu_clips(cmu_root, tmp_path):
    """Trained on synthetic clips of all 24 keywords only; every CMU clip gets a row with the
    keyword from INDEX.tsv, a valid top-3 and probabilities that sum to at most 1."""
    torch.set_num_threads(1)
    config = load_config()
    words = config["vocabulary"]["words"]
    clips = synthetic_training_clips(words, count=4,
                                     duration_s=config["motion"]["synth"]["duration_s"], seed=3)
    names = judge_joint_names(tuple(TIENKUNG_KEYPOINTS))
    idx = [JOINT_INDEX[n] for n in names]
    data = [(c.joints[:, idx], c.keyword) for c in clips]
    n_features = judge_features(data[0][0], names).shape[1]
    judge, history = train_judge(data, names, words, JudgeSizes(n_features, len(words), width=48,
                                                                embed_dim=32, n_layers=3),
                                 JudgeTraining.from_settings(JudgeSettings(steps=250, lr=3e-3)),
                                 seed=0)
    assert history["accuracy"][-1] > 0.7
    path = tmp_path / "judge.pt"
    torch.save(judge.state(JudgeTraining.from_settings(JudgeSettings())), path)
    files = [str(cmu_root / f) for f in EXPECTED]
    done = subprocess.run([sys.executable, "-m", "e2h.cli", "motion", "judge", *files, "--judge",
                           str(path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    rows = list(csv.DictReader(io.StringIO(done.stdout), delimiter="\t"))
    assert [r["file"] for r in rows] == files
    correct = 0
    for row in rows:
        name = row["file"].rsplit("/", 1)[-1]
        assert row["true_keyword"] == EXPECTED[name]
        top3 = row["top3"].split(",")
        assert len(top3) == 3 and row["predicted"] == top3[0] and set(top3) <= set(words)
        probs = [float(p.split(":")[1]) for p in row["probabilities"].split(",")]
        assert probs == sorted(probs, reverse=True) and 0 < sum(probs) <= 1.0 + 1e-3
        correct += row["predicted"] == row["true_keyword"]
    print(f"CMU top-1 {correct}/7:\n{done.stdout}")
    # In process, the same answers (the CLI only formats them).
    points = load_human_points(cmu_root / "09_01_running.bvh", names).points
    _, probs = judge.judge(points)
    assert words[int(np.argmax(probs))] == rows[0]["predicted"]
