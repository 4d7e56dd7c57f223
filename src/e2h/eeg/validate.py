"""Preprocessing measured against the synthetic ground truth (``derivatives/synth``).

Per run, with ``truth`` = the artefact-free copy processed like the output (0.5–50 Hz band-pass,
average reference), ``before`` = the recorded data processed the same way without any cleaning,
and ``after`` = the pipeline's cleaned data; on the truth's good channels:

* ``line_db_before`` / ``line_db_after``: median-channel power at the mains frequency (dB re
  1 µV²/Hz) of the raw recording and of the cleaned data, and their difference;
* ``eye_variance_removed``: 1 − Σ(after − truth)² / Σ(before − truth)² at frontal channels
  (y > 6 cm) during blinks and saccades (onset − 0.1 s to offset + 0.2 s);
* ``corr_before`` / ``corr_after``: median over channels of the correlation with the truth;
* per injected source kind (blink, saccade, left/right muscle, cardiac): the ICA component whose
  pattern correlates best with the true topography, its |r|, ICLabel label and whether it was
  excluded; "found" = |r| ≥ 0.8 and excluded.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import mne
import numpy as np
import pandas as pd

from e2h.eeg.io import find_recordings, read_recording
from e2h.eeg.line_noise import line_power_db
from e2h.eeg.settings import EEGSettings, PreprocessSettings
from e2h.io_utils import atomic_path, write_json
from e2h.paths import preprocess_outputs
from e2h.reporting import ReportFragment
from e2h.synth.eeg import SynthEEGSpec
from e2h.synth.truth import SOURCE_KINDS, clean_truth_raw, read_truth

MATCH_R = 0.8
TABLE_FIRST_COLUMNS = ["subject", "line_db_before", "line_db_after", "line_reduction_db",
                       "eye_variance_removed", "corr_before", "corr_after", "sources_found",
                       "sources_total"]


def _processed(raw: mne.io.BaseRaw, band: tuple[float, float]) -> np.ndarray:
    out = raw.copy().load_data(verbose=False).filter(*band, verbose=False)
    out.set_eeg_reference("average", projection=False, verbose=False)
    return out.get_data() * 1e6


def _rowwise_corr(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = a - a.mean(axis=1, keepdims=True)
    b = b - b.mean(axis=1, keepdims=True)
    return (a * b).sum(axis=1) / np.sqrt((a**2).sum(axis=1) * (b**2).sum(axis=1))


def eye_mask(artefacts: pd.DataFrame, n_times: int, sfreq: float) -> np.ndarray:
    mask = np.zeros(n_times, bool)
    eye = artefacts[artefacts["type"].isin(["blink", "saccade"])]
    for onset, duration in zip(eye["onset"], eye["duration"], strict=True):
        mask[max(0, int((onset - 0.1) * sfreq)):int((onset + duration + 0.2) * sfreq)] = True
    return mask


def run_metrics(raw_recorded: mne.io.BaseRaw, cleaned: np.ndarray, truth_raw: mne.io.BaseRaw,
                artefacts: pd.DataFrame, good: Sequence[str], line_freq: float,
                band: tuple[float, float]) -> dict:
    """Metrics of one run (see the module docstring). ``cleaned`` is (n_ch, n) µV in the
    recorded raw's channel order."""
    sfreq = raw_recorded.info["sfreq"]
    names = raw_recorded.ch_names
    keep = np.isin(names, list(good))
    before = _processed(raw_recorded, band)
    truth = _processed(truth_raw.copy().reorder_channels(names), band)
    pos = np.array([ch["loc"][:3] for ch in raw_recorded.info["chs"]])
    frontal = keep & (pos[:, 1] > 0.06)
    mask = eye_mask(artefacts, before.shape[1], sfreq)
    err_before = np.sum((before[frontal][:, mask] - truth[frontal][:, mask]) ** 2)
    err_after = np.sum((cleaned[frontal][:, mask] - truth[frontal][:, mask]) ** 2)
    recorded_uv = raw_recorded.get_data() * 1e6
    return {
        "line_db_before": line_power_db(recorded_uv[keep], sfreq, line_freq),
        "line_db_after": line_power_db(cleaned[keep], sfreq, line_freq),
        "eye_variance_removed": float(1 - err_after / err_before) if err_before else float("nan"),
        "corr_before": float(np.median(_rowwise_corr(before[keep], truth[keep]))),
        "corr_after": float(np.median(_rowwise_corr(cleaned[keep], truth[keep]))),
        "n_frontal": int(frontal.sum()),
        "eye_seconds": float(mask.sum() / sfreq),
    }


def source_matches(ica: mne.preprocessing.ICA, labels: pd.DataFrame,
                   topographies: Mapping[str, np.ndarray],
                   ch_names: Sequence[str]) -> list[dict[str, Any]]:
    """Best-matching ICA component per injected source kind (topographies in ``ch_names``
    order, average-referenced here like the ICA's data)."""
    patterns = ica.get_components()  # (n_channels, n_components), ICA channel order
    order = [list(ch_names).index(n) for n in ica.ch_names]
    rows = []
    for kind in SOURCE_KINDS:
        topo = np.asarray(topographies[kind])[order]
        topo = topo - topo.mean()
        r = np.array([np.corrcoef(topo, patterns[:, c])[0, 1] for c in range(patterns.shape[1])])
        best = int(np.nanargmax(np.abs(r)))
        row = labels.loc[best]
        rows.append({"source": kind, "component": best, "abs_r": round(float(abs(r[best])), 3),
                     "label": row["label"], "p_label": round(float(row[row["label"]]), 3),
                     "excluded": bool(row["excluded"]),
                     "found": bool(abs(r[best]) >= MATCH_R and row["excluded"])})
    return rows


def summarize(per_run: list[dict], matches: list[dict]) -> dict[str, Any]:
    """``{"summary": run means + line reduction + sources found, "runs": ..., "sources": ...}``."""
    table = pd.DataFrame(per_run)
    means = table.drop(columns=["recording"], errors="ignore").mean(numeric_only=True)
    summary = {k: round(float(v), 4) for k, v in means.items()}
    summary["line_reduction_db"] = round(summary["line_db_before"] - summary["line_db_after"], 2)
    summary["sources_found"] = int(sum(m["found"] for m in matches))
    summary["sources_total"] = len(matches)
    return {"summary": summary, "runs": per_run, "sources": matches}


def validation_fragment(per_run: Sequence[Mapping[str, Any]],
                        matches: Sequence[Mapping[str, Any]]) -> ReportFragment:
    """The "Preprocessing vs ground truth" report section: metrics per run, sources found."""
    fragment = ReportFragment(title="Preprocessing vs ground truth", order=25)
    fragment.add_table(pd.DataFrame(per_run), "validation_runs", "Artefact metrics per run",
                       "Line power in dB re 1 µV²/Hz at the mains; eye variance removed at "
                       "frontal channels during blinks/saccades; correlation with the "
                       "artefact-free signal (median over good channels).")
    fragment.add_table(pd.DataFrame(matches), "validation_sources",
                       "Injected sources vs ICA components",
                       "found = |r| ≥ 0.8 with the true topography and removed.")
    return fragment


def validate_subject(subject: str, bids_root: Path, truth_dir: Path, eeg_dir: Path,
                     eeg: EEGSettings, preprocess: PreprocessSettings, spec: SynthEEGSpec,
                     out: Path, fragment_dir: Path) -> dict[str, Any]:
    """Measure the subject's cleaned data (under ``eeg_dir``) against the synthetic truth
    (``truth_dir`` = ``derivatives/synth/sub-XX``; ``spec`` regenerates the artefact-free runs
    where they were not saved, its keywords are the vocabulary); write the result JSON to
    ``out`` and the report section to ``fragment_dir``. Returns the result
    (:func:`summarize`, with the subject in its summary)."""
    outputs = preprocess_outputs(eeg_dir, subject)
    truth = read_truth(truth_dir, subject)
    good = truth.good_channels
    clean = mne.io.read_raw_fif(outputs["clean"], preload=False, verbose=False)
    per_run, offset = [], 0
    for bids_path in find_recordings(bids_root, subject, eeg.task):
        rec = read_recording(bids_path, eeg, spec.keywords)
        raw = rec.raw.load_data(verbose=False).pick("eeg")
        n = raw.n_times
        cleaned = clean.get_data(start=offset, stop=offset + n, picks=raw.ch_names) * 1e6
        offset += n
        session, run = int(bids_path.session), int(bids_path.run)
        truth_raw = clean_truth_raw(spec, subject, session, run, truth_dir)
        artefacts = truth.artefacts
        run_art = artefacts[(artefacts["session"] == session) & (artefacts["run"] == run)]
        metrics = run_metrics(raw, cleaned, truth_raw, run_art, good, rec.line_freq,
                              preprocess.band)
        per_run.append({"recording": f"ses-{session:02d}_run-{run:02d}", **metrics})
    ica = mne.preprocessing.read_ica(outputs["ica"], verbose=False)
    labels = pd.read_csv(outputs["labels"], sep="\t", index_col="component")
    matches = source_matches(ica, labels, truth.topographies, truth.ch_names)
    result = summarize(per_run, matches)
    result["summary"]["subject"] = subject
    write_json(out, result)
    validation_fragment(per_run, matches).save(fragment_dir)
    return result


def validation_table(inputs: Sequence[Path], out: Path) -> pd.DataFrame:
    """The subjects' validation summaries (``preprocess_validation.json``) as one TSV at
    ``out``, :data:`TABLE_FIRST_COLUMNS` first; returns the table."""
    rows = [json.loads(Path(p).read_text())["summary"] for p in inputs]
    table = pd.DataFrame(rows)
    first = TABLE_FIRST_COLUMNS
    table = table[first + [c for c in table.columns if c not in first]]
    with atomic_path(out) as tmp:
        table.to_csv(tmp, sep="\t", index=False, float_format="%.4f")
    return table
