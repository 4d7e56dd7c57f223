"""One closed-loop episode: an intended keyword, attempts until success or the budget runs out.

An attempt: the subject thinks the intent (a held-out EEG trial of it, :mod:`.trials`); the
strategy picks a keyword from the decoder's probabilities (:mod:`.strategies`); the keyword's
motion is generated and executed by the robot (a measured execution, :mod:`.executions`); the
subject watches and accepts when the robot did the intended motion: the motion judge's verdict
on the executed robot motion is that motion and the robot did not fall. An attempt's time is the
protocol's fixation + cue + thinking window, plus the measured decoding, generation and
execution times; an attempt that would end after the budget does not count.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from e2h.closedloop.executions import ExecutionTable
from e2h.closedloop.strategies import Strategy
from e2h.closedloop.trials import TrialSampler

OUTCOMES = ("success", "decoding", "fell", "wrong_motion", "no_motion")


@dataclass(frozen=True)
class AttemptTiming:
    """Seconds of the fixed parts of an attempt."""

    fixation_s: float
    cue_s: float
    thinking_s: float
    decode_s: float

    @property
    def protocol_s(self) -> float:
        return self.fixation_s + self.cue_s + self.thinking_s


@dataclass
class Attempt:
    index: int
    trial_id: str
    decoded: str
    decoded_correct: bool
    motion: str
    clip: str
    rollout: int
    file: str
    fell: bool
    judged: str
    outcome: str
    protocol_s: float
    decode_s: float
    generation_s: float
    execution_s: float
    ends_at_s: float

    @property
    def seconds(self) -> float:
        return self.protocol_s + self.decode_s + self.generation_s + self.execution_s


@dataclass
class EpisodeResult:
    intent: str
    success: bool
    time_to_success_s: float | None
    attempts: list[Attempt] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"intent": self.intent, "success": self.success,
                "time_to_success_s": self.time_to_success_s,
                "attempts": [asdict(a) for a in self.attempts]}


def classify(decoded_motion: str, intended_motion: str, fell: bool | None, judged: str | None
             ) -> str:
    """The attempt's outcome: success, or the first cause of failure (a wrong keyword is a
    decoding failure whatever the robot then did)."""
    if fell is None:
        return "decoding" if decoded_motion != intended_motion else "no_motion"
    if not fell and judged == intended_motion:
        return "success"
    if decoded_motion != intended_motion:
        return "decoding"
    return "fell" if fell else "wrong_motion"


def run_episode(intent: str, keywords: Sequence[str], motion_of: Mapping[str, str],
                sampler: TrialSampler, strategy: Strategy, executions: ExecutionTable,
                timing: AttemptTiming, budget_s: float, rng: np.random.Generator
                ) -> EpisodeResult:
    """Attempts of ``intent`` until one succeeds or the next would end after ``budget_s``.

    Args:
        keywords: the decoder's classes, in probability order.
        motion_of: vocabulary word → the motion keyword the robot performs for it.
    """
    intended_motion = motion_of[intent]
    history: list[np.ndarray] = []
    rejected: list[int] = []
    result = EpisodeResult(intent, False, None)
    elapsed = 0.0
    while True:
        trial_id, proba = sampler.draw()
        history.append(proba)
        choice = strategy.choose(history, rejected)
        decoded = keywords[choice]
        motion = motion_of[decoded]
        execution = executions.sample(motion, rng)
        generation_s = float(executions.generation_s.get(motion, 0.0))
        execution_s = execution.executed_s if execution else 0.0
        seconds = timing.protocol_s + timing.decode_s + generation_s + execution_s
        if elapsed + seconds > budget_s:
            return result
        elapsed += seconds
        outcome = classify(motion, intended_motion, execution.fell if execution else None,
                           execution.judged if execution else None)
        result.attempts.append(Attempt(
            index=len(result.attempts), trial_id=trial_id, decoded=decoded,
            decoded_correct=decoded == intent, motion=motion,
            clip=execution.clip if execution else "", rollout=execution.rollout if execution
            else -1, file=execution.file if execution else "",
            fell=bool(execution.fell) if execution else False,
            judged=execution.judged if execution else "", outcome=outcome,
            protocol_s=timing.protocol_s, decode_s=timing.decode_s, generation_s=generation_s,
            execution_s=execution_s, ends_at_s=elapsed))
        if outcome == "success":
            result.success = True
            result.time_to_success_s = elapsed
            return result
        rejected.append(choice)
