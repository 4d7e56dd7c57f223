"""Playing a recording as LSL streams, for demos and tests without hardware (``e2h live replay``).

Two outlets on this machine: the EEG (``live.stream``, float32, the recording's channels and
rate, pushed in chunks at the recording's own pace, timestamped on the LSL clock) and its cues
(``<stream>-annotations``, irregular, one string per cue: the keyword). A recorded session's cues
come at the recording's pace, not when the live loop is ready for the next attempt, so
:func:`intent_recording` splices the trials of one intended keyword out of a recording with
``interval_s`` between cues: an unattended episode then meets one cue per attempt cycle
(pseudo-online replay, as BCI studies evaluate a recorded session).

:class:`Faults` injects what a live link does to a stream, for the robustness tests: a stall
(nothing sent for a while, then the backlog at once), dropped samples (a gap in timestamps) and
an unknown cue.

liblsl's outlets serve their data over TCP on every interface (its ``tcp_server`` binds the
wildcard address; only the discovery responders honour ``multicast.ListenAddress``): the player
runs in its own process, and :data:`LSL_API_CONFIG` keeps discovery on this machine.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mne
import numpy as np
import pandas as pd

log = logging.getLogger(__name__)

# liblsl settings for a loop on one machine: IPv4 only, discovery restricted to this machine.
LSL_API_CONFIG = """[ports]
IPv6 = disable
[multicast]
ResolveScope = machine
ListenAddress = 127.0.0.1
AddressesOverride = {127.0.0.1}
[lab]
KnownPeers = {127.0.0.1}
"""
CHUNK_S = 0.04     # seconds per pushed chunk (25 chunks/s, a typical amplifier block)
LEAD_S = 3.0       # EEG kept before each spliced cue (filters settle, baseline inside)
TAIL_S = 4.0       # EEG kept after each spliced cue


@dataclass(frozen=True)
class Faults:
    """Link faults to inject, each at a stream time (s from the start) or None."""

    stall_at_s: float | None = None
    stall_s: float = 2.0
    drop_at_s: float | None = None
    drop_s: float = 0.2
    unknown_cue_at_s: float | None = None
    unknown_cue: str = "not_a_keyword"


@dataclass
class Recording:
    """EEG (channels, samples) in volts at ``sfreq`` and its cues (onset s, keyword)."""

    data: np.ndarray
    sfreq: float
    ch_names: list[str]
    cues: pd.DataFrame  # onset, keyword[, trial_id]
    source: str = ""
    extras: dict = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        return self.data.shape[1] / self.sfreq


def from_raw(raw: mne.io.BaseRaw, cues: pd.DataFrame, source: str = "") -> Recording:
    """A recording from an MNE raw (EEG channels) and its keyword cues (``onset``, ``keyword``)."""
    eeg = raw.copy().load_data(verbose=False).pick("eeg")
    columns = [c for c in ("onset", "keyword", "trial_id") if c in cues]
    return Recording(data=eeg.get_data(), sfreq=float(eeg.info["sfreq"]),
                     ch_names=list(eeg.ch_names), cues=cues[columns].reset_index(drop=True),
                     source=source)


def intent_recording(recording: Recording, intent: str, interval_s: float,
                     max_trials: int | None = None) -> Recording:
    """The trials of ``intent`` spliced one after another, ``interval_s`` apart (each keeps
    :data:`LEAD_S` before and :data:`TAIL_S` after its cue; the gap between is filled with the
    recording's EEG that follows the trial, so the signal stays EEG). The original onset of
    each kept cue is in ``extras["original_onset"]``."""
    if interval_s < LEAD_S + TAIL_S:
        raise ValueError(f"interval_s {interval_s} is shorter than a trial's "
                         f"{LEAD_S + TAIL_S} s")
    sf = recording.sfreq
    n_span = int(round(interval_s * sf))
    lead = int(round(LEAD_S * sf))
    mine = recording.cues[recording.cues["keyword"] == intent]
    ids = mine["trial_id"] if "trial_id" in mine else [""] * len(mine)
    parts, onsets, originals, kept_ids = [], [], [], []
    for onset, trial_id in zip(mine["onset"], ids, strict=True):
        start = int(round(onset * sf)) - lead
        if start < 0 or start + n_span > recording.data.shape[1]:
            continue
        onsets.append((len(parts) * n_span + lead) / sf)
        originals.append(float(onset))
        kept_ids.append(trial_id)
        parts.append(recording.data[:, start:start + n_span])
        if max_trials and len(parts) >= max_trials:
            break
    if not parts:
        raise ValueError(f"the recording has no complete trial of {intent!r}")
    cues = pd.DataFrame({"onset": onsets, "keyword": [intent] * len(onsets),
                         "trial_id": kept_ids})
    return Recording(data=np.concatenate(parts, axis=1), sfreq=sf,
                     ch_names=list(recording.ch_names), cues=cues, source=recording.source,
                     extras={"original_onset": originals, "intent": intent})


def play(recording: Recording, name: str, faults: Faults = Faults(),
         start_delay_s: float = 1.0) -> None:
    """Stream ``recording`` in real time until it ends (blocking)."""
    # heavy: mne_lsl loads liblsl; only the player and the live loop need it
    from mne_lsl.lsl import StreamInfo, StreamOutlet, local_clock

    sf, data = recording.sfreq, recording.data.astype(np.float32)
    info = StreamInfo(name, "EEG", data.shape[0], sf, "float32", f"e2h-replay-{name}")
    info.set_channel_names(recording.ch_names)
    info.set_channel_types("eeg")
    info.set_channel_units("volts")
    eeg = StreamOutlet(info, chunk_size=int(round(CHUNK_S * sf)))
    markers = StreamOutlet(StreamInfo(f"{name}-annotations", "Markers", 1, 0.0, "string",
                                      f"e2h-replay-{name}-annotations"))
    ids = recording.cues["trial_id"] if "trial_id" in recording.cues else [""] * len(
        recording.cues)
    cues = sorted((float(onset), f"{keyword}|{trial_id}" if trial_id else str(keyword))
                  for onset, keyword, trial_id in zip(recording.cues["onset"],
                                                      recording.cues["keyword"], ids,
                                                      strict=True))
    if faults.unknown_cue_at_s is not None:
        cues = sorted([*cues, (faults.unknown_cue_at_s, faults.unknown_cue)])
    time.sleep(start_delay_s)  # let inlets connect before the first sample
    t0 = local_clock()
    step = int(round(CHUNK_S * sf))
    sent_cue = 0
    stalled = False
    for first in range(0, data.shape[1], step):
        t_chunk = first / sf
        if faults.stall_at_s is not None and not stalled and t_chunk >= faults.stall_at_s:
            stalled = True
            time.sleep(faults.stall_s)  # nothing sent; the backlog goes out afterwards
        _wait_until(t0 + t_chunk + CHUNK_S, local_clock)
        dropped = (faults.drop_at_s is not None
                   and faults.drop_at_s <= t_chunk < faults.drop_at_s + faults.drop_s)
        if not dropped:
            chunk = data[:, first:first + step]
            stamps = t0 + (first + np.arange(chunk.shape[1])) / sf
            eeg.push_chunk(np.ascontiguousarray(chunk.T), timestamp=stamps)
        while sent_cue < len(cues) and cues[sent_cue][0] < t_chunk + CHUNK_S:
            onset, label = cues[sent_cue]
            markers.push_sample([str(label)], timestamp=t0 + float(onset))
            sent_cue += 1
    log.info("replayed %.1f s of %s (%d cues)", data.shape[1] / sf, recording.source, len(cues))


def _wait_until(deadline: float, clock) -> None:
    remaining = deadline - clock()
    if remaining > 0:
        time.sleep(remaining)


def write_lsl_config(folder: Path) -> Path:
    """:data:`LSL_API_CONFIG` as a file (point ``LSLAPICFG`` at it before liblsl loads)."""
    path = Path(folder) / "lsl_api.cfg"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(LSL_API_CONFIG)
    return path


def cue_table(cues: Sequence[tuple[float, str]]) -> pd.DataFrame:
    return pd.DataFrame(cues, columns=["onset", "keyword"])
