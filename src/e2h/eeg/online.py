"""The subject's fitted preprocessing, applied causally to new EEG (a live stream, fresh trials).

Offline, a run is cleaned by (``e2h.eeg.preprocess``, ``e2h.eeg.clean``): bad channels
interpolated, line noise regressed out, average reference, then a zero-phase 0.5–50 Hz band-pass
and the ICA with its artefact components removed. Every step but the line-noise regression and the
band-pass is a fixed linear map across channels, and the two temporal filters act on each channel
alike, so the chain is ``y = S · h(x) + b``: ``h`` the temporal filters, ``S`` the spatial map
(interpolation → reference → ICA cleaning) and ``b`` the ICA's mean term.

Online, ``S`` and ``b`` are *the offline ones*, read off by running MNE's own interpolation,
referencing and ``ICA.apply`` on an identity and a zero input built on the subject's channel info,
so they cannot drift from the offline code. ``h`` becomes causal: a Butterworth band-pass over the
same band and a notch at each mains harmonic inside it (IIR, state carried across chunks: no
look-ahead). Causal filtering shifts phase and the notch is not the offline multitaper
regression, so a few trials may decode differently from offline: `e2h live` measures how many.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mne
import numpy as np
from scipy.signal import butter, iirnotch, sosfilt, sosfilt_zi, tf2sos

from e2h.eeg.io import normalize_channel_names
from e2h.errors import E2HInputError
from e2h.paths import preprocess_outputs

BANDPASS_ORDER = 4  # Butterworth order of the causal band-pass
NOTCH_Q = 30.0      # quality factor of the causal mains notch


@dataclass
class OnlinePreprocessor:
    """Causal cleaning of chunks of a stream whose channels are ``stream_channels``.

    ``process(chunk)`` takes (n_stream_channels, n_samples) in volts and returns the cleaned
    (n_channels, n_samples) of :attr:`ch_names`, carrying the filter state to the next chunk.
    """

    ch_names: list[str]            # output channels (the subject's preprocessed channels)
    sfreq: float                   # Hz
    pick: np.ndarray               # (n_in,) stream channel index of each input channel
    spatial: np.ndarray            # (n_channels, n_in) S
    offset: np.ndarray             # (n_channels,) b, volts
    sos: np.ndarray                # (n_sections, 6) band-pass then notches
    band: tuple[float, float]
    notches: tuple[float, ...]
    zi: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget the filter state (a new recording, or after a gap)."""
        self.zi = np.zeros((len(self.sos), len(self.pick), 2))

    def process(self, chunk: np.ndarray) -> np.ndarray:
        x = np.asarray(chunk, dtype=np.float64)[self.pick]
        filtered, self.zi = sosfilt(self.sos, x, axis=1, zi=self.zi)
        return self.spatial @ filtered + self.offset[:, None]

    def warm_start(self, first: np.ndarray) -> None:
        """Set the state to the steady state of a constant input equal to ``first`` (one sample
        per stream channel), so a stream that starts at a DC offset does not ring."""
        x0 = np.asarray(first, dtype=np.float64)[self.pick]
        self.zi = sosfilt_zi(self.sos)[:, None, :] * x0[None, :, None]


def causal_filter(sfreq: float, band: tuple[float, float], notches: Sequence[float]
                  ) -> np.ndarray:
    """Second-order sections: a Butterworth band-pass over ``band`` Hz then a notch at each of
    ``notches`` Hz."""
    sections = [butter(BANDPASS_ORDER, band, btype="bandpass", fs=sfreq, output="sos")]
    for freq in notches:
        b, a = iirnotch(freq, NOTCH_Q, fs=sfreq)
        sections.append(tf2sos(b, a))
    return np.concatenate(sections)


def spatial_map(info: mne.Info, bads: Sequence[str], ica: mne.preprocessing.ICA
                ) -> tuple[np.ndarray, np.ndarray]:
    """(S, b) of the offline chain on channels ``info`` (positions set): interpolation of
    ``bads``, average reference, ICA cleaning (its ``exclude``), read off MNE's own functions."""
    n = len(info["ch_names"])

    def chain(data: np.ndarray) -> np.ndarray:
        raw = mne.io.RawArray(data, info.copy(), verbose=False)
        raw.info["bads"] = [b for b in bads if b in raw.ch_names]
        if raw.info["bads"]:
            raw.interpolate_bads(reset_bads=True, verbose=False)
        raw.set_eeg_reference("average", projection=False, verbose=False)
        ica.apply(raw, verbose=False)
        return raw.get_data()

    offset = chain(np.zeros((n, n)))[:, 0]
    spatial = chain(np.eye(n)) - offset[:, None]
    return spatial, offset


def stream_indices(stream_channels: Sequence[str], wanted: Sequence[str]) -> np.ndarray:
    """Index in ``stream_channels`` of each ``wanted`` channel: by name, else by the normalised
    name (``Fc5.`` → ``FC5``, as :func:`e2h.eeg.io.normalize_channel_names`)."""
    exact = {name: i for i, name in enumerate(stream_channels)}
    normalised = normalize_channel_names(list(stream_channels), list(wanted))
    by_norm = {normalised.get(name, name): i for i, name in enumerate(stream_channels)}
    missing = [w for w in wanted if w not in exact and w not in by_norm]
    if missing:
        raise ValueError(f"the stream lacks channels {missing[:8]} of the subject's "
                         f"preprocessing ({len(missing)} of {len(wanted)})")
    return np.array([exact.get(w, by_norm.get(w)) for w in wanted])


def subject_preprocessor(eeg_dir: Path, subject: str, band: tuple[float, float],
                         stream_channels: Sequence[str], stream_sfreq: float
                         ) -> OnlinePreprocessor:
    """The causal preprocessor of ``subject`` from the offline outputs under ``eeg_dir``
    (``results/eeg/sub-XX``: the ICA, its summary with the bad channels, a preprocessed run's
    channel info and mains frequency).

    Raises:
        E2HInputError: an offline output is missing, or the stream's rate differs.
    """
    outputs = preprocess_outputs(eeg_dir, subject)
    for key in ("ica", "summary"):
        if not outputs[key].is_file():
            raise E2HInputError(outputs[key], key, "missing: run the subject's preprocessing")
    summary = json.loads(outputs["summary"].read_text())
    runs = sorted((eeg_dir / "runs").glob(f"sub-{subject}_*_proc-prep_raw.fif"))
    if not runs:
        raise E2HInputError(eeg_dir / "runs", "proc-prep_raw.fif", "no preprocessed run")
    info = mne.io.read_info(runs[0], verbose=False)
    run_summary = json.loads(runs[0].with_name(runs[0].name.replace(
        "_proc-prep_raw.fif", "_proc-prep_summary.json")).read_text())
    if abs(float(info["sfreq"]) - float(stream_sfreq)) > 1e-6:
        raise E2HInputError(runs[0], "sfreq", f"the subject was preprocessed at "
                            f"{info['sfreq']} Hz, the stream runs at {stream_sfreq} Hz")
    info["bads"] = []
    bads = sorted({ch for per_run in summary["bad_channels"].values() for ch in per_run})
    ica = mne.preprocessing.read_ica(outputs["ica"], verbose=False)
    spatial, offset = spatial_map(info, bads, ica)
    nyquist = float(info["sfreq"]) / 2
    notches = tuple(f for f in run_summary.get("line_freqs_removed", [])
                    if band[0] < f < min(band[1] * 1.2, nyquist - 1))
    return OnlinePreprocessor(
        ch_names=list(info["ch_names"]), sfreq=float(info["sfreq"]),
        pick=stream_indices(stream_channels, info["ch_names"]), spatial=spatial,
        offset=offset, sos=causal_filter(float(info["sfreq"]), band, notches), band=band,
        notches=notches)
