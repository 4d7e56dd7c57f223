"""How the oracle, the Conformer and the best baseline grow with SNR and repetitions per word.

Run by hand (each cell is the real pipeline — synthesis, preprocessing with ICA, features,
cross-validated decoders — on one synthetic subject of the default preset, with its SNR fixed
and its repetitions per word set):

    ./e2h-env python bench/learnability_sweep.py --workdir /tmp/learnability \\
        [--snr -30 -25 -20 -15] [--repetitions 10 20 40] [--cores 2]

Cells already computed under ``--workdir`` are reused (Snakemake finds nothing to do), so the
sweep can be stopped and resumed. Writes ``learnability.tsv`` (one row per cell × vocabulary:
oracle, conformer, best baseline and which one, chance, trials) and ``learnability.png`` (top-1
vs SNR, one panel per vocabulary, a line per repetition count) into ``--workdir`` and prints
the table as Markdown.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

REPO = Path(__file__).resolve().parents[1]
BASELINES = ("csp", "fbcsp", "wavelet_lda")
DECODERS = ("conformer", *BASELINES, "chance")


def run_cell(workdir: Path, snr_db: float, repetitions: int, cores: int) -> tuple[Path, float]:
    """Run the pipeline up to the accuracy table for one cell; (its folder, wall seconds)."""
    folder = workdir / f"snr{snr_db:+.0f}_rep{repetitions}"
    config = {"synth": {"eeg": {"n_subjects": 1, "n_repetitions": repetitions,
                                "signal": {"snr_db_range": [snr_db, snr_db]}}},
              "decoder": {"decoders": list(DECODERS)}}
    args = [f"{key}={json.dumps(value)}" for key, value in config.items()]
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "Snakefile"),
           "--directory", str(folder), "--cores", str(cores), "--quiet",
           "results/eeg/accuracy_table.tsv",
           "resources/synth_eeg/derivatives/synth/oracle_accuracy.tsv", "--config", *args]
    started = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"cell {folder.name} failed:\n{done.stderr[-3000:]}")
    return folder, time.perf_counter() - started


def cell_rows(folder: Path, snr_db: float, repetitions: int, seconds: float) -> list[dict]:
    """One row per vocabulary from the cell's decoder metrics and oracle table."""
    oracle = pd.read_csv(folder / "resources/synth_eeg/derivatives/synth/oracle_accuracy.tsv",
                         sep="\t", dtype={"vocab": str})
    rows = []
    for vocab in ("6", "24"):
        metrics = {d: json.loads((folder / f"results/eeg/sub-01/vocab-{vocab}/{d}/metrics.json")
                                 .read_text()) for d in DECODERS}
        best = max(BASELINES, key=lambda d: metrics[d]["top1"])
        rows.append({
            "snr_db": snr_db, "repetitions": repetitions, "vocab": vocab,
            "trials": metrics["conformer"]["n_trials"],
            "oracle_top1": float(oracle.loc[oracle["vocab"] == vocab, "top1"].iloc[0]),
            "conformer_top1": metrics["conformer"]["top1"],
            "conformer_top3": metrics["conformer"]["top3"],
            "best_baseline": best, "best_baseline_top1": metrics[best]["top1"],
            "chance_top1": metrics["conformer"]["chance_top1"],
            "conformer_p": metrics["conformer"].get("p_top1"),
            "cell_seconds": round(seconds, 1),
        })
    return rows


def plot(table: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, vocab in zip(axes, ("6", "24"), strict=True):
        part = table[table["vocab"] == vocab]
        for colour, (reps, rows) in zip(colours, part.groupby("repetitions"), strict=False):
            rows = rows.sort_values("snr_db")
            ax.plot(rows["snr_db"], rows["conformer_top1"], "o-", color=colour,
                    label=f"Conformer, {reps} rep.")
            ax.plot(rows["snr_db"], rows["best_baseline_top1"], "s--", color=colour, alpha=0.6,
                    label=f"best baseline, {reps} rep.")
            ax.plot(rows["snr_db"], rows["oracle_top1"], ":", color=colour, alpha=0.8,
                    label=f"oracle, {reps} rep.")
        ax.axhline(part["chance_top1"].iloc[0], color="grey", lw=1, label="chance")
        ax.set_title(f"{vocab} words, one subject")
        ax.set_xlabel("SNR (dB)")
        ax.set_ylabel("held-out top-1")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workdir", type=Path, required=True)
    parser.add_argument("--snr", type=float, nargs="+", default=[-30.0, -25.0, -20.0, -15.0])
    parser.add_argument("--repetitions", type=int, nargs="+", default=[10, 20, 40])
    parser.add_argument("--cores", type=int, default=2)
    args = parser.parse_args()
    rows = []
    for repetitions in args.repetitions:
        for snr_db in args.snr:
            folder, seconds = run_cell(args.workdir, snr_db, repetitions, args.cores)
            rows += cell_rows(folder, snr_db, repetitions, seconds)
            print(f"{folder.name}: {seconds:.0f} s", flush=True)
    table = pd.DataFrame(rows)
    table.to_csv(args.workdir / "learnability.tsv", sep="\t", index=False, float_format="%.4f")
    plot(table, args.workdir / "learnability.png")
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))


if __name__ == "__main__":
    main()
