"""Decoder metrics: top-k accuracy, chance tests, confusion matrices, the paper's table (the
figures are in :mod:`e2h.decode.plots`)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from scipy.stats import binomtest

from e2h.scoring import top_k_accuracy

__all__ = ["top_k_accuracy", "probability_matrix", "summarize", "confusion_table",
           "accuracy_table"]

PROBA_PREFIX = "p_"


def probability_matrix(predictions: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(proba (trials, K), true class index (trials,), keywords) from a predictions table."""
    columns = [c for c in predictions.columns if c.startswith(PROBA_PREFIX)]
    keywords = [c.removeprefix(PROBA_PREFIX) for c in columns]
    index = {k: i for i, k in enumerate(keywords)}
    y = predictions["true"].map(index).to_numpy()
    return predictions[columns].to_numpy(float), y, keywords


def binomial_p_value(n_correct: int, n_trials: int, chance: float) -> float:
    """One-sided exact binomial p-value of ``n_correct`` hits in ``n_trials`` when each trial
    is a hit with probability ``chance``: how likely a decoder at chance scores this well."""
    return float(binomtest(int(n_correct), int(n_trials), float(chance),
                           alternative="greater").pvalue)


def summarize(predictions: pd.DataFrame) -> dict[str, float]:
    """top1, top3 (held-out), n_trials, n_classes, chance levels for balanced classes, and
    ``p_top1``: the binomial p-value of the held-out top-1 against the larger of 1/K and the
    majority-class share (what always guessing the commonest keyword would score)."""
    proba, y, keywords = probability_matrix(predictions)
    k = len(keywords)
    top1 = top_k_accuracy(proba, y, 1)
    majority = float(np.bincount(y, minlength=k).max() / max(len(y), 1))
    return {"top1": top1, "top3": top_k_accuracy(proba, y, 3),
            "n_trials": int(len(y)), "n_classes": k, "n_folds": int(predictions["fold"].nunique()),
            "chance_top1": 1.0 / k, "chance_top3": min(3, k) / k, "majority_top1": majority,
            "p_top1": binomial_p_value(round(top1 * len(y)), len(y), max(1.0 / k, majority))}


def shows_top3(n_classes: int) -> bool:
    """Top-3 says something only with more than 3 classes (with ≤ 3 it is 100 % for anyone)."""
    return int(n_classes) > 3


def vocab_labels(n_classes: Mapping[str, int]) -> dict[str, str]:
    """Vocabulary code ("6"/"24") → its name by real size ("6 words", or "2 words" on a
    2-class recording); when both have the same size, ", subset6" / ", all words" tell them
    apart."""
    labels = {v: f"{int(n)} words" for v, n in n_classes.items()}
    if len(set(labels.values())) < len(labels):
        labels = {v: f"{label}, {'subset6' if v == '6' else 'all words'}"
                  for v, label in labels.items()}
    return labels


def confusion_table(predictions: pd.DataFrame) -> pd.DataFrame:
    """Counts, rows = true keyword, columns = predicted keyword (vocabulary order)."""
    _, _, keywords = probability_matrix(predictions)
    table = pd.crosstab(pd.Categorical(predictions["true"], keywords),
                        pd.Categorical(predictions["predicted"], keywords), dropna=False)
    table.index.name, table.columns.name = "true", "predicted"
    return table


def accuracy_table(scores: pd.DataFrame, oracle: pd.DataFrame | None = None) -> pd.DataFrame:
    """The paper's layout: one block of rows per decoder, subjects as columns, then mean and sd.

    scores: columns decoder, subject, vocab ("6"/"24"), top1, top3, n_classes. oracle
    (optional): columns subject, vocab, top1, top3 (oracle_accuracy.tsv), added as the block
    ``oracle``. Rows name a vocabulary by its real size (:func:`vocab_labels`), and top-3 rows
    are left out for vocabularies of at most 3 classes (:func:`shows_top3`).
    """
    n_classes = scores.astype({"vocab": str}).groupby("vocab")["n_classes"].max()
    labels = vocab_labels(n_classes.to_dict())
    frames = [scores[["decoder", "subject", "vocab", "top1", "top3"]]]
    if oracle is not None:
        frames.append(oracle.assign(decoder="oracle")[["decoder", "subject", "vocab", "top1",
                                                       "top3"]])
    long = pd.concat(frames, ignore_index=True).astype({"subject": str, "vocab": str})
    long = long[long["vocab"].isin(labels)]
    long = long.melt(id_vars=["decoder", "subject", "vocab"], value_vars=["top1", "top3"],
                     var_name="metric", value_name="accuracy")
    long = long[(long["metric"] == "top1") | long["vocab"].map(n_classes).map(shows_top3)]
    wide = long.pivot_table(index=["decoder", "vocab", "metric"], columns="subject",
                            values="accuracy", aggfunc="first")
    subjects = sorted(wide.columns)
    wide = wide[subjects]
    wide.columns = [f"sub-{s}" for s in subjects]
    wide["mean"] = wide.mean(axis=1)
    wide["sd"] = wide[[f"sub-{s}" for s in subjects]].std(axis=1, ddof=1)
    wide = wide.reset_index()
    wide.insert(1, "row", [f"Accuracy@Top-{m[-1]} ({labels[v]})"
                           for v, m in zip(wide["vocab"], wide["metric"], strict=True)])
    order = {d: i for i, d in enumerate(dict.fromkeys(list(scores["decoder"]) + ["oracle"]))}
    wide["_d"] = wide["decoder"].map(order)
    wide["_v"] = wide["vocab"].map({"6": 0, "24": 1}).fillna(2)
    wide = wide.sort_values(["_d", "_v", "metric"]).drop(columns=["_d", "_v", "vocab", "metric"])
    return wide.reset_index(drop=True)


def render_markdown(table: pd.DataFrame) -> str:
    """The accuracy table as Markdown in the paper's layout, with a ``mean ± sd`` column."""
    subjects = [c for c in table.columns if c.startswith("sub-")]
    header = ["decoder", "row", *subjects, "mean ± sd"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for _, row in table.iterrows():
        cells = [f"{100 * row[s]:.2f}" if pd.notna(row[s]) else "" for s in subjects]
        sd = "" if pd.isna(row["sd"]) else f" ± {100 * row['sd']:.2f}"
        lines.append("| " + " | ".join([str(row["decoder"]), str(row["row"]), *cells,
                                        f"{100 * row['mean']:.2f}{sd}"]) + " |")
    return "\n".join(lines) + "\n\nAccuracies in %, held-out predictions only.\n"
