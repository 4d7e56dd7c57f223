"""The subject's final decoder applied to one new trial (live decoding, fresh closed-loop trials).

:class:`TrialDecoder` is the model ``e2h decode train`` fitted on every trial of a vocabulary
(``model.pt``): a neural decoder is rebuilt and gets its saved weights, with its input normaliser
fitted on the same trials as then (it is a function of the features alone); an sklearn decoder,
whose ``model.pt`` keeps numbers but not a loadable estimator, is refitted on those trials the
way ``fit_final`` fitted it. :func:`trial_features` turns a cleaned EEG window around one cue into
the :class:`~e2h.decode.feature_set.FeatureSet` of that trial with the offline feature code.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mne
import numpy as np
import pandas as pd
import torch

from e2h.decode.feature_set import FeatureSet, as_feature_set
from e2h.decode.features import build_features, wavelet_padding_s
from e2h.decode.models import build_estimator, build_neural, decoder_inputs, input_scaler
from e2h.decode.neural import predict_proba
from e2h.decode.registry import DecoderSpec, decoder_spec
from e2h.decode.settings import DecoderSettings, FeatureSettings
from e2h.decode.train import select_vocab

MARGIN_S = 0.05  # extra data on each side of the span, so rounding never drops the trial


def trial_span(features: FeatureSettings) -> tuple[float, float]:
    """(start, stop) in s relative to the cue of the EEG one trial's features need: the window
    and the baseline (when covariances use one), each with the wavelet padding."""
    pad = wavelet_padding_s(features) + MARGIN_S
    start = float(features.tmin)
    if features.covariance and features.baseline is not None:
        start = min(start, float(features.baseline[0]))
    return start - pad, float(features.tmax) + pad


def trial_features(window: np.ndarray, ch_names: Sequence[str], sfreq: float, cue_s: float,
                   keyword: str, features: FeatureSettings, keywords: Sequence[str],
                   trial_id: str = "live") -> FeatureSet:
    """The features of one trial: ``window`` (channels, samples) of cleaned EEG in volts, with
    the cue ``cue_s`` s after its first sample (the span of :func:`trial_span`)."""
    info = mne.create_info(list(ch_names), float(sfreq), "eeg")
    raw = mne.io.RawArray(np.asarray(window, dtype=np.float64), info, verbose=False)
    events = pd.DataFrame({"onset": [float(cue_s)], "duration": [0.0], "keyword": [keyword],
                           "session": ["live"], "trial_id": [trial_id]})
    return build_features(raw, events, features, keywords, source=trial_id)


@dataclass
class TrialDecoder:
    """One decoder's final model for one vocabulary; ``predict_proba`` → (trials, keywords)."""

    spec: DecoderSpec
    settings: DecoderSettings
    keywords: list[str]
    scaler: Any
    model: Any

    @classmethod
    def load(cls, features: FeatureSet | Path | str, decoder: str, vocab: str,
             settings: DecoderSettings, state: Mapping[str, torch.Tensor], *,
             subset6: Sequence[str], seed: int) -> TrialDecoder:
        """The final model of ``decoder`` on the subject's offline ``features`` (its
        ``features.npz``) with ``state`` (its ``model.pt``)."""
        spec = decoder_spec(decoder)
        features = as_feature_set(features)
        keep, keywords = select_vocab(features, vocab, subset6)
        remap = {k: i for i, k in enumerate(keywords)}
        names = np.array([str(k) for k in features.keywords])[features.y[keep]]
        y = np.array([remap[n] for n in names], dtype=np.int64)
        inputs = decoder_inputs(features, spec, settings)[keep]
        if spec.neural:
            scaler = input_scaler(spec, settings).fit(inputs)
            model = build_neural(spec, scaler.transform(inputs), len(keywords),
                                 features.epochs_sfreq, settings, scaler)
            own = model.state_dict()
            model.load_state_dict({k: v for k, v in state.items() if k in own})
            return cls(spec, settings, keywords, scaler, model.eval())
        model = build_estimator(spec, len(keywords), features.epochs_sfreq, settings, int(seed))
        return cls(spec, settings, keywords, None, model.fit(inputs, y))

    def predict_proba(self, trials: FeatureSet) -> np.ndarray:
        inputs = decoder_inputs(trials, self.spec, self.settings)
        if self.spec.neural:
            return predict_proba(self.model, self.scaler.transform(inputs))
        proba = np.zeros((len(inputs), len(self.keywords)))
        classes = getattr(self.model, "classes_", np.arange(len(self.keywords)))
        proba[:, classes] = self.model.predict_proba(inputs)
        return proba
