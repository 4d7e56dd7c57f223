"""The generation stage's random streams, all drawn from the config seed.

``[seed, SEED_STREAM, k]``: the k-th keyword's synthetic training variations;
``[seed, SEED_STREAM + 1, k]``: the k-th keyword's library split (training / held out);
``[seed, SEED_STREAM + 2, k]``: the k-th keyword's sampling seed (:func:`keyword_seed`).
"""

from __future__ import annotations

import numpy as np

from e2h.motion.dataset import SEED_STREAM  # separates the training variations from the library's

__all__ = ["SEED_STREAM", "keyword_seed"]


def keyword_seed(seed: int, index: int) -> int:
    """Per-keyword sampling seed derived from the config seed."""
    return int(np.random.SeedSequence([int(seed), SEED_STREAM + 2, index]).generate_state(1)[0])
