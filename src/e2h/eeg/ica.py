"""ICA with ICLabel: fit on a 1–100 Hz average-referenced copy, label, exclude, apply to 0.5–50 Hz.

* The fit copy is band-passed ``preprocess.ica.l_freq``–``h_freq`` (1–100 Hz, what ICLabel was
  trained on). Where the sampling rate cannot carry 100 Hz, the highest valid upper edge
  (0.45 · sfreq, e.g. 72 Hz at 160 Hz) is used and the note says so (log, report, labels file).
* Memory stays bounded: at most ``max_fit_s`` seconds enter the fit, taken as evenly spread
  stretches of every run, resampled to ``fit_sfreq`` when that is lower than the data rate.
* Picard with ``extended=True, ortho=False`` (extended infomax, faster) or extended infomax.
* ICLabel through mne-icalabel's ONNX backend gives the 7 class probabilities per component; a
  component is excluded when the probability of any class in ``reject_classes`` (eye blink,
  muscle artifact, heart beat) exceeds ``reject_threshold`` (0.9).
"""

from __future__ import annotations

import logging
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mne
import numpy as np
import pandas as pd

from e2h.eeg.preprocess import save_raw_fif
from e2h.eeg.settings import ICASettings
from e2h.errors import E2HInputError
from e2h.io_utils import atomic_path

log = logging.getLogger(__name__)

ICLABEL_CLASSES = ("brain", "muscle artifact", "eye blink", "heart beat", "line noise",
                   "channel noise", "other")


@dataclass
class FittedICA:
    ica: Any  # mne.preprocessing.ICA with .exclude set
    labels: pd.DataFrame  # component, 7 probabilities, label, excluded
    fit_raw: Any  # the 1–100 Hz copy used for the fit (for topographies/report)
    band: tuple[float, float]
    note: str


def ica_band(sfreq: float, cfg: ICASettings) -> tuple[tuple[float, float], str]:
    """The fit band and a note when the upper edge had to come down for this sampling rate."""
    l_freq, h_freq = float(cfg.l_freq), float(cfg.h_freq)
    ceiling = round(0.45 * sfreq, 1)
    if h_freq > ceiling:
        note = (f"sampling rate {sfreq:g} Hz cannot carry {h_freq:g} Hz: ICA fitted on "
                f"{l_freq:g}–{ceiling:g} Hz (ICLabel expects 1–100 Hz)")
        return (l_freq, ceiling), note
    return (l_freq, h_freq), ""


def _fit_copy(paths: Sequence[Path], cfg: ICASettings):
    raws = [mne.io.read_raw_fif(p, preload=False, verbose=False) for p in paths]
    rates = {p.name: r.info["sfreq"] for p, r in zip(paths, raws, strict=True)}
    if len(set(rates.values())) > 1:
        first = paths[0].name
        odd = next(n for n, s in rates.items() if s != rates[first])
        raise E2HInputError(paths[0].parent / odd, "sfreq",
                            f"{rates[odd]:g} Hz differs from {first} ({rates[first]:g} Hz); "
                            "set preprocess.resample_sfreq to bring runs to one rate")
    sfreq = raws[0].info["sfreq"]
    band, note = ica_band(sfreq, cfg)
    per_run = float(cfg.max_fit_s) / len(raws)
    pieces = []
    for raw in raws:
        duration = raw.n_times / sfreq
        if duration > per_run:  # evenly spread 10 stretches, so no part of the run dominates
            n_pieces = 10
            length = per_run / n_pieces
            starts = np.linspace(0, duration - length, n_pieces)
            crops = [raw.copy().crop(s, s + length, include_tmax=False).load_data(verbose=False)
                     for s in starts]
            raw = mne.concatenate_raws(crops, verbose=False)
        else:
            raw = raw.copy().load_data(verbose=False)
        raw.filter(*band, verbose=False)
        if cfg.fit_sfreq and sfreq > float(cfg.fit_sfreq) >= 2.2 * band[1]:
            raw.resample(float(cfg.fit_sfreq), verbose=False)
        pieces.append(raw)
    fit_raw = mne.concatenate_raws(pieces, verbose=False) if len(pieces) > 1 else pieces[0]
    fit_raw.set_eeg_reference("average", projection=False, verbose=False)
    return fit_raw, band, note


def fit_ica(paths: Sequence[Path], cfg: ICASettings, seed: int) -> FittedICA:
    """Fit, label and choose exclusions from the preprocessed runs at ``paths``."""
    # heavy: mne-icalabel (onnxruntime) takes seconds to import; only clean-subject fits ICA
    from mne_icalabel.iclabel import iclabel_label_components

    fit_raw, band, note = _fit_copy(paths, cfg)
    if note:
        log.warning(note)
    decim = max(1, int(np.ceil(fit_raw.n_times / int(cfg.fit_max_samples))))
    rank = data_rank(fit_raw.get_data()[:, ::decim])
    wanted = cfg.n_components
    n_components = min(int(wanted), rank) if wanted else rank
    method = cfg.method
    fit_params = {"extended": True, "ortho": False} if method == "picard" else {"extended": True}
    ica = mne.preprocessing.ICA(n_components=n_components,
                                method="picard" if method == "picard" else "infomax",
                                fit_params=fit_params, random_state=seed,
                                max_iter=int(cfg.max_iter), verbose=False)
    ica.fit(fit_raw, decim=decim, reject_by_annotation=True, verbose=False)
    probs = iclabel_label_components(fit_raw, ica, inplace=False, backend="onnx")
    labels = label_table(probs, cfg.reject_classes, float(cfg.reject_threshold))
    ica.exclude = labels.index[labels["excluded"]].tolist()
    ica.labels_ = {cls: labels.index[labels["label"] == cls].tolist() for cls in ICLABEL_CLASSES}
    return FittedICA(ica=ica, labels=labels, fit_raw=fit_raw, band=band, note=note)


def data_rank(data: np.ndarray, tol: float = 1e-6) -> int:
    """Numerical rank of (n_channels, n_samples) data from its covariance spectrum: the average
    reference and each interpolated channel remove one dimension."""
    eig = np.linalg.eigvalsh(np.cov(data))
    return int(np.sum(eig > tol * eig.max()))


def label_table(probs: np.ndarray, reject_classes: Sequence[str], threshold: float) -> pd.DataFrame:
    """One row per component: the 7 ICLabel probabilities, the top label, and the exclusion."""
    unknown = sorted(set(reject_classes) - set(ICLABEL_CLASSES))
    if unknown:
        raise ValueError(f"preprocess.ica.reject_classes: unknown ICLabel classes {unknown}")
    table = pd.DataFrame(probs, columns=list(ICLABEL_CLASSES))
    table.index.name = "component"
    table["label"] = [ICLABEL_CLASSES[i] for i in probs.argmax(axis=1)]
    rejected = table[list(reject_classes)]
    table["excluded"] = (rejected > threshold).any(axis=1)
    table["reason"] = [rejected.columns[row.argmax()] if ex else "" for row, ex in
                       zip(rejected.to_numpy(), table["excluded"], strict=True)]
    return table


def excluded_counts(labels: pd.DataFrame, reject_classes: Sequence[str]) -> dict[str, int]:
    return {cls: int(((labels["reason"] == cls) & labels["excluded"]).sum())
            for cls in reject_classes}


def apply_ica(prep_fifs: Sequence[Path], prep_events: Sequence[Path],
              ica: mne.preprocessing.ICA,
              band: tuple[float, float], out_fif: Path, out_events: Path) -> dict[str, Any]:
    """Band-pass every run to ``band`` (0.5–50 Hz), remove the excluded components, and write
    one concatenated cleaned raw plus its events (onsets on the concatenated time axis).

    Runs are cleaned one at a time and staged as FIF, then concatenated lazily while saving, so
    memory stays at about one run.
    """
    staging = Path(tempfile.mkdtemp(prefix=".apply-", dir=Path(out_fif).parent))
    try:
        staged, tables, offset = [], [], 0.0
        for i, (fif, events_tsv) in enumerate(zip(prep_fifs, prep_events, strict=True)):
            raw = mne.io.read_raw_fif(fif, preload=True, verbose=False)
            raw.filter(*band, verbose=False)
            ica.apply(raw, verbose=False)
            part = staging / f"run{i:03d}_raw.fif"
            raw.save(part, fmt="single", overwrite=True, verbose=False)
            events = pd.read_csv(events_tsv, sep="\t", dtype={"session": str, "run": str})
            events["onset"] = events["onset"] + offset
            tables.append(events)
            offset += raw.n_times / raw.info["sfreq"]
            staged.append(part)
            del raw
        parts = [mne.io.read_raw_fif(p, preload=False, verbose=False) for p in staged]
        clean = mne.concatenate_raws(parts, verbose=False) if len(parts) > 1 else parts[0]
        save_raw_fif(clean, out_fif)
        events = pd.concat(tables, ignore_index=True)
        with atomic_path(out_events) as tmp:
            events.to_csv(tmp, sep="\t", index=False)
        return {"n_runs": len(staged), "duration_s": offset, "n_trials": len(events)}
    finally:
        shutil.rmtree(staging, ignore_errors=True)
