"""Which trials go in which run of a synthetic subject, and each run's event schedule: the same
draws wherever they are needed (writing the dataset, regenerating the ground truth)."""

from __future__ import annotations

import pandas as pd

from e2h.synth.eeg import SynthEEGSpec, rng_for
from e2h.synth.protocol import assign_trials_to_runs, schedule_run

ORDER_STREAM, SCHEDULE_STREAM, BADCHAN_STREAM = 2, 90, 91


def subject_index(subject: str) -> int:
    """The subject's index in the random streams (its label as a number: ``"01"`` → 1)."""
    return int(subject)


def run_plan(spec: SynthEEGSpec, index: int) -> list[tuple[int, int, list[str]]]:
    """(session, run, keyword sequence) for every run of a subject, 1-based."""
    n_runs = spec.n_sessions * spec.runs_per_session
    order = assign_trials_to_runs(spec.keywords, spec.n_repetitions, n_runs,
                                  rng_for(spec.seed, index, ORDER_STREAM))
    return [(1 + i // spec.runs_per_session, 1 + i % spec.runs_per_session, order[i])
            for i in range(n_runs)]


def schedule(spec: SynthEEGSpec, index: int, session: int, run: int, keywords: list[str],
             first_trial: int) -> tuple[pd.DataFrame, float]:
    """The events and duration (s) of one run (see :func:`e2h.synth.protocol.schedule_run`)."""
    return schedule_run(keywords, spec.protocol,
                        rng_for(spec.seed, index, session, run, SCHEDULE_STREAM),
                        with_baseline=(run == 1), first_trial_index=first_trial,
                        sfreq=spec.sfreq)


def first_trial_of(spec: SynthEEGSpec, subject: str, session: int,
                   run: int) -> tuple[int, list[str]]:
    """(index of the run's first trial within the subject, the run's keyword sequence).

    Raises:
        ValueError: the subject has no such session and run.
    """
    first_trial = 0
    for s, r, keywords in run_plan(spec, subject_index(subject)):
        if (s, r) == (session, run):
            return first_trial, keywords
        first_trial += len(keywords)
    raise ValueError(f"sub-{subject} has no session {session} run {run}")
