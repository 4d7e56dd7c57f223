"""Bad-channel detection by robust statistics (flat, deviating, uncorrelated with neighbours).

Computed on a 1–45 Hz band-passed copy (so drift and mains do not decide), per recording:

* **flat**: standard deviation below ``flat_ratio`` × the median channel's;
* **deviation**: robust z-score of log standard deviation (median/MAD) above ``z_threshold``;
* **correlation**: median correlation with the ``n_neighbours`` nearest electrodes below
  ``min_neighbour_corr`` *and* an outlier among channels (robust z below −``z_threshold``):
  volume conduction makes good neighbours correlate strongly, but some recordings (low density,
  spiky) correlate weakly everywhere, and then no channel is singled out.

At most ``max_bad_fraction`` of the channels are marked (the most extreme first); more would
mean the criteria do not suit the recording, which is logged.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, sosfiltfilt

from e2h.eeg.settings import BadChannelSettings

MAD_TO_SD = 1.4826
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BadChannelReport:
    bads: dict[str, str]  # channel -> reason
    log_std_z: dict[str, float]
    neighbour_corr: dict[str, float]


def _robust_z(values: np.ndarray) -> np.ndarray:
    median = np.median(values)
    mad = MAD_TO_SD * np.median(np.abs(values - median))
    return (values - median) / (mad if mad > 0 else 1.0)


def find_bad_channels(data: np.ndarray, sfreq: float, ch_names: list[str],
                      positions: np.ndarray | None,
                      cfg: BadChannelSettings) -> BadChannelReport:
    """Detect bad channels in ``data`` (n_channels, n_times), volts.

    ``positions`` (n_channels, 3) m, NaN rows for channels without position (they skip the
    neighbour criterion).
    """
    hi = min(45.0, 0.45 * sfreq)
    sos = butter(4, [1.0, hi], btype="bandpass", fs=sfreq, output="sos")
    step = max(1, int(sfreq // (4 * hi)))
    band = sosfiltfilt(sos, data[:, ::1], axis=1)[:, ::step]
    std = band.std(axis=1)
    bads: dict[str, str] = {}
    flat = std < float(cfg.flat_ratio) * np.median(std)
    for i in np.flatnonzero(flat):
        bads[ch_names[i]] = "flat"
    z = np.full(len(std), np.nan)
    ok = ~flat
    z[ok] = _robust_z(np.log(std[ok]))
    for i in np.flatnonzero(ok & (z > float(cfg.z_threshold))):
        bads[ch_names[i]] = "deviation"
    corr_median = np.full(len(std), np.nan)
    if positions is not None and np.isfinite(positions).all(axis=1).sum() > cfg.n_neighbours:
        corr = np.corrcoef(band)
        placed = np.isfinite(positions).all(axis=1)
        dist = np.linalg.norm(positions[:, None] - positions[None], axis=2)
        for i in np.flatnonzero(placed & ok):
            order = [j for j in np.argsort(dist[i]) if j != i and placed[j] and ok[j]]
            corr_median[i] = np.median(corr[i, order[: int(cfg.n_neighbours)]])
        corr_z = np.full(len(std), np.nan)
        corr_z[placed & ok] = _robust_z(corr_median[placed & ok])
        low = (placed & ok & (corr_median < float(cfg.min_neighbour_corr))
               & (corr_z < -float(cfg.z_threshold)))
        for i in np.flatnonzero(low):
            bads.setdefault(ch_names[i], "correlation")
    cap = int(float(cfg.max_bad_fraction) * len(ch_names))
    if len(bads) > cap:
        severity = {n: (0 if why == "flat" else 1, -abs(z[ch_names.index(n)])
                        if np.isfinite(z[ch_names.index(n)]) else 0.0)
                    for n, why in bads.items()}
        kept = sorted(bads, key=lambda n: severity[n])[:cap]
        log.warning("bad-channel criteria flagged %d of %d channels; keeping the %d most "
                    "extreme (%s)", len(bads), len(ch_names), cap, kept)
        bads = {n: bads[n] for n in kept}
    return BadChannelReport(
        bads=bads,
        log_std_z={n: round(float(v), 2) for n, v in zip(ch_names, z, strict=True)},
        neighbour_corr={n: round(float(v), 3) for n, v in zip(ch_names, corr_median,
                                                               strict=True)},
    )
