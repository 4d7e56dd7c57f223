"""Oracle accuracy: what a classifier that knows the true patterns reaches on artefact-free trials.

The oracle knows, for every keyword k and band b, the injected topography ``a_kb`` and the band,
and the evoked topography and waveform; it also knows the ongoing-activity covariance ``C_b``
of each band (from the artefact-free background of the first run). Its features per trial are

* ``log var( bandpass_b( w_kbᵀ x ) )`` over the silent-speech window, with the matched spatial
  filter ``w_kb ∝ C_b⁻¹ a_kb`` (K·B features), and
* the projection of ``v_kᵀ x`` (1–30 Hz) on the evoked waveform of keyword k (K features),

computed on the *artefact-free* copy of each trial. A shrinkage LDA is fitted on training folds
and evaluated on held-out folds (stratified k-fold), giving top-1 and top-3 accuracy for the full
vocabulary and for the 6-word subset (6-word trials only, 6-keyword features only). It is the
ceiling later decoders are measured against: they see artefact-laden data and must learn the
patterns.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft
from scipy.signal import butter, sosfiltfilt
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.model_selection import StratifiedKFold
from sklearn.preprocessing import StandardScaler

from e2h.scoring import top_k_accuracy
from e2h.synth.eeg import SubjectModel


def band_covariances(ongoing: np.ndarray, sfreq: float, bands: np.ndarray) -> np.ndarray:
    """(B, n_ch, n_ch) covariance of ``ongoing`` (n_ch, n) within each band, via the FFT."""
    n_fft = sfft.next_fast_len(ongoing.shape[1], real=True)
    spectrum = sfft.rfft(ongoing, n=n_fft, axis=1)
    freqs = sfft.rfftfreq(n_fft, 1 / sfreq)
    covs = []
    for lo, hi in bands:
        part = spectrum[:, (freqs >= lo) & (freqs <= hi)]
        cov = 2 * np.real(part @ part.conj().T) / ongoing.shape[1] ** 2
        covs.append(cov)
    return np.stack(covs)


def _regularised_inverse(cov: np.ndarray, shrink: float = 1e-3) -> np.ndarray:
    n = cov.shape[0]
    return np.linalg.inv(cov + shrink * np.trace(cov) / n * np.eye(n))


@dataclass
class OracleFeatures:
    """Matched-filter features from the true patterns; see the module docstring."""

    model: SubjectModel
    band_filters: np.ndarray  # (B, K, n_ch)
    evoked_filters: np.ndarray  # (K, n_ch)

    @classmethod
    def from_ongoing(cls, model: SubjectModel, ongoing: np.ndarray) -> OracleFeatures:
        spec = model.spec
        bands = spec.bands
        covs = band_covariances(ongoing, spec.sfreq, bands)
        band_filters = np.empty((len(bands), len(model.keywords), model.n_channels))
        for b in range(len(bands)):
            inv = _regularised_inverse(covs[b])
            w = model.band_topos[:, b, :] @ inv  # (K, n_ch)
            band_filters[b] = w / np.linalg.norm(w, axis=1, keepdims=True)
        broad = _regularised_inverse(band_covariances(ongoing, spec.sfreq,
                                                      np.array([[1.0, 30.0]]))[0])
        evoked = model.evoked_topos @ broad
        evoked /= np.linalg.norm(evoked, axis=1, keepdims=True)
        return cls(model=model, band_filters=band_filters, evoked_filters=evoked)

    def transform(self, clean: np.ndarray, windows: np.ndarray) -> np.ndarray:
        """Features (n_trials, K·B + K) of the trials at ``windows`` (see ``speech_windows``)."""
        spec = self.model.spec
        n_kw = len(self.model.keywords)
        feats = []
        for b, (lo, hi) in enumerate(spec.bands):
            sos = butter(4, [lo, hi], btype="bandpass", fs=spec.sfreq, output="sos")
            virtual = sosfiltfilt(sos, self.band_filters[b] @ clean, axis=1)
            feats.append(np.stack([np.log(virtual[:, s:s + n].var(axis=1) + 1e-12)
                                   for s, n, *_ in windows]))
        sos = butter(4, [1.0, 30.0], btype="bandpass", fs=spec.sfreq, output="sos")
        virtual = sosfiltfilt(sos, self.evoked_filters @ clean, axis=1)
        templates = self.model.evoked_waveforms
        feats.append(np.stack([
            np.einsum("kt,kt->k", virtual[:, s:s + n], templates[:, :n]) / n
            for s, n, *_ in windows]))
        out = np.concatenate(feats, axis=1)
        assert out.shape[1] == n_kw * (len(spec.bands) + 1)
        return out

    def columns_for(self, keyword_indices: Sequence[int]) -> np.ndarray:
        """Feature columns that belong to the given keywords."""
        n_kw, n_bands = len(self.model.keywords), len(self.model.spec.bands)
        idx = np.asarray(keyword_indices)
        return np.concatenate([b * n_kw + idx for b in range(n_bands + 1)])


def cross_validated_accuracy(
    features: np.ndarray, labels: np.ndarray, n_folds: int, seed: int
) -> dict[str, float]:
    """Shrinkage-LDA top-1/top-3 accuracy over stratified folds (held-out predictions only)."""
    classes, y = np.unique(labels, return_inverse=True)
    n_folds = min(n_folds, int(np.bincount(y).min()))
    if n_folds < 3:  # too few trials per class to hold any out and still fit the LDA
        return {"top1": float("nan"), "top3": float("nan"), "n_trials": int(len(y)),
                "n_classes": int(len(classes)), "n_folds": int(n_folds)}
    proba = np.zeros((len(y), len(classes)))
    folds = StratifiedKFold(n_splits=n_folds, shuffle=True, random_state=seed)
    for train, test in folds.split(features, y):
        scaler = StandardScaler().fit(features[train])
        lda = LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto")
        lda.fit(scaler.transform(features[train]), y[train])
        proba[test] = lda.predict_proba(scaler.transform(features[test]))
    return {"top1": top_k_accuracy(proba, y, 1), "top3": top_k_accuracy(proba, y, 3),
            "n_trials": int(len(y)), "n_classes": int(len(classes)), "n_folds": int(n_folds)}
