"""Training and inference of the neural decoders (the Conformers, EEGNet).

AdamW (lr, weight decay), linear warm-up over ``warmup_steps`` then linear decay to
``final_lr`` at the last step, batches of ``batch_size`` — smaller where the training trials
would give fewer than ``min_batches_per_epoch`` batches (30 trials in batches of 32 would be one
optimiser step per epoch) —, at most ``epochs`` epochs, early stopping after ``patience`` epochs
without a lower validation loss (the best epoch's weights are kept). Every random choice
(initial weights, batch order, band masks) comes from the seed. With ``decoder.train.ensemble``
> 1 a decoder is that many networks trained apart, each from its own seed
(:func:`member_seed`), whose probabilities are averaged (:class:`SeedEnsemble`).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

from e2h.decode.settings import DecoderSettings


def device_of(settings: DecoderSettings) -> torch.device:
    """``decoder.device``: auto = CUDA when available, else CPU."""
    choice = settings.device
    if choice == "auto":
        choice = "cuda" if torch.cuda.is_available() else "cpu"
    return torch.device(choice)


MEMBER_SEED_STEP = 7919  # prime: under 1000 members no seed meets another fold's (seed + 1000 k)


def member_seed(seed: int, member: int) -> int:
    """The seed of an ensemble's ``member``-th network; member 0 keeps ``seed``, so an ensemble
    of one is the single network of the same seed."""
    return int(seed) + MEMBER_SEED_STEP * int(member)


class SeedEnsemble(nn.Module):
    """Networks of one architecture trained apart from different seeds, used as one decoder.

    ``forward(x)`` returns the log of the members' mean class probabilities, (batch, n_outputs):
    its softmax is that mean. Averaging seeds removes the part of a small training set's
    accuracy that is the draw of the initial weights and batches (on 45 real trials one seed
    to the next moves a Conformer by up to three trials).
    """

    def __init__(self, members: Sequence[nn.Module]):
        super().__init__()
        if not members:
            raise ValueError("an ensemble needs at least one member")
        self.members = nn.ModuleList(members)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        log_p = torch.stack([torch.log_softmax(m(x), 1) for m in self.members])
        return torch.logsumexp(log_p, 0) - math.log(len(self.members))


def _lr_lambda(warmup: int, total: int, lr: float, final_lr: float):
    """Multiplier of ``lr`` at each step: linear warm-up, then linear decay to final_lr."""
    floor = final_lr / lr

    def factor(step: int) -> float:
        if warmup > 0 and step < warmup:
            return (step + 1) / warmup
        span = max(total - warmup, 1)
        return max(floor, 1.0 - (1.0 - floor) * (step - warmup) / span)

    return factor


def batch_size_for(n_train: int, settings: DecoderSettings) -> int:
    """``train.batch_size``, or less so that ``n_train`` trials make at least
    ``train.min_batches_per_epoch`` batches (never below 2: BatchNorm needs two samples)."""
    cfg = settings.train
    per_batch = -(-int(n_train) // max(1, int(cfg.min_batches_per_epoch)))
    return max(2, min(int(cfg.batch_size), per_batch))


def train_neural(model: nn.Module, X_train: np.ndarray, y_train: np.ndarray,
                 X_val: np.ndarray | None, y_val: np.ndarray | None,
                 settings: DecoderSettings, seed: int, alpha: float = 1.0, beta: float = 0.0,
                 epochs: int | None = None) -> tuple[nn.Module, dict[str, list[float]], int]:
    """Train with early stopping on (X_val, y_val) if given, else for ``epochs`` epochs.

    Returns the model (best validation epoch's weights, eval mode), the per-epoch history
    (train_loss, train_acc, val_loss, val_acc) and the number of epochs of the kept weights.
    """
    cfg = settings.train
    device = device_of(settings)
    torch.manual_seed(seed)
    shuffle = torch.Generator().manual_seed(seed)
    masks = torch.Generator().manual_seed(seed + 1)
    model = model.to(device)
    n_epochs = int(epochs or cfg.epochs)
    batch = batch_size_for(len(y_train), settings)
    steps_per_epoch = max(1, -(-len(y_train) // batch))
    optimiser = torch.optim.AdamW(model.parameters(), lr=cfg.lr,
                                  weight_decay=cfg.weight_decay)
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimiser, _lr_lambda(int(cfg.warmup_steps), n_epochs * steps_per_epoch,
                              float(cfg.lr), float(cfg.final_lr)))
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
            if waited >= int(cfg.patience):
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
