"""Cross-validated training and held-out prediction of every keyword decoder.

``cross_validate(features, decoder, vocab, config)`` returns one row per trial, predicted by the
model of the fold that held it out (columns ``trial_id, session, fold, true, predicted,
p_<keyword>...``). Inside each fold: the input standardiser is fitted on the training trials;
neural decoders stop early on a validation set carved from the training trials (splits.py);
sklearn decoders fit on training + validation trials. ``vocab = "6"`` keeps only the trials of
``vocabulary.subset6`` and solves a 6-class problem.

Neural training: AdamW (lr, weight decay), linear warm-up over ``warmup_steps`` then linear decay
to ``final_lr`` at the last step, batches of ``batch_size``, at most ``epochs`` epochs, early
stopping after ``patience`` epochs without a lower validation loss (the best epoch's weights are
kept). Seeds come from ``config["seed"]`` (per fold), so the same config gives the same predictions.
"""

from __future__ import annotations

import copy
import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
from torch import nn

from e2h.decode.baselines import ChancePrior, EEGNet, fbcsp_lda, mne_csp_lda, wavelet_lda
from e2h.decode.conformer import BandConformer
from e2h.decode.features import ChannelBandStandardizer, CovarianceWhitener, FeatureSet
from e2h.decode.metrics import PROBA_PREFIX
from e2h.decode.splits import Fold, make_folds, split_kind

log = logging.getLogger(__name__)

DECODERS = ("conformer", "conformer_nossl", "conformer_power", "eegnet", "csp", "fbcsp",
            "wavelet_lda", "mne_csp", "chance")
NEURAL = ("conformer", "conformer_nossl", "conformer_power", "eegnet")
USES_EPOCHS = ("eegnet", "csp", "fbcsp", "mne_csp")


@dataclass
class CVResult:
    """Held-out predictions plus what MLflow wants: per-epoch curves and fold details."""

    predictions: pd.DataFrame
    keywords: list[str]
    metric_history: dict[str, list[float]] = field(default_factory=dict)
    best_epochs: list[int] = field(default_factory=list)
    split: str = "trial"
    fit_seconds: float = 0.0


def select_vocab(features: FeatureSet, vocab: str, config: Mapping[str, Any]) -> tuple[
        np.ndarray, list[str]]:
    """(trial mask, keywords of the problem): all keywords for "24", subset6 trials for "6"."""
    keywords = [str(k) for k in features.keywords]
    if str(vocab) != "6":
        present = sorted(set(features.y.tolist()))
        return np.ones(len(features.y), bool), [keywords[i] for i in present]
    subset = [k for k in config["vocabulary"]["subset6"] if k in keywords]
    names = np.array(keywords)[features.y]
    return np.isin(names, subset), subset


def _device(config: Mapping[str, Any]) -> torch.device:
    choice = config["decoder"].get("device", "auto")
    if choice == "auto":
        choice = "cuda" if torch.cuda.is_available() else "cpu"
    return torch.device(choice)


def _lr_lambda(warmup: int, total: int, lr: float, final_lr: float):
    """Multiplier of ``lr`` at each step: linear warm-up, then linear decay to final_lr."""
    floor = final_lr / lr

    def factor(step: int) -> float:
        if warmup > 0 and step < warmup:
            return (step + 1) / warmup
        span = max(total - warmup, 1)
        return max(floor, 1.0 - (1.0 - floor) * (step - warmup) / span)

    return factor


def tokenizer_of(name: str, config: Mapping[str, Any]) -> str | None:
    """The Conformer tokeniser a decoder uses (None for non-Conformers)."""
    if name == "conformer_power":
        return "power"
    if name in ("conformer", "conformer_nossl"):
        return config["decoder"]["conformer"].get("tokenizer", "covariance")
    return None


def uses_covariances(name: str, config: Mapping[str, Any]) -> bool:
    """Whether a decoder reads the band covariances (the Conformer's covariance tokeniser)."""
    return tokenizer_of(name, config) == "covariance"


def input_scaler(name: str, config: Mapping[str, Any]):
    """The per-fold input normaliser of a neural decoder (fitted on training trials only)."""
    if uses_covariances(name, config):
        return CovarianceWhitener(config["decoder"]["conformer"].get("whitening_shrinkage", 1e-3))
    return ChannelBandStandardizer(kept_axes=1 if name == "eegnet" else 2)


def build_neural(name: str, inputs: np.ndarray, n_outputs: int, sfreq: float,
                 config: Mapping[str, Any], scaler=None) -> nn.Module:
    """The untrained module for ``name`` given the scaled input arrays (trials, ...); a fitted
    :class:`CovarianceWhitener` seeds the covariance tokeniser's spatial filters."""
    cfg = config["decoder"]
    if name == "eegnet":
        e = cfg["eegnet"]
        return EEGNet(inputs.shape[1], inputs.shape[2], n_outputs, sfreq, f1=e["f1"],
                      depth=e["depth"], f2=e["f2"], dropout=e["dropout"])
    c = cfg["conformer"]
    common = dict(d_model=c["d_model"], n_heads=c["n_heads"], ffn_dim=c["ffn_dim"],
                  n_blocks=c["n_blocks"], dropout=c["dropout"], conv_kernel=c["conv_kernel"],
                  mask_ratio=c["mask_ratio"], pooling=c.get("pooling", "flatten"))
    if uses_covariances(name, config):
        n_filters = min(int(c.get("n_filters", 16)), inputs.shape[-1])
        init = None
        if isinstance(scaler, CovarianceWhitener):
            init = torch.from_numpy(scaler.initial_filters(n_filters))
        return BandConformer(inputs.shape[-1], inputs.shape[1], n_outputs,
                             tokenizer="covariance", n_filters=n_filters, init_filters=init,
                             **common)
    return BandConformer(inputs.shape[1], inputs.shape[2], n_outputs,
                         n_times=inputs.shape[3] if inputs.ndim == 4 else None,
                         tokenizer="power", **common)


def loss_weights(name: str, config: Mapping[str, Any]) -> tuple[float, float]:
    """(alpha, beta): conformer_nossl is the ablation with beta = 0; EEGNet is CE only."""
    c = config["decoder"]["conformer"]
    if name in ("conformer", "conformer_power"):
        return float(c["alpha"]), float(c["beta"])
    return (float(c["alpha"]) if name == "conformer_nossl" else 1.0), 0.0


def train_neural(model: nn.Module, X_train: np.ndarray, y_train: np.ndarray,
                 X_val: np.ndarray | None, y_val: np.ndarray | None, config: Mapping[str, Any],
                 seed: int, alpha: float = 1.0, beta: float = 0.0,
                 epochs: int | None = None) -> tuple[nn.Module, dict[str, list[float]], int]:
    """Train with early stopping on (X_val, y_val) if given, else for ``epochs`` epochs.

    Returns the model (best validation epoch's weights, eval mode), the per-epoch history
    (train_loss, train_acc, val_loss, val_acc) and the number of epochs of the kept weights.
    """
    cfg = config["decoder"]["train"]
    device = _device(config)
    torch.manual_seed(seed)
    shuffle = torch.Generator().manual_seed(seed)
    masks = torch.Generator().manual_seed(seed + 1)
    model = model.to(device)
    n_epochs = int(epochs or cfg["epochs"])
    batch = int(cfg["batch_size"])
    steps_per_epoch = max(1, -(-len(y_train) // batch))
    optimiser = torch.optim.AdamW(model.parameters(), lr=cfg["lr"],
                                  weight_decay=cfg["weight_decay"])
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimiser, _lr_lambda(int(cfg["warmup_steps"]), n_epochs * steps_per_epoch,
                              float(cfg["lr"]), float(cfg["final_lr"])))
    Xt, yt = torch.from_numpy(X_train).float(), torch.from_numpy(y_train).long()
    has_val = X_val is not None and len(X_val) > 0
    history: dict[str, list[float]] = {"train_loss": [], "train_acc": []}
    if has_val:
        history |= {"val_loss": [], "val_acc": []}
    best = (float("inf"), copy.deepcopy(model.state_dict()), n_epochs)
    waited = 0
    for epoch in range(n_epochs):
        model.train()
        total, correct, seen = 0.0, 0, 0
        for batch_idx in torch.randperm(len(yt), generator=shuffle).split(batch):
            if len(batch_idx) < 2 and len(yt) >= 2:  # BatchNorm needs two samples
                continue
            xb, yb = Xt[batch_idx].to(device), yt[batch_idx].to(device)
            logits = model(xb)
            ce = nn.functional.cross_entropy(logits, yb)
            loss = alpha * ce
            if beta > 0:
                loss = loss + beta * model.reconstruction_loss(xb, masks)
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            schedule.step()
            total += float(ce.detach()) * len(yb)
            correct += int((logits.argmax(1) == yb).sum())
            seen += len(yb)
        history["train_loss"].append(total / max(seen, 1))
        history["train_acc"].append(correct / max(seen, 1))
        if not has_val:
            continue
        val_loss, val_acc = evaluate(model, X_val, y_val, device)
        history["val_loss"].append(val_loss)
        history["val_acc"].append(val_acc)
        if val_loss < best[0] - 1e-6:
            best, waited = (val_loss, copy.deepcopy(model.state_dict()), epoch + 1), 0
        else:
            waited += 1
            if waited >= int(cfg["patience"]):
                break
    if has_val:
        model.load_state_dict(best[1])
    return model.eval(), history, best[2] if has_val else n_epochs


@torch.no_grad()
def predict_proba(model: nn.Module, X: np.ndarray, device: torch.device | None = None,
                  batch: int = 512) -> np.ndarray:
    device = device or next(model.parameters()).device
    model.eval()
    out = [torch.softmax(model(torch.from_numpy(X[i:i + batch]).float().to(device)), 1).cpu()
           for i in range(0, len(X), batch)]
    return torch.cat(out).numpy().astype(np.float64)


@torch.no_grad()
def evaluate(model: nn.Module, X: np.ndarray, y: np.ndarray,
             device: torch.device) -> tuple[float, float]:
    proba = predict_proba(model, X, device)
    loss = float(-np.log(np.clip(proba[np.arange(len(y)), y], 1e-12, None)).mean())
    return loss, float((proba.argmax(1) == y).mean())


def build_sklearn(name: str, n_classes: int, sfreq: float, config: Mapping[str, Any], seed: int):
    cfg = config["decoder"]
    if name == "csp":
        return fbcsp_lda([cfg["csp"]["band"]], sfreq, cfg["csp"]["n_components"],
                         cfg["csp"]["multiclass"])
    if name == "fbcsp":
        return fbcsp_lda(cfg["fbcsp"]["bands"], sfreq, cfg["fbcsp"]["n_components"],
                         cfg["fbcsp"]["multiclass"])
    if name == "wavelet_lda":
        return wavelet_lda()
    if name == "mne_csp":
        return mne_csp_lda(cfg["mne_csp"]["band"], sfreq, cfg["mne_csp"]["n_components"])
    if name == "chance":
        return ChancePrior(n_classes, seed)
    raise ValueError(f"unknown decoder {name!r}; choose from {DECODERS}")


def decoder_inputs(features: FeatureSet, name: str, config: Mapping[str, Any]) -> np.ndarray:
    """The array a decoder reads, trials first: epochs, band features, or band covariances
    with the baseline's stacked on axis 1 (trials, 1 or 2, bands, ch, ch)."""
    if name in USES_EPOCHS:
        if features.epochs is None:
            raise ValueError(f"decoder {name} needs the epochs array (features.save_epochs)")
        return features.epochs
    if uses_covariances(name, config):
        if features.cov is None:
            raise ValueError(f"decoder {name} needs band covariances (features.covariance)")
        parts = [features.cov] + ([features.rest_cov] if features.rest_cov is not None else [])
        return np.stack(parts, axis=1)
    return features.X


def _fit_predict(name: str, inputs: np.ndarray, y: np.ndarray, fold: Fold, n_classes: int,
                 sfreq: float, config: Mapping[str, Any], seed: int):
    """Fit on the fold's training part; return (test probabilities, history, best epoch)."""
    if name in NEURAL:
        scaler = input_scaler(name, config).fit(inputs[fold.train])
        train_x = scaler.transform(inputs[fold.train])
        torch.manual_seed(seed)  # the initial weights come from the fold's seed too
        model = build_neural(name, train_x, n_classes, sfreq, config, scaler)
        alpha, beta = loss_weights(name, config)
        model, history, best_epoch = train_neural(
            model, train_x, y[fold.train], scaler.transform(inputs[fold.val]), y[fold.val],
            config, seed, alpha, beta)
        return predict_proba(model, scaler.transform(inputs[fold.test])), history, best_epoch
    train = np.concatenate([fold.train, fold.val])
    model = build_sklearn(name, n_classes, sfreq, config, seed).fit(inputs[train], y[train])
    proba = np.zeros((len(fold.test), n_classes))
    proba[:, getattr(model, "classes_", np.arange(n_classes))] = model.predict_proba(
        inputs[fold.test])
    return proba, {}, 0


def as_feature_set(features: FeatureSet | Path | str) -> FeatureSet:
    return features if isinstance(features, FeatureSet) else FeatureSet.load(features)


def _vocab_arrays(features: FeatureSet, decoder: str, vocab: str, config: Mapping[str, Any]):
    """Trial mask, keywords, labels remapped to 0..K-1 and the decoder's inputs for ``vocab``."""
    keep, keywords = select_vocab(features, vocab, config)
    remap = {k: i for i, k in enumerate(keywords)}
    names = np.array([str(k) for k in features.keywords])[features.y[keep]]
    y = np.array([remap[n] for n in names], dtype=np.int64)
    return keep, keywords, y, decoder_inputs(features, decoder, config)[keep]


def run_cross_validation(features: FeatureSet | Path | str, decoder: str, vocab: str,
                         config: Mapping[str, Any]) -> CVResult:
    """Cross-validated held-out predictions of ``decoder`` for ``vocab`` ("6" or "24")."""
    if decoder not in DECODERS:
        raise ValueError(f"unknown decoder {decoder!r}; choose from {DECODERS}")
    features = as_feature_set(features)
    keep, keywords, y, inputs = _vocab_arrays(features, decoder, vocab, config)
    sessions = features.session[keep].astype(str)
    trial_ids = features.trial_id[keep].astype(str)
    dcfg = config["decoder"]
    seed = int(config["seed"])
    folds = make_folds(y, sessions, dcfg["n_folds"], dcfg["split"], dcfg["val_fraction"], seed)
    proba = np.zeros((len(y), len(keywords)))
    fold_of = np.full(len(y), -1)
    result = CVResult(pd.DataFrame(), keywords, split=split_kind(sessions, dcfg["split"]))
    started = time.perf_counter()
    for fold in folds:
        fold_proba, history, best_epoch = _fit_predict(
            decoder, inputs, y, fold, len(keywords), features.epochs_sfreq, config,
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
                   config: Mapping[str, Any]) -> pd.DataFrame:
    """Held-out predictions table (see the module docstring)."""
    return run_cross_validation(features, decoder, vocab, config).predictions


def fit_final(features: FeatureSet | Path | str, decoder: str, vocab: str,
              config: Mapping[str, Any], epochs: int | None = None) -> dict[str, torch.Tensor]:
    """A model trained on every trial of the vocabulary, as a flat dict of tensors.

    Neural decoders: their state_dict plus ``input_mean``/``input_scale`` (the standardiser),
    trained for ``epochs`` (use the folds' median best epoch). sklearn decoders: every fitted
    numpy attribute of the pipeline's steps (scaler statistics, CSP filters, LDA weights), so
    the file loads with ``torch.load(..., weights_only=True)``.
    """
    features = as_feature_set(features)
    keep, keywords, y, inputs = _vocab_arrays(features, decoder, vocab, config)
    seed = int(config["seed"])
    if decoder in NEURAL:
        scaler = input_scaler(decoder, config).fit(inputs)
        train_x = scaler.transform(inputs)
        torch.manual_seed(seed)
        model = build_neural(decoder, train_x, len(keywords), features.epochs_sfreq, config,
                             scaler)
        alpha, beta = loss_weights(decoder, config)
        model, _, _ = train_neural(model, train_x, y, None, None, config, seed, alpha, beta,
                                   epochs=epochs)
        state = {k: v.detach().cpu() for k, v in model.state_dict().items()}
        state |= {k: torch.from_numpy(v) for k, v in scaler.state().items()}
        return state
    model = build_sklearn(decoder, len(keywords), features.epochs_sfreq, config, seed)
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
                      config: Mapping[str, Any], state: Mapping[str, torch.Tensor] | None = None,
                      repeats: int = 20) -> float:
    """Median wall time (s, one thread as configured by the caller) of decoding one trial:
    input scaling + forward pass of the final model (neural decoders; ``state`` is its
    ``model.pt``), or ``predict_proba`` of the pipeline refitted on every trial (sklearn
    decoders, whose saved attributes are not a loadable estimator). Feature extraction (the
    wavelet transform of the epoch) is not included."""
    import time

    features = as_feature_set(features)
    _, keywords, y, inputs = _vocab_arrays(features, decoder, vocab, config)
    one = inputs[:1]
    if decoder in NEURAL:
        scaler = input_scaler(decoder, config).fit(inputs)
        model = build_neural(decoder, scaler.transform(inputs), len(keywords),
                             features.epochs_sfreq, config, scaler)
        if state is not None:
            model.load_state_dict({k: v for k, v in state.items()
                                   if k in model.state_dict()})

        def run() -> None:
            predict_proba(model, scaler.transform(one))
    else:
        model = build_sklearn(decoder, len(keywords), features.epochs_sfreq, config,
                              int(config["seed"])).fit(inputs, y)

        def run() -> None:
            model.predict_proba(one)
    run()
    times = []
    for _ in range(int(repeats)):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return float(np.median(times))
