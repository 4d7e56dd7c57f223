"""Write the synthetic EEG as a real BIDS dataset, with its ground truth under derivatives/synth.

Layout (``<root>`` = ``resources/synth_eeg``)::

    <root>/dataset_description.json, participants.tsv/.json, README          (dataset rule)
    <root>/sub-XX/ses-YY/eeg/sub-XX_ses-YY_task-silentspeech_run-ZZ_eeg.vhdr  (+ .vmrk/.eeg,
        channels.tsv, events.tsv/.json, eeg.json, electrodes.tsv, coordsystem.json)
    <root>/derivatives/synth/sub-XX/   the ground truth (:mod:`e2h.synth.truth`)
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import tempfile
import time
from collections.abc import Sequence
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import mne
import numpy as np
import pandas as pd
from mne_bids import BIDSPath, write_raw_bids

from e2h.io_utils import atomic_path, honour_umask, write_json
from e2h.paths import SYNTH_TASK
from e2h.settings import as_dict
from e2h.synth.eeg import SubjectModel, SynthEEGSpec, rng_for
from e2h.synth.oracle import OracleFeatures, cross_validated_accuracy
from e2h.synth.plan import BADCHAN_STREAM, run_plan, schedule, subject_index
from e2h.synth.render import render_run
from e2h.synth.settings import SynthEEGSettings
from e2h.synth.subject import build_subject_model, measurement_info
from e2h.synth.truth import clean_fif_path, write_truth
from e2h.vocabulary import VocabularySettings

log = logging.getLogger(__name__)

TASK = SYNTH_TASK
_EPOCH = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)

EVENT_COLUMN_DESCRIPTIONS = {
    "trial_index": "Index of the trial within the subject (cue rows; -1 for other rows).",
    "speech_onset": "Start of the silent-speech window, seconds from the recording start.",
    "speech_duration": "Length of the silent-speech window, seconds.",
}


def _make_raw(model: SubjectModel, data_uv: np.ndarray, events: pd.DataFrame,
              session: int) -> mne.io.RawArray:
    raw = mne.io.RawArray(data_uv.astype(np.float64) * 1e-6, measurement_info(model),
                          verbose=False)
    raw.set_meas_date(_EPOCH + timedelta(days=7 * (session - 1) + model.index))
    extras = [
        {"trial_index": int(row.trial_index),
         "speech_onset": None if row.trial_index < 0 else round(float(row.speech_onset), 6),
         "speech_duration": None if row.trial_index < 0 else float(row.speech_duration)}
        for row in events.itertuples()
    ]
    raw.set_annotations(mne.Annotations(events["onset"].to_numpy(), events["duration"].to_numpy(),
                                        events["trial_type"].tolist(), extras=extras))
    return raw


def _write_bids_run(raw: mne.io.RawArray, root: Path, subject: str, session: int, run: int,
                    fmt: str) -> Path:
    bids_path = BIDSPath(subject=subject, session=f"{session:02d}", task=TASK, run=f"{run:02d}",
                         datatype="eeg", root=root)
    write_raw_bids(raw, bids_path, format=fmt, allow_preload=True, overwrite=True,
                   extra_columns_descriptions=EVENT_COLUMN_DESCRIPTIONS, verbose=False)
    sidecar = bids_path.copy().update(suffix="eeg", extension=".json")
    meta = json.loads(Path(sidecar.fpath).read_text())
    meta.update({
        "TaskDescription": "Silent speech of motion keywords: fixation cross, visual cue of the "
                           "keyword, silent-speech window, jittered inter-trial interval.",
        "Instructions": "Silently say the word shown, without moving your lips.",
        "Manufacturer": "E2H synthetic generator (BioSemi-like)",
        "EEGReference": "CMS/DRL (reference-free recording, BioSemi-like)",
    })
    Path(sidecar.fpath).write_text(json.dumps(meta, indent=4) + "\n")
    return Path(bids_path.fpath)


def _write_clean_fif(clean_uv: np.ndarray, model: SubjectModel, path: Path) -> None:
    raw = mne.io.RawArray(clean_uv.astype(np.float64) * 1e-6, measurement_info(model),
                          verbose=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    raw.save(path, fmt="single", overwrite=True, verbose=False)


def _replace_dir(src: Path, dst: Path) -> None:
    if dst.exists():
        shutil.rmtree(dst)
    dst.parent.mkdir(parents=True, exist_ok=True)
    os.replace(src, dst)


def folder_mb(folder: Path) -> float:
    """Total size of the files under ``folder``, MB."""
    return sum(f.stat().st_size for f in folder.rglob("*") if f.is_file()) / 2**20


def synthesize_subject(eeg: SynthEEGSettings, vocabulary: VocabularySettings, seed: int,
                       subject: str, bids_root: Path, truth_root: Path) -> dict[str, Any]:
    """Generate one subject: BIDS files under ``bids_root/sub-XX`` and ground truth under
    ``truth_root/sub-XX``. Both appear only when complete (staged in a temporary folder).

    Returns the truth summary (also written as ``sub-XX_truth.json``).
    """
    spec = SynthEEGSpec.from_settings(eeg, vocabulary.words, seed)
    index = subject_index(subject)
    started = time.perf_counter()
    model = build_subject_model(spec, subject, index)
    subset = [spec.keywords.index(k) for k in vocabulary.subset6]

    bids_root.mkdir(parents=True, exist_ok=True)
    truth_root.mkdir(parents=True, exist_ok=True)
    stage_bids = Path(tempfile.mkdtemp(prefix=f".sub-{subject}.", dir=bids_root))
    stage_truth = Path(tempfile.mkdtemp(prefix=f".sub-{subject}.", dir=truth_root))
    try:
        features, labels, artefacts, runs = [], [], [], []
        oracle: OracleFeatures | None = None
        first_trial = 0
        for session, run, keywords in run_plan(spec, index):
            events, duration = schedule(spec, index, session, run, keywords, first_trial)
            first_trial += len(keywords)
            rendered = render_run(model, events, duration, session, run)
            if oracle is None:
                oracle = OracleFeatures.from_ongoing(model, rendered.ongoing)
            clean = rendered.clean()
            features.append(oracle.transform(clean, rendered.windows))
            labels.append(rendered.windows[:, 2])
            data = rendered.recorded(model, rng_for(spec.seed, index, session, run,
                                                    BADCHAN_STREAM))
            records, rendered = rendered.artefacts, None
            raw_path = _write_bids_run(_make_raw(model, data, events, session), stage_bids,
                                       subject, session, run, eeg.format)
            del data
            if eeg.save_clean:
                _write_clean_fif(clean, model, clean_fif_path(stage_truth, subject, session, run))
            del clean
            artefacts += [{"session": session, "run": run, **rec} for rec in records]
            runs.append({"session": session, "run": run, "duration_s": duration,
                         "n_trials": len(keywords),
                         "file": str(raw_path.relative_to(stage_bids))})
            log.info("sub-%s ses-%02d run-%02d: %.0f s, %d trials", subject, session, run,
                     duration, len(keywords))

        X, y = np.concatenate(features), np.concatenate(labels)
        oracle_seed = spec.seed + index
        in_subset = np.isin(y, subset)
        oracle_acc = {
            "vocab24": cross_validated_accuracy(X, y, eeg.oracle_folds, oracle_seed),
            "vocab6": cross_validated_accuracy(X[in_subset][:, oracle.columns_for(subset)],
                                               y[in_subset], eeg.oracle_folds, oracle_seed),
        }
        truth = model.truth_summary() | {
            "seed": spec.seed,
            "sfreq": spec.sfreq,
            "n_channels": spec.n_channels,
            "line_freq": spec.line_freq,
            "protocol": as_dict(eeg.protocol),
            "runs": runs,
            "n_trials": int(len(y)),
            "oracle": oracle_acc,
            "generation_s": round(time.perf_counter() - started, 2),
        }
        write_truth(stage_truth, subject, model, truth, artefacts)
        _replace_dir(stage_bids / f"sub-{subject}", bids_root / f"sub-{subject}")
        honour_umask(stage_truth, is_dir=True)  # mkdtemp made it private (0700)
        _replace_dir(stage_truth, truth_root / f"sub-{subject}")
    finally:
        shutil.rmtree(stage_bids, ignore_errors=True)
        shutil.rmtree(stage_truth, ignore_errors=True)
    return truth


def write_dataset_files(eeg: SynthEEGSettings, vocabulary: VocabularySettings, bids_root: Path,
                        truth_root: Path, subjects: Sequence[str]) -> pd.DataFrame:
    """Dataset-level BIDS files and the oracle table; returns the oracle table."""
    description = {
        "Name": "E2H synthetic silent-speech EEG",
        "BIDSVersion": "1.9.0",
        "DatasetType": "raw",
        "License": "CC0",
        "Authors": ["E2H pipeline (synthetic generator)"],
        "GeneratedBy": [{"Name": "e2h synth eeg", "Description": "procedural EEG generator"}],
        "HowToAcknowledge": "Synthetic data; no participants were recorded.",
    }
    write_json(bids_root / "dataset_description.json", description)
    truths = [json.loads((truth_root / f"sub-{s}" / f"sub-{s}_truth.json").read_text())
              for s in subjects]
    participants = pd.DataFrame({
        "participant_id": [f"sub-{s}" for s in subjects],
        "snr_db": [round(t["snr_db"], 2) for t in truths],
        "n_trials": [t["n_trials"] for t in truths],
    })
    with atomic_path(bids_root / "participants.tsv") as tmp:
        participants.to_csv(tmp, sep="\t", index=False)
    write_json(bids_root / "participants.json", {
        "snr_db": {"Description": "Synthetic keyword-pattern SNR of the subject", "Units": "dB"},
        "n_trials": {"Description": "Number of cued trials"},
    })
    with atomic_path(bids_root / "README") as tmp:
        tmp.write_text(
            "E2H synthetic silent-speech EEG\n\n"
            f"{len(subjects)} subjects x {eeg.n_sessions} sessions x "
            f"{eeg.runs_per_session} runs, {eeg.n_channels} channels (BioSemi "
            f"montage) at {eeg.sfreq} Hz, mains {eeg.line_freq} Hz, "
            f"{len(vocabulary.words)} keywords x {eeg.n_repetitions} cues.\n"
            "Ground truth (patterns, artefacts, oracle accuracy) in derivatives/synth.\n")
    write_json(truth_root / "dataset_description.json", {
        "Name": "E2H synthetic ground truth", "BIDSVersion": "1.9.0", "DatasetType": "derivative",
        "GeneratedBy": [{"Name": "e2h synth eeg"}]})
    rows = []
    for s, t in zip(subjects, truths, strict=True):
        for vocab, acc in t["oracle"].items():
            rows.append({"subject": s, "vocab": vocab.removeprefix("vocab"), "snr_db": t["snr_db"],
                         "top1": acc["top1"], "top3": acc["top3"], "n_trials": acc["n_trials"],
                         "chance_top1": 1 / acc["n_classes"],
                         "chance_top3": min(1.0, 3 / acc["n_classes"])})
    table = pd.DataFrame(rows)
    with atomic_path(truth_root / "oracle_accuracy.tsv") as tmp:
        table.to_csv(tmp, sep="\t", index=False, float_format="%.4f")
    return table
