"""The live episode: cue → window → decode → strategy → generate → execute → accept or retry.

One episode is one intended keyword within the time budget (the paper's 3 minutes), as in the
offline closed loop (:mod:`e2h.closedloop`), but on live streams: the first cue of a vocabulary
word sets the intent, each later cue of it is the subject's next attempt, cues of other words are
skipped, an unknown cue is reported and skipped. The budget runs on the wall clock from the first
cue. Every attempt's latency is measured per stage: marker received → window complete (the
stream passed the window's end) → window cut (the EEG is cleaned as it streams in) → decoded
(features + the final model) → motion generated (LM + decoder + retargeting) → first robot frame.

The subject's answer comes from the page (``respond: page``) or, for unattended runs, from the
simulated subject (``simulated``): accept when the robot stayed up and the motion judge sees the
intended motion in the executed motion, retry otherwise.
"""

from __future__ import annotations

import logging
import queue
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from e2h.closedloop.episode import classify
from e2h.closedloop.strategies import Strategy
from e2h.decode.online import TrialDecoder, trial_features, trial_span
from e2h.decode.settings import FeatureSettings
from e2h.live.page import PageState
from e2h.live.robot import RobotStage
from e2h.live.settings import LiveSettings
from e2h.live.stream import Cue, CueReader, EEGBuffer, WindowError

log = logging.getLogger(__name__)

STAGES = ("window_complete", "window_cut", "decoded", "generated", "first_frame")


@dataclass
class AttemptRecord:
    """One attempt (or skipped cue) as logged: times are local-clock seconds."""

    attempt: int | None
    cue: str
    trial_id: str
    cue_timestamp: float
    received_s: float
    status: str                       # attempted, skipped_<reason>
    detail: str = ""
    decoded: str = ""
    probabilities: dict[str, float] = field(default_factory=dict)
    executed: str = ""
    fell: bool | None = None
    judged: str = ""
    answer: str = ""
    outcome: str = ""
    latency_ms: dict[str, float] = field(default_factory=dict)
    execution_s: float = 0.0
    ended_s: float = 0.0
    attempt_s: float = 0.0


@dataclass
class EpisodeLog:
    intent: str | None
    strategy: str
    budget_s: float
    records: list[AttemptRecord] = field(default_factory=list)
    success: bool = False
    time_to_success_s: float | None = None

    def attempts(self) -> list[AttemptRecord]:
        return [r for r in self.records if r.status == "attempted"]

    def to_dict(self) -> dict[str, Any]:
        return {"intent": self.intent, "strategy": self.strategy, "budget_s": self.budget_s,
                "success": self.success, "time_to_success_s": self.time_to_success_s,
                "records": [asdict(r) for r in self.records]}


@dataclass
class LiveLoop:
    """The parts of a live session (built by :func:`e2h.live.session.open_session`)."""

    settings: LiveSettings
    features: FeatureSettings
    keywords: Sequence[str]            # the decoder's keywords (the live vocabulary)
    all_words: Sequence[str]           # vocabulary.words (the feature builder's keyword list)
    motion_of: Mapping[str, str]       # word → the motion the robot performs
    buffer: EEGBuffer
    cues: CueReader
    decoder: TrialDecoder
    robot: RobotStage
    page: PageState
    clock: Any
    work_dir: Path
    seed: int

    def run_episode(self, strategy: Strategy, budget_s: float, intent: str | None = None,
                    idle_timeout_s: float = 20.0) -> EpisodeLog:
        """One episode; ends at success, when the budget is spent, or when no cue comes for
        ``idle_timeout_s`` (the stream ended)."""
        episode = EpisodeLog(intent=intent, strategy=strategy.name, budget_s=budget_s)
        history: list[np.ndarray] = []
        rejected: list[int] = []
        started: float | None = None
        busy_until = -np.inf  # cues that come while an attempt runs were never presented
        self.page.update(phase="waiting for a cue", intent=intent, attempt=None,
                         budget_left_s=budget_s, strategy=strategy.name,
                         respond=self.settings.respond, summary=None)
        while True:
            if started is not None and self.clock() - started >= budget_s:
                break
            wait = idle_timeout_s if started is None else min(
                idle_timeout_s, max(0.1, budget_s - (self.clock() - started)))
            cue = self.cues.next(timeout=wait)
            if cue is None:
                if started is None or self.clock() - started < budget_s:
                    self.page.message("no cue for a while: the stream ended")
                break
            skip = self._skip_reason(cue, episode.intent, busy_until)
            if skip:
                episode.records.append(self._skipped(cue, *skip))
                continue
            if episode.intent is None:  # the episode's first cue names what the subject wants
                episode.intent = cue.label
                self.page.update(intent=episode.intent)
            if started is None:
                started = cue.received
            record = self._attempt(cue, len(episode.attempts()) + 1, strategy, history,
                                   rejected, episode.intent, started, budget_s)
            episode.records.append(record)
            busy_until = record.ended_s
            if record.status == "attempted":
                self.page.add_attempt(_row(record))
            if record.outcome == "success" and record.answer == "accept":
                episode.success = True
                episode.time_to_success_s = record.ended_s - started
                break
        summary = (f"{'success' if episode.success else 'no success'} after "
                   f"{len(episode.attempts())} attempts"
                   + (f" in {episode.time_to_success_s:.1f} s" if episode.success else ""))
        self.page.update(phase="episode over", summary=summary)
        return episode

    def _skip_reason(self, cue: Cue, intent: str | None, busy_until: float
                     ) -> tuple[str, str] | None:
        if cue.label not in self.all_words:
            return "unknown_cue", f"cue {cue.label!r} is not a vocabulary word"
        if cue.label not in self.keywords:
            return "other_vocabulary", f"{cue.label} is not in the {self.settings.vocab}-word task"
        if intent is not None and cue.label != intent:
            return "other_intent", f"cue {cue.label} while the intent is {intent}"
        if cue.received < busy_until:
            return "busy", "the cue came while the previous attempt ran"
        return None

    def _skipped(self, cue: Cue, reason: str, detail: str) -> AttemptRecord:
        self.page.message(f"{cue.label}: skipped ({detail})")
        log.warning("cue %s skipped: %s", cue.label, detail)
        return AttemptRecord(attempt=None, cue=cue.label, trial_id=cue.trial_id,
                             cue_timestamp=cue.timestamp,
                             received_s=cue.received, status=f"skipped_{reason}",
                             detail=detail, ended_s=self.clock())

    def _attempt(self, cue: Cue, number: int, strategy: Strategy, history: list[np.ndarray],
                 rejected: list[int], intent: str, started: float,
                 budget_s: float) -> AttemptRecord:
        s = self.settings
        self.page.update(phase="recording the trial", attempt=number, decoded=None,
                         probabilities={}, latency_ms={},
                         budget_left_s=budget_s - (self.clock() - started))
        start, stop = trial_span(self.features)
        times = {"marker": cue.received}
        try:
            times["window_complete"] = self.buffer.wait_past(cue.timestamp + stop, s.stall_s)
            window = self.buffer.window(cue.timestamp + start, cue.timestamp + stop, s.max_gap_s)
        except WindowError as err:
            record = self._skipped(cue, err.reason, str(err))
            return record
        times["window_cut"] = self.clock()
        trial = trial_features(window, self.decoder_channels, self.buffer.pre.sfreq, -start,
                               cue.label, self.features, self.all_words)
        if len(trial.y) == 0:
            return self._skipped(cue, "rejected", "the trial's window exceeds the artefact limit")
        proba = self.decoder.predict_proba(trial)[0]
        times["decoded"] = self.clock()
        history.append(proba)
        choice = strategy.choose(history, rejected)
        decoded = self.decoder.keywords[choice]
        motion = self.motion_of[decoded]
        self.page.update(phase=f"generating {motion}", decoded=decoded,
                         probabilities=dict(zip(self.decoder.keywords, map(float, proba),
                                                strict=True)))
        clip = self.robot.generate(motion, self.seed + 7919 * number)
        times["generated"] = self.clock()
        self.page.update(phase=f"the robot performs {motion}")
        execution = self.robot.execute(clip, motion, self.page.pose, self.seed + number,
                                       self.work_dir / f"attempt-{number:02d}.npz")
        times["first_frame"] = execution.first_frame_s
        intended = self.motion_of[intent]
        outcome = classify(motion, intended, execution.fell, execution.judged)
        answer = self._answer(number, outcome)
        if answer != "accept":
            rejected.append(choice)
        latency = {k: 1000.0 * (times[k] - times[prev]) for prev, k in zip(
            ("marker", *STAGES[:-1]), STAGES, strict=True)}
        latency["marker_to_first_frame"] = 1000.0 * (times["first_frame"] - times["marker"])
        latency["window_complete_to_first_frame"] = 1000.0 * (
            times["first_frame"] - times["window_complete"])
        self.page.update(latency_ms=latency, phase=f"{answer} ({outcome})")
        ended = self.clock()
        return AttemptRecord(
            attempt=number, cue=cue.label, trial_id=cue.trial_id, cue_timestamp=cue.timestamp,
            received_s=cue.received,
            status="attempted", decoded=decoded,
            probabilities=dict(zip(self.decoder.keywords, map(float, proba), strict=True)),
            executed=motion, fell=execution.fell, judged=execution.judged, answer=answer,
            outcome=outcome, latency_ms=latency, execution_s=execution.duration_s,
            ended_s=ended, attempt_s=ended - cue.received)

    def warm_up(self) -> None:
        """One decode and one generation before the first cue: the first call of each pays for
        torch's and NumPy's first-use costs, which would otherwise land in attempt 1."""
        start, stop = trial_span(self.features)
        n = int(round((stop - start) * self.buffer.pre.sfreq))
        word = self.keywords[0]
        trial = trial_features(np.zeros((len(self.decoder_channels), n)), self.decoder_channels,
                               self.buffer.pre.sfreq, -start, word, self.features,
                               self.all_words)
        self.decoder.predict_proba(trial)
        self.robot.generate(self.motion_of[word], self.seed).unlink()

    @property
    def decoder_channels(self) -> list[str]:
        return self.buffer.pre.ch_names

    def _answer(self, number: int, outcome: str) -> str:
        """accept / retry: the simulated subject's verdict, or the page's key press."""
        if self.settings.respond == "simulated":
            return "accept" if outcome == "success" else "retry"
        self.page.update(phase="accept or retry?", awaiting=number)
        deadline = self.clock() + self.settings.response_timeout_s
        while self.clock() < deadline:
            try:
                answer, attempt = self.page.responses.get(timeout=0.1)
            except queue.Empty:
                continue
            if attempt == number:
                self.page.update(awaiting=None)
                return answer
        self.page.message(f"attempt {number}: no answer in "
                          f"{self.settings.response_timeout_s:g} s, counted as retry")
        return "retry"


def _row(record: AttemptRecord) -> dict[str, Any]:
    return {"attempt": record.attempt, "cue": record.cue, "decoded": record.decoded,
            "executed": record.executed, "judged": record.judged, "answer": record.answer,
            "outcome": record.outcome, "attempt_s": round(record.attempt_s, 2)}
