"""Decoding section of the per-subject report: accuracies, confusion matrices, learning curves.

Input: the decoder stage's result folders of one subject (``results/eeg/sub-XX/vocab-V/DECODER/``
with ``metrics.json``, ``predictions.tsv`` and ``learning_curves.png``, as ``e2h decode train``
writes them) and, for synthetic data, the oracle table (``oracle_accuracy.tsv``: subject, vocab,
top1, top3[, n_trials]). Output: one :class:`~e2h.report.ReportFragment` titled "Decoding" with

* a table of held-out top-1/top-3 per decoder for 6 and 24 words, with trial counts, the split
  kind, the chance level (from ``metrics.json``) and the oracle row when given;
* per vocabulary, the confusion matrix of the Conformer and of the best other decoder (by top-1),
  re-plotted from ``predictions.tsv``;
* per vocabulary, the Conformer's learning curves (``learning_curves.png``: the per-epoch history
  is not kept on disk by ``e2h decode train``, only this figure).

Reading and checking the files happens in the ``read_*`` functions; the rest is pure.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from e2h.decode.metrics import PROBA_PREFIX, confusion_table, shows_top3, vocab_labels
from e2h.decode.plots import confusion_figure
from e2h.decode.registry import featured_decoder
from e2h.errors import E2HInputError
from e2h.reporting import ReportFragment

TITLE = "Decoding"
ORDER = 30  # after Dataset (10), Preprocessing (20) and Preprocessing vs ground truth (25)
FEATURED = featured_decoder().name  # the Conformer: confusion matrix and learning curves
VOCABS = ("6", "24")
ORACLE_ROW = "oracle"
CHANCE_ROW = "chance level"
METRICS_FIELDS = ("subject", "vocab", "decoder", "split", "top1", "top3", "n_trials",
                  "chance_top1", "chance_top3")
PREDICTION_COLUMNS = ("true", "predicted")
ORACLE_COLUMNS = ("subject", "vocab", "top1", "top3")
LEARNING_CURVES = "learning_curves.png"


@dataclass(frozen=True)
class DecoderResult:
    """One decoder's result folder and its ``metrics.json`` (checked to hold METRICS_FIELDS)."""

    folder: Path
    metrics: dict[str, Any]

    @property
    def decoder(self) -> str:
        return str(self.metrics["decoder"])

    @property
    def vocab(self) -> str:
        return str(self.metrics["vocab"])


# --- reading (the I/O edge) -------------------------------------------------------------------


def read_decoder_result(folder: Path | str) -> DecoderResult:
    """``folder/metrics.json`` of one decoder run; E2HInputError if missing or incomplete."""
    path = Path(folder) / "metrics.json"
    if not path.is_file():
        raise E2HInputError(path, "metrics.json",
                            "missing (run `e2h decode train` for this folder)")
    try:
        metrics = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise E2HInputError(path, "metrics.json", f"not JSON ({err})") from None
    if not isinstance(metrics, dict):
        raise E2HInputError(path, "metrics.json", "not a JSON object")
    for name in METRICS_FIELDS:
        if name not in metrics:
            raise E2HInputError(path, name, "field missing")
    if str(metrics["vocab"]) not in VOCABS:
        raise E2HInputError(path, "vocab", f"{metrics['vocab']!r} is not one of {VOCABS}")
    return DecoderResult(Path(folder), metrics)


def read_predictions(folder: Path) -> pd.DataFrame:
    """``folder/predictions.tsv`` with its ``true``, ``predicted`` and ``p_<keyword>`` columns."""
    path = folder / "predictions.tsv"
    if not path.is_file():
        raise E2HInputError(path, "predictions.tsv", "missing")
    try:
        predictions = pd.read_csv(path, sep="\t", dtype={"trial_id": str, "session": str,
                                                         "true": str, "predicted": str})
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as err:
        raise E2HInputError(path, "predictions", f"not a readable TSV ({err})") from None
    for column in PREDICTION_COLUMNS:
        if column not in predictions.columns:
            raise E2HInputError(path, column, "column missing")
    if not any(c.startswith(PROBA_PREFIX) for c in predictions.columns):
        raise E2HInputError(path, f"{PROBA_PREFIX}<keyword>", "no probability columns")
    return predictions


def read_oracle(path: Path | str, subject: str) -> pd.DataFrame:
    """The oracle table's rows of ``subject`` (columns ORACLE_COLUMNS, ``n_trials`` if given)."""
    path = Path(path)
    try:
        oracle = pd.read_csv(path, sep="\t", dtype={"subject": str, "vocab": str})
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as err:
        raise E2HInputError(path, "oracle", f"not a readable TSV ({err})") from None
    for column in ORACLE_COLUMNS:
        if column not in oracle.columns:
            raise E2HInputError(path, column, "column missing")
    rows = oracle[oracle["subject"] == str(subject)]
    if rows.empty:
        raise E2HInputError(path, "subject", f"no row for subject {subject!r}")
    return rows.reset_index(drop=True)


def learning_curves_file(result: DecoderResult) -> Path:
    """``learning_curves.png`` of a decoder folder (``e2h decode train`` keeps no per-epoch
    table)."""
    path = result.folder / LEARNING_CURVES
    if not path.is_file():
        raise E2HInputError(path, LEARNING_CURVES, "missing (written by `e2h decode train`)")
    return path


def read_subject_results(subject: str, decoder_dirs: Sequence[Path | str]) -> list[DecoderResult]:
    """Every folder's result; each must belong to ``subject`` and be a distinct vocab × decoder."""
    results: list[DecoderResult] = []
    seen: set[tuple[str, str]] = set()
    for folder in decoder_dirs:
        result = read_decoder_result(folder)
        path = result.folder / "metrics.json"
        if str(result.metrics["subject"]) != str(subject):
            raise E2HInputError(path, "subject",
                                f"{result.metrics['subject']!r}, expected {subject!r}")
        if (result.vocab, result.decoder) in seen:
            raise E2HInputError(path, "decoder",
                                f"vocab-{result.vocab} {result.decoder} given twice")
        seen.add((result.vocab, result.decoder))
        results.append(result)
    if not results:
        raise ValueError("no decoder result folder given")
    return results


# --- pure assembly ----------------------------------------------------------------------------


def _score_rows(results: Sequence[DecoderResult], oracle: pd.DataFrame | None) -> pd.DataFrame:
    """Long table (decoder, vocab, split, top1, top3, n_trials): decoders, oracle, chance."""
    rows = [{"decoder": r.decoder, "vocab": r.vocab, "split": str(r.metrics["split"]),
             "top1": float(r.metrics["top1"]), "top3": float(r.metrics["top3"]),
             "n_trials": int(r.metrics["n_trials"]),
             "p_top1": float(r.metrics.get("p_top1", float("nan")))} for r in results]
    if oracle is not None:
        rows += [{"decoder": ORACLE_ROW, "vocab": str(o["vocab"]), "split": "",
                  "top1": float(o["top1"]), "top3": float(o["top3"]),
                  "n_trials": o.get("n_trials", pd.NA), "p_top1": float("nan")}
                 for _, o in oracle.iterrows()]
    chance: dict[str, DecoderResult] = {}
    for r in results:
        chance.setdefault(r.vocab, r)
    rows += [{"decoder": CHANCE_ROW, "vocab": v, "split": "",
              "top1": float(r.metrics["chance_top1"]), "top3": float(r.metrics["chance_top3"]),
              "n_trials": pd.NA, "p_top1": float("nan")} for v, r in chance.items()]
    return pd.DataFrame(rows)


def scores_table(results: Sequence[DecoderResult],
                 oracle: pd.DataFrame | None = None) -> pd.DataFrame:
    """One row per decoder (input order), then ``oracle`` (when given) and ``chance level``.

    Columns: decoder, split, then per vocabulary present ("6" before "24"), named by its real
    size L (e.g. "6 words", or "2 words" on a 2-class recording; see
    :func:`~e2h.decode.metrics.vocab_labels`): ``top-1 (L)``, ``p vs chance (L)`` (one-sided
    binomial p-value of the top-1, from ``metrics.json``), ``top-3 (L)`` (only with more than 3
    classes) and ``trials (L)``. ``oracle``: rows of one subject from :func:`read_oracle`.
    Missing cells (e.g. trials of the chance row) are NA.
    """
    long = _score_rows(results, oracle)
    n_classes = {}
    for r in results:
        n_classes.setdefault(r.vocab, int(r.metrics.get("n_classes") or _classes_from(r)))
    labels = vocab_labels(n_classes)
    table = pd.DataFrame({"decoder": list(dict.fromkeys(long["decoder"]))})
    splits = long.groupby("decoder", sort=False)["split"].agg(
        lambda s: "/".join(dict.fromkeys(x for x in s if x)))
    table["split"] = table["decoder"].map(splits)
    for vocab in (v for v in VOCABS if v in labels):
        part = long[long["vocab"] == vocab].set_index("decoder")
        label = labels[vocab]
        table[f"top-1 ({label})"] = table["decoder"].map(part["top1"])
        table[f"p vs chance ({label})"] = table["decoder"].map(part["p_top1"])
        if shows_top3(n_classes[vocab]):
            table[f"top-3 ({label})"] = table["decoder"].map(part["top3"])
        table[f"trials ({label})"] = table["decoder"].map(part["n_trials"]).astype("Int64")
    return table


def _classes_from(result: DecoderResult) -> int:
    """Class count of a metrics.json without ``n_classes``: from its balanced chance level."""
    return round(1.0 / float(result.metrics["chance_top1"]))


def display_table(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` with its integer (Int64) columns and p-values as text, missing cells empty,
    for HTML."""
    shown = table.copy()
    for column in shown.columns:
        if isinstance(shown[column].dtype, pd.Int64Dtype):
            shown[column] = ["" if pd.isna(v) else str(int(v)) for v in shown[column]]
        elif column.startswith("p vs chance"):
            shown[column] = ["" if pd.isna(v) else f"{v:.2g}" for v in shown[column]]
    return shown


def shown_decoders(results: Sequence[DecoderResult], vocab: str) -> list[DecoderResult]:
    """The featured decoder (the Conformer) of ``vocab`` (if run) and the best other decoder by
    top-1 (first on ties)."""
    of_vocab = [r for r in results if r.vocab == vocab]
    conformer = [r for r in of_vocab if r.decoder == FEATURED]
    others = [r for r in of_vocab if r.decoder != FEATURED]
    best = [max(others, key=lambda r: float(r.metrics["top1"]))] if others else []
    return conformer + best


def _confusion_caption(result: DecoderResult) -> str:
    m = result.metrics
    return (f"{result.decoder}, {result.vocab} words: top-1 {float(m['top1']):.3f} "
            f"(chance {float(m['chance_top1']):.3f}), top-3 {float(m['top3']):.3f}; "
            f"{int(m['n_trials'])} held-out trials, {m['split']}-wise folds. "
            "Rows: true keyword, share of its trials per predicted keyword.")


def _table_caption(results: Sequence[DecoderResult], with_oracle: bool) -> str:
    splits = ", ".join(sorted({str(r.metrics["split"]) for r in results}))
    caption = (f"Held-out accuracy (cross-validated, split by {splits}: every trial predicted by "
               "a model that never saw it). Chance level: balanced classes. p vs chance: "
               "one-sided exact binomial test of the top-1 hits against the larger of 1/K and "
               "the commonest keyword's share; p < 0.05 means distinguishable from chance. "
               "Top-3 is shown only for more than 3 keywords (it is 100 % for any decoder "
               "otherwise).")
    if with_oracle:
        caption += (" Oracle: classifier that knows the injected patterns, on artefact-free "
                    "held-out trials (the ceiling).")
    return caption


def build_decoding_fragment(subject: str, decoder_dirs: Sequence[Path | str],
                            oracle_path: Path | str | None = None) -> ReportFragment:
    """The "Decoding" fragment of ``subject`` from its decoder result folders.

    Args:
        subject: the subject label (``01``); every ``metrics.json`` must name it.
        decoder_dirs: result folders ``.../vocab-V/DECODER/`` (any vocab × decoder, each once).
        oracle_path: ``oracle_accuracy.tsv`` of a synthetic dataset, or None.
    Raises:
        E2HInputError: a folder lacks ``metrics.json`` / ``predictions.tsv`` (or the Conformer's
            ``learning_curves.png``), or a file lacks a field or column.
    """
    results = read_subject_results(subject, decoder_dirs)
    oracle = read_oracle(oracle_path, subject) if oracle_path is not None else None
    vocabs = [v for v in VOCABS if any(r.vocab == v for r in results)]
    confusions = [(r, confusion_table(read_predictions(r.folder)))
                  for v in vocabs for r in shown_decoders(results, v)]
    curves = [(r, learning_curves_file(r)) for v in vocabs for r in results
              if r.vocab == v and r.decoder == FEATURED]

    fragment = ReportFragment(title=TITLE, order=ORDER)
    fragment.add_table(display_table(scores_table(results, oracle)), "accuracy",
                       "Accuracy per decoder", _table_caption(results, oracle is not None),
                       na_rep="")
    for result, table in confusions:
        fragment.add_figure(confusion_figure(table, f"sub-{subject} vocab-{result.vocab} "
                                                    f"{result.decoder}"),
                            f"confusion_vocab{result.vocab}_{result.decoder}",
                            f"Confusion matrix, {result.vocab} words: {result.decoder}",
                            _confusion_caption(result))
    for result, path in curves:
        best = ", ".join(str(e) for e in result.metrics.get("best_epochs") or []) or "n/a"
        fragment.add_image_file(path, f"learning_curves_vocab{result.vocab}",
                                f"Learning curves, {result.vocab} words: {result.decoder}",
                                "Loss and accuracy per epoch, one line per fold; best "
                                f"(early-stopping) epoch per fold: {best}.")
    return fragment
