"""Cross-validated training and held-out prediction of every keyword decoder.

``cross_validate(features, decoder, vocab, settings, subset6=..., seed=...)`` returns one row
per trial, predicted by the model of the fold that held it out (columns ``trial_id, session,
fold, true, predicted, p_<keyword>...``). Inside each fold: the input standardiser is fitted on
the training trials; neural decoders stop early on a validation set carved from the training
trials (splits.py; training in neural.py) — where that set has fewer than
``decoder.train.min_val_trials`` trials they train on it too, for ``decoder.train.epochs``
epochs, without early stopping —; sklearn decoders fit on training + validation trials.
``vocab = "6"`` keeps only the trials of ``subset6`` (``vocabulary.subset6``) and solves a
6-class problem. Seeds come from ``seed`` (``config["seed"]``, per fold), so the same
settings give the same predictions. What differs by decoder comes from its
:class:`~e2h.decode.registry.DecoderSpec`.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from e2h.decode.feature_set import FeatureSet, as_feature_set
from e2h.decode.metrics import PROBA_PREFIX
from e2h.decode.models import (
    build_estimator,
    build_member,
    build_neural,
    decoder_inputs,
    input_scaler,
    loss_weights,
)
from e2h.decode.neural import SeedEnsemble, member_seed, predict_proba, train_neural
from e2h.decode.registry import DecoderSpec, decoder_spec
from e2h.decode.settings import DecoderSettings
from e2h.decode.splits import Fold, make_folds, split_kind

log = logging.getLogger(__name__)


@dataclass
class CVResult:
    """Held-out predictions plus what MLflow wants: per-epoch curves and fold details."""

    predictions: pd.DataFrame
    keywords: list[str]
    metric_history: dict[str, list[float]] = field(default_factory=dict)
    best_epochs: list[int] = field(default_factory=list)
    split: str = "trial"
    fit_seconds: float = 0.0


def select_vocab(features: FeatureSet, vocab: str,
                 subset6: Sequence[str]) -> tuple[np.ndarray, list[str]]:
    """(trial mask, keywords of the problem): all keywords for "24", subset6 trials for "6"."""
    keywords = [str(k) for k in features.keywords]
    if str(vocab) != "6":
        present = sorted(set(features.y.tolist()))
        return np.ones(len(features.y), bool), [keywords[i] for i in present]
    subset = [k for k in subset6 if k in keywords]
    names = np.array(keywords)[features.y]
    return np.isin(names, subset), subset


def _fit_predict(spec: DecoderSpec, inputs: np.ndarray, y: np.ndarray, fold: Fold,
                 n_classes: int, sfreq: float, settings: DecoderSettings, seed: int):
    """Fit on the fold's training part; return (test probabilities, history, best epoch)."""
    if spec.neural:
        train, val = fold.train, fold.val
        if len(val) < int(settings.train.min_val_trials):
            # Too few validation trials to stop on: train on them too, for `epochs` epochs.
            train, val = np.sort(np.concatenate([train, val])), val[:0]
        scaler = input_scaler(spec, settings).fit(inputs[train], y[train])
        train_x = scaler.transform(inputs[train])
        val_x = scaler.transform(inputs[val]) if len(val) else None
        model, history, best_epoch = _train_networks(
            spec, train_x, y[train], val_x, y[val] if len(val) else None, n_classes, sfreq,
            settings, scaler, seed)
        return predict_proba(model, scaler.transform(inputs[fold.test])), history, best_epoch
    train = np.concatenate([fold.train, fold.val])
    model = build_estimator(spec, n_classes, sfreq, settings, seed).fit(inputs[train], y[train])
    proba = np.zeros((len(fold.test), n_classes))
    proba[:, getattr(model, "classes_", np.arange(n_classes))] = model.predict_proba(
        inputs[fold.test])
    return proba, {}, 0


def _train_networks(spec: DecoderSpec, train_x: np.ndarray, y_train: np.ndarray,
                    val_x: np.ndarray | None, y_val: np.ndarray | None, n_classes: int,
                    sfreq: float, settings: DecoderSettings, scaler, seed: int,
                    epochs: int | None = None) -> tuple[torch.nn.Module, dict, int]:
    """A neural decoder trained on scaled inputs: ``decoder.train.ensemble`` networks, each
    with its initial weights, batches and masks from :func:`member_seed`. Returns (the network
    or the :class:`SeedEnsemble`, the first network's history, the median of the networks'
    best epochs)."""
    alpha, beta = loss_weights(spec, settings)
    trained = []
    for member in range(int(settings.train.ensemble)):
        own_seed = member_seed(seed, member)
        torch.manual_seed(own_seed)  # the initial weights come from the seed too
        network = build_member(spec, train_x, n_classes, sfreq, settings, scaler)
        trained.append(train_neural(network, train_x, y_train, val_x, y_val, settings,
                                    own_seed, alpha, beta, epochs))
    networks = [network for network, _, _ in trained]
    model = networks[0] if len(networks) == 1 else SeedEnsemble(networks).eval()
    return model, trained[0][1], int(np.median([best for _, _, best in trained]))


def _vocab_arrays(features: FeatureSet, spec: DecoderSpec, vocab: str,
                  settings: DecoderSettings, subset6: Sequence[str]):
    """Trial mask, keywords, labels remapped to 0..K-1 and the decoder's inputs for ``vocab``."""
    keep, keywords = select_vocab(features, vocab, subset6)
    remap = {k: i for i, k in enumerate(keywords)}
    names = np.array([str(k) for k in features.keywords])[features.y[keep]]
    y = np.array([remap[n] for n in names], dtype=np.int64)
    return keep, keywords, y, decoder_inputs(features, spec, settings)[keep]


def run_cross_validation(features: FeatureSet | Path | str, decoder: str, vocab: str,
                         settings: DecoderSettings, *, subset6: Sequence[str],
                         seed: int) -> CVResult:
    """Cross-validated held-out predictions of ``decoder`` for ``vocab`` ("6" or "24").

    Raises:
        ConfigError: ``decoder`` is not a known decoder.
    """
    spec = decoder_spec(decoder)
    features = as_feature_set(features)
    keep, keywords, y, inputs = _vocab_arrays(features, spec, vocab, settings, subset6)
    sessions = features.session[keep].astype(str)
    trial_ids = features.trial_id[keep].astype(str)
    seed = int(seed)
    folds = make_folds(y, sessions, settings.n_folds, settings.split, settings.val_fraction,
                       seed)
    proba = np.zeros((len(y), len(keywords)))
    fold_of = np.full(len(y), -1)
    result = CVResult(pd.DataFrame(), keywords, split=split_kind(sessions, settings.split))
    started = time.perf_counter()
    for fold in folds:
        fold_proba, history, best_epoch = _fit_predict(
            spec, inputs, y, fold, len(keywords), features.epochs_sfreq, settings,
            seed + 1000 * (fold.index + 1))
        proba[fold.test], fold_of[fold.test] = fold_proba, fold.index
        result.best_epochs.append(best_epoch)
        for key, series in history.items():
            result.metric_history[f"{key}_fold{fold.index}"] = series
    result.fit_seconds = time.perf_counter() - started
    predictions = pd.DataFrame({"trial_id": trial_ids, "session": sessions, "fold": fold_of,
                                "true": [keywords[i] for i in y],
                                "predicted": [keywords[i] for i in proba.argmax(1)]})
    probs = pd.DataFrame(proba, columns=[f"{PROBA_PREFIX}{k}" for k in keywords])
    result.predictions = pd.concat([predictions, probs], axis=1)
    log.info("%s vocab-%s: %d trials, %d folds (%s), %.1f s", decoder, vocab, len(y), len(folds),
             result.split, result.fit_seconds)
    return result


def cross_validate(features: FeatureSet | Path | str, decoder: str, vocab: str,
                   settings: DecoderSettings, *, subset6: Sequence[str],
                   seed: int) -> pd.DataFrame:
    """Held-out predictions table (see the module docstring)."""
    return run_cross_validation(features, decoder, vocab, settings, subset6=subset6,
                                seed=seed).predictions


def fit_final(features: FeatureSet | Path | str, decoder: str, vocab: str,
              settings: DecoderSettings, *, subset6: Sequence[str], seed: int,
              epochs: int | None = None) -> dict[str, torch.Tensor]:
    """A model trained on every trial of the vocabulary, as a flat dict of tensors.

    Neural decoders: their state_dict plus ``input_mean``/``input_scale`` (the standardiser),
    trained for ``epochs`` (use the folds' median best epoch). sklearn decoders: every fitted
    numpy attribute of the pipeline's steps (scaler statistics, CSP filters, LDA weights), so
    the file loads with ``torch.load(..., weights_only=True)``.
    """
    spec = decoder_spec(decoder)
    features = as_feature_set(features)
    keep, keywords, y, inputs = _vocab_arrays(features, spec, vocab, settings, subset6)
    seed = int(seed)
    if spec.neural:
        scaler = input_scaler(spec, settings).fit(inputs, y)
        train_x = scaler.transform(inputs)
        model, _, _ = _train_networks(spec, train_x, y, None, None, len(keywords),
                                      features.epochs_sfreq, settings, scaler, seed, epochs)
        state = {k: v.detach().cpu() for k, v in model.state_dict().items()}
        state |= {k: torch.from_numpy(v) for k, v in scaler.state().items()}
        return state
    model = build_estimator(spec, len(keywords), features.epochs_sfreq, settings, seed)
    model.fit(inputs, y)
    return _numeric_attributes(model)


def _numeric_attributes(estimator, prefix: str = "") -> dict[str, torch.Tensor]:
    out: dict[str, torch.Tensor] = {}
    steps = getattr(estimator, "steps", None)
    if steps:
        for name, step in steps:
            out |= _numeric_attributes(step, f"{prefix}{name}.")
        return out
    for attr, value in vars(estimator).items():
        if attr.endswith("_") and isinstance(value, np.ndarray) and value.dtype.kind in "fiu":
            out[f"{prefix}{attr}"] = torch.from_numpy(np.ascontiguousarray(value))
        elif attr == "steps_":  # FilterBankCSP: one (bandpass, CSP) per band
            for index, (_, csp) in enumerate(value):
                out |= _numeric_attributes(csp, f"{prefix}band{index}.")
    return out


def inference_seconds(features: FeatureSet | Path | str, decoder: str, vocab: str,
                      settings: DecoderSettings, *, subset6: Sequence[str], seed: int,
                      state: Mapping[str, torch.Tensor] | None = None,
                      repeats: int = 20) -> float:
    """Median wall time (s, one thread as configured by the caller) of decoding one trial:
    input scaling + forward pass of the final model (neural decoders; ``state`` is its
    ``model.pt``), or ``predict_proba`` of the pipeline refitted on every trial (sklearn
    decoders, whose saved attributes are not a loadable estimator). Feature extraction (the
    wavelet transform of the epoch) is not included."""
    spec = decoder_spec(decoder)
    features = as_feature_set(features)
    _, keywords, y, inputs = _vocab_arrays(features, spec, vocab, settings, subset6)
    one = inputs[:1]
    if spec.neural:
        scaler = input_scaler(spec, settings).fit(inputs, y)
        model = build_neural(spec, scaler.transform(inputs), len(keywords),
                             features.epochs_sfreq, settings, scaler)
        if state is not None:
            model.load_state_dict({k: v for k, v in state.items()
                                   if k in model.state_dict()})

        def run() -> None:
            predict_proba(model, scaler.transform(one))
    else:
        model = build_estimator(spec, len(keywords), features.epochs_sfreq, settings,
                                int(seed)).fit(inputs, y)

        def run() -> None:
            model.predict_proba(one)
    run()
    times = []
    for _ in range(int(repeats)):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


__all__ = ["CVResult", "as_feature_set", "cross_validate", "fit_final",
           "inference_seconds", "run_cross_validation", "select_vocab"]
