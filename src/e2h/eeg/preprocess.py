"""Per-recording preprocessing: read BIDS, bad channels, interpolation, line noise, reference.

One recording (run) in, one FIF out (``*_proc-prep_raw.fif``, float32) plus its keyword events
(``*_proc-prep_events.tsv``) and a JSON of what was done. The band-pass filters come later
(``e2h.eeg.ica``): the ICA is fitted on a 1–100 Hz copy and applied to the 0.5–50 Hz data, and
since filtering and spatial unmixing are both linear they commute with the steps here. Order:

1. read with mne-bids, keep EEG channels, normalise names, set the montage (``e2h.eeg.io``);
2. NaN samples → annotated ``BAD_nan`` and set to 0 (logged); channels without montage positions
   are dropped (logged) since they can be neither interpolated nor seen by ICLabel;
3. bad channels by robust statistics (``e2h.eeg.bad_channels``), interpolated (spherical
   splines);
4. line noise: CleanLine-style multitaper regression at the mains frequency from the sidecar
   (``PowerLineFrequency``, or ``eeg.line_freq``) and its harmonics (``e2h.eeg.line_noise``);
5. average reference.
"""

from __future__ import annotations

import logging
import shutil
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mne
import numpy as np
import pandas as pd
from scipy.signal import welch

from e2h.eeg.bad_channels import find_bad_channels
from e2h.eeg.io import Recording, find_recording, read_recording, recording_label
from e2h.eeg.line_noise import line_frequencies, remove_line_noise
from e2h.eeg.settings import EEGSettings, PreprocessSettings
from e2h.errors import E2HInputError
from e2h.io_utils import atomic_path, write_json

if TYPE_CHECKING:
    from mne_bids import BIDSPath

log = logging.getLogger(__name__)

EVENT_COLUMNS = ["onset", "duration", "keyword", "trial_type", "session", "run", "task",
                 "trial_id"]


@dataclass
class PreprocessedRun:
    raw: Any  # mne.io.RawArray, average-referenced, volts
    events: pd.DataFrame  # EVENT_COLUMNS, onset in s from the first sample
    summary: dict[str, Any] = field(default_factory=dict)


def keyword_event_table(rec: Recording, label: str) -> pd.DataFrame:
    """The recording's keyword cues with session/run/task and a subject-unique trial_id."""
    events = rec.events.reset_index(drop=True)
    sfreq = rec.raw.info["sfreq"]
    duration = rec.raw.n_times / sfreq
    late = events["onset"] > duration
    if late.any():
        raise E2HInputError(rec.path, "events.tsv onset",
                            f"{int(late.sum())} cues after the end of the data ({duration:.1f} s)"
                            ": truncated data file?")
    return pd.DataFrame({
        "onset": events["onset"].astype(float),
        "duration": events["duration"].astype(float),
        "keyword": events["keyword"],
        "trial_type": events["trial_type"].astype(str),
        "session": rec.session or "n/a",
        "run": rec.run or "n/a",
        "task": rec.task or "n/a",
        "trial_id": [f"{label}_trial-{i:04d}" for i in range(len(events))],
    })


def median_psd_db(data: np.ndarray, sfreq: float, fmax: float = 120.0) -> dict[str, list]:
    """Channel-median Welch PSD (2 s segments) up to ``fmax``: freqs (Hz) and dB re 1 µV²/Hz."""
    freqs, psd = welch(data, fs=sfreq, nperseg=min(int(2 * sfreq), data.shape[1]), axis=-1)
    keep = freqs <= fmax
    median = np.median(psd[:, keep], axis=0) * 1e12
    return {"freqs": freqs[keep].round(3).tolist(),
            "db": np.round(10 * np.log10(median + 1e-30), 3).tolist()}


def _handle_nans(raw) -> float:
    """Annotate NaN stretches as BAD_nan and zero them; returns the seconds affected."""
    data = raw._data
    bad = np.isnan(data).any(axis=0)
    if not bad.any():
        return 0.0
    data[:, bad] = 0.0
    edges = np.flatnonzero(np.diff(np.r_[0, bad.astype(int), 0]))
    sfreq = raw.info["sfreq"]
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        raw.annotations.append(start / sfreq, (stop - start) / sfreq, "BAD_nan")
    return float(bad.sum() / sfreq)


def _drop_unplaced(raw) -> list[str]:
    positions = np.array([ch["loc"][:3] for ch in raw.info["chs"]])
    unplaced = [raw.ch_names[i] for i in np.flatnonzero(
        ~np.isfinite(positions).all(axis=1) | (np.abs(positions).sum(axis=1) == 0))]
    if unplaced:
        raw.drop_channels(unplaced)
    return unplaced


def preprocess_recording(bids_path: BIDSPath, eeg: EEGSettings, preprocess: PreprocessSettings,
                         vocabulary: Sequence[str]) -> PreprocessedRun:
    """Steps 1–5 of the module docstring for one BIDS recording (``vocabulary``: the words)."""
    cfg = preprocess
    timings: dict[str, float] = {}
    started = time.perf_counter()
    rec = read_recording(bids_path, eeg, vocabulary)
    label = recording_label(bids_path)
    events = keyword_event_table(rec, label)
    raw = rec.raw.load_data(verbose=False).pick("eeg")
    if cfg.resample_sfreq and raw.info["sfreq"] != float(cfg.resample_sfreq):
        raw.resample(float(cfg.resample_sfreq), verbose=False)
    timings["read_s"] = time.perf_counter() - started

    if rec.line_freq is None:
        raise E2HInputError(rec.path.with_name(rec.path.name.rsplit("_", 1)[0] + "_eeg.json"),
                            "PowerLineFrequency", "missing; set eeg.line_freq in the config")
    nan_s = _handle_nans(raw)
    if nan_s:
        log.warning("%s: %.2f s of NaN samples annotated BAD_nan and zeroed", rec.path.name, nan_s)
    unplaced = _drop_unplaced(raw)
    if unplaced:
        log.warning("%s: dropped channels without montage positions: %s", rec.path.name,
                    unplaced)

    psd_raw = median_psd_db(raw.get_data(), raw.info["sfreq"])
    t0 = time.perf_counter()
    positions = np.array([ch["loc"][:3] for ch in raw.info["chs"]])
    report = find_bad_channels(raw.get_data(), raw.info["sfreq"], raw.ch_names, positions,
                               cfg.bad_channels)
    raw.info["bads"] = sorted(report.bads)
    if raw.info["bads"]:
        raw.interpolate_bads(reset_bads=True, verbose=False)
    timings["bad_channels_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    freqs = line_frequencies(rec.line_freq, raw.info["sfreq"], cfg.line_noise.n_harmonics)
    raw._data[:] = remove_line_noise(raw._data, raw.info["sfreq"], freqs,
                                     window_s=cfg.line_noise.window_s,
                                     half_bandwidth=cfg.line_noise.half_bandwidth)
    timings["line_noise_s"] = time.perf_counter() - t0

    raw.set_eeg_reference("average", projection=False, verbose=False)
    timings["total_s"] = time.perf_counter() - started
    summary = {
        "recording": label, "file": str(rec.path), "sfreq": raw.info["sfreq"],
        "n_channels": len(raw.ch_names), "duration_s": raw.n_times / raw.info["sfreq"],
        "line_freq": rec.line_freq, "line_freqs_removed": freqs,
        "bad_channels": report.bads, "dropped_unplaced": unplaced, "nan_s": nan_s,
        "n_trials": len(events), "timings": {k: round(v, 3) for k, v in timings.items()},
        "psd_raw": psd_raw,
    }
    log.info("%s: bad %s, line %s Hz, %.1f s", label, report.bads or "none", freqs,
             timings["total_s"])
    return PreprocessedRun(raw=raw, events=events, summary=summary)


def save_raw_fif(raw: mne.io.BaseRaw, fif: Path) -> list[Path]:
    """Save ``raw`` as float32 FIF atomically, split parts included (MNE splits at 2 GB:
    ``x_raw.fif``, ``x_raw-1.fif``, ...). Returns the files written."""
    fif = Path(fif)
    fif.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".save-", dir=fif.parent))
    try:
        raw.save(staging / fif.name, fmt="single", overwrite=True, verbose=False)
        written = []
        for part in sorted(staging.iterdir()):
            part.replace(fif.parent / part.name)
            written.append(fif.parent / part.name)
        return written
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def save_preprocessed(run: PreprocessedRun, fif: Path, events_tsv: Path) -> None:
    """Write the run atomically (FIF as float32, events as TSV)."""
    with atomic_path(events_tsv) as tmp:
        run.events.to_csv(tmp, sep="\t", index=False)
    save_raw_fif(run.raw, fif)


def preprocess_run(bids_root: Path, subject: str, recording: str, eeg: EEGSettings,
                   preprocess: PreprocessSettings, vocabulary: Sequence[str], out_fif: Path,
                   out_events: Path, out_summary: Path) -> dict[str, Any]:
    """Preprocess the subject's recording labelled ``recording`` (``ses-01_task-x_run-01``) and
    write its FIF, events TSV and summary JSON; returns the summary."""
    bids_path = find_recording(bids_root, subject, recording, eeg.task)
    run = preprocess_recording(bids_path, eeg, preprocess, vocabulary)
    save_preprocessed(run, out_fif, out_events)
    write_json(out_summary, run.summary)
    return run.summary
