"""One closed-loop episode: an intended keyword, attempts until success or the budget runs out.

An attempt: the subject thinks the intent (a held-out EEG trial of it, :mod:`.trials`); the
strategy picks a keyword from the decoder's probabilities (:mod:`.strategies`); the keyword's
motion is generated and executed by the robot (a measured execution, :mod:`.executions`); the
subject watches and accepts when the robot did the intended motion: the motion judge's verdict
on the executed robot motion is that motion and the robot did not fall.

An attempt's time is the protocol's fixation + cue + thinking window, the measured decoding,
generation and execution times and the subject's decision (``decide_s``); it counts when that
ends within the budget (a success ends there). A failed attempt is followed by the robot's way
back to its start stance (measured in the simulator by the same controller; ``fall_reset_s``
after a fall) and the subject's rest (``rest_s``) before the next attempt starts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from e2h.closedloop.adaptation import level_after
from e2h.closedloop.executions import Execution, ExecutionTable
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
    decide_s: float = 0.0
    rest_s: float = 0.0
    fall_reset_s: float = 0.0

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
    decide_s: float = 0.0
    return_s: float = 0.0  # after the attempt: back to the stance (or reset after a fall)
    rest_s: float = 0.0
    level_db: float = 0.0  # the subject's SNR increase (adaptation) at this attempt

    @property
    def seconds(self) -> float:
        """The attempt's whole cycle, s, the return and rest after it included."""
        return (self.protocol_s + self.decode_s + self.generation_s + self.execution_s
                + self.decide_s + self.return_s + self.rest_s)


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


def return_seconds(execution: Execution | None, timing: AttemptTiming) -> float:
    """Seconds from the end of an attempt's motion until the robot stands at its start stance:
    the measured way back, the reset after a fall (or a fall on the way back), 0 without
    motion."""
    if execution is None:
        return 0.0
    if execution.fell or execution.return_fell or not np.isfinite(execution.return_s):
        return timing.fall_reset_s
    return execution.return_s


def run_episode(intent: str, keywords: Sequence[str], motion_of: Mapping[str, str],
                sampler: TrialSampler, strategy: Strategy, executions: ExecutionTable,
                timing: AttemptTiming, budget_s: float, rng: np.random.Generator,
                adaptation_db: float = 0.0, cap_db: float = 0.0) -> EpisodeResult:
    """Attempts of ``intent`` until one succeeds or the next would end after ``budget_s``.

    Args:
        keywords: the decoder's classes, in probability order.
        motion_of: vocabulary word → the motion keyword the robot performs for it.
        adaptation_db, cap_db: the subject's SNR rises by ``adaptation_db`` per failed attempt,
            up to ``cap_db`` (the sampler draws trials at that level).
    """
    intended_motion = motion_of[intent]
    history: list[np.ndarray] = []
    rejected: list[int] = []
    result = EpisodeResult(intent, False, None)
    elapsed = 0.0
    while True:
        level = level_after(len(result.attempts), adaptation_db, cap_db)
        trial_id, proba = sampler.draw(level)
        history.append(proba)
        choice = strategy.choose(history, rejected)
        decoded = keywords[choice]
        motion = motion_of[decoded]
        execution = executions.sample(motion, rng)
        generation_s = float(executions.generation_s.get(motion, 0.0))
        execution_s = execution.executed_s if execution else 0.0
        seconds = (timing.protocol_s + timing.decode_s + generation_s + execution_s
                   + timing.decide_s)
        if elapsed + seconds > budget_s:
            return result
        elapsed += seconds
        outcome = classify(motion, intended_motion, execution.fell if execution else None,
                           execution.judged if execution else None)
        after = (0.0, 0.0) if outcome == "success" else (return_seconds(execution, timing),
                                                         timing.rest_s)
        result.attempts.append(Attempt(
            index=len(result.attempts), trial_id=trial_id, decoded=decoded,
            decoded_correct=decoded == intent, motion=motion,
            clip=execution.clip if execution else "", rollout=execution.rollout if execution
            else -1, file=execution.file if execution else "",
            fell=bool(execution.fell) if execution else False,
            judged=execution.judged if execution else "", outcome=outcome,
            protocol_s=timing.protocol_s, decode_s=timing.decode_s, generation_s=generation_s,
            execution_s=execution_s, ends_at_s=elapsed, decide_s=timing.decide_s,
            return_s=after[0], rest_s=after[1], level_db=level))
        if outcome == "success":
            result.success = True
            result.time_to_success_s = elapsed
            return result
        elapsed += sum(after)
        rejected.append(choice)
