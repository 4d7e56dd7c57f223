"""The subject model: EEG trials of an intended keyword that the decoder never trained on.

A decoder's ``predictions.tsv`` holds, for every recorded trial, the probabilities that the
cross-validation fold which held the trial out gave it (``p_<keyword>`` columns, ``true``). An
attempt of intent *k* draws one of the recorded trials of *k*, without replacement inside an
episode (a subject does not produce the same trial twice; the pool is reshuffled when an episode
uses every trial of *k*), and hands its probability vector to the retry strategy. Trials are real
held-out decoder outputs, so per-attempt accuracy equals the decoder's held-out accuracy.

A synthetic subject's fresh trials (:mod:`e2h.closedloop.fresh`) come in the same form, with the
``decoder`` that decoded them and the SNR increase ``level_db`` they were drawn at: an attempt
then draws from its adaptation level.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from e2h.decode.metrics import PROBA_PREFIX
from e2h.errors import E2HInputError


@dataclass(frozen=True)
class TrialPool:
    """Held-out probability vectors per intended keyword.

    Attributes:
        keywords: the decoder's classes, in probability-column order (K,).
        proba: per keyword, an array (n_trials_k, K) of held-out probabilities.
        trial_ids: per keyword, the trials' ids (n_trials_k,).
    """

    keywords: tuple[str, ...]
    proba: dict[str, np.ndarray]
    trial_ids: dict[str, np.ndarray]
    level_db: dict[str, np.ndarray] | None = None  # per keyword (n_trials_k,); None: all 0

    @classmethod
    def from_predictions(cls, path: Path | str, decoder: str | None = None) -> TrialPool:
        """The trials of a predictions table (only ``decoder``'s rows when it has a
        ``decoder`` column, as fresh trials do)."""
        path = Path(path)
        try:
            table = pd.read_csv(path, sep="\t")
        except (OSError, pd.errors.ParserError) as err:
            raise E2HInputError(path, "<file>", f"not a readable predictions table ({err})"
                                ) from None
        if decoder is not None and "decoder" in table.columns:
            table = table[table["decoder"] == decoder]
            if table.empty:
                raise E2HInputError(path, "decoder", f"no trials of {decoder!r}")
        columns = [c for c in table.columns if c.startswith(PROBA_PREFIX)]
        if not columns:
            raise E2HInputError(path, f"{PROBA_PREFIX}<keyword>", "no probability columns")
        if "true" not in table.columns:
            raise E2HInputError(path, "true", "missing column")
        keywords = tuple(c.removeprefix(PROBA_PREFIX) for c in columns)
        unknown = sorted(set(table["true"]) - set(keywords))
        if unknown:
            raise E2HInputError(path, "true", f"keywords {unknown} have no probability column")
        values = table[columns].to_numpy(float)
        if not np.isfinite(values).all():
            row = int(np.argwhere(~np.isfinite(values))[0][0])
            raise E2HInputError(path, f"row {row}", "non-finite probability")
        ids = (table["trial_id"].astype(str).to_numpy() if "trial_id" in table.columns
               else np.arange(len(table)).astype(str))
        truth = table["true"].to_numpy()
        proba = {k: values[truth == k] for k in keywords}
        trial_ids = {k: ids[truth == k] for k in keywords}
        levels = None
        if "level_db" in table.columns:
            level = table["level_db"].to_numpy(float)
            levels = {k: level[truth == k] for k in keywords}
        return cls(keywords, proba, trial_ids, levels)

    def intents(self) -> list[str]:
        """Keywords with at least one recorded trial."""
        return [k for k in self.keywords if len(self.proba[k])]

    def sampler(self, intent: str, rng: np.random.Generator) -> TrialSampler:
        if intent not in self.proba or not len(self.proba[intent]):
            raise KeyError(f"no recorded trial of {intent!r}")
        levels = (self.level_db[intent] if self.level_db is not None
                  else np.zeros(len(self.proba[intent])))
        return TrialSampler(self.proba[intent], self.trial_ids[intent], rng, levels)

    def levels(self) -> list[float]:
        """The adaptation levels (dB) the pool has trials at."""
        if self.level_db is None:
            return [0.0]
        return sorted({float(v) for values in self.level_db.values() for v in values})


class TrialSampler:
    """Draws one intent's trials without replacement, reshuffling when all were used; at an
    adaptation level, from that level's trials (the highest level the pool has up to it)."""

    def __init__(self, proba: np.ndarray, trial_ids: np.ndarray, rng: np.random.Generator,
                 level_db: np.ndarray | None = None):
        self._proba, self._ids, self._rng = proba, trial_ids, rng
        self._level = np.zeros(len(proba)) if level_db is None else np.asarray(level_db, float)
        self._order: dict[float, list[int]] = {}

    def draw(self, level_db: float = 0.0) -> tuple[str, np.ndarray]:
        """(trial id, probabilities (K,)) of the next trial at ``level_db``."""
        available = self._level[self._level <= level_db + 1e-9]
        level = float(available.max()) if len(available) else float(self._level.min())
        if not self._order.get(level):
            mine = np.flatnonzero(np.isclose(self._level, level))
            self._order[level] = list(mine[self._rng.permutation(len(mine))])
        index = self._order[level].pop()
        return str(self._ids[index]), self._proba[index]
