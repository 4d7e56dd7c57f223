"""Input normalisers of the neural decoders, fitted on a fold's training trials only."""

from __future__ import annotations

import numpy as np
from scipy.linalg import eigh


class ChannelBandStandardizer:
    """z-score with statistics of the trials it is fitted on (fit on training trials only).

    ``kept_axes`` leading feature axes keep their own statistics; trials and every later axis are
    pooled. Band features (trials, channels, bands[, time_bins]): ``kept_axes=2`` → one mean/sd
    per (channel, band). Epochs (trials, channels, times): ``kept_axes=1`` → per channel.
    """

    def __init__(self, kept_axes: int = 2):
        self.kept_axes = kept_axes

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> ChannelBandStandardizer:
        """Statistics of ``X``; ``y`` is accepted (and unused) like the other scalers'."""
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
    band b is the training mean of the baseline (else of the window). A ridge of ``shrinkage``
    × the reference's mean eigenvalue is added to the reference *and to every trial's
    covariance* (a noise floor): average reference, interpolation and ICA leave the data
    rank-deficient, and with the ridge on the reference alone the near-null directions became
    the whitened covariances' smallest (and, where a trial's noise exceeds the ridge, largest)
    eigenvalues, i.e. noise the filters were seeded on; with the floor on both they whiten to 1
    (neutral). ``transform`` returns ``R_b^{-1/2} (C_b + r_b I) R_b^{-1/2}`` (trials, bands,
    ch, ch) with ``R_b`` the ridged reference: activity the task adds over the baseline has
    eigenvalues above 1, activity it suppresses (event-related desynchronisation, the motor
    rhythms' signature) below 1.
    """

    def __init__(self, shrinkage: float = 1e-2):
        self.shrinkage = shrinkage

    def fit(self, stacked: np.ndarray, y: np.ndarray | None = None) -> CovarianceWhitener:
        """The reference and noise floor from the training trials ``stacked``; with labels
        ``y`` also each class's mean whitened window (for label-aware filter seeds)."""
        reference = stacked[:, -1].astype(np.float64).mean(axis=0)  # (bands, ch, ch)
        n = reference.shape[-1]
        ridge = self.shrinkage * np.trace(reference, axis1=-2, axis2=-1) / n
        reference = reference + ridge[:, None, None] * np.eye(n)
        inverse_sqrt = _symmetric_power(reference, -0.5)
        self.inverse_sqrt_ = inverse_sqrt.astype(np.float32)
        self.ridge_ = ridge.astype(np.float32)  # (bands,) µV²
        floor = ridge[:, None, None] * np.eye(n)
        window = stacked[:, 0].astype(np.float64)
        # Whitening is linear: the mean of the whitened covariances is the whitened mean.
        self.task_mean_ = inverse_sqrt @ (window.mean(axis=0) + floor) @ inverse_sqrt
        self.class_means_ = None
        if y is not None:
            y = np.asarray(y)
            self.class_means_ = np.stack([
                (inverse_sqrt @ (window[y == k].mean(axis=0) + floor) @ inverse_sqrt).mean(axis=0)
                for k in np.unique(y)])  # (classes, ch, ch), averaged over bands
        return self

    def transform(self, stacked: np.ndarray) -> np.ndarray:
        W = self.inverse_sqrt_[None]
        n = stacked.shape[-1]
        floored = stacked[:, 0].astype(np.float32) + self.ridge_[None, :, None, None] * np.eye(
            n, dtype=np.float32)
        return (W @ floored @ W).astype(np.float32)

    def task_filters(self, n_filters: int) -> np.ndarray:
        """(n_filters, channels), label-free: eigenvectors of the training trials' whitened
        window covariance averaged over bands, from both ends of its spectrum — half (rounded
        up) with the largest eigenvalues (most power the task adds over the baseline, e.g. the
        synthetic keyword patterns), half with the smallest (most power it suppresses: motor
        rhythms' event-related desynchronisation)."""
        values, vectors = np.linalg.eigh(self.task_mean_.mean(axis=0))  # ascending
        n_top = min(len(values), -(-n_filters // 2))
        n_bottom = min(len(values) - n_top, n_filters - n_top)
        order = np.concatenate([np.arange(len(values) - 1, len(values) - 1 - n_top, -1),
                                np.arange(n_bottom)])
        return np.ascontiguousarray(vectors[:, order].T).astype(np.float32)

    def class_filters(self, n_filters: int, max_cosine: float = 0.9) -> np.ndarray:
        """(≤ n_filters, channels), label-aware (needs ``fit(..., y)``): for every class k the
        generalised eigenvectors of its mean whitened window against the mean of all classes'
        (one-vs-rest CSP in the whitened space), ranked over all classes by |log eigenvalue|
        (how much more or less power class k has along it), skipping any within
        ``max_cosine`` of one already taken."""
        if self.class_means_ is None:
            raise ValueError("class_filters needs the labels: fit(stacked, y)")
        pooled = self.class_means_.mean(axis=0)
        candidates = []
        for class_mean in self.class_means_:
            values, vectors = eigh(class_mean, pooled)
            vectors = vectors / np.linalg.norm(vectors, axis=0, keepdims=True)
            candidates += [(abs(np.log(max(v, 1e-12))), vectors[:, i])
                           for i, v in enumerate(values)]
        candidates.sort(key=lambda item: -item[0])
        chosen: list[np.ndarray] = []
        for _, vector in candidates:
            if len(chosen) == n_filters:
                break
            if all(abs(vector @ other) < max_cosine for other in chosen):
                chosen.append(vector)
        return np.asarray(chosen, dtype=np.float32).reshape(-1, self.task_mean_.shape[-1])

    def initial_filters(self, n_filters: int, init: str = "task") -> np.ndarray:
        """(n_filters, channels): the spatial filters the Conformer's covariance tokeniser
        starts from. ``init``: ``task`` = :meth:`task_filters`; ``class`` =
        :meth:`class_filters` (topped up with task filters if the classes give fewer);
        ``mixed`` = half (rounded up) task filters, the rest class filters. Without labels
        (``fit`` without ``y``) every init is ``task``."""
        if init not in ("task", "class", "mixed"):
            raise ValueError(f"filter init must be task, class or mixed, not {init!r}")
        if init == "task" or self.class_means_ is None:
            return self.task_filters(n_filters)
        n_class = n_filters if init == "class" else n_filters // 2
        by_class = self.class_filters(n_class)
        by_task = self.task_filters(n_filters - len(by_class))
        return np.ascontiguousarray(np.concatenate([by_task, by_class])).astype(np.float32)

    def state(self) -> dict[str, np.ndarray]:
        return {"input_whitening": self.inverse_sqrt_, "input_ridge": self.ridge_}
