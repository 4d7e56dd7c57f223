"""Cue-locked epochs and complex-Morlet wavelet band features: the decoders' input.

Per trial the window ``[tmin, tmax]`` s relative to the cue (the synthetic protocol's silent
speech runs 0.5–2.0 s after the cue) is cut from the cleaned raw with ``pad_s`` of margin on each
side, decimated when the band allows it, and transformed into complex-Morlet power at ``n_bands``
log-spaced centre frequencies in ``[fmin, fmax]`` (``n_cycles`` per wavelet). The feature is the
log band power (log10 µV², of the power averaged inside the window, or inside each of
``n_time_bins`` equal bins), so each trial gives ``e ∈ R^{N×D}`` (channels × bands) or
``R^{N×D×n_time_bins}``. The margin is dropped after the transform, so the window never sees the
wavelets' edge effects.

Wavelet implementation (:mod:`e2h.decode.wavelets`), chosen by measurement
(``measure_wavelet_methods``; sub-01 of the default
synthetic dataset, 480 trials × 64 channels, 125 Hz after decimation, 16 bands 4–45 Hz, 2.5 s
padded epochs, one thread, 2026-12-13, on a shared, loaded machine):

* ``fft``  — our FFT filter bank (one rFFT per trial, one Gaussian analytic filter per band,
  one inverse FFT per band): **4.0 s** (0.66 s in an earlier, less loaded run);
* ``pywt`` — ``pywt.cwt(..., "cmor", method="fft")``: **18.5 s** (4.6 s in that run).

The two give the same features up to a constant per band (PyWavelets scales the wavelet by
1/sqrt(scale)): after removing the per-band offset the correlation is 0.99995, the median
difference 0.2 % of the features' spread (99th percentile 5 %). ``fft`` is the default;
``pywt`` stays selectable (``features.wavelet``) as the reference implementation.

Normalisation is *not* done here: :class:`ChannelBandStandardizer` is fitted on training trials
inside each cross-validation fold.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mne
import numpy as np
import pandas as pd
from scipy.signal import resample_poly

from e2h.decode.feature_set import FeatureSet
from e2h.decode.settings import FeatureSettings
from e2h.decode.wavelets import band_frequencies, wavelet_covariances, wavelet_features
from e2h.errors import E2HInputError
from e2h.io_utils import atomic_path

log = logging.getLogger(__name__)

EVENT_COLUMNS = ("onset", "keyword", "session", "trial_id")
V_TO_UV = 1e6


def auto_decimation(sfreq: float, fmax: float, decim: int | None) -> int:
    """The decimation factor: ``decim`` if given, else the largest integer keeping the decimated
    rate ≥ 2.5·fmax (new Nyquist ≥ 1.25·fmax: the top wavelet's Gaussian spectrum keeps its
    centre and its inner ±1.25 sd for n_cycles ≥ 5; the cleaned raw is low-passed at 50 Hz)."""
    if decim is not None:
        return int(decim)
    return max(1, int(math.floor(sfreq / (2.5 * fmax))))


def wavelet_padding_s(cfg: FeatureSettings) -> float:
    """Margin cut on each side of the window, s: ``pad_s``, or (null) 3 wavelet sds at
    ``fmin``, so the window is free of edge effects."""
    if cfg.pad_s is not None:
        return float(cfg.pad_s)
    return 3.0 * float(cfg.n_cycles) / (2.0 * np.pi * float(cfg.fmin))


def cue_locked_segments(data: np.ndarray, sfreq: float, onsets_s: np.ndarray, start_s: float,
                        stop_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Cut (trials, channels, samples) from continuous ``data`` (channels, n) at
    ``onset + [start_s, stop_s)``. Returns the segments and a mask of the trials that fit."""
    start = np.round((onsets_s + start_s) * sfreq).astype(int)
    length = int(round((stop_s - start_s) * sfreq))
    inside = (start >= 0) & (start + length <= data.shape[1])
    idx = start[inside, None] + np.arange(length)[None, :]
    return np.transpose(data[:, idx], (1, 0, 2)), inside


def read_clean_events(path: Path | str) -> pd.DataFrame:
    """The preprocessing stage's events table, checked for the columns features need."""
    path = Path(path)
    try:
        events = pd.read_csv(path, sep="\t", dtype={"session": str, "run": str, "trial_id": str},
                             keep_default_na=False, na_values=["n/a"])
    except (OSError, pd.errors.ParserError) as err:
        raise E2HInputError(path, "events", f"not a readable TSV ({err})") from None
    for column in EVENT_COLUMNS:
        if column not in events.columns:
            raise E2HInputError(path, column, f"column missing (have {list(events.columns)})")
    if events["trial_id"].duplicated().any():
        raise E2HInputError(path, "trial_id", "not unique")
    return events


@dataclass(frozen=True)
class _WindowGrid:
    """A window and its wavelet margin as whole decimated samples (both survive decimation)."""

    sfreq: float
    decim: int
    pad_dec: int

    @property
    def pad_raw(self) -> int:
        return self.pad_dec * self.decim

    def cut(self, data_uv: np.ndarray, onsets: np.ndarray, tmin: float,
            tmax: float) -> tuple[np.ndarray, np.ndarray]:
        """Padded segments (trials, channels, samples) at the raw rate and the inside mask."""
        n_window = int(round((tmax - tmin) * self.sfreq / self.decim)) * self.decim
        start_s = tmin - self.pad_raw / self.sfreq
        return cue_locked_segments(data_uv, self.sfreq, onsets, start_s,
                                   start_s + (n_window + 2 * self.pad_raw) / self.sfreq)

    def decimate(self, segments: np.ndarray) -> np.ndarray:
        # resample_poly low-passes before decimating; its edge transient falls in the margin.
        return resample_poly(segments, 1, self.decim, axis=-1) if self.decim > 1 else segments


def build_features(raw: mne.io.BaseRaw, events: pd.DataFrame, cfg: FeatureSettings,
                   keywords: Sequence[str], source: Path | str = "<events>") -> FeatureSet:
    """Epochs, wavelet features and (optionally) band covariances of one subject.

    raw: mne Raw (cleaned, all runs concatenated); events: onset (s from the raw's first sample),
    keyword, session, trial_id. Trials whose keyword is not in ``keywords`` are an error; trials
    whose padded window (or baseline window) leaves the recording, or whose window exceeds
    ``reject_ptp_uv`` peak-to-peak on any channel, are dropped (and logged).
    """
    keywords = list(keywords)
    unknown = sorted(set(events["keyword"]) - set(keywords))
    if unknown:
        raise E2HInputError(source, "keyword", f"{unknown} are not in vocabulary.words")
    picks = raw.copy().pick("eeg", exclude="bads")
    sfreq = float(picks.info["sfreq"])
    fmax = min(float(cfg.fmax), 0.45 * sfreq)
    freqs = band_frequencies(float(cfg.fmin), fmax, int(cfg.n_bands))
    decim = auto_decimation(sfreq, fmax, cfg.decim)
    grid = _WindowGrid(sfreq, decim, int(math.ceil(wavelet_padding_s(cfg) * sfreq / decim)))
    data_uv = picks.get_data() * V_TO_UV
    onsets = events["onset"].to_numpy(float)
    segments, inside = grid.cut(data_uv, onsets, float(cfg.tmin), float(cfg.tmax))
    baseline = cfg.baseline if cfg.covariance else None
    if baseline is not None:
        rest_segments, rest_inside = grid.cut(data_uv, onsets, *map(float, baseline))
        inside_both = inside & rest_inside
        segments = segments[inside_both[inside]]
        rest_segments = rest_segments[inside_both[rest_inside]]
        inside = inside_both
    if (~inside).any():
        log.warning("%s: %d trials dropped: padded window outside the recording",
                    source, int((~inside).sum()))
    kept = events[inside].reset_index(drop=True)
    if cfg.reject_ptp_uv is not None:
        window = segments[..., grid.pad_raw:segments.shape[-1] - grid.pad_raw]
        ptp = window.max(axis=-1) - window.min(axis=-1)
        good = (ptp <= float(cfg.reject_ptp_uv)).all(axis=1)
        log.info("%s: peak-to-peak rejection at %.0f µV dropped %d of %d trials", source,
                 cfg.reject_ptp_uv, int((~good).sum()), len(good))
        segments, kept = segments[good], kept[good].reset_index(drop=True)
        if baseline is not None:
            rest_segments = rest_segments[good]
    if len(kept) == 0:
        raise E2HInputError(source, "onset", "no trial left after windowing/rejection")

    segments = grid.decimate(segments)
    new_sfreq = sfreq / decim
    n_cycles = float(cfg.n_cycles)
    method = cfg.wavelet
    started = time.perf_counter()
    cov = rest_cov = None
    if cfg.covariance and method == "fft":  # one transform gives both
        cov, X = wavelet_covariances(segments, new_sfreq, freqs, n_cycles, grid.pad_dec,
                                     cfg.n_time_bins)
    else:
        X = wavelet_features(segments, new_sfreq, freqs, n_cycles, grid.pad_dec,
                             cfg.n_time_bins, method=method)
        if cfg.covariance:
            cov, _ = wavelet_covariances(segments, new_sfreq, freqs, n_cycles, grid.pad_dec)
    if baseline is not None:
        rest_cov, _ = wavelet_covariances(grid.decimate(rest_segments), new_sfreq, freqs,
                                          n_cycles, grid.pad_dec)
    log.info("%s: wavelet features %s, band covariances %s (baseline %s) in %.2f s (decim %d "
             "→ %.1f Hz, %s)", source, X.shape, None if cov is None else cov.shape, baseline,
             time.perf_counter() - started, decim, new_sfreq, method)
    epochs = None
    if cfg.save_epochs:
        epochs = segments[..., grid.pad_dec:segments.shape[-1] - grid.pad_dec].astype(np.float32)
    index = {k: i for i, k in enumerate(keywords)}
    return FeatureSet(X=X, y=kept["keyword"].map(index).to_numpy(np.int64),
                      trial_id=kept["trial_id"].astype(str).to_numpy(),
                      session=kept["session"].astype(str).to_numpy(),
                      keywords=np.array(keywords), ch_names=np.array(picks.ch_names),
                      band_freqs=freqs, epochs=epochs, epochs_sfreq=new_sfreq, cov=cov,
                      rest_cov=rest_cov)


def write_features(raw_path: Path, events_path: Path, cfg: FeatureSettings,
                   keywords: Sequence[str], out: Path) -> FeatureSet:
    """Read the cleaned raw FIF and its events TSV, build the features of every trial
    (:func:`build_features`) and write them atomically to ``out`` (``features.npz``)."""
    try:
        raw = mne.io.read_raw_fif(raw_path, preload=True, verbose="ERROR")
    except (OSError, ValueError) as err:
        raise E2HInputError(raw_path, "fif", f"cannot read ({err})") from None
    features = build_features(raw, read_clean_events(events_path), cfg, keywords,
                              source=events_path)
    with atomic_path(out) as tmp:
        features.save(tmp)
    return features
