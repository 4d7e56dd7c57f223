"""The synthetic keyword library: coverage, determinism, kinematic plausibility."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from e2h.config import load_config
from e2h.formats.skeleton import (
    ANKLE_HEIGHT_M,
    FOOT_JOINT_HEIGHT_M,
    JOINT_INDEX,
    SMPL_JOINTS,
    forward_kinematics,
)
from e2h.motion.io import read_amass
from e2h.settings import from_config
from e2h.synth import motion_generators
from e2h.synth.body import HUMAN_ROTATION_LIMITS_DEG
from e2h.synth.motion import (
    GENERATORS,
    Variation,
    clip_names,
    library_keywords,
    make_clip,
    synthesize_library,
    variations,
)
from e2h.synth.settings import MotionSynthSettings
from e2h.vocabulary import VocabularySettings

WORDS = load_config()["vocabulary"]["words"]
FLIGHT = {"running", "jumping", "skipping", "hopping"}


@pytest.fixture(scope="module")
def clips():
    """Two variations (plain and styled+mirrored) of every keyword, 2 s each."""
    out = {}
    for i, word in enumerate(WORDS):
        for k, v in enumerate(variations(7, i, 4, 2.0)[::3]):
            out[(word, k)] = make_clip(word, v)
    return out


def test_every_vocabulary_word_has_a_generator_and_a_docstring_row():
    module = motion_generators
    assert set(WORDS) <= set(GENERATORS)
    for word in WORDS:
        assert f"| {word} |" in module.__doc__ or f"{word}:" in module.__doc__


def test_library_is_deterministic_from_the_seed(tmp_path):
    synth = MotionSynthSettings(keywords=("walking", "waving"), variations_per_keyword=2,
                                duration_s=1.0)
    vocabulary = VocabularySettings(words=tuple(WORDS), subset6=tuple(WORDS[:6]))
    first = synthesize_library(synth, vocabulary, 3, tmp_path / "a")
    second = synthesize_library(synth, vocabulary, 3, tmp_path / "b")
    assert [p.name for p in first] == [f"{n}.npz" for n in clip_names(synth, vocabulary)]
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(np.load(a)["poses"], np.load(b)["poses"])
    other = synthesize_library(synth, vocabulary, 4, tmp_path / "c")
    assert not np.array_equal(np.load(first[1])["poses"], np.load(other[1])["poses"])
    clip = read_amass(first[0])
    assert clip.keyword == "walking" and clip.fps == 30.0


def _joints(poses, trans):
    return forward_kinematics(poses, trans)


def test_feet_touch_the_ground_and_never_go_below(clips):
    for (word, _), (poses, trans) in clips.items():
        joints = _joints(poses, trans)
        sole = np.minimum(joints[:, [7, 8], 2] - ANKLE_HEIGHT_M,
                          joints[:, [10, 11], 2] - FOOT_JOINT_HEIGHT_M).min(axis=1)
        assert sole.min() > -0.03, word
        if word == "crawling":
            continue  # on hands and knees: the knees carry the weight
        grounded = sole < 0.005
        assert grounded.mean() > (0.2 if word in FLIGHT else 0.95), word


def test_planted_feet_do_not_skate(clips):
    for (word, _), (poses, trans) in clips.items():
        if word == "crawling":
            continue
        joints = _joints(poses, trans)
        for ankle, ball in ((7, 10), (8, 11)):
            low = np.minimum(joints[:, ankle, 2] - ANKLE_HEIGHT_M,
                             joints[:, ball, 2] - FOOT_JOINT_HEIGHT_M) < 0.003
            both = low[1:] & low[:-1]
            step = np.linalg.norm(np.diff(joints[:, ball, :2], axis=0), axis=1)[both]
            # Turning and spinning pivot the feet about the stance point (like people do).
            limit = 0.02 if word in ("turning", "spinning") else 0.01
            if step.size:
                assert np.median(step) < limit, word


def test_joint_rotations_stay_in_human_ranges(clips):
    for (word, _), (poses, _) in clips.items():
        angles = np.degrees(np.linalg.norm(poses, axis=-1))  # (T, 24)
        for j, name in enumerate(SMPL_JOINTS):
            part = name.split("_", 1)[1] if name.startswith(("left_", "right_")) else name
            assert angles[:, j].max() <= HUMAN_ROTATION_LIMITS_DEG[part] + 1e-6, (word, name)
        for side in ("left", "right"):
            knee = poses[:, JOINT_INDEX[f"{side}_knee"]]
            assert np.all(knee[:, 0] > -np.radians(1)), (word, "knee hyperextends")
            assert np.abs(knee[:, 1:]).max() < 1e-9, (word, "knee is a hinge")
            elbow = Rotation.from_rotvec(poses[:, JOINT_INDEX[f"{side}_elbow"]]).as_rotvec()
            sign = -1 if side == "left" else 1  # flexion about -y (left) / +y (right)
            assert np.all(sign * elbow[:, 1] > -np.radians(1)), (word, "elbow hyperextends")


def test_no_limb_self_penetration(clips):
    for (word, _), (poses, trans) in clips.items():
        joints = _joints(poses, trans)
        spine = joints[:, [0, 3, 6, 9, 12]]  # trunk polyline
        for wrist in (20, 21):
            # Distance from each wrist to the trunk axis: > 10 cm (a trunk half-depth).
            d = np.linalg.norm(joints[:, wrist, None] - spine, axis=-1).min(axis=1)
            assert d.min() > 0.10, (word, SMPL_JOINTS[wrist])
        assert np.linalg.norm(joints[:, 20] - joints[:, 21], axis=1).min() > 0.03, word
        for a, b in ((4, 5), (7, 8), (10, 11)):
            assert np.linalg.norm(joints[:, a] - joints[:, b], axis=1).min() > 0.08, word


def test_variations_differ_and_mirror_swaps_sides():
    plain, _ = make_clip("waving", Variation(duration_s=1.0))
    mirrored, _ = make_clip("waving", Variation(duration_s=1.0, mirror=True))
    right, left = JOINT_INDEX["right_elbow"], JOINT_INDEX["left_elbow"]
    assert np.ptp(plain[:, right, 1]) > 0.2 and np.ptp(plain[:, left, 1]) < 1e-9
    assert np.ptp(mirrored[:, left, 1]) > 0.2
    fast = variations(1, 0, 3, 2.0)
    assert len({(v.speed, v.amplitude) for v in fast}) == 3


def test_library_keywords_default_to_the_words_motions_and_the_schema_duration():
    """Null keywords: the motions of the vocabulary's words (each once, in word order); the
    validated config carries the schema's duration (3 s), which the settings mirror."""
    vocabulary = VocabularySettings(words=("a", "b", "c"), subset6=("a", "b"),
                                    motion={"a": "walking", "b": "waving", "c": "walking"})
    assert library_keywords(MotionSynthSettings(), vocabulary) == ["walking", "waving"]
    assert clip_names(MotionSynthSettings(variations_per_keyword=1), vocabulary) == [
        "walking_00", "waving_00"]
    default = from_config(MotionSynthSettings, load_config())
    assert default.duration_s == MotionSynthSettings().duration_s == 3.0
