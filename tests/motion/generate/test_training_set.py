"""The training set of a mixed library: recorded clips of the train split (cut into segments),
never a held-out take; synthetic variations kept for the judge, and for the generator only
where a keyword has no recorded training clip; keyword-balanced draws."""

from __future__ import annotations

import numpy as np

from e2h.formats.motion_clip import MotionClip, save_clip
from e2h.motion.dataset import (
    Clip,
    balanced_draw,
    generator_clips,
    keyword_groups,
    load_training_set,
    save_training_set,
    split_library,
)
from e2h.motion.generate.training_set import segments, training_clips, trim_still_ends
from e2h.motion.settings import FeaturesSettings


def _clip(path, keyword, frames, split, kind="bvh", source="mocap"):
    joints = np.random.default_rng(frames).normal(size=(frames, 24, 3))
    quat = np.tile([1.0, 0, 0, 0], (frames, 1))
    save_clip(MotionClip(joints, joints[:, 0], quat, 30.0, keyword, path.stem, "x",
                         {"source": source, "kind": kind, "split": split}), path)
    return path


def test_the_split_by_take_decides_and_the_fraction_splits_the_rest(tmp_path):
    paths = [_clip(tmp_path / "a.npz", "walking", 40, "train"),
             _clip(tmp_path / "b.npz", "walking", 40, "heldout"),
             _clip(tmp_path / "c.npz", "running", 40, "heldout"),
             _clip(tmp_path / "s0.npz", "cowboy", 40, "", "synthetic", "synthetic"),
             _clip(tmp_path / "s1.npz", "cowboy", 41, "", "synthetic", "synthetic")]
    train, held = split_library(paths, 0.5, seed=3)
    assert tmp_path / "a.npz" in train and {tmp_path / "b.npz", tmp_path / "c.npz"} <= set(held)
    cowboy = [p for p in train if p.stem.startswith("s")]
    assert len(cowboy) == 1 and len([p for p in held if p.stem.startswith("s")]) == 1
    assert split_library(paths, 0.0, seed=3)[0] == [tmp_path / "a.npz"]


def test_training_clips_use_the_train_takes_cut_into_segments(tmp_path):
    paths = [_clip(tmp_path / "long.npz", "walking", 700, "train"),
             _clip(tmp_path / "held.npz", "walking", 90, "heldout")]
    features = FeaturesSettings(train_variations_per_keyword=2, max_clip_s=10.0)
    clips = training_clips(["walking", "cowboy"], paths, features, duration_s=2.0, seed=1)
    recorded = [c for c in clips if c.recorded]
    assert [c.name for c in recorded] == ["long_s0", "long_s1", "long_s2"]
    assert sum(len(c.joints) for c in recorded) == 700 and max(len(c.joints)
                                                               for c in recorded) <= 300
    assert all(c.origin == "mocap" for c in recorded)
    assert sorted(c.keyword for c in clips if not c.recorded) == ["cowboy"] * 2 + ["walking"] * 2
    save_training_set(tmp_path / "set.npz", clips)
    again = load_training_set(tmp_path / "set.npz")
    assert [c.origin for c in again] == [c.origin for c in clips]
    generator = generator_clips(again, "fill")
    assert sorted({(c.keyword, c.recorded) for c in generator}) == [
        ("cowboy", False), ("walking", True)]
    assert len(generator_clips(again, "all")) == len(again)


def test_segments_keep_short_clips_whole():
    clip = Clip(np.zeros((90, 24, 3)), "walking", "x", "mocap")
    assert segments(clip, 300) == [clip]
    parts = segments(Clip(np.zeros((301, 24, 3)), "walking", "x", "mocap"), 300)
    assert [len(p.joints) for p in parts] == [150, 151] or [len(p.joints) for p in parts] == [
        151, 150]


def test_balanced_draws_give_every_keyword_its_share():
    keywords = ["walking"] * 90 + ["kicking"] * 1 + ["cowboy"] * 9
    draws = balanced_draw(keyword_groups(keywords), 3000, np.random.default_rng(0))
    counts = np.bincount([["walking", "kicking", "cowboy"].index(keywords[i]) for i in draws])
    assert (np.abs(counts / 3000 - 1 / 3) < 0.04).all()


def _standing_then_moving(frames_still: int, frames_moving: int, frames_after: int) -> np.ndarray:
    joints = np.zeros((frames_still + frames_moving + frames_after, 24, 3))
    moving = np.arange(frames_moving)[:, None, None] * np.full((1, 24, 3), 0.02)   # 1.0 m/s
    joints[frames_still:frames_still + frames_moving] = moving
    joints[frames_still + frames_moving:] = moving[-1]
    return joints


def test_still_ends_are_trimmed_from_recorded_training_clips_only(tmp_path):
    # 9 s standing, 3 s moving, 2 s standing: with max_still_s 0.5, 15 still frames are left
    # at each end; the synthetic fill and the held-out take are never trimmed
    joints = _standing_then_moving(270, 90, 60)
    clip = Clip(joints, "dancing", "take", "mocap")
    trimmed = trim_still_ends(clip, 15)
    assert len(trimmed.joints) == 15 + 90 + 15
    assert np.array_equal(trimmed.joints[15], joints[270])
    still = Clip(np.zeros((100, 24, 3)), "dancing", "still", "mocap")
    assert len(trim_still_ends(still, 15).joints) == 31
    recorded = tmp_path / "take.npz"
    save_clip(MotionClip(joints, joints[:, 0], np.tile([1.0, 0, 0, 0], (len(joints), 1)), 30.0,
                         "dancing", "take", "x", {"source": "mocap", "kind": "bvh",
                                                  "split": "train"}), recorded)
    held = _clip(tmp_path / "held.npz", "dancing", 400, "heldout")
    whole = training_clips(["dancing"], [recorded, held], FeaturesSettings(
        train_variations_per_keyword=0, max_clip_s=60), 2.0, 0)
    cut = training_clips(["dancing"], [recorded, held], FeaturesSettings(
        train_variations_per_keyword=0, max_clip_s=60, max_still_s=0.5), 2.0, 0)
    assert [len(c.joints) for c in whole] == [420] and [len(c.joints) for c in cut] == [120]
