"""How much of the oracle's accuracy survives preprocessing, when the patterns are known.

The generator's oracle (``oracle_accuracy.tsv``) classifies the *artefact-free* trials with
matched filters built from the true keyword topographies. This script asks the in-between
question that separates "the preprocessing lost the signal" from "the decoders cannot learn it
from this many trials": it takes a subject's *preprocessed* epochs (``features.npz``, what every
decoder sees), band-passes them in the generator's bands, and classifies with the same matched
filters ``w_kb = R_b⁻¹ a_kb`` (``a_kb`` the true topographies from ``sub-XX_patterns.npz``, ``R_b``
the training-fold mean covariance) + shrinkage LDA, in the decoders' folds.

    .venv/bin/python bench/known_topography_ceiling.py --workdir . --subject 01

Prints top-1 for 6 and 24 words with the session-wise folds the decoders use and with 5-fold
by trial (the oracle's folds).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from scipy.signal import butter, sosfiltfilt
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis

from e2h.config import load_config
from e2h.decode.feature_set import FeatureSet
from e2h.decode.splits import make_folds
from e2h.paths import WorkflowPaths


def band_covariances(epochs: np.ndarray, sfreq: float, bands: np.ndarray) -> np.ndarray:
    """(trials, bands, ch, ch) covariance of band-passed epochs (trials, ch, times)."""
    out = []
    for lo, hi in bands:
        sos = butter(4, [lo, min(hi, 0.45 * sfreq)], btype="bandpass", fs=sfreq, output="sos")
        x = sosfiltfilt(sos, epochs.astype(np.float64), axis=-1)
        out.append(np.einsum("nct,ndt->ncd", x, x) / x.shape[-1])
    return np.stack(out, axis=1)


def matched_filter_top1(cov: np.ndarray, topographies: np.ndarray, y: np.ndarray,
                        sessions: np.ndarray, split: str, seed: int) -> float:
    """topographies (K, bands, ch) of the K classes in ``y``'s order."""
    predicted = np.zeros(len(y), dtype=int)
    for fold in make_folds(y, sessions, 5, split, 0.0, seed):
        features = []
        for b in range(cov.shape[1]):
            reference = cov[fold.train, b].mean(axis=0)
            n = len(reference)
            inverse = np.linalg.inv(reference + 1e-3 * np.trace(reference) / n * np.eye(n))
            filters = topographies[:, b] @ inverse
            features.append(np.log(np.einsum("kc,ncd,kd->nk", filters, cov[:, b], filters)))
        x = np.concatenate(features, axis=1)
        x = (x - x[fold.train].mean(axis=0)) / x[fold.train].std(axis=0)
        lda = LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto")
        predicted[fold.test] = lda.fit(x[fold.train], y[fold.train]).predict(x[fold.test])
    return float(np.mean(predicted == y))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workdir", type=Path, default=Path("."))
    parser.add_argument("--subject", default="01")
    args = parser.parse_args()
    config = load_config()
    paths = WorkflowPaths.from_config(config)
    features = FeatureSet.load(args.workdir / paths.features(args.subject))
    patterns = np.load(args.workdir / paths.synth_truth_dir(args.subject)
                       / f"sub-{args.subject}_patterns.npz")
    channel = [list(patterns["ch_names"]).index(c) for c in features.ch_names]
    topographies = patterns["band_topographies"][:, :, channel]
    keywords = list(patterns["keywords"])
    cov = band_covariances(features.epochs, features.epochs_sfreq, patterns["bands_hz"])
    names = features.keywords[features.y]
    for vocab in ("6", "24"):
        keep = (np.isin(names, config["vocabulary"]["subset6"]) if vocab == "6"
                else np.ones(len(names), dtype=bool))
        classes, y = np.unique(names[keep], return_inverse=True)
        topo = topographies[[keywords.index(k) for k in classes]]
        for split in ("auto", "trial"):
            top1 = matched_filter_top1(cov[keep], topo, y, features.session[keep], split,
                                       int(config["seed"]))
            print(f"sub-{args.subject} vocab-{vocab} split={split:5s} known-topography top-1 "
                  f"{top1:.3f} ({len(y)} trials, chance {1 / len(classes):.3f})")


if __name__ == "__main__":
    main()
