"""The tiny tokenizer + LM the generation tests share (trained once per session, seconds)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from e2h.motion.generate import MotionGenerator, code_sequences
from e2h.motion.generate.features import N_FEATURES, Normalizer, joints_to_features
from e2h.motion.generate.lm import LMSizes, LMTraining
from e2h.motion.generate.lm_training import train_lm
from e2h.motion.generate.tokenizer import TokenizerSizes, TokenizerTraining
from e2h.motion.generate.tokenizer_training import train_tokenizer
from e2h.motion.generate.training_set import synthetic_training_clips
from e2h.motion.generate.vocabulary import MotionVocabulary
from e2h.motion.settings import TokenizerSettings

WORDS = ["running", "jumping", "dancing", "battle", "cowboy", "walking"]


@pytest.fixture(scope="session")
def models():
    """A tiny tokenizer + LM trained on 4 synthetic clips of each of 6 keywords (seconds)."""
    torch.set_num_threads(1)
    clips = synthetic_training_clips(WORDS, count=4, duration_s=2.0, seed=7)
    feats = [joints_to_features(c.joints) for c in clips]
    normalizer = Normalizer.fit(feats)
    norm = [normalizer.normalize(f).astype(np.float32) for f in feats]
    tokenizer_settings = TokenizerSettings(width=48, code_dim=32, n_codes=64, depth=1,
                                           steps=300, batch_size=16, window=48, lr=3e-3)
    tokenizer, history = train_tokenizer(
        norm, TokenizerSizes.from_settings(tokenizer_settings, N_FEATURES),
        TokenizerTraining.from_settings(tokenizer_settings), seed=0)
    vocab = MotionVocabulary.build(WORDS, 64)
    pairs = [(c.keyword, code_sequences(tokenizer, normalizer, c.joints)) for c in clips]
    lm, lm_history = train_lm(pairs, vocab, LMSizes(vocab_size=vocab.size, d_model=64,
                                                    n_heads=4, n_layers=2, ffn_dim=128,
                                                    max_len=40, dropout=0.1),
                              LMTraining(steps=200, batch_size=16, lr=3e-3), seed=0)
    return {"clips": clips, "normalizer": normalizer, "tokenizer": tokenizer,
            "history": history, "lm": lm, "vocab": vocab, "lm_history": lm_history,
            "generator": MotionGenerator(tokenizer, normalizer, lm, vocab)}
