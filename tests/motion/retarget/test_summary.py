"""The retargeting summary: one row per clip (sorted), frame-weighted aggregates."""

from __future__ import annotations

import json

import pytest

from e2h.errors import E2HInputError
from e2h.motion.retarget.summary import SUMMARY_COLUMNS, aggregate, write_summary


def _metrics(clip: str, n_frames: int, kp_err: float, fps: float) -> dict:
    row = {c: 0.0 for c in SUMMARY_COLUMNS}
    row |= {"clip": clip, "keyword": clip.split("_")[0], "n_frames": float(n_frames),
            "kp_err_mean_cm": kp_err, "kp_err_max_cm": 2 * kp_err, "throughput_fps": fps,
            "joint_limit_violations": 1.0}
    return row


def test_summary_rows_and_weighted_aggregate(tmp_path):
    paths = []
    for row in (_metrics("walking_01", 30, 4.0, 300.0), _metrics("running_00", 90, 2.0, 100.0)):
        paths.append(tmp_path / f"{row['clip']}.json")
        paths[-1].write_text(json.dumps(row))
    out = tmp_path / "summary.tsv"
    n_clips, summary = write_summary(paths, out)
    lines = out.read_text().splitlines()
    assert n_clips == 2 and lines[0].split("\t") == list(SUMMARY_COLUMNS)
    assert [ln.split("\t")[0] for ln in lines[1:]] == ["running_00", "walking_01"]
    assert lines[1].split("\t")[3] == "2"            # %.4g
    assert summary["kp_err_mean_cm"] == pytest.approx((30 * 4.0 + 90 * 2.0) / 120)
    assert summary["worst_clip_kp_err_mean_cm"] == 4.0 and summary["kp_err_max_cm"] == 8.0
    assert summary["joint_limit_violations"] == 2.0
    # throughput: total frames over total IK seconds (0.1 s + 0.9 s)
    assert summary["throughput_fps"] == pytest.approx(120.0)
    assert aggregate([_metrics("a_0", 10, 1.0, 10.0)])["n_frames"] == 10.0


def test_unreadable_metrics_name_the_file(tmp_path):
    bad = tmp_path / "x.json"
    bad.write_text("{not json")
    with pytest.raises(E2HInputError, match=r"x\.json: <file>: not a readable metrics json"):
        write_summary([bad], tmp_path / "summary.tsv")
    assert not (tmp_path / "summary.tsv").exists()
