"""The "Preprocessing" section of a subject's report: the PSD before / after cleaning, the bad
channels per run, the ICA components with their ICLabel labels and what was removed."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib.pyplot as plt
import mne
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from e2h.eeg.ica import FittedICA
from e2h.eeg.preprocess import median_psd_db
from e2h.reporting import ReportFragment

TITLE = "Preprocessing"
ORDER = 20


def psd_before_after(psd_raw: Mapping[str, Sequence[float]], after: mne.io.BaseRaw,
                     line_freq: float, fmax: float) -> Figure:
    """The channel-median PSD (dB µV²/Hz) of the first run as recorded (``psd_raw``, from its
    preprocessing summary) and of ``after`` (the same run cleaned), up to ``fmax`` Hz."""
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(psd_raw["freqs"], psd_raw["db"], label="raw recording (first run)")
    cleaned = median_psd_db(after.get_data(), after.info["sfreq"], fmax)
    ax.plot(cleaned["freqs"], cleaned["db"], label="cleaned (same run)")
    ax.axvline(line_freq, color="tab:red", ls="--", lw=0.8)
    ax.set(xlabel="Frequency (Hz)", ylabel="median PSD (dB µV²/Hz)", xlim=(0, fmax),
           title=f"Before / after preprocessing (mains {line_freq:g} Hz)")
    ax.legend()
    return fig


def component_grid(ica: mne.preprocessing.ICA, labels: pd.DataFrame) -> Figure:
    """Topographies of every ICA component titled with its ICLabel label (✗ = removed)."""
    n = ica.n_components_
    cols = 8
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(1.6 * cols, 1.8 * rows), squeeze=False)
    patterns = ica.get_components()
    for c, ax in enumerate(axes.flat):
        if c >= n:
            ax.axis("off")
            continue
        mne.viz.plot_topomap(patterns[:, c], ica.info, axes=ax, show=False, contours=0)
        row = labels.loc[c]
        mark = "✗ " if row["excluded"] else ""
        ax.set_title(f"{mark}IC{c} {row['label']}\n{row[row['label']]:.2f}", fontsize=6,
                     color="tab:red" if row["excluded"] else "k")
    fig.suptitle("ICA components with ICLabel (✗ = removed)", fontsize=9)
    return fig


def preprocessing_fragment(first_run: Mapping[str, Any], first_cleaned: mne.io.BaseRaw,
                           bads: Mapping[str, Mapping[str, str]], fitted: FittedICA,
                           counts: Mapping[str, int], reject_threshold: float,
                           psd_fmax: float) -> ReportFragment:
    """The section from the first run's preprocessing summary, its cleaned stretch, the bad
    channels per recording (channel → reason), the fitted ICA and the removed counts."""
    fragment = ReportFragment(title=TITLE, order=ORDER)
    fmax = min(float(psd_fmax), first_cleaned.info["sfreq"] / 2)
    fragment.add_figure(psd_before_after(first_run["psd_raw"], first_cleaned,
                                         first_run["line_freq"], fmax),
                        "psd_before_after", "PSD before / after",
                        "Channel-median PSD of the first run as recorded and after bad-channel "
                        "interpolation, line-noise removal, average reference, band-pass and ICA.")
    fragment.add_table(pd.DataFrame([{"recording": r, "bad_channels": ", ".join(
        f"{c} ({why})" for c, why in b.items()) or "none"} for r, b in bads.items()]),
        "bad_channels", "Bad channels (detected, interpolated)")
    fragment.add_figure(component_grid(fitted.ica, fitted.labels), "ica_components",
                        "ICA components", fitted.note or
                        f"ICA fitted on {fitted.band[0]:g}–{fitted.band[1]:g} Hz.")
    fragment.add_table(fitted.labels.reset_index().round(3), "ica_labels",
                       "ICLabel probabilities")
    fragment.add_table(pd.DataFrame([counts]), "excluded", "Components removed per class",
                       f"threshold {reject_threshold}")
    return fragment
