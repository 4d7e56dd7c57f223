"""A stand-in for the preprocessing stage's output, for tests and measurements only.

Reads every BIDS recording of a subject, band-passes 0.5–50 Hz (no line-noise removal, no
re-reference, no ICA: NOT the cleaned data), concatenates the runs and builds the events table of
the ``clean_events.tsv`` contract (onset in s from the concatenated raw's first sample).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import mne
import pandas as pd

from e2h.eeg.io import find_recordings, read_recording
from e2h.eeg.settings import EEGSettings

EEGBCI_EEG = EEGSettings(keyword_map={"left_fist": "left_fist", "right_fist": "right_fist"},
                         montage=None)
EEGBCI_WORDS = ["left_fist", "right_fist", "rest"]


def standin_clean(bids_root: Path | str, subject: str, eeg_config: EEGSettings,
                  words: Sequence[str]):
    """(raw, events) like results/eeg/sub-{s}/sub-{s}_clean_{raw.fif,events.tsv}."""
    raws, tables, offset = [], [], 0.0
    for bids_path in find_recordings(bids_root, subject):
        rec = read_recording(bids_path, eeg_config, words)
        raw = rec.raw.load_data().filter(0.5, 50.0, verbose="ERROR")
        session = rec.session or "01"
        cues = rec.events.reset_index(drop=True)
        tables.append(pd.DataFrame({
            "onset": cues["onset"].to_numpy(float) + offset,
            "duration": cues["duration"].to_numpy(float),
            "keyword": cues["keyword"].astype(str),
            "session": session,
            "run": rec.run or "01",
            "trial_id": [f"ses-{session}_task-{rec.task}_run-{rec.run}_trial-{i:04d}"
                         for i in range(len(cues))],
            "task": rec.task,
        }))
        offset += raw.n_times / raw.info["sfreq"]
        raws.append(raw)
    raw = mne.concatenate_raws(raws, verbose="ERROR") if len(raws) > 1 else raws[0]
    return raw, pd.concat(tables, ignore_index=True)
