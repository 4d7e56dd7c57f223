"""Scores shared by stages that must not import each other: the synthetic data's oracle
(:mod:`e2h.synth.oracle`) and the decoders (:mod:`e2h.decode.metrics`) rank the same way."""

from __future__ import annotations

import numpy as np


def top_k_accuracy(proba: np.ndarray, y: np.ndarray, k: int) -> float:
    """Share of rows of ``proba`` (trials, classes) whose true class index ``y`` (trials,) is
    among the ``k`` largest probabilities."""
    k = min(k, proba.shape[1])
    top = np.argsort(-proba, axis=1)[:, :k]
    return float(np.mean(np.any(top == y[:, None], axis=1)))
