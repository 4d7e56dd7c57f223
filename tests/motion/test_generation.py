"""Motion generation: features, tokenizer, LM, judge, seeds, clear errors (tiny sizes)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import torch

from e2h.formats.skeleton import JOINT_INDEX, forward_kinematics
from e2h.motion.features import (
    N_FEATURES,
    Normalizer,
    features_to_joints,
    heading_angles,
    joints_to_amass,
    joints_to_clip,
    joints_to_features,
    mpjpe,
)
from e2h.motion.generate import (
    MotionGenerator,
    code_sequences,
    reconstruct,
    synthetic_training_clips,
)
from e2h.motion.judge import (
    JudgeSizes,
    JudgeTraining,
    fid,
    judge_features,
    judge_joint_names,
    r_precision,
    train_judge,
)
from e2h.motion.lm import (
    EOM,
    KEYWORD_PHRASES,
    LMSizes,
    LMTraining,
    MotionLM,
    MotionVocabulary,
    UnknownTextError,
    sample_codes,
    train_lm,
)
from e2h.motion.tokenizer import TokenizerSizes, TokenizerTraining, train_tokenizer
from e2h.robot.spec import TIENKUNG_KEYPOINTS
from e2h.synth.motion import Variation, make_clip

WORDS = ["running", "jumping", "dancing", "battle", "cowboy", "walking"]
CONFIG = {"seed": 7, "vocabulary": {"words": WORDS},
          "motion": {"synth": {"duration_s": 2.0}, "features": {"train_variations_per_keyword": 4}}}
GEN_OPTIONS = {"temperature": 1.0, "top_k": 10, "min_tokens": 2, "max_tokens": 20}


def _clip_joints(keyword: str, **variation) -> np.ndarray:
    poses, trans = make_clip(keyword, Variation(**variation))
    return forward_kinematics(poses, trans)


@pytest.fixture(scope="module")
def models():
    """A tiny tokenizer + LM trained on 4 synthetic clips of each of 6 keywords (seconds)."""
    torch.set_num_threads(1)
    clips = synthetic_training_clips(CONFIG, WORDS)
    feats = [joints_to_features(c.joints) for c in clips]
    normalizer = Normalizer.fit(feats)
    norm = [normalizer.normalize(f).astype(np.float32) for f in feats]
    tokenizer, history = train_tokenizer(
        norm, TokenizerSizes(n_features=N_FEATURES, width=48, code_dim=32, n_codes=64, depth=1),
        TokenizerTraining(steps=300, batch_size=16, window=48, lr=3e-3), seed=0)
    vocab = MotionVocabulary.build(WORDS, 64)
    pairs = [(c.keyword, code_sequences(tokenizer, normalizer, c.joints)) for c in clips]
    lm, lm_history = train_lm(pairs, vocab, LMSizes(vocab_size=vocab.size, d_model=64,
                                                    n_heads=4, n_layers=2, ffn_dim=128,
                                                    max_len=40),
                              LMTraining(steps=200, batch_size=16, lr=3e-3), seed=0)
    return {"clips": clips, "normalizer": normalizer, "tokenizer": tokenizer,
            "history": history, "lm": lm, "vocab": vocab, "lm_history": lm_history,
            "generator": MotionGenerator(tokenizer, normalizer, lm, vocab)}


# --- features -------------------------------------------------------------------------------

def test_features_invert_exactly_and_export_to_amass():
    joints = _clip_joints("turning", style=1, mirror=True)
    feats = joints_to_features(joints)
    assert feats.shape == (len(joints) - 1, N_FEATURES)
    back = features_to_joints(feats, heading0=heading_angles(joints[:1])[0],
                              position0=joints[0, 0, :2])
    np.testing.assert_allclose(back, joints[:-1], atol=1e-9)
    poses, trans = joints_to_amass(joints)
    np.testing.assert_allclose(forward_kinematics(poses, trans), joints, atol=1e-9)
    # Heading follows the 180° turn of the style-1 turning clip (mirrored: to the right).
    turn = np.degrees(np.unwrap(heading_angles(joints))[-1] - heading_angles(joints)[0])
    assert turn == pytest.approx(-180.0, abs=10.0)
    clip = joints_to_clip(joints, 30.0, "turning", "t")
    assert clip.root_quat.shape == (len(joints), 4)
    np.testing.assert_allclose(np.linalg.norm(clip.root_quat, axis=1), 1.0, atol=1e-9)


def test_features_refuse_non_finite_joints():
    joints = _clip_joints("walking")
    joints[3, 5, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        joints_to_features(joints)


# --- tokenizer ------------------------------------------------------------------------------

def test_tokenizer_round_trip_error_bound(models):
    history = models["history"]
    assert history["loss"][-1] < 0.5 * history["loss"][0]
    tokenizer, normalizer = models["tokenizer"], models["normalizer"]
    # A held-out clip (a variation the tokenizer never saw) and its codes: 1 per 4 frames.
    joints = _clip_joints("running", speed=1.1, amplitude=0.95, duration_s=2.0)
    ref, rec = reconstruct(tokenizer, normalizer, joints)
    assert len(ref) == len(rec) == ((len(joints) - 1) // 4) * 4
    error = mpjpe(ref, rec, root_relative=True)
    # The trivial reconstruction (the training mean pose) is far worse than the VQ round trip.
    mean_pose = features_to_joints(np.broadcast_to(normalizer.mean, (len(ref), N_FEATURES)))
    baseline = mpjpe(ref, mean_pose, root_relative=True)
    assert error < 0.12 and error < 0.5 * baseline, (error, baseline)
    codes = code_sequences(tokenizer, normalizer, joints)
    assert len(codes) == 4 and len(codes[0]) == (len(joints) - 1) // 4


# --- LM -------------------------------------------------------------------------------------

class _ScriptedLM(MotionLM):
    """Puts all mass on <eom> once ``stop_after`` codes follow the prompt, else on code 3."""

    def __init__(self, sizes: LMSizes, vocab: MotionVocabulary, prompt_len: int, stop_after):
        super().__init__(sizes)
        self.vocab, self.prompt_len, self.stop_after = vocab, prompt_len, stop_after

    def forward(self, tokens):
        logits = torch.full((*tokens.shape, self.sizes.vocab_size), -30.0)
        logits[..., self.vocab.motion_offset + 3] = 0.0
        generated = tokens.shape[1] - self.prompt_len
        if self.stop_after is not None and generated >= self.stop_after:
            logits[..., EOM] = 30.0
        return logits


def test_lm_stops_at_end_token_and_respects_max_length():
    vocab = MotionVocabulary.build(WORDS, 16)
    sizes = LMSizes(vocab_size=vocab.size, d_model=16, n_heads=2, n_layers=1, ffn_dim=16,
                    max_len=32)
    prompt = vocab.encode_text("a person is running")
    stops = _ScriptedLM(sizes, vocab, len(prompt), stop_after=5)
    assert sample_codes(stops, vocab, "a person is running", n_samples=2, max_tokens=20) == \
        [[3] * 5, [3] * 5]
    never = _ScriptedLM(sizes, vocab, len(prompt), stop_after=None)
    assert sample_codes(never, vocab, "a person is running", max_tokens=7) == [[3] * 7]
    # The cap also comes from the model's positions: max_len - prompt length.
    assert len(sample_codes(never, vocab, "a person is running", max_tokens=500)[0]) == \
        32 - len(prompt)
    early = _ScriptedLM(sizes, vocab, len(prompt), stop_after=0)
    assert sample_codes(early, vocab, "run", min_tokens=3) == [[3] * 3]


def test_trained_lm_learns_the_length_from_the_end_token():
    vocab = MotionVocabulary.build(["walking", "jumping"], 8)
    pairs = [("walking", [[1, 2, 3, 4, 5, 6]]), ("jumping", [[7, 7, 0]])]
    lm, history = train_lm(pairs, vocab, LMSizes(vocab_size=vocab.size, d_model=32, n_heads=2,
                                                 n_layers=1, ffn_dim=64, max_len=24,
                                                 dropout=0.0),
                           LMTraining(steps=150, batch_size=8, lr=3e-3), seed=1)
    assert history["accuracy"][-1] > 0.95
    assert sample_codes(lm, vocab, "walk forward", temperature=0, min_tokens=1) == \
        [[1, 2, 3, 4, 5, 6]]
    assert sample_codes(lm, vocab, "someone is leaping", temperature=0, min_tokens=1) == \
        [[7, 7, 0]]


def test_unknown_text_is_a_clear_error_naming_the_vocabulary():
    vocab = MotionVocabulary.build(WORDS, 8)
    assert vocab.match("Jog forward, please") == "running"
    assert vocab.match("a woman is strolling") == "walking"
    with pytest.raises(UnknownTextError, match=r"'a person is flying' matches no motion keyword "
                       r"\(vocabulary: running, jumping, dancing, battle, cowboy, walking\)"):
        vocab.encode_text("a person is flying")


def test_keyword_verbs_are_unambiguous():
    vocab = MotionVocabulary.build(list(KEYWORD_PHRASES), 4)
    verbs = vocab.keyword_words()
    for a in verbs:
        for b in verbs:
            if a != b:
                assert not verbs[a] & verbs[b], (a, b, verbs[a] & verbs[b])
    for keyword in KEYWORD_PHRASES:
        assert vocab.match(f"a person is {KEYWORD_PHRASES[keyword][0][0]}") == keyword


def test_same_seed_same_clips(models):
    generator = models["generator"]
    first = generator.generate("a person is jumping", 2, seed=11, options=GEN_OPTIONS)
    again = generator.generate("a person is jumping", 2, seed=11, options=GEN_OPTIONS)
    other = generator.generate("a person is jumping", 2, seed=12, options=GEN_OPTIONS)
    assert len(first) == 2
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    assert any(a.shape != b.shape or not np.array_equal(a, b)
               for a, b in zip(first, other, strict=True))
    for joints in first:
        assert joints.shape[1:] == (24, 3) and len(joints) % 4 == 0
        assert 2 * 4 <= len(joints) <= 20 * 4 and np.isfinite(joints).all()


def test_generate_motion_cli_refuses_unknown_text(models, tmp_path):
    from e2h.motion.lm import lm_state
    from e2h.motion.tokenizer import tokenizer_state

    tok, lm = tmp_path / "tokenizer.pt", tmp_path / "lm.pt"
    torch.save(tokenizer_state(models["tokenizer"], TokenizerTraining())
               | {"normalizer": models["normalizer"].state()}, tok)
    torch.save(lm_state(models["lm"], models["vocab"], LMTraining()), lm)
    config = '{"seed": 1, "vocabulary": {"words": ["running"]}}'
    done = subprocess.run([sys.executable, "-m", "e2h.cli", "motion", "generate", "--config-json",
                           config, "--tokenizer", str(tok), "--lm", str(lm), "--out-dir",
                           str(tmp_path / "gen"), "--text", "a person is flying"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 2, done.stderr[-2000:]
    errors = [ln for ln in done.stderr.splitlines() if "error:" in ln]
    assert errors == [f"e2h motion generate: error: {lm}: text: 'a person is flying' matches no "
                      f"motion keyword (vocabulary: {', '.join(WORDS)})"]
    assert not (tmp_path / "gen").exists()


# --- judge ----------------------------------------------------------------------------------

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


def test_judge_on_a_tiny_set(models):
    names = judge_joint_names(tuple(TIENKUNG_KEYPOINTS))
    idx = [JOINT_INDEX[n] for n in names]
    data = [(c.joints[:, idx], c.keyword) for c in models["clips"]]
    n_features = judge_features(data[0][0], names).shape[1]
    judge, history = train_judge(data, names, WORDS, JudgeSizes(n_features, len(WORDS), width=32,
                                                                embed_dim=16, n_layers=2),
                                 JudgeTraining(steps=150, lr=3e-3), seed=0)
    assert history["accuracy"][-1] > 0.8
    held = [(_clip_joints(w, speed=0.9, amplitude=1.05, duration_s=2.0)[:, idx], w) for w in WORDS]
    correct = 0
    for points, word in held:
        emb, probs = judge.judge(points)
        assert emb.shape == (16,) and probs.sum() == pytest.approx(1.0)
        correct += WORDS[int(probs.argmax())] == word
    assert correct >= 5


def test_external_clips_plug_in_as_joints_npy(tmp_path):
    from e2h.errors import E2HInputError
    from e2h.motion.generate import load_external_clip
    from e2h.motion.judge import load_human_points

    joints = _clip_joints("waving", duration_s=1.0)
    path = tmp_path / "waving_ext.npy"
    np.save(path, joints)
    clip = load_external_clip(path, "waving", "waving_ext")
    np.testing.assert_allclose(clip.joints, joints)
    assert clip.source == f"external:{path}" and clip.keyword == "waving"
    names = judge_joint_names(tuple(TIENKUNG_KEYPOINTS))
    points = load_human_points(path, names).points
    np.testing.assert_allclose(points, joints[:, [JOINT_INDEX[n] for n in names]])
    joints[4, 0, 2] = np.inf
    np.save(path, joints)
    with pytest.raises(E2HInputError, match=r"waving_ext\.npy: joints frame 4: non-finite"):
        load_external_clip(path, "waving", "waving_ext")


def test_recover_joints_matches_the_numpy_inverse():
    """The tokenizer's differentiable inverse (position loss) equals features_to_joints."""
    from e2h.motion.tokenizer import recover_joints

    joints = _clip_joints("turning", style=1, duration_s=1.0)
    feats = joints_to_features(joints)
    back = recover_joints(torch.from_numpy(feats)[None])[0].numpy()
    np.testing.assert_allclose(back, features_to_joints(feats), atol=1e-9)


def test_generation_report_fragment_draws_a_strip_per_keyword(tmp_path):
    import json

    from e2h.formats.motion_clip import save_clip
    from e2h.motion.figures import generation_fragment, generation_strip

    clips = {}
    for word in ("walking", "waving"):
        joints = _clip_joints(word, duration_s=1.0)
        for kind in ("gen", "lib"):
            path = tmp_path / f"{word}_{kind}.npz"
            save_clip(joints_to_clip(joints, 30.0, word, f"{word}_{kind}"), path)
            clips[word, kind] = path
    table = tmp_path / "eval.md"
    table.write_text("| set | r_precision_top1 |\n| --- | --- |\n| generated | 0.9 |\n")
    out = generation_fragment({w: [clips[w, "gen"]] for w in ("walking", "waving")},
                              {w: clips[w, "lib"] for w in ("walking", "waving")}, table,
                              tmp_path / "fragment", n_panels=3)
    manifest = json.loads((out / "fragment.json").read_text())
    images = [i for i in manifest["items"] if i["kind"] == "image"]
    assert [i["title"] for i in images] == ["Generated: walking", "Generated: waving"]
    for item in images:
        assert (out / item["file"]).stat().st_size > 1000
    assert "| generated | 0.9 |" in (out / manifest["items"][0]["file"]).read_text()
    assert (out / images[0]["file"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = _clip_joints("walking", duration_s=0.5)
    bad[2, 3, 0] = np.nan
    with pytest.raises(ValueError, match="generated: joints contain NaN"):
        generation_strip([("generated", bad)], tmp_path / "bad.png")
    assert not (tmp_path / "bad.png").exists()


def test_judge_augmentation_keeps_the_legs_and_changes_travel():
    from e2h.motion.judge import augment_points

    names = judge_joint_names(tuple(TIENKUNG_KEYPOINTS))
    idx = {n: i for i, n in enumerate(names)}
    points = _clip_joints("walking", duration_s=1.0)[:, [JOINT_INDEX[n] for n in names]]
    straight = JudgeTraining(travel_scale=(2.0, 2.0), yaw_rate_max=0.0, arm_rotation_deg=0.0,
                             shoulder_width_scale=(1.0, 1.0), torso_height_scale=(1.0, 1.0))
    out = augment_points(points, names, np.random.default_rng(0), straight)
    travel = np.linalg.norm(points[-1, 0, :2] - points[0, 0, :2])
    assert np.linalg.norm(out[-1, 0, :2] - out[0, 0, :2]) == pytest.approx(2 * travel)
    np.testing.assert_allclose(out - out[:, :1], points - points[:, :1], atol=1e-12)
    turned = augment_points(points, names, np.random.default_rng(0), JudgeTraining())
    knee = idx["left_knee"]
    for a, b in ((points, turned),):
        thigh_a = a[:, knee] - a[:, 0]
        thigh_b = b[:, knee] - b[:, 0]
        np.testing.assert_allclose(np.linalg.norm(thigh_a, axis=1),
                                   np.linalg.norm(thigh_b, axis=1), atol=1e-9)
        np.testing.assert_allclose(thigh_a[:, 2], thigh_b[:, 2], atol=1e-9)
    assert np.isfinite(turned).all() and not np.allclose(turned, points)
