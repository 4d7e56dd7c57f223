"""The paper's silent-speech trial protocol as an event schedule (pure, no I/O).

A session starts with a relaxed baseline (first run only); each trial is a fixation cross, a
visual cue of the keyword, a silent-speech window and a jittered inter-trial interval::

    | baseline | fix | cue | speech | iti | fix | cue | speech | iti | ...

Events rows (seconds from the run start): ``baseline`` and ``fixation`` rows, and one cue row per
trial whose ``trial_type`` is the keyword; the silent-speech window starts at the cue's offset and
lasts ``speech_s`` (also written as ``speech_onset`` / ``speech_duration`` columns).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from e2h.synth.settings import ProtocolSettings

END_PADDING_S = 2.0


def assign_trials_to_runs(
    keywords: Sequence[str], n_repetitions: int, n_runs: int, rng: np.random.Generator
) -> list[list[str]]:
    """Spread ``n_repetitions`` cues of every keyword over ``n_runs`` runs as evenly as possible
    (round-robin per keyword, starting run rotated per keyword), then shuffle within each run.

    Returns one keyword sequence per run; class counts per run differ by at most one.
    """
    runs: list[list[str]] = [[] for _ in range(n_runs)]
    for index, keyword in enumerate(keywords):
        for rep in range(n_repetitions):
            runs[(index + rep) % n_runs].append(keyword)
    for run in runs:
        rng.shuffle(run)
    return runs


def schedule_run(
    trial_keywords: Sequence[str],
    protocol: ProtocolSettings,
    rng: np.random.Generator,
    with_baseline: bool,
    first_trial_index: int = 0,
    sfreq: float | None = None,
) -> tuple[pd.DataFrame, float]:
    """Event table of one run and its duration in seconds.

    With ``sfreq`` every trial starts on the sample grid (jittered intervals are rounded), so
    onsets in events.tsv and the speech windows agree exactly with sample indices.

    Columns: onset, duration (s), trial_type, trial_index (-1 for non-cue rows),
    speech_onset, speech_duration (s; NaN for non-cue rows).
    """
    baseline_s, fixation_s = float(protocol.baseline_s), float(protocol.fixation_s)
    cue_s, speech_s = float(protocol.cue_s), float(protocol.speech_s)
    iti_s = (float(protocol.iti_s[0]), float(protocol.iti_s[1]))
    rows = []
    t = 0.0
    if with_baseline and baseline_s > 0:
        rows.append(("baseline", t, baseline_s, -1, np.nan, np.nan))
        t += baseline_s
    t += 1.0  # settle before the first fixation
    for offset, keyword in enumerate(trial_keywords):
        rows.append(("fixation", t, fixation_s, -1, np.nan, np.nan))
        cue_onset = t + fixation_s
        speech_onset = cue_onset + cue_s
        rows.append((keyword, cue_onset, cue_s, first_trial_index + offset,
                     speech_onset, speech_s))
        t = speech_onset + speech_s + rng.uniform(*iti_s)
        if sfreq:
            t = round(t * sfreq) / sfreq
    events = pd.DataFrame(rows, columns=["trial_type", "onset", "duration", "trial_index",
                                         "speech_onset", "speech_duration"])
    events = events[["onset", "duration", "trial_type", "trial_index", "speech_onset",
                     "speech_duration"]]
    return events, t + END_PADDING_S
