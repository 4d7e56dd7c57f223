"""Retry strategies: which keyword the system acts on at each attempt of one intent.

The subject's feedback is binary: after the robot moved, the subject accepts (success) or
rejects (tries again). A strategy sees the decoder's probabilities of every attempt so far and
which keywords were rejected.

* :class:`NaiveStrategy` — the paper's protocol: every attempt is independent, the system acts
  on the most probable keyword of the current trial.
* :class:`FeedbackAwareStrategy` — what the pipeline adds: the attempts of one intent are
  independent trials of the *same* keyword, so their evidence adds up (sum of log-probabilities,
  i.e. the product of the likelihoods under a uniform prior), and a rejected keyword is
  down-weighted by ``reject_weight`` per rejection (multiplied into its likelihood). The weight is
  not 0 because a rejection can be the robot's fault (it fell, or the motion looked wrong) and not
  the decoder's.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from e2h.closedloop.settings import FeedbackAwareSettings

EPS = 1e-6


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
    """Accumulated log-evidence with rejected keywords down-weighted.

    Args:
        reject_weight: likelihood factor per rejection of a keyword, in (0, 1].
        memory: how many of the latest attempts' evidence counts (None: all).
    """

    reject_weight: float = 0.1
    memory: int | None = None
    name: str = "feedback_aware"

    def __post_init__(self) -> None:
        if not 0.0 < self.reject_weight <= 1.0:
            raise ValueError(f"reject_weight must be in (0, 1], got {self.reject_weight}")

    def scores(self, attempts: Sequence[np.ndarray], rejected: Sequence[int]) -> np.ndarray:
        """Log-score (K,) of every keyword."""
        window = attempts if self.memory is None else attempts[-int(self.memory):]
        score = np.sum([np.log(np.clip(p, EPS, None)) for p in window], axis=0)
        for index in rejected:
            score[index] += np.log(self.reject_weight)
        return score

    def choose(self, attempts: Sequence[np.ndarray], rejected: Sequence[int]) -> int:
        return int(np.argmax(self.scores(attempts, rejected)))


STRATEGIES = ("naive", "feedback_aware")


def make_strategy(name: str, feedback_aware: FeedbackAwareSettings | None = None) -> Strategy:
    """The strategy ``name``; ``feedback_aware`` holds its options (None: the defaults)."""
    options = feedback_aware if feedback_aware is not None else FeedbackAwareSettings()
    if name == "naive":
        return NaiveStrategy()
    if name == "feedback_aware":
        return FeedbackAwareStrategy(reject_weight=float(options.reject_weight),
                                     memory=options.memory)
    raise ValueError(f"unknown strategy {name!r} (choose one of {list(STRATEGIES)})")
