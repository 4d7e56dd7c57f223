"""The generation-evaluation metrics and table."""

from __future__ import annotations

import numpy as np
import pytest

from e2h.motion.generate.evaluation import TABLE_COLUMNS, markdown, write_table
from e2h.motion.generate.metrics import fid, frozen_share, keyword_matched_weights, r_precision


def test_metrics_behave():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(200, 4))
    assert fid(a, a) == pytest.approx(0.0, abs=1e-6)
    assert fid(a, a + 3.0) == pytest.approx(4 * 9.0, rel=1e-3)
    protos = np.eye(4) * 10
    labels = np.repeat(np.arange(4), 10)
    perfect = protos[labels] + rng.normal(scale=0.1, size=(40, 4))
    r = r_precision(perfect, labels, protos, rng)
    assert r[1] == 1.0
    wrong = protos[(labels + 1) % 4]
    assert r_precision(wrong, labels, protos, rng)[1] == 0.0


def test_keyword_matched_fid_compares_motion_not_the_keyword_mix():
    weights = keyword_matched_weights(np.array([0, 0, 1, 2]), np.array([0, 1, 1, 1]))
    np.testing.assert_allclose(weights, [0.125, 0.125, 0.75, 0.0])
    rng = np.random.default_rng(1)
    centres = np.array([[5.0, 0, 0], [-5.0, 0, 0]])
    ref_labels = np.repeat([0, 1], [400, 100])       # the real set: 80 % of keyword 0
    gen_labels = np.repeat([0, 1], [250, 250])       # generated: every keyword as often
    real = centres[ref_labels] + rng.normal(size=(500, 3))
    same_motion = centres[gen_labels] + rng.normal(size=(500, 3))
    matched = fid(real, same_motion, weights_b=keyword_matched_weights(gen_labels, ref_labels))
    unmatched = fid(real, same_motion)
    assert matched < 0.2 < 5.0 < unmatched
    assert fid(real, same_motion, weights_b=np.ones(500)) == pytest.approx(unmatched)
    worse = same_motion + np.array([1.0, 1.0, 0.0])   # the same mix, but off the real motion
    assert fid(real, worse, weights_b=keyword_matched_weights(gen_labels, ref_labels)) > 1.5


def test_table_writes_absent_and_nan_values_as_empty_cells(tmp_path):
    rows = {"real (held-out library)": {"n_clips": 4.0, "fid": 0.123456, "diversity": np.nan},
            "generated": {"n_clips": 2.0, "mpjpe_cm": 12.5}}
    out = tmp_path / "eval.tsv"
    write_table(out, rows)
    lines = out.read_text().splitlines()
    assert lines[0].split("\t") == list(TABLE_COLUMNS)
    real = dict(zip(TABLE_COLUMNS, lines[1].split("\t"), strict=True))
    assert real["set"] == "real (held-out library)" and real["n_clips"] == "4"
    assert real["fid"] == "0.1235" and real["diversity"] == "" and real["mpjpe_cm"] == ""
    generated = dict(zip(TABLE_COLUMNS, lines[2].split("\t"), strict=True))
    assert generated["mpjpe_cm"] == "12.5" and generated["fid"] == ""
    assert out.with_suffix(".md").read_text() == markdown(rows) + "\n"
    assert markdown(rows).splitlines()[2].startswith("| real (held-out library) | 4 | ")


def test_a_held_pose_is_frozen_and_a_moving_clip_is_not():
    t = np.arange(60)[:, None, None] / 30.0
    moving = np.zeros((60, 13, 3)) + np.sin(2 * np.pi * t) * 0.2       # up to 1.3 m/s
    held = np.zeros((60, 13, 3)) + 0.001 * np.sin(2 * np.pi * t)       # below 0.15 m/s
    # one pose held for 40 of 60 frames after a 20-frame movement: frozen; 20 of 60: not
    mostly_held = np.concatenate([moving[:20], np.repeat(moving[19:20], 40, axis=0)])
    rarely_held = np.concatenate([moving[:40], np.repeat(moving[39:40], 20, axis=0)])
    assert frozen_share([held], 30.0) == 1.0 and frozen_share([moving], 30.0) == 0.0
    assert frozen_share([mostly_held, rarely_held], 30.0) == 0.5
    assert np.isnan(frozen_share([], 30.0))
    assert "frozen_share" in TABLE_COLUMNS
