"""Decoder metrics: top-k accuracy, confusion matrices, learning curves, the paper's table."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from e2h.synth.oracle import top_k_accuracy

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


def summarize(predictions: pd.DataFrame) -> dict[str, float]:
    """top1, top3 (held-out), n_trials, n_classes, chance levels for balanced classes."""
    proba, y, keywords = probability_matrix(predictions)
    k = len(keywords)
    return {"top1": top_k_accuracy(proba, y, 1), "top3": top_k_accuracy(proba, y, 3),
            "n_trials": int(len(y)), "n_classes": k, "n_folds": int(predictions["fold"].nunique()),
            "chance_top1": 1.0 / k, "chance_top3": min(3, k) / k}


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


ROW_LABELS = {("6", "top1"): "Accuracy@Top-1 (6 words)", ("6", "top3"): "Accuracy@Top-3 (6 words)",
              ("24", "top1"): "Accuracy@Top-1 (24 words)",
              ("24", "top3"): "Accuracy@Top-3 (24 words)"}


def accuracy_table(scores: pd.DataFrame, oracle: pd.DataFrame | None = None) -> pd.DataFrame:
    """The paper's layout: one block of rows per decoder, subjects as columns, then mean and sd.

    scores: columns decoder, subject, vocab ("6"/"24"), top1, top3. oracle (optional): columns
    subject, vocab, top1, top3 (oracle_accuracy.tsv), added as the block ``oracle``.
    """
    frames = [scores[["decoder", "subject", "vocab", "top1", "top3"]]]
    if oracle is not None:
        frames.append(oracle.assign(decoder="oracle")[["decoder", "subject", "vocab", "top1",
                                                       "top3"]])
    long = pd.concat(frames, ignore_index=True).astype({"subject": str, "vocab": str})
    long = long.melt(id_vars=["decoder", "subject", "vocab"], value_vars=["top1", "top3"],
                     var_name="metric", value_name="accuracy")
    wide = long.pivot_table(index=["decoder", "vocab", "metric"], columns="subject",
                            values="accuracy", aggfunc="first")
    subjects = sorted(wide.columns)
    wide = wide[subjects]
    wide.columns = [f"sub-{s}" for s in subjects]
    wide["mean"] = wide.mean(axis=1)
    wide["sd"] = wide[[f"sub-{s}" for s in subjects]].std(axis=1, ddof=1)
    wide = wide.reset_index()
    wide.insert(1, "row", [ROW_LABELS.get((v, m), f"Accuracy@{m} ({v} words)")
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
