"""The ``eeg`` (reading BIDS), ``preprocess`` (cleaning) and ``report`` (the dataset and
preprocessing report fragments) config sections."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from e2h.settings import section


@section("eeg")
@dataclass(frozen=True, kw_only=True)
class EEGSettings:
    """How a BIDS dataset is read (``e2h.eeg.io``); null everywhere suits the synthetic data."""

    bids_root: str | None = None
    task: str | tuple[str, ...] | None = None
    subjects: tuple[str, ...] | None = None
    keyword_map: Mapping[str, str] | None = None
    montage: str | None = None
    normalize_channel_names: bool = True
    channel_rename: Mapping[str, str] = field(default_factory=dict)
    line_freq: float | None = None


@dataclass(frozen=True, kw_only=True)
class BadChannelSettings:
    """Robust bad-channel criteria (``e2h.eeg.bad_channels``)."""

    flat_ratio: float = 0.05
    z_threshold: float = 4.0
    n_neighbours: int = 6
    min_neighbour_corr: float = 0.3
    max_bad_fraction: float = 0.2


@dataclass(frozen=True, kw_only=True)
class LineNoiseSettings:
    """CleanLine-style line-noise regression (``e2h.eeg.line_noise``)."""

    window_s: float = 4.0
    half_bandwidth: float = 4.0
    n_harmonics: int = 3


@dataclass(frozen=True, kw_only=True)
class ICASettings:
    """ICA + ICLabel (``e2h.eeg.ica``); frequencies in Hz, durations in s."""

    l_freq: float = 1.0
    h_freq: float = 100.0
    method: str = "picard"
    n_components: int | None = 30
    max_iter: int = 500
    max_fit_s: float = 2400
    fit_sfreq: float | None = 250.0
    fit_max_samples: int = 120000
    reject_classes: tuple[str, ...] = ("eye blink", "muscle artifact", "heart beat")
    reject_threshold: float = 0.9


@section("preprocess")
@dataclass(frozen=True, kw_only=True)
class PreprocessSettings:
    """EEG preprocessing: bad channels, line noise, reference, ICA + ICLabel, band-pass (Hz)."""

    l_freq: float = 0.5
    h_freq: float = 50.0
    resample_sfreq: float | None = None
    bad_channels: BadChannelSettings = field(default_factory=BadChannelSettings)
    line_noise: LineNoiseSettings = field(default_factory=LineNoiseSettings)
    ica: ICASettings = field(default_factory=ICASettings)

    @property
    def band(self) -> tuple[float, float]:
        """The cleaned data's band-pass ``(l_freq, h_freq)``, Hz."""
        return (self.l_freq, self.h_freq)


@section("report")
@dataclass(frozen=True, kw_only=True)
class ReportSettings:
    """Plots of the dataset and preprocessing report fragments."""

    psd_fmax: float = 120.0
    epoch_tmax: float = 2.0
