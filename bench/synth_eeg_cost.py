"""Generation time, disk size and peak memory of one synthetic subject per preset.

Run by hand:  ./e2h-env python bench/synth_eeg_cost.py [tiny default paper]

For tiny and default one whole subject is generated; for paper one paper-sized run of a subject
(1 session, 1 run, ceil(250 / 24) = 11 cues per keyword). Each runs in a temporary folder, in a
child process (this script with ``--child``) so that its peak memory (ru_maxrss) is its own.
Time and disk are extrapolated linearly in the number of trials to a whole subject and to the
preset's whole dataset (one job at a time). Prints one table.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _measure(preset: str, one_run: bool) -> None:
    from e2h.config import load_config
    from e2h.settings import from_config
    from e2h.synth.bids import folder_mb, synthesize_subject
    from e2h.synth.settings import SynthEEGSettings
    from e2h.vocabulary import VocabularySettings

    overrides: dict = {"preset": preset}
    if one_run:
        full = load_config(overrides=overrides)["synth"]["eeg"]
        n_runs = full["n_sessions"] * full["runs_per_session"]
        overrides["synth"] = {"eeg": {"n_sessions": 1, "runs_per_session": 1, "oracle_folds": 3,
                                      "n_repetitions": -(-full["n_repetitions"] // n_runs)}}
    config = load_config(overrides=overrides)
    root = Path(tempfile.mkdtemp(prefix=f"synth-{preset}-"))
    try:
        started = time.perf_counter()
        truth = synthesize_subject(from_config(SynthEEGSettings, config),
                                   from_config(VocabularySettings, config), config["seed"], "01",
                                   root, root / "derivatives" / "synth")
        seconds = time.perf_counter() - started
        print(json.dumps({
            "seconds": seconds,
            "bids_mb": folder_mb(root / "sub-01"),
            "truth_mb": folder_mb(root / "derivatives" / "synth" / "sub-01"),
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "recording_h": sum(r["duration_s"] for r in truth["runs"]) / 3600,
            "n_trials": truth["n_trials"],
            "oracle": {v: round(a["top1"], 3) for v, a in truth["oracle"].items()},
        }))
    finally:
        shutil.rmtree(root, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("presets", nargs="*", default=["tiny", "default", "paper"])
    parser.add_argument("--child", nargs=2, metavar=("PRESET", "ONE_RUN"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        preset, one_run = args.child
        _measure(preset, one_run == "run")
        return

    from e2h.config import load_config

    rows = []
    for preset in args.presets:
        full = load_config(overrides={"preset": preset})["synth"]["eeg"]
        one_run = preset == "paper"
        done = subprocess.run([sys.executable, __file__, "--child", preset,
                               "run" if one_run else "subject"],
                              capture_output=True, text=True, check=True)
        result = json.loads(done.stdout.strip().splitlines()[-1])
        subject_trials = full["n_repetitions"] * len(load_config()["vocabulary"]["words"])
        scale = subject_trials / result["n_trials"]
        rows.append({
            "preset": preset,
            "measured": f"{result['n_trials']}/{subject_trials} trials",
            "subject_recording_h": round(result["recording_h"] * scale, 2),
            "subject_gen_s": round(result["seconds"] * scale, 1),
            "subject_bids_mb": round(result["bids_mb"] * scale, 1),
            "subject_truth_mb": round(result["truth_mb"] * scale, 1),
            "peak_rss_mb": round(result["peak_rss_mb"]),
            "dataset_gen_min": round(result["seconds"] * scale * full["n_subjects"] / 60, 1),
            "dataset_disk_gb": round((result["bids_mb"] + result["truth_mb"]) * scale
                                     * full["n_subjects"] / 1024, 2),
            "oracle_top1_sub01": json.dumps(result["oracle"]),
        })
    header = list(rows[0])
    print("\t".join(header))
    for row in rows:
        print("\t".join(str(row[h]) for h in header))


if __name__ == "__main__":
    main()
