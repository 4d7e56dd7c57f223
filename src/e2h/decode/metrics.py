"""Decoder metrics: top-k accuracy, confusion matrices, learning curves, the paper's table."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from e2h.scoring import top_k_accuracy

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["top_k_accuracy", "probability_matrix", "summarize", "confusion_table",
           "confusion_figure", "plot_confusion", "plot_learning_curves", "accuracy_table"]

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
    from scipy.stats import binomtest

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


def confusion_figure(table: pd.DataFrame, title: str = "") -> Figure:
    """A matplotlib Figure of ``table`` (counts from :func:`confusion_table`) as row shares."""
    import matplotlib.pyplot as plt

    rates = table.to_numpy(float) / np.maximum(table.to_numpy().sum(axis=1, keepdims=True), 1)
    size = 2.5 + 0.3 * len(table)
    fig, ax = plt.subplots(figsize=(size, size))
    image = ax.imshow(rates, vmin=0, vmax=1, cmap="viridis")
    ax.set_xticks(range(len(table.columns)), table.columns, rotation=90, fontsize=7)
    ax.set_yticks(range(len(table.index)), table.index, fontsize=7)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(title, fontsize=9)
    fig.colorbar(image, ax=ax, fraction=0.046, label="share of true class")
    fig.tight_layout()
    return fig


def plot_confusion(table: pd.DataFrame, path: Path | str, title: str = "") -> None:
    """Write :func:`confusion_figure` of ``table`` to ``path`` as PNG."""
    import matplotlib.pyplot as plt

    fig = confusion_figure(table, title)
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)


def plot_learning_curves(history: Mapping[str, Sequence[float]], path: Path | str,
                         title: str = "") -> None:
    """Loss and accuracy per epoch; one line per series in ``history`` (e.g. val_loss_fold0)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5))
    for name, series in sorted(history.items()):
        ax = axes[0] if "loss" in name else axes[1]
        ax.plot(np.arange(1, len(series) + 1), series, label=name, lw=1)
    for ax, label in zip(axes, ("loss", "accuracy"), strict=True):
        ax.set_xlabel("epoch")
        ax.set_ylabel(label)
        if ax.lines:
            ax.legend(fontsize=6)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)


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
