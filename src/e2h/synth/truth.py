"""The ground truth of a synthetic subject under ``derivatives/synth/sub-XX``: writing it, reading
it back, and the artefact-free copy of a run (saved, or regenerated from the seed).

Files (``<truth>`` = ``derivatives/synth/sub-XX``)::

    sub-XX_truth.json      SNR, bad channels, alpha peak, runs, trial counts, timings, oracle
    sub-XX_patterns.npz    keyword topographies per band, band amplitudes, evoked topographies
                           and waveforms, artefact topographies (``artefact_topography_<kind>``)
    sub-XX_artefacts.tsv   every injected artefact: session, run, type, onset, duration, ...
    sub-XX_oracle.json     oracle top-1/top-3 for the full vocabulary and the subset
    ses-YY/sub-XX_ses-YY_task-silentspeech_run-ZZ_desc-clean_eeg.fif   (if save_clean)
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mne
import numpy as np
import pandas as pd

from e2h.io_utils import write_json
from e2h.paths import SYNTH_TASK
from e2h.synth.eeg import CLEAN_COMPONENTS, SubjectModel, SynthEEGSpec
from e2h.synth.plan import first_trial_of, schedule, subject_index
from e2h.synth.render import render_run
from e2h.synth.subject import build_subject_model, measurement_info

ARTEFACT_COLUMNS = ["session", "run", "type", "onset", "duration", "amplitude_uv", "count"]
# Injected artefact sources with a topography in the patterns file.
SOURCE_KINDS = ("blink", "saccade", "muscle_left", "muscle_right", "cardiac")


def run_stem(subject: str, session: int, run: int) -> str:
    """``sub-XX_ses-YY_task-silentspeech_run-ZZ``: the BIDS stem of one synthetic run."""
    return f"sub-{subject}_ses-{session:02d}_task-{SYNTH_TASK}_run-{run:02d}"


def clean_fif_path(truth_dir: Path, subject: str, session: int, run: int) -> Path:
    """Where the artefact-free copy of a run is saved under ``derivatives/synth/sub-XX``."""
    return (Path(truth_dir) / f"ses-{session:02d}"
            / f"{run_stem(subject, session, run)}_desc-clean_eeg.fif")


def write_truth(folder: Path, subject: str, model: SubjectModel, truth: dict[str, Any],
                artefacts: list[dict[str, Any]]) -> None:
    """The patterns, artefact log, oracle and truth summary files of one subject in ``folder``."""
    prefix = folder / f"sub-{subject}"
    np.savez_compressed(
        f"{prefix}_patterns.npz",
        keywords=np.array(model.keywords), ch_names=np.array(model.ch_names),
        ch_pos=model.ch_pos, bands_hz=model.spec.bands, band_topographies=model.band_topos,
        band_amplitudes=model.band_amps, evoked_topographies=model.evoked_topos,
        evoked_waveforms=model.evoked_waveforms, signal_gain_uv=model.signal_gain_uv,
        keyword_groups=model.keyword_groups, shared_fraction=model.shared_fraction,
        **{f"artefact_topography_{k}": v for k, v in model.artefact_topos.items()},
    )
    pd.DataFrame(artefacts).reindex(columns=ARTEFACT_COLUMNS).to_csv(
        f"{prefix}_artefacts.tsv", sep="\t", index=False, na_rep="n/a")
    write_json(f"{prefix}_oracle.json", truth["oracle"])
    write_json(f"{prefix}_truth.json", truth)


@dataclass(frozen=True)
class SubjectTruth:
    """What ``derivatives/synth/sub-XX`` says about the subject."""

    summary: dict[str, Any]  # sub-XX_truth.json
    artefacts: pd.DataFrame  # sub-XX_artefacts.tsv (onset, duration in s; amplitude in µV)
    ch_names: list[str]  # the recording's channels, in the topographies' order
    topographies: dict[str, np.ndarray]  # SOURCE_KINDS → (n_channels,), peak |value| 1

    @property
    def good_channels(self) -> list[str]:
        """The channels the generator did not corrupt."""
        bad = {b["name"] for b in self.summary["bad_channels"]}
        return [n for n in self.ch_names if n not in bad]


def has_truth(truth_dir: Path, subject: str) -> bool:
    """Whether ``truth_dir`` holds the subject's ``sub-XX_truth.json``."""
    return (Path(truth_dir) / f"sub-{subject}_truth.json").is_file()


def read_truth(truth_dir: Path, subject: str, patterns: bool = True) -> SubjectTruth:
    """The truth summary and artefact log (and, with ``patterns``, the artefact topographies)."""
    truth_dir = Path(truth_dir)
    prefix = truth_dir / f"sub-{subject}"
    summary = json.loads(Path(f"{prefix}_truth.json").read_text())
    artefacts = pd.read_csv(f"{prefix}_artefacts.tsv", sep="\t", na_values=["n/a"])
    ch_names: list[str] = []
    topographies: dict[str, np.ndarray] = {}
    if patterns:
        npz = np.load(f"{prefix}_patterns.npz")
        ch_names = [str(n) for n in npz["ch_names"]]
        topographies = {k: npz[f"artefact_topography_{k}"] for k in SOURCE_KINDS}
    return SubjectTruth(summary=summary, artefacts=artefacts, ch_names=ch_names,
                        topographies=topographies)


def clean_truth_raw(spec: SynthEEGSpec, subject: str, session: int, run: int,
                    truth_dir: Path) -> mne.io.BaseRaw:
    """The artefact-free copy of one run as an MNE Raw (volts): the saved
    ``*_desc-clean_eeg.fif`` when present, else regenerated from the seed (same numbers)."""
    saved = clean_fif_path(truth_dir, subject, session, run)
    if saved.is_file():
        return mne.io.read_raw_fif(saved, preload=True, verbose=False)
    model = build_subject_model(spec, subject, subject_index(subject))
    first_trial, keywords = first_trial_of(spec, subject, session, run)
    events, duration = schedule(spec, model.index, session, run, keywords, first_trial)
    clean = render_run(model, events, duration, session, run, CLEAN_COMPONENTS).clean()
    return mne.io.RawArray(clean.astype(np.float64) * 1e-6, measurement_info(model),
                           verbose=False)
