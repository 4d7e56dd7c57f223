"""``features.npz``: the features stage's output and the decoders' input (see ARCHITECTURE.md,
contract ``features``), with the band covariances packed to their upper triangles on disk."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from e2h.errors import E2HInputError


@dataclass
class FeatureSet:
    """What ``features.npz`` holds (see ARCHITECTURE.md, contract ``features``).

    X: float32 (trials, channels, bands[, time_bins]) log10 band power (µV²).
    y: int64 (trials,) index into ``keywords``.
    epochs: float32 (trials, channels, times) decimated cue-locked window (µV), or None.
    cov: float32 (trials, bands, channels, channels) wavelet cross-spectral covariance of the
        window per band (µV², real part), or None; ``rest_cov`` the same for the baseline
        window. On disk both are packed to their upper triangles (``*_triu``).
    """

    X: np.ndarray
    y: np.ndarray
    trial_id: np.ndarray
    session: np.ndarray
    keywords: np.ndarray
    ch_names: np.ndarray
    band_freqs: np.ndarray
    epochs: np.ndarray | None = None
    epochs_sfreq: float = float("nan")
    cov: np.ndarray | None = None
    rest_cov: np.ndarray | None = None

    def subset(self, keep: np.ndarray) -> FeatureSet:
        """The trials selected by ``keep`` (boolean mask or indices), every per-trial array cut."""
        per_trial = {name: getattr(self, name)[keep]
                     for name in ("X", "y", "trial_id", "session", "epochs", "cov", "rest_cov")
                     if getattr(self, name) is not None}
        return dataclasses.replace(self, **per_trial)

    def save(self, path: Path | str) -> None:
        """Write the npz (``path`` should be a temporary path; see io_utils.atomic_path)."""
        arrays = {"X": self.X.astype(np.float32), "y": self.y.astype(np.int64),
                  "trial_id": self.trial_id.astype(str), "session": self.session.astype(str),
                  "keywords": self.keywords.astype(str), "ch_names": self.ch_names.astype(str),
                  "band_freqs": self.band_freqs.astype(np.float64),
                  "epochs_sfreq": np.float64(self.epochs_sfreq)}
        if self.epochs is not None:
            arrays["epochs"] = self.epochs.astype(np.float32)
        for name in ("cov", "rest_cov"):
            if getattr(self, name) is not None:
                arrays[f"{name}_triu"] = pack_upper(getattr(self, name))
        with open(path, "wb") as handle:
            # Uncompressed: float features barely compress, and decompressing the covariances
            # cost every decode job seconds.
            np.savez(handle, **arrays)

    @classmethod
    def load(cls, path: Path | str, covariances: bool = True) -> FeatureSet:
        """Read ``features.npz``; ``covariances=False`` skips the (large) band covariances."""
        path = Path(path)
        try:
            data = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as err:
            raise E2HInputError(path, "npz", f"not a readable npz ({err})") from None
        for key in ("X", "y", "trial_id", "session", "keywords"):
            if key not in data:
                raise E2HInputError(path, key, f"missing (have {sorted(data.files)})")
        n = len(data["y"])
        if data["X"].shape[0] != n or len(data["trial_id"]) != n:
            raise E2HInputError(path, "X", "X, y and trial_id disagree on the number of trials")
        return cls(X=data["X"], y=data["y"], trial_id=data["trial_id"],
                   session=data["session"], keywords=data["keywords"],
                   ch_names=data["ch_names"] if "ch_names" in data else np.array([]),
                   band_freqs=data["band_freqs"] if "band_freqs" in data else np.array([]),
                   epochs=data["epochs"] if "epochs" in data else None,
                   epochs_sfreq=float(data["epochs_sfreq"]) if "epochs_sfreq" in data
                   else float("nan"),
                   cov=unpack_upper(data["cov_triu"]) if covariances and "cov_triu" in data
                   else None,
                   rest_cov=unpack_upper(data["rest_cov_triu"])
                   if covariances and "rest_cov_triu" in data else None)


def pack_upper(matrices: np.ndarray) -> np.ndarray:
    """(..., n, n) symmetric → float32 (..., n(n+1)/2) upper triangle, row by row."""
    rows, cols = np.triu_indices(matrices.shape[-1])
    return matrices[..., rows, cols].astype(np.float32)


def unpack_upper(packed: np.ndarray) -> np.ndarray:
    """Inverse of :func:`pack_upper`: float32 (..., n, n)."""
    n = int(round((math.sqrt(8 * packed.shape[-1] + 1) - 1) / 2))
    rows, cols = np.triu_indices(n)
    out = np.empty(packed.shape[:-1] + (n, n), dtype=np.float32)
    out[..., rows, cols] = packed
    out[..., cols, rows] = packed
    return out


def as_feature_set(features: FeatureSet | Path | str) -> FeatureSet:
    """``features`` itself, or the FeatureSet read from that path."""
    return features if isinstance(features, FeatureSet) else FeatureSet.load(features)
