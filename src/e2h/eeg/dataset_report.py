"""Dataset report of one subject's raw EEG (synthetic or real), before any processing.

Sections: power spectrum with the mains peak marked (and its height in dB), per-keyword evoked
responses (global field power) and a time–frequency snapshot at a left-central channel, and —
for synthetic data — the injected artefact counts, bad channels and the oracle accuracies.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import mne
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from mne.time_frequency import tfr_array_morlet

from e2h.eeg.io import Recording, find_recordings, read_recording
from e2h.eeg.settings import EEGSettings, ReportSettings
from e2h.reporting import ReportFragment
from e2h.synth.truth import has_truth, read_truth
from e2h.vocabulary import VocabularySettings

LEFT_CENTRAL = np.array([-0.055, 0.0, 0.075])  # m, head coordinates (near C3)


def line_peak_db(freqs: np.ndarray, psd: np.ndarray, line_freq: float,
                 flank_hz: tuple[float, float] = (2.0, 5.0)) -> float:
    """Height of the mains peak over its flanks, dB, from the channel-median PSD (robust to a
    bad channel).

    Peak = max PSD within ±0.5 Hz of ``line_freq``; flanks = median PSD at 2–5 Hz on both sides.
    """
    mean = np.median(psd, axis=0) if psd.ndim == 2 else psd
    near = np.abs(freqs - line_freq) <= 0.5
    offset = np.abs(freqs - line_freq)
    flank = (offset >= flank_hz[0]) & (offset <= flank_hz[1])
    if not near.any() or not flank.any():
        return float("nan")
    return float(10 * np.log10(mean[near].max() / np.median(mean[flank])))


def _nearest_channel(raw, target: np.ndarray) -> str:
    montage = raw.get_montage()
    positions = montage.get_positions()["ch_pos"] if montage is not None else {}
    candidates = {n: p for n, p in positions.items()
                  if n in raw.ch_names and np.all(np.isfinite(p))}
    if not candidates:
        return raw.ch_names[0]
    return min(candidates, key=lambda n: float(np.linalg.norm(candidates[n] - target)))


def _psd_figure(raw: mne.io.BaseRaw, fmax: float,
                line_freq: float | None) -> tuple[Figure, float]:
    spectrum = raw.compute_psd(fmax=fmax, n_fft=int(2 * raw.info["sfreq"]), verbose=False)
    psd, freqs = spectrum.get_data(return_freqs=True)
    fig, ax = plt.subplots(figsize=(7, 3.2))
    db = 10 * np.log10(psd * 1e12 + 1e-30)
    ax.plot(freqs, db.T, color="0.6", lw=0.4, alpha=0.5)
    ax.plot(freqs, 10 * np.log10(np.median(psd, axis=0) * 1e12), color="k", lw=1.5,
            label="channel median")
    peak = float("nan")
    if line_freq:
        peak = line_peak_db(freqs, psd, line_freq)
        for h in range(1, 4):
            if h * line_freq <= fmax:
                ax.axvline(h * line_freq, color="tab:red", ls="--", lw=0.8)
        ax.set_title(f"Raw PSD — mains {line_freq:g} Hz peak {peak:.1f} dB over its flanks")
    ax.set(xlabel="Frequency (Hz)", ylabel="PSD (dB µV²/Hz)", xlim=(0, fmax))
    ax.legend(loc="upper right")
    return fig, peak


def _keyword_epochs(recordings: Sequence[Recording], tmin: float, tmax: float) -> mne.Epochs:
    all_epochs = []
    for rec in recordings:
        raw = rec.raw.copy().load_data(verbose=False)
        raw.filter(1.0, min(40.0, raw.info["sfreq"] / 2.5), verbose=False)
        keywords = sorted(rec.events["keyword"].unique())
        samples = np.round(rec.events["onset"].to_numpy() * raw.info["sfreq"]).astype(int)
        codes = rec.events["keyword"].map({k: i + 1 for i, k in enumerate(keywords)}).to_numpy()
        events = np.column_stack([samples + raw.first_samp, np.zeros_like(samples), codes])
        epochs = mne.Epochs(raw, events, {k: i + 1 for i, k in enumerate(keywords)}, tmin=tmin,
                            tmax=tmax, baseline=(tmin, 0), preload=True, verbose=False,
                            on_missing="ignore", reject_by_annotation=False)
        all_epochs.append(epochs)
    return mne.concatenate_epochs(all_epochs, verbose=False) if len(all_epochs) > 1 \
        else all_epochs[0]


def _evoked_figure(epochs: mne.Epochs, keywords: list[str]) -> Figure:
    fig, ax = plt.subplots(figsize=(7, 3.2))
    times = epochs.times
    for keyword in keywords:
        if keyword not in epochs.event_id:
            continue
        evoked = epochs[keyword].average()
        gfp = evoked.data.std(axis=0) * 1e6
        ax.plot(times, gfp, lw=1.2, label=f"{keyword} (n={len(epochs[keyword])})")
    ax.axvline(0, color="k", lw=0.8)
    ax.set(xlabel="Time from cue (s)", ylabel="GFP (µV)", title="Evoked response per keyword")
    ax.legend(fontsize=7, ncol=2)
    return fig


def _tfr_figure(epochs: mne.Epochs, keywords: list[str], channel: str) -> Figure:
    sfreq = epochs.info["sfreq"]
    freqs = np.geomspace(4, min(45, sfreq / 3), 16)
    pick = epochs.ch_names.index(channel)
    shown = [k for k in keywords if k in epochs.event_id][:6]
    fig, axes = plt.subplots(1, len(shown), figsize=(2.2 * len(shown), 2.6), sharey=True,
                             squeeze=False)
    baseline = epochs.times < 0
    for ax, keyword in zip(axes[0], shown, strict=True):
        data = epochs[keyword].get_data(picks=[pick])
        power = tfr_array_morlet(data, sfreq, freqs, n_cycles=freqs / 2, output="avg_power")[0]
        logratio = 10 * np.log10(power / power[:, baseline].mean(axis=1, keepdims=True))
        ax.pcolormesh(epochs.times, freqs, logratio, cmap="RdBu_r", vmin=-3, vmax=3,
                      shading="auto")
        ax.set_title(keyword, fontsize=8)
        ax.set_xlabel("s")
    axes[0][0].set_ylabel("Hz")
    fig.suptitle(f"Induced power at {channel} (dB vs pre-cue)", fontsize=9, y=1.04)
    return fig


def artefact_counts(artefacts: pd.DataFrame, total_minutes: float) -> pd.DataFrame:
    """Count and rate per minute of each injected artefact type (cardiac: beats)."""
    rows = []
    for kind, group in artefacts.groupby("type"):
        count = int(group["count"].sum()) if kind == "cardiac" else len(group)
        rows.append({"type": kind, "count": count, "per_minute": count / total_minutes,
                     "mean_amplitude_uv": float(group["amplitude_uv"].mean())})
    return pd.DataFrame(rows)


def build_dataset_fragment(eeg: EEGSettings, report: ReportSettings,
                           vocabulary: VocabularySettings, subject: str, bids_root: Path,
                           truth_dir: Path | None) -> tuple[ReportFragment, dict[str, float]]:
    """The report fragment and the metrics logged to MLflow for one subject's raw data
    (``truth_dir``: ``derivatives/synth/sub-XX`` of a synthetic dataset, else None)."""
    paths = find_recordings(bids_root, subject, eeg.task)
    recordings = [read_recording(p, eeg, vocabulary.words) for p in paths]
    first = recordings[0]
    fragment = ReportFragment(title="Dataset", order=10)
    metrics: dict[str, float] = {"n_recordings": len(recordings)}

    raw = first.raw.copy().load_data(verbose=False)
    fmax = min(float(report.psd_fmax), raw.info["sfreq"] / 2)
    fig, peak = _psd_figure(raw, fmax, first.line_freq)
    fragment.add_figure(fig, "psd", "Power spectrum (raw)",
                        f"{first.path.name}: {len(raw.ch_names)} channels at "
                        f"{raw.info['sfreq']:g} Hz; PowerLineFrequency {first.line_freq} Hz.")
    metrics["line_peak_db"] = peak

    counts = pd.concat([r.events["keyword"] for r in recordings]).value_counts().sort_index()
    metrics["n_trials"] = int(counts.sum())
    fragment.add_table(counts.rename_axis("keyword").reset_index(name="trials"), "trials",
                       "Trials per keyword")

    tmin = -0.2
    tmax = float(report.epoch_tmax)
    epochs = _keyword_epochs(recordings, tmin, tmax)
    subset = [k for k in vocabulary.subset6 if k in counts.index]
    shown = subset or list(counts.index[:6])
    fragment.add_figure(_evoked_figure(epochs, shown), "evoked", "Evoked per keyword",
                        "Global field power of the 1–40 Hz filtered average, by keyword.")
    channel = _nearest_channel(epochs, LEFT_CENTRAL)
    fragment.add_figure(_tfr_figure(epochs, shown, channel), "tfr", "Time–frequency snapshot",
                        "Morlet power, trial average, log-ratio to the pre-cue baseline.")

    if truth_dir and has_truth(truth_dir, subject):
        truth = read_truth(truth_dir, subject, patterns=False)
        info, artefacts = truth.summary, truth.artefacts
        minutes = sum(r["duration_s"] for r in info["runs"]) / 60
        table = artefact_counts(artefacts, minutes)
        fragment.add_table(table, "artefacts", "Injected artefacts (ground truth)",
                           f"{minutes:.1f} min of recording.")
        for row in table.itertuples():
            metrics[f"artefact_{row.type}_count"] = row.count
        bad = pd.DataFrame(info["bad_channels"])
        fragment.add_table(bad, "bad_channels", "Bad channels (ground truth)")
        oracle = pd.DataFrame([{"vocab": v.removeprefix("vocab"), **a}
                               for v, a in info["oracle"].items()])
        fragment.add_table(oracle, "oracle", "Oracle accuracy (ceiling)",
                           f"Subject SNR {info['snr_db']:.1f} dB. Classifier that knows the true "
                           "patterns, on artefact-free held-out trials.")
        metrics["snr_db"] = info["snr_db"]
        for v, a in info["oracle"].items():
            metrics[f"oracle_{v}_top1"] = a["top1"]
            metrics[f"oracle_{v}_top3"] = a["top3"]
    return fragment, metrics
