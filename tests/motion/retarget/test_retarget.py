"""Retargeting: real CMU clips meet the targets; synthetic clips and limits behave."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from e2h.motion.io import read_amass, read_bvh
from e2h.motion.retarget import RetargetSettings, clip_metrics, retarget_clip
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel
from e2h.robot.spec import tienkung_lite
from e2h.synth.motion import synthesize_library
from e2h.synth.settings import MotionSynthSettings
from e2h.vocabulary import VocabularySettings
from e2h_testing import CMU_BVH_ROOT

CMU = CMU_BVH_ROOT


@pytest.fixture(scope="module")
def robot():
    return RobotModel.load(tienkung_lite())


def _retarget(clip, robot, tmp_path):
    result = retarget_clip(clip, robot, RetargetSettings())
    path = tmp_path / f"{clip.name}.npz"
    result.clip.save(path)
    saved = RobotClip.load(path, robot)
    return result, saved, clip_metrics(saved, robot)


def _cmu_rows():
    if not (CMU / "INDEX.tsv").is_file():
        return []
    with open(CMU / "INDEX.tsv", newline="") as handle:
        return list(csv.DictReader(handle, delimiter="\t"))


@pytest.mark.realdata
@pytest.mark.skipif(not (CMU / "INDEX.tsv").is_file(), reason="../shared/data/cmu_bvh absent")
@pytest.mark.parametrize("row", _cmu_rows(), ids=lambda r: r["file"])
def test_real_cmu_clip_meets_the_targets(row, robot, tmp_path):
    clip = read_bvh(CMU / row["file"], keyword=row["keyword"])
    assert clip.fps == 30.0
    # Frames: the header count at 120 fps, less a leading reference frame, resampled to 30.
    assert abs(clip.n_frames - (int(row["frames"]) - 1) / 4) <= 1.5
    unit = float(clip.source.split("unit=")[1].rstrip("m"))
    assert 0.045 < unit < 0.075  # inferred from the skeleton; CMU is ~0.056 m per unit
    result, saved, metrics = _retarget(clip, robot, tmp_path)
    assert saved.qpos.shape == (clip.n_frames, 27) and saved.qvel.shape == (clip.n_frames, 26)
    assert saved.contacts.shape == (clip.n_frames, 2) and saved.contacts.dtype == bool
    assert saved.robot == "tienkung_lite" and saved.keyword == row["keyword"]
    assert metrics["kp_err_mean_cm"] <= 5.0
    assert metrics["joint_limit_violations"] == 0
    assert metrics["velocity_limit_violations"] == 0
    assert metrics["skating_cm"] <= 2.0
    assert metrics["penetration_max_cm"] <= 0.5
    assert saved.contacts.any()


def test_synthetic_clips_retarget_within_limits(robot, tmp_path):
    synth = MotionSynthSettings(variations_per_keyword=1, duration_s=2.0)
    words = VocabularySettings(words=("walking", "squatting", "jumping"), subset6=())
    for path in synthesize_library(synth, words, 1, tmp_path / "lib"):
        _, saved, metrics = _retarget(read_amass(path), robot, tmp_path)
        assert metrics["kp_err_mean_cm"] <= 5.0, path.stem
        assert metrics["joint_limit_violations"] == 0
        assert metrics["penetration_max_cm"] <= 0.5
        quat = saved.qpos[:, 3:7]
        np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-9)


def test_joint_limits_hold_even_for_unreachable_targets(robot, tmp_path):
    """Human poses far outside the robot's range (knees bent backwards) stay clipped."""
    synth = MotionSynthSettings(variations_per_keyword=1, duration_s=1.0)
    words = VocabularySettings(words=("walking",), subset6=())
    clip = read_amass(synthesize_library(synth, words, 1, tmp_path / "lib")[0])
    knee, ankle = 4, 7
    clip.joints[:, ankle] = 2 * clip.joints[:, knee] - clip.joints[:, ankle]  # shin flipped up
    result, saved, metrics = _retarget(clip, robot, tmp_path)
    assert metrics["joint_limit_violations"] == 0
    assert metrics["kp_err_max_cm"] > 10  # the error is reported, not hidden
