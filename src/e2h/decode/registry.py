"""Every keyword decoder, one :class:`DecoderSpec` each: what input it reads, whether it is a
neural network (trained with early stopping, saved as a state_dict), where its options live in
``decoder.<field>`` and how it is built. Code that chooses by decoder asks the spec, never
compares names.

This module is cheap to import (no torch, MNE or sklearn): the Snakefile reads it at DAG build
(``decode_runtime``). Builders are named as ``module:function`` and imported when first used.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

from e2h.config import ConfigError
from e2h.decode.settings import DecoderSettings

# What a decoder reads from features.npz (:class:`e2h.decode.feature_set.FeatureSet`).
BANDS = "bands"  # X: log band power (trials, channels, bands[, time bins])
EPOCHS = "epochs"  # epochs: the decimated cue-locked window (trials, channels, times)
COVARIANCES = "covariances"  # cov (+ rest_cov) stacked: (trials, 1 or 2, bands, ch, ch)

# Conformer tokenisers: "covariance" reads COVARIANCES, "power" reads BANDS.
CONFIGURED = "configured"  # the tokeniser of decoder.conformer.tokenizer


@dataclass(frozen=True)
class DecoderSpec:
    """One decoder.

    ``input``: what it reads (BANDS, EPOCHS; a Conformer's depends on its tokeniser, see
    :meth:`input_of`). ``tokenizer``: None (not a Conformer), "power", or CONFIGURED.
    ``options``: the field of :class:`DecoderSettings` holding its options (None: it has none).
    ``ssl``: trained with the masked-band reconstruction term (``decoder.conformer.beta``).
    ``build``: ``module:function``; neural builders take ``(spec, inputs, n_outputs, sfreq,
    settings, scaler)`` and return an untrained ``torch.nn.Module``, the others take
    ``(spec, n_classes, sfreq, settings, seed)`` and return an unfitted sklearn-style estimator.
    ``featured``: the paper's model, whose confusion matrix and learning curves the report shows.
    """

    name: str
    neural: bool
    input: str
    build: str
    options: str | None = None
    tokenizer: str | None = None
    ssl: bool = False
    featured: bool = False

    def tokenizer_of(self, settings: DecoderSettings) -> str | None:
        """The Conformer tokeniser this decoder uses (None for non-Conformers)."""
        if self.tokenizer == CONFIGURED:
            return settings.conformer.tokenizer
        return self.tokenizer

    def input_of(self, settings: DecoderSettings) -> str:
        """What this decoder reads under ``settings``: BANDS, EPOCHS or COVARIANCES."""
        return COVARIANCES if self.tokenizer_of(settings) == "covariance" else self.input

    def options_of(self, settings: DecoderSettings) -> Any:
        """Its options section (e.g. ``settings.csp``), None when it has none."""
        return getattr(settings, self.options) if self.options else None

    def builder(self) -> Callable[..., Any]:
        """The function that builds it (imported on first use)."""
        return _resolve(self.build)


_MODELS = "e2h.decode.models"

SPECS: tuple[DecoderSpec, ...] = (
    DecoderSpec("conformer", neural=True, input=BANDS, tokenizer=CONFIGURED, ssl=True,
                options="conformer", build=f"{_MODELS}:conformer", featured=True),
    DecoderSpec("conformer_nossl", neural=True, input=BANDS, tokenizer=CONFIGURED,
                options="conformer", build=f"{_MODELS}:conformer"),
    DecoderSpec("conformer_power", neural=True, input=BANDS, tokenizer="power", ssl=True,
                options="conformer", build=f"{_MODELS}:conformer"),
    DecoderSpec("eegnet", neural=True, input=EPOCHS, options="eegnet",
                build=f"{_MODELS}:eegnet"),
    DecoderSpec("csp", neural=False, input=EPOCHS, options="csp", build=f"{_MODELS}:csp"),
    DecoderSpec("fbcsp", neural=False, input=EPOCHS, options="fbcsp", build=f"{_MODELS}:fbcsp"),
    DecoderSpec("wavelet_lda", neural=False, input=BANDS, build=f"{_MODELS}:wavelet_lda"),
    DecoderSpec("mne_csp", neural=False, input=EPOCHS, options="mne_csp",
                build=f"{_MODELS}:mne_csp"),
    DecoderSpec("chance", neural=False, input=BANDS, build=f"{_MODELS}:chance"),
)
DECODERS: dict[str, DecoderSpec] = {spec.name: spec for spec in SPECS}


def decoder_spec(name: str) -> DecoderSpec:
    """The spec of decoder ``name``.

    Raises:
        ConfigError: no decoder has that name (naming ``decoder.decoders`` and the known ones).
    """
    try:
        return DECODERS[name]
    except KeyError:
        raise ConfigError(f"config key decoder.decoders: unknown decoder {name!r} (known: "
                          f"{', '.join(DECODERS)})") from None


def decoder_specs(names: Sequence[str]) -> list[DecoderSpec]:
    """The specs of ``names`` in order (every unknown name is a :class:`ConfigError`)."""
    return [decoder_spec(name) for name in names]


def featured_decoder() -> DecoderSpec:
    """The paper's model (the Conformer)."""
    return next(spec for spec in SPECS if spec.featured)


@cache
def _resolve(reference: str) -> Callable[..., Any]:
    module, _, function = reference.partition(":")
    return getattr(importlib.import_module(module), function)
