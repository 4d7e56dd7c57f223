"""The subject's adaptation (``closedloop.adaptation``): after each failed attempt of an episode
the subject's SNR rises by a step (dB), up to a cap: the paper's subjects "adjust their mental
focus" after seeing the robot fail. Only synthetic subjects can adapt (their fresh trials are
drawn at every level, :mod:`e2h.closedloop.fresh`); recorded trials stay as they are."""

from __future__ import annotations

import math

from e2h.closedloop.settings import AdaptationSettings


def adaptation_levels(adaptation: AdaptationSettings) -> list[float]:
    """Every SNR increase (dB) an episode can reach: 0, and k·step up to the cap for each step."""
    levels = {0.0}
    for step in adaptation.steps_db:
        if step > 0:
            n = math.ceil(float(adaptation.cap_db) / float(step) - 1e-9)
            levels |= {round(min(k * float(step), float(adaptation.cap_db)), 6)
                       for k in range(1, n + 1)}
    return sorted(levels)


def level_after(failures: int, step_db: float, cap_db: float) -> float:
    """The SNR increase (dB) of an attempt after ``failures`` failed ones."""
    return round(min(failures * float(step_db), float(cap_db)), 6) if step_db > 0 else 0.0
