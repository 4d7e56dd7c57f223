"""Cross-validation splits without leakage: test folds, and validation carved from training only.

* ``split = "session"`` (or ``"auto"`` with ≥ 2 sessions): leave-one-session-out — the model is
  always tested on a session it never saw, as a new day of use would be.
* ``split = "trial"`` (or ``"auto"`` with one session): stratified k-fold over trials.

For early stopping, a stratified ``val_fraction`` of each fold's *training* trials is held out
as validation; the test fold is never looked at.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.model_selection import StratifiedKFold


@dataclass(frozen=True)
class Fold:
    """Indices (into the trial arrays) of one fold."""

    index: int
    train: np.ndarray
    val: np.ndarray
    test: np.ndarray


def split_kind(sessions: np.ndarray, split: str) -> str:
    """"session" or "trial" for ``split`` in {auto, session, trial}."""
    if split == "auto":
        return "session" if len(np.unique(sessions)) >= 2 else "trial"
    if split == "session" and len(np.unique(sessions)) < 2:
        raise ValueError("decoder.split = session needs at least 2 sessions")
    return split


def _stratified_holdout(y: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """Boolean mask: ``fraction`` of each class (at least 1 where the class has ≥ 2 trials)."""
    held = np.zeros(len(y), dtype=bool)
    if fraction <= 0:
        return held
    for label in np.unique(y):
        members = np.flatnonzero(y == label)
        n_held = int(round(fraction * len(members)))
        n_held = min(max(n_held, 1 if len(members) >= 2 else 0), len(members) - 1)
        held[rng.permutation(members)[:n_held]] = True
    return held


def make_folds(y: np.ndarray, sessions: np.ndarray, n_folds: int, split: str = "auto",
               val_fraction: float = 0.15, seed: int = 0) -> list[Fold]:
    """Folds over trials (arrays of equal length ``n_trials``); every trial is tested once.

    With stratified k-fold, ``n_folds`` is capped at the smallest class count (≥ 2).
    """
    y = np.asarray(y)
    sessions = np.asarray(sessions).astype(str)
    rng = np.random.default_rng(seed)
    all_idx = np.arange(len(y))
    if split_kind(sessions, split) == "session":
        tests = [all_idx[sessions == s] for s in np.unique(sessions)]
    else:
        n = min(n_folds, int(np.bincount(np.unique(y, return_inverse=True)[1]).min()))
        if n < 2:
            raise ValueError("every class needs at least 2 trials for cross-validation")
        folds = StratifiedKFold(n_splits=n, shuffle=True, random_state=seed)
        tests = [test for _, test in folds.split(all_idx, y)]
    out = []
    for index, test in enumerate(tests):
        train_all = np.setdiff1d(all_idx, test)
        held = _stratified_holdout(y[train_all], val_fraction, rng)
        out.append(Fold(index, train=train_all[~held], val=train_all[held], test=np.sort(test)))
    return out
