"""Decoder figures: confusion matrices (row shares) and learning curves."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure


def confusion_figure(table: pd.DataFrame, title: str = "") -> Figure:
    """A matplotlib Figure of ``table`` (counts from :func:`confusion_table`) as row shares."""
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
    fig = confusion_figure(table, title)
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)


def plot_learning_curves(history: Mapping[str, Sequence[float]], path: Path | str,
                         title: str = "") -> None:
    """Loss and accuracy per epoch; one line per series in ``history`` (e.g. val_loss_fold0)."""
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
