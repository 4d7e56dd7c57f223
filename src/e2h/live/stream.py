"""The live loop's inlets: cleaned EEG in a ring buffer, cue markers in a queue.

:class:`EEGBuffer` pulls chunks from the EEG inlet in a thread, cleans each with the subject's
causal preprocessing as it arrives (:class:`e2h.eeg.online.OnlinePreprocessor`: no look-ahead),
and keeps the last ``buffer_s`` seconds with their LSL timestamps. A trial's window is cut by
timestamp once the stream has passed its end; a stall (no sample for ``stall_s``) or a hole in the
timestamps inside the window (dropped samples) makes the window unusable, and says so.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from dataclasses import dataclass

import numpy as np

from e2h.eeg.online import OnlinePreprocessor

log = logging.getLogger(__name__)


class WindowError(RuntimeError):
    """A trial window that cannot be decoded: ``reason`` is stall, gap or expired."""

    def __init__(self, reason: str, detail: str):
        self.reason = reason
        super().__init__(f"{reason}: {detail}")


@dataclass(frozen=True)
class Cue:
    """A cue marker: its label (the keyword), its LSL timestamp, when it was received (local
    clock, s), and the trial it replays when the marker says (``keyword|trial_id``)."""

    label: str
    timestamp: float
    received: float
    trial_id: str = ""

    @classmethod
    def parse(cls, marker: str, timestamp: float, received: float) -> Cue:
        label, _, trial_id = str(marker).partition("|")
        return cls(label.strip(), float(timestamp), float(received), trial_id.strip())


class EEGBuffer:
    """Cleaned EEG of the last ``buffer_s`` seconds (see the module docstring)."""

    def __init__(self, inlet, preprocessor: OnlinePreprocessor, buffer_s: float, clock):
        self.inlet = inlet
        self.pre = preprocessor
        self.clock = clock
        self.size = int(round(buffer_s * preprocessor.sfreq))
        self.data = np.zeros((len(preprocessor.ch_names), self.size), dtype=np.float32)
        self.stamps = np.full(self.size, -np.inf)
        self.count = 0                 # samples received so far
        self.last_arrival = clock()    # local clock of the last chunk
        self.lock = threading.Lock()
        self.stop_event = threading.Event()
        self.thread = threading.Thread(target=self._run, name="eeg-inlet", daemon=True)
        self.error: BaseException | None = None

    def start(self) -> EEGBuffer:
        self.thread.start()
        return self

    def stop(self) -> None:
        self.stop_event.set()
        self.thread.join(timeout=5)

    def _run(self) -> None:
        try:
            while not self.stop_event.is_set():
                chunk, stamps = self.inlet.pull_chunk(timeout=0.05, max_samples=1024)
                if len(stamps):
                    self._append(np.asarray(chunk).T, np.asarray(stamps))
        except BaseException as err:  # the loop reports it; the thread must not die silently
            self.error = err
            log.exception("EEG inlet failed")

    def _append(self, chunk: np.ndarray, stamps: np.ndarray) -> None:
        if self.count == 0:
            self.pre.warm_start(chunk[:, 0])
        clean = self.pre.process(chunk).astype(np.float32)
        n = len(stamps)
        index = (self.count + np.arange(n)) % self.size
        with self.lock:
            self.data[:, index] = clean[:, -self.size:] if n > self.size else clean
            self.stamps[index] = stamps[-self.size:] if n > self.size else stamps
            self.count += n
            self.last_arrival = self.clock()

    def latest(self) -> float:
        """LSL timestamp of the newest sample (-inf before any)."""
        with self.lock:
            return float(self.stamps[(self.count - 1) % self.size]) if self.count else -np.inf

    def wait_past(self, t_stop: float, stall_s: float) -> float:
        """Block until a sample stamped after ``t_stop`` arrived; returns the local clock then.

        Raises:
            WindowError("stall"): no sample arrived for ``stall_s`` meanwhile.
        """
        while True:
            if self.error is not None:
                raise WindowError("stall", f"the EEG inlet failed: {self.error}")
            if self.latest() >= t_stop:
                return self.clock()
            with self.lock:
                silent = self.clock() - self.last_arrival
            if silent > stall_s:
                raise WindowError("stall", f"no EEG sample for {silent:.1f} s")
            time.sleep(0.005)

    def window(self, t_start: float, t_stop: float, max_gap_s: float) -> np.ndarray:
        """Cleaned EEG (channels, samples) stamped in [t_start, t_stop).

        Raises:
            WindowError("expired" | "gap"): the window left the buffer, or its timestamps have a
                hole longer than ``max_gap_s`` (dropped samples).
        """
        with self.lock:
            order = np.argsort(self.stamps)
            stamps = self.stamps[order]
            inside = (stamps >= t_start) & (stamps < t_stop)
            data = self.data[:, order[inside]].astype(np.float64)
            kept = stamps[inside]
        expected = int(round((t_stop - t_start) * self.pre.sfreq))
        if len(kept) == 0 or kept[0] - t_start > max_gap_s:
            raise WindowError("expired", f"the window starts before the buffer "
                                         f"({len(kept)} of {expected} samples)")
        gaps = np.diff(np.r_[kept, t_stop])
        if gaps.max() > max_gap_s:
            at = float(kept[int(np.argmax(gaps))] - t_start)
            raise WindowError("gap", f"{gaps.max():.3f} s without samples at {at:.2f} s into "
                                     "the window (dropped samples)")
        return data[:, :expected] if data.shape[1] >= expected else np.pad(
            data, ((0, 0), (0, expected - data.shape[1])), mode="edge")


class CueReader:
    """Cue markers from the marker inlet, in a thread, into a queue of :class:`Cue`."""

    def __init__(self, inlet, clock):
        self.inlet = inlet
        self.clock = clock
        self.queue: queue.Queue[Cue] = queue.Queue()
        self.stop_event = threading.Event()
        self.thread = threading.Thread(target=self._run, name="marker-inlet", daemon=True)

    def start(self) -> CueReader:
        self.thread.start()
        return self

    def stop(self) -> None:
        self.stop_event.set()
        self.thread.join(timeout=5)

    def _run(self) -> None:
        while not self.stop_event.is_set():
            samples, stamps = self.inlet.pull_chunk(timeout=0.05)
            for sample, stamp in zip(samples, stamps, strict=True):
                self.queue.put(Cue.parse(sample[0], stamp, self.clock()))

    def next(self, timeout: float) -> Cue | None:
        try:
            return self.queue.get(timeout=timeout)
        except queue.Empty:
            return None
