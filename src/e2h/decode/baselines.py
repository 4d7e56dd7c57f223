"""Baseline decoders: EEGNet, CSP + LDA, filter-bank CSP + LDA, wavelet LDA and chance.

* EEGNet (Lawhern et al. 2018, EEGNet-8,2) runs on the decimated cue-locked *epochs*
  (trials, channels, times) in ``features.npz`` — its temporal convolutions learn their own
  filters, so it gets time series, not our wavelet features. Kernel length: half a second.
* CSP + LDA: mne.decoding.CSP (log-variance of ``n_components`` spatial filters) on the epochs
  band-passed to one band, then shrinkage LDA.
* FBCSP + LDA: the same per band of a filter bank, features concatenated, shrinkage LDA.
* wavelet LDA: shrinkage LDA on the standardised wavelet features (channels × bands flattened):
  the linear reference for what the Conformer adds.
* mne_csp: the reference recipe of MNE's motor-imagery example, unchanged: band-pass, then
  ``mne.decoding.CSP(n_components=4, reg=None, log=True, norm_trace=False)`` and a plain LDA.
* chance: the training class prior (ties broken by seeded noise): top-k = k/K on balanced data.

The sklearn-style decoders take (X, y) arrays and return probabilities; they are fitted on training
trials only, inside the folds (see train.py).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from scipy.signal import butter, sosfiltfilt
from sklearn.base import BaseEstimator, TransformerMixin
from torch import nn


class EEGNet(nn.Module):
    """EEGNet-8,2 on epochs (batch, n_chans, n_times) → logits (batch, n_outputs)."""

    def __init__(self, n_chans: int, n_times: int, n_outputs: int, sfreq: float,
                 f1: int = 8, depth: int = 2, f2: int = 16, dropout: float = 0.25):
        super().__init__()
        kernel = max(3, int(round(sfreq / 2)) | 1)  # odd, half a second
        pool1, pool2 = 4, 8
        self.features = nn.Sequential(
            nn.Conv2d(1, f1, (1, kernel), padding=(0, kernel // 2), bias=False),
            nn.BatchNorm2d(f1),
            nn.Conv2d(f1, f1 * depth, (n_chans, 1), groups=f1, bias=False),  # depthwise spatial
            nn.BatchNorm2d(f1 * depth), nn.ELU(), nn.AvgPool2d((1, pool1)), nn.Dropout(dropout),
            nn.Conv2d(f1 * depth, f1 * depth, (1, 15), padding=(0, 7), groups=f1 * depth,
                      bias=False),  # separable = depthwise temporal + pointwise
            nn.Conv2d(f1 * depth, f2, 1, bias=False),
            nn.BatchNorm2d(f2), nn.ELU(), nn.AvgPool2d((1, pool2)), nn.Dropout(dropout),
        )
        with torch.no_grad():
            n_flat = self.features(torch.zeros(1, 1, n_chans, n_times)).numel()
        self.classifier = nn.Linear(n_flat, n_outputs)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.classifier(self.features(x.unsqueeze(1)).flatten(1))


class BandPass(BaseEstimator, TransformerMixin):
    """Zero-phase Butterworth band-pass of (trials, channels, times) epochs (stateless)."""

    def __init__(self, band: Sequence[float] = (8.0, 30.0), sfreq: float = 125.0, order: int = 4):
        self.band, self.sfreq, self.order = band, sfreq, order

    def fit(self, X, y=None):
        return self

    def transform(self, X):
        hi = min(float(self.band[1]), 0.45 * self.sfreq)
        sos = butter(self.order, [float(self.band[0]), hi], btype="bandpass", fs=self.sfreq,
                     output="sos")
        return sosfiltfilt(sos, X, axis=-1).astype(np.float64)


class FilterBankCSP(BaseEstimator, TransformerMixin):
    """CSP log-variance features per band of a filter bank, concatenated."""

    def __init__(self, bands: Sequence[Sequence[float]] = ((8.0, 30.0),), sfreq: float = 125.0,
                 n_components: int = 4):
        self.bands, self.sfreq, self.n_components = bands, sfreq, n_components

    def fit(self, X, y):
        from mne.decoding import CSP

        self.steps_ = []
        for band in self.bands:
            bandpass = BandPass(band, self.sfreq)
            csp = CSP(n_components=self.n_components, reg="ledoit_wolf", log=True,
                      component_order="mutual_info" if len(np.unique(y)) > 2 else "alternate")
            csp.fit(bandpass.transform(X), y)
            self.steps_.append((bandpass, csp))
        return self

    def transform(self, X):
        return np.concatenate([csp.transform(bp.transform(X)) for bp, csp in self.steps_], axis=1)


def fbcsp_lda(bands: Sequence[Sequence[float]], sfreq: float, n_components: int):
    """sklearn Pipeline: FilterBankCSP → StandardScaler → shrinkage LDA."""
    from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    return make_pipeline(FilterBankCSP([tuple(b) for b in bands], sfreq, n_components),
                         StandardScaler(),
                         LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto"))


def mne_csp_lda(band: Sequence[float], sfreq: float, n_components: int):
    """MNE's own CSP + LDA motor-imagery recipe (the reference ours must reach): BandPass →
    CSP (no regularisation, log-variance) → LDA."""
    from mne.decoding import CSP
    from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
    from sklearn.pipeline import make_pipeline

    return make_pipeline(BandPass(tuple(band), sfreq),
                         CSP(n_components=n_components, reg=None, log=True, norm_trace=False),
                         LinearDiscriminantAnalysis())


def wavelet_lda():
    """sklearn Pipeline on flattened wavelet features: StandardScaler → shrinkage LDA."""
    from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import FunctionTransformer, StandardScaler

    return make_pipeline(FunctionTransformer(lambda X: X.reshape(len(X), -1)),
                         StandardScaler(),
                         LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto"))


class ChancePrior(BaseEstimator):
    """Predicts the training class prior; seeded noise (1e-9) breaks ties at random."""

    def __init__(self, n_classes: int, seed: int = 0):
        self.n_classes, self.seed = n_classes, seed

    def fit(self, X, y):
        counts = np.bincount(np.asarray(y), minlength=self.n_classes).astype(float)
        self.prior_ = counts / counts.sum()
        return self

    def predict_proba(self, X):
        rng = np.random.default_rng(self.seed)
        proba = self.prior_[None, :] + 1e-9 * rng.random((len(X), self.n_classes))
        return proba / proba.sum(axis=1, keepdims=True)
