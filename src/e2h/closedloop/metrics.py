"""Closed-loop success metrics, in the paper's form (success within the time budget)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from e2h.closedloop.episode import OUTCOMES, EpisodeResult


def budget_grid(budget_s: float, n: int = 61) -> np.ndarray:
    return np.linspace(0.0, float(budget_s), n)


def success_curve(episodes: Sequence[EpisodeResult], budgets: np.ndarray) -> np.ndarray:
    """Share of episodes that succeeded within each budget (len(budgets),)."""
    times = np.array([e.time_to_success_s if e.success else np.inf for e in episodes])
    if not len(times):
        return np.zeros(len(budgets))
    return np.array([(times <= b).mean() for b in budgets])


def summarize(episodes: Sequence[EpisodeResult]) -> dict[str, float]:
    """Success within the budget, attempts, time to success, per-attempt accuracy, causes.

    ``attempt_top1`` is the share of attempts whose acted-on keyword was the intent (for
    ``naive`` this is the decoder's held-out top-1; for ``feedback_aware`` it includes the
    accumulated evidence); ``first_attempt_top1`` is the share of first attempts (the decoder
    alone, whatever the strategy). ``fail_<cause>`` counts failed attempts per cause, as shares
    of all attempts; ``exec_success_given_decoded`` is how often the robot's execution of a
    correctly decoded keyword was accepted. ``repeated_trial_share`` is the share of attempts
    whose EEG trial an earlier attempt of the same episode had already used (the pool ran out:
    those attempts are not independent of the earlier ones).
    """
    attempts = [a for e in episodes for a in e.attempts]
    n_attempts = len(attempts)
    successes = [e for e in episodes if e.success]
    out: dict[str, float] = {
        "episodes": float(len(episodes)),
        "success_rate": float(np.mean([e.success for e in episodes])) if episodes else np.nan,
        "mean_attempts": float(np.mean([len(e.attempts) for e in episodes])) if episodes
        else np.nan,
        "mean_attempts_to_success": float(np.mean([len(e.attempts) for e in successes]))
        if successes else np.nan,
        "mean_time_to_success_s": float(np.mean([e.time_to_success_s for e in successes]))
        if successes else np.nan,
        "attempts": float(n_attempts),
        "attempt_top1": float(np.mean([a.decoded_correct for a in attempts])) if attempts
        else np.nan,
        "first_attempt_top1": float(np.mean([e.attempts[0].decoded_correct for e in episodes
                                             if e.attempts])) if attempts else np.nan,
        "mean_attempt_s": float(np.mean([a.seconds for a in attempts])) if attempts else np.nan,
    }
    for part in ("protocol_s", "decode_s", "generation_s", "execution_s", "decide_s",
                 "return_s", "rest_s"):
        out[f"mean_{part}"] = (float(np.mean([getattr(a, part) for a in attempts]))
                               if attempts else np.nan)
    for cause in OUTCOMES[1:]:
        out[f"fail_{cause}"] = (float(np.mean([a.outcome == cause for a in attempts]))
                                if attempts else np.nan)
    repeated = sum(len(e.attempts) - len({a.trial_id for a in e.attempts}) for e in episodes)
    out["repeated_trial_share"] = repeated / n_attempts if n_attempts else np.nan
    decoded = [a for a in attempts if a.decoded_correct]
    out["exec_success_given_decoded"] = (float(np.mean([a.outcome == "success"
                                                        for a in decoded]))
                                         if decoded else np.nan)
    out["success_by_wrong_decode"] = float(sum(a.outcome == "success" and not a.decoded_correct
                                               for a in attempts))
    # Accepted although the keyword acted on was not the intent: the judge saw the intended
    # motion in another keyword's clip (or two words share a motion).
    out["wrong_decode_share_of_successes"] = (
        out["success_by_wrong_decode"] / len(successes) if successes else np.nan)
    return out
