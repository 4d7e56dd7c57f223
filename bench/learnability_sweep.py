"""How the oracle, the Conformer and the best baseline grow with SNR and repetitions per word.

Run by hand:

    ./e2h-env python bench/learnability_sweep.py --workdir /tmp/learnability \\
        [--snr -30 -25 -20 -15] [--repetitions 10 20 40] [--jobs 2]

Per SNR, the real pipeline (synthesis, preprocessing with ICA + ICLabel, features) runs on one
synthetic subject of the default preset with that SNR and the largest repetition count, up to
its ``features.npz``. Each smaller repetition count R is then the first R cues of every keyword
(R/2 per session: a learning curve on one recording, so the cells differ only in training
trials, not in noise draws; ICA was fitted on the whole recording). On every (SNR, R,
vocabulary) the default preset's decoders are cross-validated exactly as ``e2h decode train`` does
(same folds, same budgets): the Conformer and the baselines csp and wavelet_lda (fbcsp, the
slowest by far, only where ``--fbcsp`` asks), and chance. Two ceilings are printed:

* ``oracle``: the generator's oracle (``oracle_accuracy.tsv``: matched filters on the
  *artefact-free* trials, 5-fold by trial), measured on all trials of the recording;
* ``known_topo``: the same matched-filter idea on the *preprocessed* epochs of the R-subset, in
  the decoders' folds (``bench/known_topography_ceiling.py``): what a decoder that knew the
  topographies would reach with these trials.

Recordings already made under ``--workdir`` are reused. Writes ``learnability.tsv`` and
``learnability.png`` (top-1 vs repetitions, a panel per vocabulary, a line per SNR) there.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))


def recording_config(snr_db: float, repetitions: int) -> dict:
    return {"synth": {"eeg": {"n_subjects": 1, "n_repetitions": repetitions,
                              "signal": {"snr_db_range": [snr_db, snr_db]}}}}


def make_recording(workdir: Path, snr_db: float, repetitions: int) -> Path:
    """Run the pipeline to features.npz for one SNR; the folder it ran in."""
    folder = workdir / f"snr{snr_db:+.0f}_rep{repetitions}"
    args = [f"{k}={json.dumps(v)}" for k, v in recording_config(snr_db, repetitions).items()]
    cmd = [sys.executable, "-m", "snakemake", "results/eeg/sub-01/features.npz",
           "resources/synth_eeg/derivatives/synth/oracle_accuracy.tsv",
           "--snakefile", str(REPO / "Snakefile"), "--directory", str(folder), "--cores", "1",
           "--config", *args]
    started = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"recording {folder.name} failed:\n{done.stderr[-3000:]}")
    seconds = time.perf_counter() - started
    print(f"{folder.name}: recording + preprocessing + features {seconds:.0f} s", flush=True)
    return folder


def first_repetitions(features, repetitions: int) -> np.ndarray:
    """Mask of the first ``repetitions`` cues of every keyword, half from each session."""
    keep = np.zeros(len(features.y), dtype=bool)
    sessions = sorted(set(features.session.tolist()))
    per_session = max(1, repetitions // len(sessions))
    order = np.argsort(features.trial_id.astype(str), kind="stable")
    for session in sessions:
        for label in np.unique(features.y):
            rows = [i for i in order if features.y[i] == label and features.session[i] == session]
            keep[rows[:per_session]] = True
    return keep


def score_cell(folder: Path, snr_db: float, repetitions: int, max_repetitions: int,
               decoders: tuple[str, ...]) -> list[dict]:
    """Cross-validated top-1 of every decoder and both ceilings on one (SNR, R) cell."""
    import torch
    from known_topography_ceiling import band_covariances, matched_filter_top1

    from e2h.config import load_config
    from e2h.decode.feature_set import FeatureSet
    from e2h.decode.metrics import summarize
    from e2h.decode.settings import DecoderSettings
    from e2h.decode.train import run_cross_validation
    from e2h.settings import from_config

    torch.set_num_threads(1)
    config = load_config(overrides=recording_config(snr_db, max_repetitions))
    config["decoder"]["decoders"] = list(decoders)
    settings = from_config(DecoderSettings, config)
    features = FeatureSet.load(folder / "results/eeg/sub-01/features.npz")
    features = features.subset(first_repetitions(features, repetitions))
    oracle = pd.read_csv(folder / "resources/synth_eeg/derivatives/synth/oracle_accuracy.tsv",
                         sep="\t", dtype={"vocab": str})
    patterns = np.load(folder / "resources/synth_eeg/derivatives/synth/sub-01/"
                       "sub-01_patterns.npz")
    channel = [list(patterns["ch_names"]).index(c) for c in features.ch_names]
    topographies = patterns["band_topographies"][:, :, channel]
    keywords = list(patterns["keywords"])
    cov = band_covariances(features.epochs, features.epochs_sfreq, patterns["bands_hz"])
    names = features.keywords[features.y]
    rows = []
    for vocab in ("6", "24"):
        keep = (np.isin(names, config["vocabulary"]["subset6"]) if vocab == "6"
                else np.ones(len(names), dtype=bool))
        classes, y = np.unique(names[keep], return_inverse=True)
        topo = topographies[[keywords.index(k) for k in classes]]
        row = {"snr_db": snr_db, "repetitions": repetitions, "vocab": vocab,
               "trials": int(keep.sum()), "chance_level": 1 / len(classes),
               "oracle_top1": float(oracle.loc[oracle["vocab"] == vocab, "top1"].iloc[0]),
               "known_topo_top1": matched_filter_top1(cov[keep], topo, y,
                                                      features.session[keep], "auto",
                                                      int(config["seed"]))}
        for decoder in decoders:
            started = time.perf_counter()
            result = run_cross_validation(features, decoder, vocab, settings,
                                          subset6=config["vocabulary"]["subset6"],
                                          seed=config["seed"])
            row[f"{decoder}_top1"] = summarize(result.predictions)["top1"]
            row[f"{decoder}_seconds"] = round(time.perf_counter() - started, 1)
        rows.append(row)
    print(f"snr {snr_db:+.0f} dB, {repetitions} rep.: "
          + ", ".join(f"{r['vocab']} words conformer {r['conformer_top1']:.3f}" for r in rows),
          flush=True)
    return rows


def plot(table: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, vocab in zip(axes, ("6", "24"), strict=True):
        part = table[table["vocab"] == vocab]
        for colour, (snr, rows) in zip(colours, part.groupby("snr_db"), strict=False):
            rows = rows.sort_values("repetitions")
            ax.plot(rows["repetitions"], rows["conformer_top1"], "o-", color=colour,
                    label=f"{snr:+.0f} dB Conformer")
            ax.plot(rows["repetitions"], rows["best_baseline_top1"], "s--", color=colour,
                    alpha=0.6, label=f"{snr:+.0f} dB best baseline")
            ax.plot(rows["repetitions"], rows["known_topo_top1"], ":", color=colour,
                    label=f"{snr:+.0f} dB known topographies")
        ax.axhline(part["chance_level"].iloc[0], color="grey", lw=1, label="chance")
        ax.set_title(f"{vocab} words, one subject, 2 sessions")
        ax.set_xlabel("repetitions per word")
        ax.set_ylabel("held-out top-1")
        ax.set_xticks(sorted(part["repetitions"].unique()))
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=5, fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.14, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workdir", type=Path, required=True)
    parser.add_argument("--snr", type=float, nargs="+", default=[-30.0, -25.0, -20.0, -15.0])
    parser.add_argument("--repetitions", type=int, nargs="+", default=[10, 20, 40])
    parser.add_argument("--jobs", type=int, default=2, help="processes in parallel")
    parser.add_argument("--fbcsp", action="store_true", help="also run fbcsp (slow)")
    parser.add_argument("--replot", action="store_true",
                        help="only redraw learnability.png from an existing learnability.tsv")
    args = parser.parse_args()
    if args.replot:
        table = pd.read_csv(args.workdir / "learnability.tsv", sep="\t", dtype={"vocab": str})
        plot(table, args.workdir / "learnability.png")
        return
    decoders = ("conformer", "csp", "wavelet_lda", *(("fbcsp",) if args.fbcsp else ()),
                "chance")
    baselines = [d for d in decoders if d not in ("conformer", "chance")]
    top = max(args.repetitions)
    with ProcessPoolExecutor(args.jobs) as pool:
        folders = dict(zip(args.snr, pool.map(make_recording, [args.workdir] * len(args.snr),
                                              args.snr, [top] * len(args.snr)), strict=True))
        cells = [(folders[s], s, r, top, decoders) for s in args.snr for r in args.repetitions]
        rows = [row for part in pool.map(score_cell, *zip(*cells, strict=True)) for row in part]
    table = pd.DataFrame(rows)
    best = table[[f"{b}_top1" for b in baselines]].idxmax(axis=1).str.removesuffix("_top1")
    table.insert(5, "best_baseline", best)
    table.insert(6, "best_baseline_top1", table[[f"{b}_top1" for b in baselines]].max(axis=1))
    table["conformer_over_known_topo"] = table["conformer_top1"] / table["known_topo_top1"]
    table.to_csv(args.workdir / "learnability.tsv", sep="\t", index=False, float_format="%.4f")
    plot(table, args.workdir / "learnability.png")
    shown = ["snr_db", "repetitions", "vocab", "trials", "chance_level", "oracle_top1",
             "known_topo_top1", "conformer_top1", "best_baseline", "best_baseline_top1"]
    print(table[shown].to_string(index=False, float_format=lambda v: f"{v:.3f}"))


if __name__ == "__main__":
    main()
