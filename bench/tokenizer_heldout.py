"""The motion tokenizer alone: train it on a finished run's training set with the config's
tokenizer settings (plus overrides) and measure its round trip on the held-out library clips,
without the LM, the judge or generation (minutes instead of the stage's quarter hour).

Run by hand (one torch thread), e.g. on the results of a `bench/generation_table.py` run:

    .venv/bin/python bench/tokenizer_heldout.py --results /tmp/opt/A/results \\
        --config-json '{"motion": {"tokenizer": {"width": 128, "n_codes": 256, "steps": 2000}}}'

Prints one JSON line: the settings, training seconds, the training reconstruction loss and the
codebook perplexity at every tenth of training, the mean dead-code resets per step in each
tenth, and the held-out VQ MPJPE (cm, global and root-relative) on the clips that
`evaluate-generation` holds out (same split: `motion.features.library_train_fraction`, `seed`).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from e2h.config import deep_merge, load_config  # noqa: E402
from e2h.motion.dataset import (  # noqa: E402
    generator_clips,
    library_clip,
    load_training_set,
    split_library,
)
from e2h.motion.generate.codes import reconstruct  # noqa: E402
from e2h.motion.generate.features import (  # noqa: E402
    Normalizer,
    feature_weights,
    joints_to_features,
    mpjpe,
)
from e2h.motion.generate.tokenizer import TokenizerSizes, TokenizerTraining  # noqa: E402
from e2h.motion.generate.tokenizer_training import train_tokenizer  # noqa: E402
from e2h.motion.settings import MotionSettings  # noqa: E402
from e2h.settings import from_config  # noqa: E402


def deciles(series: list[float], digits: int = 3) -> list[float]:
    """The series at 0, 10, …, 100 % of its length."""
    last = len(series) - 1
    return [round(series[min(last, i * len(series) // 10)], digits) for i in range(11)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, required=True,
                        help="a run's results folder (motion/model/training_clips.npz, "
                             "motion/library/)")
    parser.add_argument("--preset", default="default")
    parser.add_argument("--config-json", default="{}", help="overrides on top of the preset")
    args = parser.parse_args()
    torch.set_num_threads(1)
    config = load_config(overrides=deep_merge({"preset": args.preset},
                                              json.loads(args.config_json)))
    motion = from_config(MotionSettings, config)
    settings, seed = motion.tokenizer, int(config["seed"])
    clips = generator_clips(load_training_set(args.results / "motion/model/training_clips.npz"),
                            str(motion.features.generator_synthetic))
    feats = [joints_to_features(c.joints) for c in clips]
    normalizer = Normalizer.fit(feats)
    norm = [normalizer.normalize(f).astype(np.float32) for f in feats]
    start = time.perf_counter()
    model, history = train_tokenizer(
        norm, TokenizerSizes.from_settings(settings, norm[0].shape[1]),
        TokenizerTraining.from_settings(settings), seed, None,
        feature_weights(float(settings.root_weight), float(settings.rotation_weight)),
        normalizer, [c.keyword for c in clips])
    seconds = time.perf_counter() - start
    library = sorted((args.results / "motion/library").glob("*.npz"))
    _, held = split_library(library, float(motion.features.library_train_fraction), seed)
    pairs = [reconstruct(model, normalizer, library_clip(p).joints) for p in held]
    resets = history["dead_code_resets"]
    print(json.dumps({
        "tokenizer": {k: getattr(settings, k) for k in ("width", "code_dim", "n_codes", "depth",
                                                        "steps", "batch_size", "lr")},
        "train_seconds": round(seconds, 1), "n_train_clips": len(clips),
        "train_recon_deciles": deciles(history["recon"]),
        "perplexity_deciles": deciles(history["perplexity"], 1),
        "dead_code_resets_per_step_deciles": deciles(resets, 2),
        "n_heldout": len(held),
        "heldout_vq_mpjpe_cm": round(100 * float(np.mean([mpjpe(a, b) for a, b in pairs])), 2),
        "heldout_vq_mpjpe_root_relative_cm": round(100 * float(np.mean(
            [mpjpe(a, b, root_relative=True) for a, b in pairs])), 2)}))


if __name__ == "__main__":
    main()
