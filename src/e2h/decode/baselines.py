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
from mne.decoding import CSP
from scipy.linalg import eigh
from scipy.signal import butter, sosfiltfilt
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.covariance import ledoit_wolf
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer, StandardScaler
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


class OneVsRestCSP(BaseEstimator, TransformerMixin):
    """Multi-class CSP as one-vs-rest two-class problems (the FBCSP paper's multi-class scheme,
    Ang et al. 2012), on (trials, channels, times) epochs → (trials, K · n_components)
    log-powers.

    Per class *k*: Ledoit–Wolf-shrunk covariances of the class's concatenated epochs (C_k) and
    of the rest (their trial-weighted mean, C_rest), the generalised eigenvectors of
    (C_k, C_k + C_rest), and the ``n_components // 2`` filters from each end of the spectrum
    (most and least of class *k*'s variance). One eigendecomposition per class replaces MNE's
    approximate joint diagonalisation of all classes (``_ajd_pham``, pure Python), which took
    67 of 91 s of a 24-class 5-band fit measured here (384 trials × 64 channels × 250 samples).
    """

    def __init__(self, n_components: int = 4):
        self.n_components = n_components

    def fit(self, X, y):
        X = np.asarray(X, dtype=np.float64)
        y = np.asarray(y)
        self.classes_ = np.unique(y)
        covs, counts = [], []
        for k in self.classes_:
            trials = X[y == k]
            samples = trials.transpose(0, 2, 1).reshape(-1, X.shape[1])
            covs.append(ledoit_wolf(samples - samples.mean(axis=0))[0])
            counts.append(len(trials))
        covs, counts = np.asarray(covs), np.asarray(counts, float)
        half = max(1, self.n_components // 2)
        filters = []
        for index in range(len(self.classes_)):
            rest = np.delete(np.arange(len(covs)), index)
            c_rest = np.tensordot(counts[rest] / counts[rest].sum(), covs[rest], axes=1)
            _, vectors = eigh(covs[index], covs[index] + c_rest)
            filters.append(np.concatenate([vectors[:, -half:], vectors[:, :half]], axis=1).T)
        self.filters_ = np.concatenate(filters, axis=0)
        return self

    def transform(self, X):
        sources = np.einsum("fc,nct->nft", self.filters_, np.asarray(X, dtype=np.float64))
        return np.log(np.mean(sources ** 2, axis=2))


class FilterBankCSP(BaseEstimator, TransformerMixin):
    """CSP log-variance features per band of a filter bank, concatenated.

    Two classes: ``mne.decoding.CSP`` (Ledoit–Wolf). More: ``multiclass="ovr"``
    (:class:`OneVsRestCSP`) or ``"ajd"`` (MNE's joint diagonalisation, mutual-information
    component order; slow for many classes).
    """

    def __init__(self, bands: Sequence[Sequence[float]] = ((8.0, 30.0),), sfreq: float = 125.0,
                 n_components: int = 4, multiclass: str = "ovr"):
        self.bands, self.sfreq, self.n_components = bands, sfreq, n_components
        self.multiclass = multiclass

    def _csp(self, n_classes: int):
        if n_classes > 2 and self.multiclass == "ovr":
            return OneVsRestCSP(self.n_components)
        if self.multiclass not in ("ovr", "ajd"):
            raise ValueError(f"multiclass must be ovr or ajd, got {self.multiclass!r}")
        return CSP(n_components=self.n_components, reg="ledoit_wolf", log=True,
                   component_order="mutual_info" if n_classes > 2 else "alternate")

    def fit(self, X, y):
        self.fit_transform(X, y)
        return self

    def fit_transform(self, X, y=None, **fit_params):
        """Fit every band's CSP and return the features (each band is filtered once)."""
        self.steps_ = []
        parts = []
        for band in self.bands:
            bandpass = BandPass(band, self.sfreq)
            filtered = bandpass.transform(X)
            csp = self._csp(len(np.unique(y)))
            parts.append(csp.fit(filtered, y).transform(filtered))
            self.steps_.append((bandpass, csp))
        return np.concatenate(parts, axis=1)

    def transform(self, X):
        return np.concatenate([csp.transform(bp.transform(X)) for bp, csp in self.steps_], axis=1)


def fbcsp_lda(bands: Sequence[Sequence[float]], sfreq: float, n_components: int,
              multiclass: str = "ovr"):
    """sklearn Pipeline: FilterBankCSP → StandardScaler → shrinkage LDA."""
    return make_pipeline(FilterBankCSP([tuple(b) for b in bands], sfreq, n_components,
                                       multiclass),
                         StandardScaler(),
                         LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto"))


def mne_csp_lda(band: Sequence[float], sfreq: float, n_components: int):
    """MNE's own CSP + LDA motor-imagery recipe (the reference ours must reach): BandPass →
    CSP (no regularisation, log-variance) → LDA."""
    return make_pipeline(BandPass(tuple(band), sfreq),
                         CSP(n_components=n_components, reg=None, log=True, norm_trace=False),
                         LinearDiscriminantAnalysis())


def wavelet_lda():
    """sklearn Pipeline on flattened wavelet features: StandardScaler → shrinkage LDA."""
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
