"""Input normalisers of the neural decoders, fitted on a fold's training trials only."""

from __future__ import annotations

import numpy as np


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
