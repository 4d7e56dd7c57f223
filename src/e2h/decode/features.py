"""Cue-locked epochs and complex-Morlet wavelet band features: the decoders' input.

Per trial the window ``[tmin, tmax]`` s relative to the cue (the synthetic protocol's silent
speech runs 0.5–2.0 s after the cue) is cut from the cleaned raw with ``pad_s`` of margin on each
side, decimated when the band allows it, and transformed into complex-Morlet power at ``n_bands``
log-spaced centre frequencies in ``[fmin, fmax]`` (``n_cycles`` per wavelet). The feature is the
log band power (log10 µV², of the power averaged inside the window, or inside each of
``n_time_bins`` equal bins), so each trial gives ``e ∈ R^{N×D}`` (channels × bands) or
``R^{N×D×n_time_bins}``. The margin is dropped after the transform, so the window never sees the
wavelets' edge effects.

Wavelet implementation, chosen by measurement (``measure_wavelet_methods``; sub-01 of the default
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

import dataclasses
import logging
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import scipy.fft as sfft
from scipy.signal import resample_poly

from e2h.errors import E2HInputError

log = logging.getLogger(__name__)

EVENT_COLUMNS = ("onset", "keyword", "session", "trial_id")
V_TO_UV = 1e6


@dataclass
class FeatureSet:
    """What ``features.npz`` holds (see ARCHITECTURE.md, contract ``features``).

    X: float32 (trials, channels, bands[, time_bins]) log10 band power (µV²).
    y: int64 (trials,) index into ``keywords``.
    epochs: float32 (trials, channels, times) decimated cue-locked window (µV), or None.
    cov: float32 (trials, bands, channels, channels) wavelet cross-spectral covariance of the
        window per band (µV², real part), or None; ``rest_cov`` the same for the baseline
        window. On disk both are packed to their upper triangles (``*_triu``).
    """

    X: np.ndarray
    y: np.ndarray
    trial_id: np.ndarray
    session: np.ndarray
    keywords: np.ndarray
    ch_names: np.ndarray
    band_freqs: np.ndarray
    epochs: np.ndarray | None = None
    epochs_sfreq: float = float("nan")
    cov: np.ndarray | None = None
    rest_cov: np.ndarray | None = None

    def subset(self, keep: np.ndarray) -> FeatureSet:
        """The trials selected by ``keep`` (boolean mask or indices), every per-trial array cut."""
        per_trial = {name: getattr(self, name)[keep]
                     for name in ("X", "y", "trial_id", "session", "epochs", "cov", "rest_cov")
                     if getattr(self, name) is not None}
        return dataclasses.replace(self, **per_trial)

    def save(self, path: Path | str) -> None:
        """Write the npz (``path`` should be a temporary path; see io_utils.atomic_path)."""
        arrays = {"X": self.X.astype(np.float32), "y": self.y.astype(np.int64),
                  "trial_id": self.trial_id.astype(str), "session": self.session.astype(str),
                  "keywords": self.keywords.astype(str), "ch_names": self.ch_names.astype(str),
                  "band_freqs": self.band_freqs.astype(np.float64),
                  "epochs_sfreq": np.float64(self.epochs_sfreq)}
        if self.epochs is not None:
            arrays["epochs"] = self.epochs.astype(np.float32)
        for name in ("cov", "rest_cov"):
            if getattr(self, name) is not None:
                arrays[f"{name}_triu"] = pack_upper(getattr(self, name))
        with open(path, "wb") as handle:
            # Uncompressed: float features barely compress, and decompressing the covariances
            # cost every decode job seconds.
            np.savez(handle, **arrays)

    @classmethod
    def load(cls, path: Path | str, covariances: bool = True) -> FeatureSet:
        """Read ``features.npz``; ``covariances=False`` skips the (large) band covariances."""
        path = Path(path)
        try:
            data = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as err:
            raise E2HInputError(path, "npz", f"not a readable npz ({err})") from None
        for key in ("X", "y", "trial_id", "session", "keywords"):
            if key not in data:
                raise E2HInputError(path, key, f"missing (have {sorted(data.files)})")
        n = len(data["y"])
        if data["X"].shape[0] != n or len(data["trial_id"]) != n:
            raise E2HInputError(path, "X", "X, y and trial_id disagree on the number of trials")
        return cls(X=data["X"], y=data["y"], trial_id=data["trial_id"],
                   session=data["session"], keywords=data["keywords"],
                   ch_names=data["ch_names"] if "ch_names" in data else np.array([]),
                   band_freqs=data["band_freqs"] if "band_freqs" in data else np.array([]),
                   epochs=data["epochs"] if "epochs" in data else None,
                   epochs_sfreq=float(data["epochs_sfreq"]) if "epochs_sfreq" in data
                   else float("nan"),
                   cov=unpack_upper(data["cov_triu"]) if covariances and "cov_triu" in data
                   else None,
                   rest_cov=unpack_upper(data["rest_cov_triu"])
                   if covariances and "rest_cov_triu" in data else None)


def band_frequencies(fmin: float, fmax: float, n_bands: int) -> np.ndarray:
    """(n_bands,) log-spaced centre frequencies, Hz."""
    return np.geomspace(fmin, fmax, n_bands)


def pack_upper(matrices: np.ndarray) -> np.ndarray:
    """(..., n, n) symmetric → float32 (..., n(n+1)/2) upper triangle, row by row."""
    rows, cols = np.triu_indices(matrices.shape[-1])
    return matrices[..., rows, cols].astype(np.float32)


def unpack_upper(packed: np.ndarray) -> np.ndarray:
    """Inverse of :func:`pack_upper`: float32 (..., n, n)."""
    n = int(round((math.sqrt(8 * packed.shape[-1] + 1) - 1) / 2))
    rows, cols = np.triu_indices(n)
    out = np.empty(packed.shape[:-1] + (n, n), dtype=np.float32)
    out[..., rows, cols] = packed
    out[..., cols, rows] = packed
    return out


def band_covariances(analytic: np.ndarray) -> np.ndarray:
    """(trials, channels, bands, times) complex coefficients → float32 (trials, bands,
    channels, channels): Re(z zᴴ)/n_times per band, the power of any spatial filter w being
    ``wᵀ C w`` (what the Conformer's covariance tokeniser uses)."""
    return (np.einsum("ncbt,ndbt->nbcd", analytic, analytic.conj()).real
            / analytic.shape[-1]).astype(np.float32)


def auto_decimation(sfreq: float, fmax: float, decim: int | None) -> int:
    """The decimation factor: ``decim`` if given, else the largest integer keeping the decimated
    rate ≥ 2.5·fmax (new Nyquist ≥ 1.25·fmax: the top wavelet's Gaussian spectrum keeps its
    centre and its inner ±1.25 sd for n_cycles ≥ 5; the cleaned raw is low-passed at 50 Hz)."""
    if decim is not None:
        return int(decim)
    return max(1, int(math.floor(sfreq / (2.5 * fmax))))


def wavelet_padding_s(features_config: Mapping[str, Any]) -> float:
    """Margin cut on each side of the window: ``pad_s``, or (null) 3 wavelet sds at ``fmin``,
    so the window is free of edge effects."""
    if features_config.get("pad_s") is not None:
        return float(features_config["pad_s"])
    return 3.0 * float(features_config["n_cycles"]) / (2.0 * np.pi * float(features_config["fmin"]))


def morlet_analytic_fft(x: np.ndarray, sfreq: float, freqs: np.ndarray,
                        n_cycles: float) -> np.ndarray:
    """Complex-Morlet coefficients by an FFT filter bank.

    x: (..., n_times) signal; returns complex64 (..., n_freqs, n_times) in x's units. The Morlet
    wavelet at f has a Gaussian spectrum centred on f with sd ``f / n_cycles``; the filter is
    analytic (positive frequencies only, gain 2 at f), so a sinusoid of amplitude A at f gives
    |coefficient|² = A² in the steady state. The signal is zero-padded by 3 wavelet sds of the
    lowest frequency, so the convolution is linear (no wrap-around), as PyWavelets' is.
    """
    n = x.shape[-1]
    sigma_t_max = n_cycles / (2.0 * np.pi * float(np.min(freqs)))
    n_fft = sfft.next_fast_len(n + int(np.ceil(3 * sigma_t_max * sfreq)), real=False)
    spectrum = sfft.fft(x.astype(np.float32), n=n_fft, axis=-1)  # single precision: 2× faster
    fft_freqs = sfft.fftfreq(n_fft, 1.0 / sfreq)
    out = np.empty(x.shape[:-1] + (len(freqs), n), dtype=np.complex64)
    for index, f in enumerate(freqs):
        sigma_f = f / n_cycles
        gain = 2.0 * np.exp(-0.5 * ((fft_freqs - f) / sigma_f) ** 2) * (fft_freqs > 0)
        out[..., index, :] = sfft.ifft(spectrum * gain.astype(np.float32), axis=-1)[..., :n]
    return out


def morlet_power_fft(x: np.ndarray, sfreq: float, freqs: np.ndarray,
                     n_cycles: float) -> np.ndarray:
    """Complex-Morlet power |:func:`morlet_analytic_fft`|², float32 (..., n_freqs, n_times)."""
    analytic = morlet_analytic_fft(x, sfreq, freqs, n_cycles)
    return analytic.real ** 2 + analytic.imag ** 2


def morlet_power_pywt(x: np.ndarray, sfreq: float, freqs: np.ndarray,
                      n_cycles: float) -> np.ndarray:
    """Complex-Morlet power with PyWavelets (``cmorB-1.0``, B = 2σ² from ``n_cycles``).

    Same shape as :func:`morlet_power_fft`; differs from it by a constant factor per frequency
    (PyWavelets' 1/sqrt(scale) normalisation).
    """
    import pywt

    bandwidth = 2.0 * (n_cycles / (2.0 * np.pi)) ** 2  # σ_t at centre frequency 1
    wavelet = pywt.ContinuousWavelet(f"cmor{bandwidth:.6f}-1.0")
    scales = sfreq / np.asarray(freqs)  # centre frequency 1 cycle/unit → f = sfreq/scale
    coefs, _ = pywt.cwt(x, scales, wavelet, sampling_period=1.0 / sfreq, method="fft", axis=-1)
    power = (np.abs(coefs) ** 2).astype(np.float32)  # (n_freqs, ..., n_times)
    return np.moveaxis(power, 0, -2)


WAVELETS = {"fft": morlet_power_fft, "pywt": morlet_power_pywt}


def cue_locked_segments(data: np.ndarray, sfreq: float, onsets_s: np.ndarray, start_s: float,
                        stop_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Cut (trials, channels, samples) from continuous ``data`` (channels, n) at
    ``onset + [start_s, stop_s)``. Returns the segments and a mask of the trials that fit."""
    start = np.round((onsets_s + start_s) * sfreq).astype(int)
    length = int(round((stop_s - start_s) * sfreq))
    inside = (start >= 0) & (start + length <= data.shape[1])
    idx = start[inside, None] + np.arange(length)[None, :]
    return np.transpose(data[:, idx], (1, 0, 2)), inside


def _time_pool(log_input: np.ndarray, n_bins: int | None) -> np.ndarray:
    """(…, n_times) power → log10 of the mean over the window or over ``n_bins`` equal bins."""
    if not n_bins:
        return np.log10(log_input.mean(axis=-1) + 1e-12)
    bins = np.array_split(np.arange(log_input.shape[-1]), n_bins)
    return np.stack([np.log10(log_input[..., b].mean(axis=-1) + 1e-12) for b in bins], axis=-1)


def wavelet_features(segments_uv: np.ndarray, sfreq: float, freqs: np.ndarray, n_cycles: float,
                     pad_samples: int, n_time_bins: int | None = None,
                     method: str = "fft", chunk: int = 64) -> np.ndarray:
    """Log band power of padded segments.

    segments_uv: (trials, channels, pad + window + pad) µV at ``sfreq``.
    Returns float32 (trials, channels, bands) or (trials, channels, bands, n_time_bins).
    """
    transform = WAVELETS[method]
    out = []
    for start in range(0, len(segments_uv), chunk):  # bounded memory for paper-sized data
        power = transform(segments_uv[start:start + chunk], sfreq, freqs, n_cycles)
        window = power[..., pad_samples:power.shape[-1] - pad_samples]
        out.append(_time_pool(window, n_time_bins).astype(np.float32))
    return np.concatenate(out) if out else np.empty((0,), np.float32)


def wavelet_covariances(segments_uv: np.ndarray, sfreq: float, freqs: np.ndarray,
                        n_cycles: float, pad_samples: int, n_time_bins: int | None = None,
                        chunk: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """Per-band covariances and log band power of padded segments in one FFT Morlet pass
    (the margin is dropped first).

    segments_uv: (trials, channels, pad + window + pad) µV. Returns float32 (trials, bands,
    channels, channels) µV², and the :func:`wavelet_features` array of the same transform.
    """
    covs, powers = [], []
    for start in range(0, len(segments_uv), chunk):
        analytic = morlet_analytic_fft(segments_uv[start:start + chunk], sfreq, freqs, n_cycles)
        window = analytic[..., pad_samples:analytic.shape[-1] - pad_samples]
        covs.append(band_covariances(window))
        powers.append(_time_pool(window.real ** 2 + window.imag ** 2, n_time_bins)
                      .astype(np.float32))
    return np.concatenate(covs), np.concatenate(powers)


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


def build_features(raw, events: pd.DataFrame, features_config: Mapping[str, Any],
                   keywords: Sequence[str], source: Path | str = "<events>") -> FeatureSet:
    """Epochs, wavelet features and (optionally) band covariances of one subject.

    raw: mne Raw (cleaned, all runs concatenated); events: onset (s from the raw's first sample),
    keyword, session, trial_id. Trials whose keyword is not in ``keywords`` are an error; trials
    whose padded window (or baseline window) leaves the recording, or whose window exceeds
    ``reject_ptp_uv`` peak-to-peak on any channel, are dropped (and logged).
    """
    cfg = features_config
    keywords = list(keywords)
    unknown = sorted(set(events["keyword"]) - set(keywords))
    if unknown:
        raise E2HInputError(source, "keyword", f"{unknown} are not in vocabulary.words")
    picks = raw.copy().pick("eeg", exclude="bads")
    sfreq = float(picks.info["sfreq"])
    fmax = min(float(cfg["fmax"]), 0.45 * sfreq)
    freqs = band_frequencies(float(cfg["fmin"]), fmax, int(cfg["n_bands"]))
    decim = auto_decimation(sfreq, fmax, cfg.get("decim"))
    grid = _WindowGrid(sfreq, decim, int(math.ceil(wavelet_padding_s(cfg) * sfreq / decim)))
    data_uv = picks.get_data() * V_TO_UV
    onsets = events["onset"].to_numpy(float)
    segments, inside = grid.cut(data_uv, onsets, float(cfg["tmin"]), float(cfg["tmax"]))
    baseline = cfg.get("baseline") if cfg.get("covariance", True) else None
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
    if cfg.get("reject_ptp_uv") is not None:
        window = segments[..., grid.pad_raw:segments.shape[-1] - grid.pad_raw]
        ptp = window.max(axis=-1) - window.min(axis=-1)
        good = (ptp <= float(cfg["reject_ptp_uv"])).all(axis=1)
        log.info("%s: peak-to-peak rejection at %.0f µV dropped %d of %d trials", source,
                 cfg["reject_ptp_uv"], int((~good).sum()), len(good))
        segments, kept = segments[good], kept[good].reset_index(drop=True)
        if baseline is not None:
            rest_segments = rest_segments[good]
    if len(kept) == 0:
        raise E2HInputError(source, "onset", "no trial left after windowing/rejection")

    segments = grid.decimate(segments)
    new_sfreq = sfreq / decim
    n_cycles = float(cfg["n_cycles"])
    method = cfg.get("wavelet", "fft")
    started = time.perf_counter()
    cov = rest_cov = None
    if cfg.get("covariance", True) and method == "fft":  # one transform gives both
        cov, X = wavelet_covariances(segments, new_sfreq, freqs, n_cycles, grid.pad_dec,
                                     cfg.get("n_time_bins"))
    else:
        X = wavelet_features(segments, new_sfreq, freqs, n_cycles, grid.pad_dec,
                             cfg.get("n_time_bins"), method=method)
        if cfg.get("covariance", True):
            cov, _ = wavelet_covariances(segments, new_sfreq, freqs, n_cycles, grid.pad_dec)
    if baseline is not None:
        rest_cov, _ = wavelet_covariances(grid.decimate(rest_segments), new_sfreq, freqs,
                                          n_cycles, grid.pad_dec)
    log.info("%s: wavelet features %s, band covariances %s (baseline %s) in %.2f s (decim %d "
             "→ %.1f Hz, %s)", source, X.shape, None if cov is None else cov.shape, baseline,
             time.perf_counter() - started, decim, new_sfreq, method)
    epochs = None
    if cfg.get("save_epochs", True):
        epochs = segments[..., grid.pad_dec:segments.shape[-1] - grid.pad_dec].astype(np.float32)
    index = {k: i for i, k in enumerate(keywords)}
    return FeatureSet(X=X, y=kept["keyword"].map(index).to_numpy(np.int64),
                      trial_id=kept["trial_id"].astype(str).to_numpy(),
                      session=kept["session"].astype(str).to_numpy(),
                      keywords=np.array(keywords), ch_names=np.array(picks.ch_names),
                      band_freqs=freqs, epochs=epochs, epochs_sfreq=new_sfreq, cov=cov,
                      rest_cov=rest_cov)


class ChannelBandStandardizer:
    """z-score with statistics of the trials it is fitted on (fit on training trials only).

    ``kept_axes`` leading feature axes keep their own statistics; trials and every later axis are
    pooled. Band features (trials, channels, bands[, time_bins]): ``kept_axes=2`` → one mean/sd
    per (channel, band). Epochs (trials, channels, times): ``kept_axes=1`` → per channel.
    """

    def __init__(self, kept_axes: int = 2):
        self.kept_axes = kept_axes

    def fit(self, X: np.ndarray) -> ChannelBandStandardizer:
        axes = (0,) + tuple(range(1 + self.kept_axes, X.ndim))
        self.mean_ = X.mean(axis=axes, keepdims=True)
        self.scale_ = X.std(axis=axes, keepdims=True) + 1e-6
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        return ((X - self.mean_) / self.scale_).astype(np.float32)

    def state(self) -> dict[str, np.ndarray]:
        return {"input_mean": self.mean_.astype(np.float32),
                "input_scale": self.scale_.astype(np.float32)}


def _symmetric_power(matrices: np.ndarray, power: float) -> np.ndarray:
    values, vectors = np.linalg.eigh(matrices)
    return (vectors * values[..., None, :] ** power) @ np.swapaxes(vectors, -1, -2)


class CovarianceWhitener:
    """Whitens band covariances by a reference fitted on training trials only.

    Input (trials, 2, bands, channels, channels): the window's ``cov`` and the baseline's
    ``rest_cov`` stacked on axis 1, or (trials, 1, ...) without a baseline. The reference of
    band b is the training mean of the baseline (else of the window), plus ``shrinkage`` × its
    mean eigenvalue on the diagonal (average reference and interpolation leave it rank-
    deficient); ``transform`` returns ``R_b^{-1/2} C_b R_b^{-1/2}`` (trials, bands, ch, ch), in
    which activity the task adds over the baseline has eigenvalues above 1.
    """

    def __init__(self, shrinkage: float = 1e-3):
        self.shrinkage = shrinkage

    def fit(self, stacked: np.ndarray) -> CovarianceWhitener:
        reference = stacked[:, -1].astype(np.float64).mean(axis=0)  # (bands, ch, ch)
        n = reference.shape[-1]
        ridge = self.shrinkage * np.trace(reference, axis1=-2, axis2=-1) / n
        reference = reference + ridge[:, None, None] * np.eye(n)
        inverse_sqrt = _symmetric_power(reference, -0.5)
        self.inverse_sqrt_ = inverse_sqrt.astype(np.float32)
        # Whitening is linear: the mean of the whitened covariances is the whitened mean.
        window_mean = stacked[:, 0].astype(np.float64).mean(axis=0)
        self.task_mean_ = inverse_sqrt @ window_mean @ inverse_sqrt
        return self

    def transform(self, stacked: np.ndarray) -> np.ndarray:
        W = self.inverse_sqrt_[None]
        return (W @ stacked[:, 0].astype(np.float32) @ W).astype(np.float32)

    def initial_filters(self, n_filters: int) -> np.ndarray:
        """(n_filters, channels): the leading eigenvectors of the training trials' whitened
        window covariance averaged over bands (most task power relative to the baseline)."""
        values, vectors = np.linalg.eigh(self.task_mean_.mean(axis=0))
        order = np.argsort(values)[::-1][:n_filters]
        return np.ascontiguousarray(vectors[:, order].T).astype(np.float32)

    def state(self) -> dict[str, np.ndarray]:
        return {"input_whitening": self.inverse_sqrt_}


def measure_wavelet_methods(segments_uv: np.ndarray, sfreq: float, freqs: np.ndarray,
                            n_cycles: float, pad_samples: int) -> dict[str, float]:
    """Time both wavelet implementations on the same segments and compare their features."""
    timings, feats = {}, {}
    for name in WAVELETS:
        started = time.perf_counter()
        feats[name] = wavelet_features(segments_uv, sfreq, freqs, n_cycles, pad_samples,
                                       method=name).astype(np.float64)
        timings[name] = time.perf_counter() - started
    # PyWavelets differs by a constant per band (its 1/sqrt(scale) normalisation): remove it.
    a, b = (v - v.mean(axis=(0, 1), keepdims=True) for v in (feats["fft"], feats["pywt"]))
    diff = np.abs(a - b)
    return {"fft_s": timings["fft"], "pywt_s": timings["pywt"],
            "median_abs_diff_rel": float(np.median(diff) / a.std()),
            "p99_abs_diff_rel": float(np.quantile(diff, 0.99) / a.std()),
            "correlation_after_band_offset": float(np.corrcoef(a.ravel(), b.ravel())[0, 1])}
