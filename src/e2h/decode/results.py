"""One decoder's result folder (``results/eeg/sub-XX/vocab-V/DECODER/``): cross-validated
held-out predictions, the final model, the confusion matrix, learning curves and metrics.json
(the files of ``DECODER_FILES`` in ``workflow/rules/common.smk``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from e2h.decode.feature_set import FeatureSet
from e2h.decode.metrics import confusion_table, summarize
from e2h.decode.plots import plot_confusion, plot_learning_curves
from e2h.decode.settings import DecoderSettings
from e2h.decode.train import CVResult, fit_final, run_cross_validation
from e2h.io_utils import atomic_path, write_json

# The files of a result folder that MLflow keeps (model.pt is not logged).
LOGGED_FILES = ("predictions.tsv", "metrics.json", "confusion.tsv", "confusion.png",
                "learning_curves.png")


@dataclass(frozen=True)
class DecoderRun:
    """What one decoder's job produced: the cross-validation and its summary scores."""

    result: CVResult
    summary: dict[str, Any]  # metrics.summarize of the held-out predictions
    out: Path

    @property
    def logged_files(self) -> list[Path]:
        return [self.out / name for name in LOGGED_FILES]


def train_decoder(features: FeatureSet, decoder: str, vocab: str, subject: str,
                  settings: DecoderSettings, subset6: Sequence[str], seed: int,
                  out: Path) -> DecoderRun:
    """Cross-validate ``decoder`` on ``vocab``, fit its final model on every trial (for the
    folds' median best epoch) and write its result folder ``out``."""
    result = run_cross_validation(features, decoder, vocab, settings, subset6=subset6,
                                  seed=seed)
    summary = summarize(result.predictions)
    out.mkdir(parents=True, exist_ok=True)
    final_epochs = int(np.median(result.best_epochs)) if result.best_epochs else None
    state = fit_final(features, decoder, vocab, settings, subset6=subset6, seed=seed,
                      epochs=max(1, final_epochs) if final_epochs else None)
    with atomic_path(out / "model.pt") as tmp:
        torch.save(state, tmp)
    with atomic_path(out / "predictions.tsv") as tmp:
        result.predictions.to_csv(tmp, sep="\t", index=False, float_format="%.6g")
    confusion = confusion_table(result.predictions)
    with atomic_path(out / "confusion.tsv") as tmp:
        confusion.to_csv(tmp, sep="\t")
    title = f"sub-{subject} vocab-{vocab} {decoder}"
    with atomic_path(out / "confusion.png") as tmp:
        plot_confusion(confusion, tmp, title)
    with atomic_path(out / "learning_curves.png") as tmp:
        plot_learning_curves(result.metric_history, tmp, title)
    payload = {"subject": subject, "vocab": vocab, "decoder": decoder,
               "split": result.split, "best_epochs": result.best_epochs,
               "final_epochs": final_epochs, "fit_seconds": result.fit_seconds,
               "keywords": result.keywords, **summary}
    write_json(out / "metrics.json", payload)
    return DecoderRun(result=result, summary=summary, out=out)
