"""Complex-Morlet wavelet transforms of cue-locked segments: band power and band covariances.

Two implementations of the power (``features.wavelet``): ``fft``, our FFT filter bank (the
faster, by measurement: :func:`measure_wavelet_methods`), and ``pywt``, PyWavelets' ``cwt``
(the reference); see :mod:`e2h.decode.features` for the measurement.
"""

from __future__ import annotations

import time

import numpy as np
import pywt
import scipy.fft as sfft


def band_frequencies(fmin: float, fmax: float, n_bands: int) -> np.ndarray:
    """(n_bands,) log-spaced centre frequencies, Hz."""
    return np.geomspace(fmin, fmax, n_bands)


def band_covariances(analytic: np.ndarray) -> np.ndarray:
    """(trials, channels, bands, times) complex coefficients → float32 (trials, bands,
    channels, channels): Re(z zᴴ)/n_times per band, the power of any spatial filter w being
    ``wᵀ C w`` (what the Conformer's covariance tokeniser uses)."""
    # Re(z zᴴ) = Re z Re zᵀ + Im z Im zᵀ: two real batched matrix products (BLAS), 10–13×
    # faster than the complex einsum it replaced (bench/wavelet_covariance_speed.py)
    by_band = np.ascontiguousarray(np.swapaxes(analytic, 1, 2))  # (trials, bands, ch, times)
    real, imag = by_band.real, by_band.imag
    power = real @ np.swapaxes(real, -1, -2) + imag @ np.swapaxes(imag, -1, -2)
    # BLAS does not promise C[i, j] == C[j, i] to the last bit; the whitening expects symmetry
    power = 0.5 * (power + np.swapaxes(power, -1, -2))
    return (power / analytic.shape[-1]).astype(np.float32)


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
    bandwidth = 2.0 * (n_cycles / (2.0 * np.pi)) ** 2  # σ_t at centre frequency 1
    wavelet = pywt.ContinuousWavelet(f"cmor{bandwidth:.6f}-1.0")
    scales = sfreq / np.asarray(freqs)  # centre frequency 1 cycle/unit → f = sfreq/scale
    coefs, _ = pywt.cwt(x, scales, wavelet, sampling_period=1.0 / sfreq, method="fft", axis=-1)
    power = (np.abs(coefs) ** 2).astype(np.float32)  # (n_freqs, ..., n_times)
    return np.moveaxis(power, 0, -2)


WAVELETS = {"fft": morlet_power_fft, "pywt": morlet_power_pywt}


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
