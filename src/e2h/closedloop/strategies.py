"""Retry strategies: which keyword the system acts on at each attempt of one intent.

The subject's feedback is binary: after the robot moved, the subject accepts (success) or
rejects (tries again). A strategy sees the decoder's probabilities of every attempt so far and
which keywords were rejected.

* :class:`NaiveStrategy` — the paper's protocol: every attempt is independent, the system acts
  on the most probable keyword of the current trial.
* :class:`FeedbackAwareStrategy` — what the pipeline adds: the attempts of one intent are
  independent trials of the *same* keyword, so their evidence adds up (sum of log-probabilities
  at a calibrated ``temperature``, i.e. the product of the likelihoods under a uniform prior),
  and a rejected keyword's likelihood is multiplied by its ``reject_weight`` entry per rejection:
  P(rejected | the robot acted on the intended keyword), not 0, because a rejection can be the
  robot's fault (it fell, or the motion looked wrong) and not the decoder's. It acts on the
  keyword with the highest posterior × P(accepted | acted on the intent), so it does not insist
  on a keyword the robot cannot show. :mod:`e2h.closedloop.calibration` measures both.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from e2h.closedloop.calibration import EPS, tempered
from e2h.closedloop.settings import MEASURED, FeedbackAwareSettings


class Strategy(Protocol):
    name: str

    def choose(self, attempts: Sequence[np.ndarray], rejected: Sequence[int]) -> int:
        """Index of the keyword to act on, given every attempt's probabilities (K,) so far
        (the current one last) and the keyword indices the subject rejected so far."""
        ...


@dataclass(frozen=True)
class NaiveStrategy:
    name: str = "naive"

    def choose(self, attempts: Sequence[np.ndarray], rejected: Sequence[int]) -> int:
        return int(np.argmax(attempts[-1]))


@dataclass(frozen=True)
class FeedbackAwareStrategy:
    """Accumulated, calibrated log-evidence; rejected keywords down-weighted by how often the
    robot fails them.

    Args:
        reject_weight: P(rejected | acted on the intended keyword), in (0, 1]: one value for
            every keyword, or one per keyword (K,) in probability order (1 = the robot never
            shows it, rejections say nothing).
        temperature: the decoder's calibration temperature (> 0; 1 = its probabilities as they
            are, > 1 flatter).
        memory: how many of the latest attempts' evidence counts (None: all).
    """

    reject_weight: float | tuple[float, ...] = 0.1
    temperature: float = 1.0
    memory: int | None = None
    name: str = "feedback_aware"

    def __post_init__(self) -> None:
        weights = np.atleast_1d(np.asarray(self.reject_weight, dtype=float))
        if not np.all((weights > 0.0) & (weights <= 1.0)):
            raise ValueError(f"reject_weight must be in (0, 1], got {self.reject_weight}")
        if not self.temperature > 0.0:
            raise ValueError(f"temperature must be > 0, got {self.temperature}")

    def _weights(self, n_keywords: int) -> np.ndarray:
        weights = np.atleast_1d(np.asarray(self.reject_weight, dtype=float))
        if weights.size == 1:
            return np.full(n_keywords, float(weights[0]))
        if weights.size != n_keywords:
            raise ValueError(f"reject_weight has {weights.size} entries for {n_keywords} "
                             "keywords")
        return weights

    def scores(self, attempts: Sequence[np.ndarray], rejected: Sequence[int]) -> np.ndarray:
        """Log-posterior (K,) of every keyword being the intent, up to a constant."""
        window = attempts if self.memory is None else attempts[-int(self.memory):]
        score = np.sum([np.log(tempered(p, self.temperature)) for p in window], axis=0)
        weights = self._weights(score.size)
        for index in rejected:
            score[index] += np.log(weights[index])
        return score

    def choose(self, attempts: Sequence[np.ndarray], rejected: Sequence[int]) -> int:
        score = self.scores(attempts, rejected)
        accepted_if_right = np.clip(1.0 - self._weights(score.size), EPS, None)
        return int(np.argmax(score + np.log(accepted_if_right)))


STRATEGIES = ("naive", "feedback_aware")


def make_strategy(name: str, feedback_aware: FeedbackAwareSettings | None = None, *,
                  measured_reject: Sequence[float] | None = None,
                  temperature: float = 1.0) -> Strategy:
    """The strategy ``name``; ``feedback_aware`` holds its options (None: the defaults).

    Args:
        measured_reject: the robot's measured P(rejected | acted on the intent) per keyword
            (:func:`~e2h.closedloop.calibration.robot_reject_likelihoods`), used when
            ``feedback_aware.reject_weight`` is ``measured``.
        temperature: the decoder's fitted temperature, used when ``feedback_aware.calibrate``.
    """
    options = feedback_aware if feedback_aware is not None else FeedbackAwareSettings()
    if name == "naive":
        return NaiveStrategy()
    if name == "feedback_aware":
        if options.reject_weight == MEASURED:
            if measured_reject is None:
                raise ValueError("closedloop.feedback_aware.reject_weight is 'measured' but no "
                                 "measured executions were given")
            weight: float | tuple[float, ...] = tuple(float(w) for w in measured_reject)
        else:
            weight = float(options.reject_weight)
        return FeedbackAwareStrategy(reject_weight=weight,
                                     temperature=float(temperature) if options.calibrate
                                     else 1.0,
                                     memory=options.memory)
    raise ValueError(f"unknown strategy {name!r} (choose one of {list(STRATEGIES)})")
