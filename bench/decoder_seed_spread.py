"""How much of a decoder comparison is the seed: ``e2h decode train`` again with other seeds.

The seed sets the folds (every decoder shares them) and the networks' initialisation, so one
seed's held-out top-1 of a 45-trial recording moves by whole trials (2.2 points each). Run by
hand on a finished run (nothing is re-preprocessed), with the stage config its decode job used
(``results/configs/stage-*.json``, the one with a ``decoder`` section and no ``preprocess``):

    nice -n 10 .venv/bin/python bench/decoder_seed_spread.py \\
        --config-json /tmp/feet/results/configs/stage-deaac21dc0c5.json \\
        --features /tmp/feet/results/eeg/sub-001/features.npz --subject 001 --vocab 6 \\
        --decoders conformer mne_csp --seeds 0 1 2 3 --out /tmp/feet/spread

Prints one line per seed (each decoder's top-1 and the first decoder's gap to the last) and the
mean ± sd over seeds; writes ``spread.tsv`` under ``--out``. The runs are tracked in
``--out``'s own MLflow store (experiment ``seed-spread``), not the run's.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd


def run_seed(config: dict, seed: int, args: argparse.Namespace) -> dict[str, float]:
    """Top-1 per decoder of ``e2h decode train`` at ``seed``."""
    out_root = args.out / f"seed-{seed}"
    out_root.mkdir(parents=True, exist_ok=True)
    seeded = out_root / "config.json"
    seeded.write_text(json.dumps(config | {"seed": int(seed)}))
    command = [str(Path(sys.executable).with_name("e2h")), "decode", "train",
               "--config-json", f"@{seeded}", "--features", str(args.features),
               "--decoders", *args.decoders, "--vocab", args.vocab, "--subject", args.subject,
               "--threads", str(args.threads), "--out-root", str(out_root)]
    with open(out_root / "decode.log", "w") as log:
        subprocess.run(command, check=True, stdout=log, stderr=subprocess.STDOUT)
    return {d: float(json.loads((out_root / d / "metrics.json").read_text())["top1"])
            for d in args.decoders}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--config-json", type=Path, required=True)
    parser.add_argument("--features", type=Path, required=True)
    parser.add_argument("--subject", required=True)
    parser.add_argument("--vocab", default="6")
    parser.add_argument("--decoders", nargs="+", required=True)
    parser.add_argument("--seeds", nargs="+", type=int, required=True)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    config = json.loads(args.config_json.read_text())
    config["tracking"] = dict(config.get("tracking", {}), experiment="seed-spread")
    config["results_dir"] = str(args.out / "results")
    rows = []
    first, last = args.decoders[0], args.decoders[-1]
    for seed in args.seeds:
        top1 = run_seed(config, seed, args)
        rows.append({"seed": seed, **top1, "gap": top1[last] - top1[first]})
        print(f"seed {seed}: " + "  ".join(f"{d} {100 * v:.1f}" for d, v in top1.items())
              + f"  {last} − {first} {100 * rows[-1]['gap']:+.1f} points", flush=True)
    table = pd.DataFrame(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "spread.tsv", sep="\t", index=False)
    for column in [*args.decoders, "gap"]:
        values = 100 * table[column].to_numpy(float)
        sd = values.std(ddof=1) if len(values) > 1 else 0.0
        print(f"{column}: mean {values.mean():.1f} ± {sd:.1f} (min {values.min():.1f}, "
              f"max {values.max():.1f}) over {len(values)} seeds")
    gaps = 100 * table["gap"].to_numpy(float)
    within = int(np.sum(gaps <= 5.0 + 1e-9))
    print(f"seeds with {last} − {first} ≤ 5 points: {within} / {len(gaps)}")


if __name__ == "__main__":
    main()
