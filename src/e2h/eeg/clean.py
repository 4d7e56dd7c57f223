"""One subject's cleaning (``e2h eeg clean-subject``): ICA + ICLabel fitted over its
preprocessed runs, applied with the final band-pass, and written as the stage's contract files
(:func:`e2h.paths.preprocess_outputs`: cleaned raw, events, ICA, labels, summary, report)."""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mne

from e2h.eeg.ica import FittedICA, apply_ica, excluded_counts, fit_ica
from e2h.eeg.preprocess_report import preprocessing_fragment
from e2h.eeg.settings import PreprocessSettings, ReportSettings
from e2h.io_utils import atomic_path, write_json
from e2h.paths import preprocess_outputs

log = logging.getLogger(__name__)

PREP_FIF = "_proc-prep_raw.fif"


@dataclass(frozen=True)
class CleanedSubject:
    """What was done to one subject (the summary JSON and what MLflow logs)."""

    summary: dict[str, Any]  # preprocess_summary.json
    fitted: FittedICA
    counts: dict[str, int]  # reject class → components removed
    bads: dict[str, dict[str, str]]  # recording → channel → reason
    line_freq: float
    timings: dict[str, float]  # s


def _sibling(fif: Path, suffix: str) -> Path:
    """The preprocessed run's summary / events file beside its FIF."""
    return fif.with_name(fif.name.replace(PREP_FIF, suffix))


def clean_subject(subject: str, runs: Sequence[Path], out_dir: Path,
                  preprocess: PreprocessSettings, report: ReportSettings,
                  seed: int) -> CleanedSubject:
    """Fit ICA on the preprocessed ``runs`` (``*_proc-prep_raw.fif``, their summary and events
    beside them), apply it with the ``preprocess`` band-pass, and write every output of the
    subject under ``out_dir`` (``results/eeg/sub-XX``)."""
    out = preprocess_outputs(out_dir, subject)
    summaries = [json.loads(_sibling(f, "_proc-prep_summary.json").read_text()) for f in runs]
    events = [_sibling(f, "_proc-prep_events.tsv") for f in runs]
    started = time.perf_counter()
    fitted = fit_ica(runs, preprocess.ica, seed)
    fit_s = time.perf_counter() - started
    out_dir.mkdir(parents=True, exist_ok=True)
    with atomic_path(out["ica"]) as tmp:
        target = tmp.with_name(tmp.stem + "-ica.fif")
        fitted.ica.save(target, overwrite=True, verbose=False)
        target.replace(tmp)
    labels = fitted.labels.copy()
    labels["ica_band_hz"] = f"{fitted.band[0]:g}-{fitted.band[1]:g}"
    with atomic_path(out["labels"]) as tmp:
        labels.round(4).to_csv(tmp, sep="\t")
    t0 = time.perf_counter()
    applied = apply_ica(runs, events, fitted.ica, preprocess.band, out["clean"], out["events"])
    apply_s = time.perf_counter() - t0

    counts = excluded_counts(fitted.labels, preprocess.ica.reject_classes)
    bads = {s["recording"]: s["bad_channels"] for s in summaries}
    line_freq = summaries[0]["line_freq"]
    clean = mne.io.read_raw_fif(out["clean"], preload=False, verbose=False)
    first = clean.copy().crop(0, min(clean.times[-1], summaries[0]["duration_s"] - 1))
    fragment = preprocessing_fragment(summaries[0], first.load_data(verbose=False), bads,
                                      fitted, counts, preprocess.ica.reject_threshold,
                                      report.psd_fmax)
    fragment.save(out["report"])

    timings = {"fit_ica_s": fit_s, "apply_s": apply_s,
               **{f"{k}_total": sum(s["timings"][k] for s in summaries)
                  for k in summaries[0]["timings"]}}
    summary = {"subject": subject, "n_components": int(fitted.ica.n_components_),
               "excluded": fitted.ica.exclude, "excluded_by_class": counts,
               "ica_band_hz": list(fitted.band), "ica_note": fitted.note,
               "bad_channels": bads, "timings": timings, **applied}
    write_json(out["summary"], summary)
    log.info("sub-%s: removed %s, bad %s", subject, counts, bads)
    return CleanedSubject(summary=summary, fitted=fitted, counts=counts, bads=bads,
                          line_freq=line_freq, timings=timings)
