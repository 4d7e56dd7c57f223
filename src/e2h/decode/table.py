"""The paper's accuracy table over subjects (``results/eeg/accuracy_table.tsv`` + ``.md``) and
the confusion matrices pooled over subjects, from the decoders' result folders."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from e2h.decode.metrics import accuracy_table, confusion_table, render_markdown, summarize
from e2h.decode.plots import plot_confusion
from e2h.errors import E2HInputError
from e2h.io_utils import atomic_dir, atomic_path


@dataclass(frozen=True)
class AccuracyTable:
    """The table as written, and its input: one score row per predictions file."""

    table: pd.DataFrame
    scores: pd.DataFrame  # decoder, subject, vocab, top1, top3, n_classes


def write_pooled_confusions(pooled: dict[tuple[str, str], list[pd.DataFrame]],
                            folder: Path) -> None:
    """One confusion matrix (tsv + png) per (vocab, decoder), summed over subjects."""
    with atomic_dir(folder) as tmp:
        for (vocab, decoder), tables in sorted(pooled.items()):
            confusion = confusion_table(pd.concat(tables, ignore_index=True))
            stem = f"vocab-{vocab}_{decoder}"
            confusion.to_csv(tmp / f"{stem}.tsv", sep="\t")
            plot_confusion(confusion, tmp / f"{stem}.png",
                           f"{decoder}, {vocab} words, {len(tables)} subjects pooled")


def _read_oracle(path: Path) -> pd.DataFrame:
    oracle = pd.read_csv(path, sep="\t", dtype={"subject": str, "vocab": str})
    for column in ("subject", "vocab", "top1", "top3"):
        if column not in oracle.columns:
            raise E2HInputError(path, column, "column missing")
    return oracle


def write_accuracy_table(predictions: Sequence[Path], out: Path, oracle: Path | None = None,
                         rendered: Path | None = None,
                         pooled_dir: Path | None = None) -> AccuracyTable:
    """The accuracy table of the ``predictions.tsv`` files (each with its ``metrics.json``
    beside it) and ``oracle_accuracy.tsv`` when given, as TSV at ``out``, optionally as
    Markdown at ``rendered`` and with pooled confusion matrices under ``pooled_dir``."""
    rows, pooled = [], {}
    for path in predictions:
        meta_path = path.parent / "metrics.json"
        if not meta_path.is_file():
            raise E2HInputError(meta_path, "metrics.json", "missing beside the predictions")
        meta = json.loads(meta_path.read_text())
        try:
            table = pd.read_csv(path, sep="\t", dtype={"trial_id": str, "session": str})
        except (OSError, pd.errors.ParserError) as err:
            raise E2HInputError(path, "predictions", f"not a readable TSV ({err})") from None
        for column in ("true", "predicted", "fold"):
            if column not in table.columns:
                raise E2HInputError(path, column, "column missing")
        scores = summarize(table)
        pooled.setdefault((str(meta["vocab"]), meta["decoder"]), []).append(table)
        rows.append({"decoder": meta["decoder"], "subject": str(meta["subject"]),
                     "vocab": str(meta["vocab"]), "top1": scores["top1"],
                     "top3": scores["top3"], "n_classes": scores["n_classes"]})
    scores = pd.DataFrame(rows)
    table = accuracy_table(scores, _read_oracle(oracle) if oracle is not None else None)
    with atomic_path(out) as tmp:
        table.to_csv(tmp, sep="\t", index=False, float_format="%.4f")
    if rendered is not None:
        with atomic_path(rendered) as tmp:
            tmp.write_text(render_markdown(table))
    if pooled_dir is not None:
        write_pooled_confusions(pooled, pooled_dir)
    return AccuracyTable(table=table, scores=scores)
