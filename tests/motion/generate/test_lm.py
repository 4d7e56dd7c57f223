"""The LM: stops at the end token, respects the length caps, learns lengths, refuses text."""

from __future__ import annotations

import pytest
import torch

from e2h.motion.generate.lm import LMSizes, LMTraining, MotionLM, sample_codes
from e2h.motion.generate.lm_training import train_lm
from e2h.motion.generate.vocabulary import (
    EOM,
    KEYWORD_PHRASES,
    MotionVocabulary,
    UnknownTextError,
)

WORDS = ["running", "jumping", "dancing", "battle", "cowboy", "walking"]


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
                    max_len=32, dropout=0.1)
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
