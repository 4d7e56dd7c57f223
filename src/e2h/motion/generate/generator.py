"""Text → joints: the trained tokenizer, normaliser, LM and vocabulary together.

Model files (``results/motion/model/``): ``tokenizer.pt`` (VQ-VAE + feature normaliser) and
``lm.pt`` (transformer + vocabulary), each a dict of plain values and tensors (read with
``torch.load(..., weights_only=True)``, :func:`e2h.motion.models.load_torch`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from e2h.formats.motion_clip import MotionClip
from e2h.motion.generate.codes import load_tokenizer
from e2h.motion.generate.features import FPS, Normalizer, features_to_joints, joints_to_clip
from e2h.motion.generate.lm import MotionLM, load_lm_state, sample_codes
from e2h.motion.generate.tokenizer import MotionTokenizer
from e2h.motion.generate.vocabulary import PREFIXES, MotionVocabulary, phrases_for
from e2h.motion.models import load_torch
from e2h.motion.settings import GenerateSettings


def description(keyword: str) -> str:
    """The canonical prompt of a keyword ("a person is running")."""
    return PREFIXES[1] + phrases_for(keyword)[0][0]


@dataclass
class MotionGenerator:
    """Tokenizer + normaliser + LM + vocabulary: text → joints."""

    tokenizer: MotionTokenizer
    normalizer: Normalizer
    lm: MotionLM
    vocab: MotionVocabulary

    @classmethod
    def load(cls, tokenizer_path: Path | str, lm_path: Path | str) -> MotionGenerator:
        tokenizer, normalizer = load_tokenizer(tokenizer_path)
        lm, vocab = load_lm_state(load_torch(lm_path))
        return cls(tokenizer, normalizer, lm, vocab)

    def decode(self, codes: Sequence[int]) -> np.ndarray:
        """Joints (4·len(codes), 24, 3) m z-up of a code sequence (heading 0 at the origin)."""
        feats = self.tokenizer.decode(torch.tensor([list(codes)], dtype=torch.long))[0]
        return features_to_joints(self.normalizer.denormalize(feats.numpy().astype(np.float64)))

    def generate(self, text: str, n_samples: int, seed: int, options: GenerateSettings
                 ) -> list[np.ndarray]:
        """``n_samples`` joint sequences for ``text`` (same seed → same clips), sampled with
        ``options`` (temperature, top_k (0: none), min_tokens, max_tokens).

        Raises:
            UnknownTextError: the text matches no keyword of the LM's vocabulary.
        """
        generator = torch.Generator().manual_seed(int(seed))
        codes = sample_codes(self.lm, self.vocab, text, n_samples=n_samples,
                             temperature=float(options.temperature),
                             top_k=int(options.top_k) or None,
                             min_tokens=int(options.min_tokens),
                             max_tokens=int(options.max_tokens), generator=generator)
        return [self.decode(c) for c in codes]


def generated_clip(joints: np.ndarray, keyword: str, name: str, text: str) -> MotionClip:
    """A generated joint sequence as a common clip (``source: generated: <text>``)."""
    return joints_to_clip(joints, FPS, keyword, name, source=f"generated: {text}")
