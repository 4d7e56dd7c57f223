"""The judge on a tiny synthetic set; its augmentation keeps the legs."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from e2h.formats.skeleton import JOINT_INDEX, forward_kinematics
from e2h.motion.dataset import save_training_set
from e2h.motion.generate.training_set import synthetic_training_clips
from e2h.motion.judge import (
    JudgeSizes,
    JudgeTraining,
    augment_points,
    judge_features,
    judge_joint_names,
    mirror_points,
    train_judge,
)
from e2h.motion.judge.features import feature_groups
from e2h.motion.judge.model import Judge
from e2h.motion.judge.training import train_judge_files
from e2h.motion.models import load_torch
from e2h.motion.settings import JudgeSettings
from e2h.robot.spec import TIENKUNG_KEYPOINTS
from e2h.synth.motion import Variation, make_clip

WORDS = ["running", "jumping", "dancing", "battle", "cowboy", "walking"]


def _clip_joints(keyword: str, **variation) -> np.ndarray:
    poses, trans = make_clip(keyword, Variation(**variation))
    return forward_kinematics(poses, trans)


def test_judge_on_a_tiny_set():
    torch.set_num_threads(1)
    clips = synthetic_training_clips(WORDS, count=4, duration_s=2.0, seed=7)
    names = judge_joint_names(tuple(TIENKUNG_KEYPOINTS))
    idx = [JOINT_INDEX[n] for n in names]
    data = [(c.joints[:, idx], c.keyword) for c in clips]
    n_features = judge_features(data[0][0], names).shape[1]
    judge, history = train_judge(data, names, WORDS, JudgeSizes(n_features, len(WORDS), width=32,
                                                                embed_dim=16, n_layers=2),
                                 JudgeTraining.from_settings(JudgeSettings(steps=150, lr=3e-3)),
                                 seed=0)
    assert history["accuracy"][-1] > 0.8
    held = [(_clip_joints(w, speed=0.9, amplitude=1.05, duration_s=2.0)[:, idx], w) for w in WORDS]
    correct = 0
    for points, word in held:
        emb, probs = judge.judge(points)
        assert emb.shape == (16,) and probs.sum() == pytest.approx(1.0)
        correct += WORDS[int(probs.argmax())] == word
    assert correct >= 5


def test_judge_augmentation_keeps_the_legs_and_changes_travel():
    names = judge_joint_names(tuple(TIENKUNG_KEYPOINTS))
    idx = {n: i for i, n in enumerate(names)}
    points = _clip_joints("walking", duration_s=1.0)[:, [JOINT_INDEX[n] for n in names]]
    straight = JudgeTraining.from_settings(JudgeSettings(), travel_scale=(2.0, 2.0),
                                           yaw_rate_max=0.0, arm_rotation_deg=0.0,
                                           shoulder_width_scale=(1.0, 1.0),
                                           torso_height_scale=(1.0, 1.0))
    out = augment_points(points, names, np.random.default_rng(0), straight)
    travel = np.linalg.norm(points[-1, 0, :2] - points[0, 0, :2])
    assert np.linalg.norm(out[-1, 0, :2] - out[0, 0, :2]) == pytest.approx(2 * travel)
    np.testing.assert_allclose(out - out[:, :1], points - points[:, :1], atol=1e-12)
    turned = augment_points(points, names, np.random.default_rng(0),
                            JudgeTraining.from_settings(JudgeSettings()))
    knee = idx["left_knee"]
    for a, b in ((points, turned),):
        thigh_a = a[:, knee] - a[:, 0]
        thigh_b = b[:, knee] - b[:, 0]
        np.testing.assert_allclose(np.linalg.norm(thigh_a, axis=1),
                                   np.linalg.norm(thigh_b, axis=1), atol=1e-9)
        np.testing.assert_allclose(thigh_a[:, 2], thigh_b[:, 2], atol=1e-9)
    assert np.isfinite(turned).all() and not np.allclose(turned, points)


def test_mirror_swaps_the_sides_and_keeps_the_features_of_symmetric_parts():
    names = judge_joint_names(tuple(TIENKUNG_KEYPOINTS))
    idx = {n: i for i, n in enumerate(names)}
    points = _clip_joints("waving", duration_s=1.0)[:, [JOINT_INDEX[n] for n in names]]
    mirrored = mirror_points(points, names)
    np.testing.assert_allclose(mirrored[:, idx["left_wrist"], 1],
                               -points[:, idx["right_wrist"], 1], atol=1e-12)
    np.testing.assert_allclose(mirrored[:, idx["pelvis"], [0, 2]],
                               points[:, idx["pelvis"], [0, 2]], atol=1e-12)
    np.testing.assert_allclose(mirror_points(mirrored, names), points, atol=1e-12)
    # the feet's heights (the last judge features) swap sides, so their sum is kept
    n_feet = sum(n.endswith(("_ankle", "_foot")) for n in names)
    feats, mirror_feats = judge_features(points, names), judge_features(mirrored, names)
    assert not np.allclose(feats, mirror_feats)
    np.testing.assert_allclose(mirror_feats[:, -n_feet:].sum(1), feats[:, -n_feet:].sum(1),
                               atol=1e-9)


def test_feature_groups_follow_the_feature_layout():
    names = judge_joint_names(tuple(TIENKUNG_KEYPOINTS))
    idx = {n: i for i, n in enumerate(names)}
    points = _clip_joints("waving", duration_s=1.0)[:, [JOINT_INDEX[n] for n in names]]
    groups = feature_groups(names)
    assert groups.shape == (judge_features(points, names).shape[1],)
    moved = points.copy()   # the left wrist alone: only the left forearm's channels change
    moved[:, idx["left_wrist"]] += np.array([0.03, -0.02, 0.05]) * np.sin(
        np.linspace(0, 3, len(points)))[:, None]
    changed = ~np.isclose(judge_features(points, names), judge_features(moved, names),
                          atol=1e-12).all(axis=0)
    assert changed.any() and len(set(groups[changed])) == 1
    assert (changed == (groups == groups[changed][0])).all()
    lifted = points.copy()  # raising the whole body changes no direction, only the heights
    lifted[..., 2] += 0.5 * np.linspace(0, 1, len(points))[:, None]
    changed = ~np.isclose(judge_features(points, names), judge_features(lifted, names),
                          atol=1e-9).all(axis=0)
    assert set(groups[changed]) <= {groups.max() - 1, groups.max()}


def test_group_dropout_trains_reproducibly_and_differs_from_none():
    torch.set_num_threads(1)
    clips = synthetic_training_clips(WORDS[:3], count=2, duration_s=2.0, seed=3)
    names = judge_joint_names(tuple(TIENKUNG_KEYPOINTS))
    data = [(c.joints[:, [JOINT_INDEX[n] for n in names]], c.keyword) for c in clips]
    sizes = JudgeSizes(judge_features(data[0][0], names).shape[1], 3, width=16, embed_dim=8,
                       n_layers=1)

    def history(dropout: float) -> list[float]:
        training = JudgeTraining.from_settings(JudgeSettings(steps=20, group_dropout=dropout))
        return train_judge(data, names, WORDS[:3], sizes, training, seed=0)[1]["loss"]

    assert history(0.5) == history(0.5)
    assert history(0.5) != history(0.0)


def test_an_ensemble_averages_its_members_and_one_member_is_the_single_judge(tmp_path):
    torch.set_num_threads(1)
    clips = synthetic_training_clips(WORDS[:3], count=2, duration_s=2.0, seed=3)
    save_training_set(tmp_path / "set.npz", clips)
    keypoints = tuple(TIENKUNG_KEYPOINTS)

    def trained(members: int) -> Judge:
        settings = JudgeSettings(width=16, embed_dim=8, n_layers=1, steps=20,
                                 ensemble=members)
        out = tmp_path / f"judge{members}.pt"
        model = train_judge_files(tmp_path / "set.npz", WORDS[:3], keypoints, settings, 5,
                                  out, tmp_path / f"judge{members}.json")
        assert model.summary["ensemble"] == members
        assert len(model.summary["member_final"]) == members
        return Judge.load(out)

    single, three = trained(1), trained(3)
    assert len(single.members) == 1 and len(three.members) == 3
    # a one-member file is the judge file as before (one state_dict), and member 0 of the
    # ensemble is that judge (seed, seed + 1, ...)
    assert "state_dict" in load_torch(tmp_path / "judge1.pt")
    for name, value in single.members[0].state_dict().items():
        assert torch.equal(value, three.members[0].state_dict()[name])
    names = judge_joint_names(keypoints)
    points = _clip_joints("jumping", duration_s=1.5)[:, [JOINT_INDEX[n] for n in names]]
    emb, probs = three.judge(points)
    apart = [Judge((m,), three.names, three.keywords).judge(points) for m in three.members]
    assert emb.shape == (24,) and three.prototypes.shape == (len(three.keywords), 24)
    np.testing.assert_allclose(probs, np.mean([p for _, p in apart], axis=0))
    np.testing.assert_allclose(emb, np.concatenate([e for e, _ in apart]))
    assert not np.allclose(apart[0][1], apart[1][1])      # the members differ
