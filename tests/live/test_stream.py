"""The live loop's pieces without LSL: the EEG ring buffer (windows, gaps, stalls), cue markers,
the replay's splicing of one intent's trials."""

from __future__ import annotations

import threading
import time

import numpy as np
import pandas as pd
import pytest

from e2h.eeg.online import OnlinePreprocessor, causal_filter
from e2h.live.replay import LEAD_S, Recording, intent_recording
from e2h.live.stream import Cue, EEGBuffer, WindowError

SFREQ = 100.0


def identity_preprocessor(n: int = 2) -> OnlinePreprocessor:
    return OnlinePreprocessor(ch_names=[f"c{i}" for i in range(n)], sfreq=SFREQ,
                              pick=np.arange(n), spatial=np.eye(n), offset=np.zeros(n),
                              sos=causal_filter(SFREQ, (0.5, 40.0), ()), band=(0.5, 40.0),
                              notches=())


class FakeInlet:
    """Hands out prepared (chunk (samples, channels), stamps) pairs, then nothing."""

    def __init__(self, chunks):
        self.chunks = list(chunks)
        self.lock = threading.Lock()

    def pull_chunk(self, timeout: float = 0.0, max_samples: int = 1024):
        with self.lock:
            if self.chunks:
                return self.chunks.pop(0)
        time.sleep(timeout)
        return np.zeros((0, 2)), np.zeros(0)


def _chunks(seconds: float, skip: tuple[float, float] | None = None, step: int = 10):
    n = int(seconds * SFREQ)
    data = np.random.default_rng(0).normal(size=(n, 2))
    stamps = 100.0 + np.arange(n) / SFREQ
    out = []
    for first in range(0, n, step):
        s = stamps[first:first + step]
        if skip and skip[0] <= s[0] < skip[1]:
            continue
        out.append((data[first:first + step], s))
    return out


def _buffer(chunks) -> EEGBuffer:
    buffer = EEGBuffer(FakeInlet(chunks), identity_preprocessor(), 10.0, time.monotonic)
    buffer.start()
    deadline = time.monotonic() + 5
    while buffer.inlet.chunks and time.monotonic() < deadline:
        time.sleep(0.01)
    return buffer


def test_a_window_is_cut_by_timestamp_and_filtered_causally():
    buffer = _buffer(_chunks(8.0))
    try:
        assert buffer.latest() == pytest.approx(100.0 + 7.99)
        assert buffer.wait_past(105.0, stall_s=1.0) > 0
        window = buffer.window(103.0, 105.0, max_gap_s=0.05)
        assert window.shape == (2, 200) and np.isfinite(window).all()
    finally:
        buffer.stop()


def test_dropped_samples_and_an_expired_window_are_refused():
    buffer = _buffer(_chunks(8.0, skip=(104.0, 104.3)))
    try:
        with pytest.raises(WindowError, match="gap") as err:
            buffer.window(103.0, 105.0, max_gap_s=0.05)
        assert err.value.reason == "gap"
        with pytest.raises(WindowError) as err:
            buffer.window(80.0, 82.0, max_gap_s=0.05)
        assert err.value.reason == "expired"
    finally:
        buffer.stop()


def test_a_stalled_stream_is_reported_not_waited_for():
    buffer = _buffer(_chunks(2.0))
    try:
        started = time.monotonic()
        with pytest.raises(WindowError) as err:
            buffer.wait_past(110.0, stall_s=0.3)
        assert err.value.reason == "stall" and time.monotonic() - started < 2.0
    finally:
        buffer.stop()


def test_cue_markers_carry_the_replayed_trial():
    cue = Cue.parse("running|ses-01_task-x_run-01_trial-0003", 12.5, 13.0)
    assert (cue.label, cue.trial_id, cue.timestamp) == ("running",
                                                         "ses-01_task-x_run-01_trial-0003", 12.5)
    assert Cue.parse("walking", 1.0, 2.0).trial_id == ""


def test_an_intent_recording_splices_that_keywords_trials_apart():
    n = int(100 * SFREQ)
    data = np.tile(np.arange(n, dtype=float), (2, 1))
    cues = pd.DataFrame({"onset": [10.0, 20.0, 30.0, 40.0, 96.0],
                         "keyword": ["run", "walk", "run", "run", "run"],
                         "trial_id": ["t0", "t1", "t2", "t3", "t4"]})
    recording = Recording(data=data, sfreq=SFREQ, ch_names=["a", "b"], cues=cues)
    spliced = intent_recording(recording, "run", interval_s=8.0)
    assert list(spliced.cues["trial_id"]) == ["t0", "t2", "t3"]  # t4 runs past the end
    assert np.allclose(np.diff(spliced.cues["onset"]), 8.0)
    first = int(spliced.cues["onset"][1] * SFREQ)
    assert spliced.data[0, first] == 30.0 * SFREQ  # the sample at the cue is the cue's
    assert spliced.cues["onset"][0] == pytest.approx(LEAD_S)
    with pytest.raises(ValueError, match="no complete trial"):
        intent_recording(recording, "jump", interval_s=8.0)
