"""What the feedback-aware strategy knows about its own parts, measured before the loop runs.

* :func:`fit_temperature` — how far to trust the decoder's probabilities. A network trained to
  zero loss is over-confident: the Conformer gives a subject's running trials p(running) = 0.04
  and p(walking) = 0.54 on average, so adding up raw log-probabilities grows walking's lead by
  log(13) per attempt, faster than any rejection takes it away, and the loop acts on walking
  until the budget ends. One temperature, fitted on the decoder's out-of-fold predictions
  (``predictions.tsv``: trials the fold's model never trained on), scales the evidence to what the
  decoder really knows (temperature scaling, Guo et al. 2017).
* :func:`robot_reject_likelihoods` — how often the subject rejects the *right* keyword's motion,
  per keyword: the robot's measured executions (``executions.tsv``: fell, or the judge saw another
  motion), with a uniform Beta(1, 1) prior, so two clean executions give 0.25 and never 0. A
  rejection of a keyword whose clips the robot executes well is strong evidence that the decoder
  was wrong; a rejection of one the robot often botches is weak evidence.
* :func:`robot_ceiling` — the share of intents the robot can show at all (one accepted
  execution or more): the loop's success cannot exceed it, whatever the decoder and strategy.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from e2h.closedloop.executions import ExecutionTable
from e2h.closedloop.trials import TrialPool

EPS = 1e-6
LOG_TEMPERATURE_BOUNDS = (np.log(0.05), np.log(100.0))


def tempered(proba: np.ndarray, temperature: float) -> np.ndarray:
    """Probabilities (..., K) at ``temperature`` (1 = unchanged, > 1 flatter), rows sum to 1."""
    logits = np.log(np.clip(proba, EPS, None)) / float(temperature)
    logits -= logits.max(axis=-1, keepdims=True)
    scaled = np.exp(logits)
    return scaled / scaled.sum(axis=-1, keepdims=True)


def mean_nll(proba: np.ndarray, truth: np.ndarray, temperature: float) -> float:
    """Mean negative log-likelihood (nats) of the true classes ``truth`` (N,) under ``proba``
    (N, K) at ``temperature``."""
    p = tempered(proba, temperature)[np.arange(len(truth)), truth]
    return float(-np.mean(np.log(np.clip(p, EPS, None))))


def fit_temperature(proba: np.ndarray, truth: np.ndarray) -> float:
    """The temperature in [0.05, 100] that minimises the mean NLL of ``truth`` (N,) under the
    held-out probabilities ``proba`` (N, K); 1.0 when there are no trials."""
    if not len(truth):
        return 1.0
    result = minimize_scalar(lambda log_t: mean_nll(proba, truth, float(np.exp(log_t))),
                             bounds=LOG_TEMPERATURE_BOUNDS, method="bounded",
                             options={"xatol": 1e-3})
    return float(np.exp(result.x))


def decoder_temperature(predictions: Path | str) -> float:
    """:func:`fit_temperature` on a decoder's out-of-fold ``predictions.tsv``."""
    pool = TrialPool.from_predictions(predictions)
    proba = np.concatenate([pool.proba[k] for k in pool.keywords])
    truth = np.concatenate([np.full(len(pool.proba[k]), i)
                            for i, k in enumerate(pool.keywords)]).astype(int)
    return fit_temperature(proba, truth)


def robot_reject_likelihoods(executions: ExecutionTable, keywords: Sequence[str],
                             motion_of: Mapping[str, str]) -> np.ndarray:
    """P(the subject rejects | the robot acted on the intended keyword) per keyword (K,), in
    (0, 1): the share of the keyword's measured executions that fell or were judged as another
    motion, under a Beta(1, 1) prior ((failures + 1) / (executions + 2)); a keyword without a
    generated clip always fails (1 - EPS: acting on it is never worth it)."""
    likelihoods = []
    for word in keywords:
        accepted, total = executions.accepted_count(motion_of[word])
        likelihoods.append((total - accepted + 1.0) / (total + 2.0) if total else 1.0 - EPS)
    return np.asarray(likelihoods, dtype=float)


def robot_ceiling(executions: ExecutionTable, intents: Sequence[str],
                  motion_of: Mapping[str, str]) -> float:
    """Share of ``intents`` whose motion has at least one accepted measured execution: the
    most any decoder and strategy can reach with this robot (up to clips of another keyword
    that the judge takes for the intent)."""
    if not len(intents):
        return float("nan")
    return float(np.mean([executions.accepted_count(motion_of[i])[0] > 0 for i in intents]))
