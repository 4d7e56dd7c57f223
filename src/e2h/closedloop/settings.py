"""The ``closedloop`` config section as typed settings (the schema holds the descriptions and the
same defaults; ``tests/test_settings.py`` keeps the two equal)."""

from __future__ import annotations

from dataclasses import dataclass, field

from e2h.settings import section


@dataclass(frozen=True, kw_only=True)
class ProtocolSettings:
    """``closedloop.protocol``: the attempt's fixed timing, s; None → the synthetic protocol's."""

    fixation_s: float | None = None
    cue_s: float | None = None
    thinking_s: float | None = None


@dataclass(frozen=True, kw_only=True)
class FeedbackAwareSettings:
    """``closedloop.feedback_aware``: likelihood factor per rejection, in (0, 1]; attempts whose
    evidence accumulates (None: all of the episode's)."""

    reject_weight: float = 0.1
    memory: int | None = None


@dataclass(frozen=True, kw_only=True)
class ClosedLoopReportSettings:
    """``closedloop.report``: attempts of the example episode rendered, frames per attempt."""

    attempts: int = 3
    frames: int = 5


@section("closedloop")
@dataclass(frozen=True, kw_only=True)
class ClosedLoopSettings:
    """``closedloop``: decoders, strategies and controllers that run, the time budget (s),
    episodes per intent, measured executions per generated clip, and the parts above."""

    decoders: tuple[str, ...] = ("conformer", "chance")
    strategies: tuple[str, ...] = ("naive", "feedback_aware")
    controllers: tuple[str, ...] = ("policy", "kinematic")
    budget_s: float = 180.0
    episodes_per_intent: int = 10
    rollouts_per_clip: int = 2
    protocol: ProtocolSettings = field(default_factory=ProtocolSettings)
    feedback_aware: FeedbackAwareSettings = field(default_factory=FeedbackAwareSettings)
    report: ClosedLoopReportSettings = field(default_factory=ClosedLoopReportSettings)
