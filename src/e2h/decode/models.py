"""How each decoder of :mod:`e2h.decode.registry` is built (the specs' ``build`` functions), and
the per-decoder choices of training: the input array, the input normaliser, the loss weights."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch import nn

from e2h.decode.baselines import ChancePrior, EEGNet, fbcsp_lda, mne_csp_lda
from e2h.decode.baselines import wavelet_lda as wavelet_lda_pipeline
from e2h.decode.conformer import BandConformer
from e2h.decode.feature_set import FeatureSet
from e2h.decode.neural import SeedEnsemble
from e2h.decode.registry import COVARIANCES, EPOCHS, DecoderSpec
from e2h.decode.scalers import ChannelBandStandardizer, CovarianceWhitener
from e2h.decode.settings import DecoderSettings

# --- neural builders: (spec, scaled inputs (trials, ...), n_outputs, sfreq Hz, settings, scaler)


def conformer(spec: DecoderSpec, inputs: np.ndarray, n_outputs: int, sfreq: float,
              settings: DecoderSettings, scaler: Any = None) -> nn.Module:
    """The band-token Conformer; a fitted :class:`CovarianceWhitener` seeds the covariance
    tokeniser's spatial filters."""
    c = settings.conformer
    common = dict(d_model=c.d_model, n_heads=c.n_heads, ffn_dim=c.ffn_dim,
                  n_blocks=c.n_blocks, dropout=c.dropout, conv_kernel=c.conv_kernel,
                  mask_ratio=c.mask_ratio, pooling=c.pooling)
    if spec.input_of(settings) == COVARIANCES:
        n_filters = min(int(c.n_filters), inputs.shape[-1])
        init = None
        if isinstance(scaler, CovarianceWhitener):
            init = torch.from_numpy(scaler.initial_filters(n_filters, c.filter_init))
        return BandConformer(inputs.shape[-1], inputs.shape[1], n_outputs,
                             tokenizer="covariance", n_filters=n_filters, init_filters=init,
                             **common)
    return BandConformer(inputs.shape[1], inputs.shape[2], n_outputs,
                         n_times=inputs.shape[3] if inputs.ndim == 4 else None,
                         tokenizer="power", **common)


def eegnet(spec: DecoderSpec, inputs: np.ndarray, n_outputs: int, sfreq: float,
           settings: DecoderSettings, scaler: Any = None) -> nn.Module:
    """EEGNet-8,2 on epochs (trials, channels, times)."""
    e = settings.eegnet
    return EEGNet(inputs.shape[1], inputs.shape[2], n_outputs, sfreq, f1=e.f1, depth=e.depth,
                  f2=e.f2, dropout=e.dropout)


# --- estimator builders: (spec, n_classes, sfreq Hz, settings, seed) ------------------------


def csp(spec: DecoderSpec, n_classes: int, sfreq: float, settings: DecoderSettings,
        seed: int) -> Any:
    """CSP + LDA on one band."""
    return fbcsp_lda([settings.csp.band], sfreq, settings.csp.n_components,
                     settings.csp.multiclass)


def fbcsp(spec: DecoderSpec, n_classes: int, sfreq: float, settings: DecoderSettings,
          seed: int) -> Any:
    """Filter-bank CSP + LDA."""
    return fbcsp_lda(settings.fbcsp.bands, sfreq, settings.fbcsp.n_components,
                     settings.fbcsp.multiclass)


def mne_csp(spec: DecoderSpec, n_classes: int, sfreq: float, settings: DecoderSettings,
            seed: int) -> Any:
    """MNE's CSP + LDA motor-imagery recipe."""
    return mne_csp_lda(settings.mne_csp.band, sfreq, settings.mne_csp.n_components)


def wavelet_lda(spec: DecoderSpec, n_classes: int, sfreq: float, settings: DecoderSettings,
                seed: int) -> Any:
    """Shrinkage LDA on the flattened wavelet features."""
    return wavelet_lda_pipeline()


def chance(spec: DecoderSpec, n_classes: int, sfreq: float, settings: DecoderSettings,
           seed: int) -> Any:
    """The training class prior."""
    return ChancePrior(n_classes, seed)


# --- per-decoder training choices ----------------------------------------------------------


def build_member(spec: DecoderSpec, inputs: np.ndarray, n_outputs: int, sfreq: float,
                 settings: DecoderSettings, scaler: Any = None) -> nn.Module:
    """One untrained network of a neural decoder for the scaled ``inputs`` (trials, ...)."""
    return spec.builder()(spec, inputs, n_outputs, sfreq, settings, scaler)


def build_neural(spec: DecoderSpec, inputs: np.ndarray, n_outputs: int, sfreq: float,
                 settings: DecoderSettings, scaler: Any = None) -> nn.Module:
    """The module a neural decoder's ``model.pt`` holds: one network, or a
    :class:`~e2h.decode.neural.SeedEnsemble` of ``decoder.train.ensemble`` networks."""
    n = int(settings.train.ensemble)
    if n == 1:
        return build_member(spec, inputs, n_outputs, sfreq, settings, scaler)
    return SeedEnsemble([build_member(spec, inputs, n_outputs, sfreq, settings, scaler)
                         for _ in range(n)])


def build_estimator(spec: DecoderSpec, n_classes: int, sfreq: float, settings: DecoderSettings,
                    seed: int) -> Any:
    """The unfitted sklearn-style estimator of a non-neural decoder."""
    return spec.builder()(spec, n_classes, sfreq, settings, seed)


def input_scaler(spec: DecoderSpec, settings: DecoderSettings) -> Any:
    """The per-fold input normaliser of a neural decoder (fitted on training trials only)."""
    kind = spec.input_of(settings)
    if kind == COVARIANCES:
        return CovarianceWhitener(settings.conformer.whitening_shrinkage)
    return ChannelBandStandardizer(kept_axes=1 if kind == EPOCHS else 2)


def loss_weights(spec: DecoderSpec, settings: DecoderSettings) -> tuple[float, float]:
    """(alpha, beta) of cross-entropy and masked-band reconstruction: the Conformers weigh CE
    by ``alpha`` and (with ``ssl``) reconstruction by ``beta``; others are CE only."""
    c = settings.conformer
    if spec.options == "conformer":
        return float(c.alpha), float(c.beta) if spec.ssl else 0.0
    return 1.0, 0.0


def decoder_inputs(features: FeatureSet, spec: DecoderSpec,
                   settings: DecoderSettings) -> np.ndarray:
    """The array a decoder reads, trials first: epochs, band features, or band covariances
    with the baseline's stacked on axis 1 (trials, 1 or 2, bands, ch, ch)."""
    kind = spec.input_of(settings)
    if kind == EPOCHS:
        if features.epochs is None:
            raise ValueError(f"decoder {spec.name} needs the epochs array (features.save_epochs)")
        return features.epochs
    if kind == COVARIANCES:
        if features.cov is None:
            raise ValueError(f"decoder {spec.name} needs band covariances (features.covariance)")
        parts = [features.cov] + ([features.rest_cov] if features.rest_cov is not None else [])
        return np.stack(parts, axis=1)
    return features.X
