"""The motion language model: a decoder-only transformer over one text + motion vocabulary.

MotionGPT-style: text tokens and motion tokens (the tokenizer's codes) share one vocabulary
(:mod:`e2h.motion.generate.vocabulary`) and one next-token objective. A training sequence is
``<bos> text… <som> m_1 … m_n <eom>``; the loss is the next-token cross-entropy of the motion
part (codes and the end token), so the model learns p(motion | description); its training is
:mod:`e2h.motion.generate.lm_training`.

Sampling (:func:`sample_codes`): temperature and top-k over the motion tokens and ``<eom>``; the
length comes from the end token, at least ``min_tokens`` and at most ``max_tokens`` codes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import torch
from torch import nn
from torch.nn import functional as F

from e2h.motion.generate.vocabulary import EOM, MotionVocabulary
from e2h.motion.settings import LMSettings


@dataclass(frozen=True, kw_only=True)
class LMSizes:
    """Transformer sizes (``motion.lm``: tiny / default / paper presets)."""

    vocab_size: int
    d_model: int
    n_heads: int
    n_layers: int
    ffn_dim: int
    max_len: int               # positions: prompt + codes + end token
    dropout: float

    @classmethod
    def from_settings(cls, settings: LMSettings, vocab_size: int) -> LMSizes:
        return cls(vocab_size=vocab_size, d_model=int(settings.d_model),
                   n_heads=int(settings.n_heads), n_layers=int(settings.n_layers),
                   ffn_dim=int(settings.ffn_dim), max_len=int(settings.max_len),
                   dropout=float(settings.dropout))


@dataclass(frozen=True, kw_only=True)
class LMTraining:
    """Optimisation: from ``motion.lm`` (:meth:`from_settings`) but for the fixed
    ``weight_decay``."""

    steps: int
    batch_size: int
    lr: float
    weight_decay: float = 0.01

    @classmethod
    def from_settings(cls, settings: LMSettings) -> LMTraining:
        return cls(steps=int(settings.steps), batch_size=int(settings.batch_size),
                   lr=float(settings.lr))


class MotionLM(nn.Module):
    """Decoder-only (causal) transformer: tokens (B, L) → next-token logits (B, L, V)."""

    def __init__(self, sizes: LMSizes):
        super().__init__()
        self.sizes = sizes
        self.token = nn.Embedding(sizes.vocab_size, sizes.d_model)
        self.position = nn.Embedding(sizes.max_len, sizes.d_model)
        layer = nn.TransformerEncoderLayer(sizes.d_model, sizes.n_heads, sizes.ffn_dim,
                                           sizes.dropout, activation="gelu", batch_first=True,
                                           norm_first=True)
        self.blocks = nn.TransformerEncoder(layer, sizes.n_layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(sizes.d_model)
        self.head = nn.Linear(sizes.d_model, sizes.vocab_size, bias=False)
        self.head.weight = self.token.weight     # tied input/output embeddings

    def forward(self, tokens: torch.Tensor) -> torch.Tensor:
        length = tokens.shape[1]
        if length > self.sizes.max_len:
            raise ValueError(f"sequence of {length} tokens exceeds max_len {self.sizes.max_len}")
        positions = torch.arange(length, device=tokens.device)
        x = self.token(tokens) + self.position(positions)[None]
        mask = nn.Transformer.generate_square_subsequent_mask(length, device=tokens.device)
        x = self.blocks(x, mask=mask, is_causal=True)
        return self.head(self.norm(x))


def training_sequence(prompt: Sequence[int], codes: Sequence[int], vocab: MotionVocabulary
                      ) -> tuple[list[int], list[int]]:
    """(input tokens, targets) of one pair; targets are -100 except for the motion part."""
    seq = list(prompt) + [vocab.motion_offset + int(c) for c in codes] + [EOM]
    targets = [-100] * len(seq)
    for i in range(len(prompt) - 1, len(seq) - 1):
        targets[i] = seq[i + 1]
    return seq, targets


@torch.no_grad()
def sample_codes(model: MotionLM, vocab: MotionVocabulary, text: str, n_samples: int = 1,
                 temperature: float = 1.0, top_k: int | None = 20, min_tokens: int = 2,
                 max_tokens: int = 50, generator: torch.Generator | None = None
                 ) -> list[list[int]]:
    """Sample ``n_samples`` code sequences for ``text``.

    Only motion tokens and ``<eom>`` can be drawn; ``<eom>`` not before ``min_tokens`` codes;
    a sequence stops at ``<eom>`` or after ``max_tokens`` codes (also capped by the model's
    ``max_len``). ``temperature`` 0 means greedy.

    Raises:
        UnknownTextError: the text matches no keyword of the vocabulary.
    """
    model.eval()
    prompt = vocab.encode_text(text)
    max_tokens = min(int(max_tokens), model.sizes.max_len - len(prompt))
    if max_tokens < 1:
        raise ValueError(f"prompt of {len(prompt)} tokens leaves no room (max_len "
                         f"{model.sizes.max_len})")
    tokens = torch.tensor([prompt] * n_samples, dtype=torch.long)
    allowed = torch.full((vocab.size,), float("-inf"))
    allowed[vocab.motion_offset:] = 0.0
    allowed[EOM] = 0.0
    done = torch.zeros(n_samples, dtype=torch.bool)
    out: list[list[int]] = [[] for _ in range(n_samples)]
    for step in range(max_tokens):
        logits = model(tokens)[:, -1] + allowed
        if step < min_tokens:
            logits[:, EOM] = float("-inf")
        if temperature <= 0:
            choice = logits.argmax(-1)
        else:
            logits = logits / temperature
            if top_k:
                kth = torch.topk(logits, min(top_k, logits.shape[-1]), dim=-1).values[:, -1:]
                logits = logits.masked_fill(logits < kth, float("-inf"))
            choice = torch.multinomial(F.softmax(logits, -1), 1, generator=generator)[:, 0]
        for i in range(n_samples):
            if done[i]:
                continue
            if int(choice[i]) == EOM:
                done[i] = True
            else:
                out[i].append(int(choice[i]) - vocab.motion_offset)
        if bool(done.all()):
            break
        tokens = torch.cat([tokens, choice[:, None]], dim=1)
    return out


def lm_state(model: MotionLM, vocab: MotionVocabulary, training: LMTraining) -> dict:
    return {"sizes": asdict(model.sizes), "vocab": vocab.state(), "training": asdict(training),
            "state_dict": model.state_dict()}


def load_lm_state(state: dict) -> tuple[MotionLM, MotionVocabulary]:
    model = MotionLM(LMSizes(**state["sizes"]))
    model.load_state_dict(state["state_dict"])
    model.eval()
    return model, MotionVocabulary.from_state(state["vocab"])
