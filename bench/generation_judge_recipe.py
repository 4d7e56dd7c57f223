"""Choose the judge's recipe on training data only: an inner validation split by take.

Run by hand (after a mixed library is imported into <workdir>/results/motion/library, e.g. by
bench/generation_table.py or the workflow):

    .venv/bin/python bench/generation_judge_recipe.py --workdir W --config-json '{...}' \\
        --variants '[{}, {"augment_copies": 3}]'

A variant's keys that are not ``motion.judge`` keys set the fixed fields of
``e2h.motion.judge.model.JudgeTraining`` (e.g. ``arm_rotation_deg``).

The training clips of the configuration (synthetic training variations + the library's
training split, exactly what `e2h motion training-set` writes) are split once more: the
recorded clips of ``--inner-styles`` styles (default: 3 of the training styles other than
"normal", a seeded draw) are the inner validation set; every variant (``motion.judge``
overrides; ``judge_synthetic: fill`` also drops the synthetic training clips of keywords with
recorded ones) trains on the rest and is scored on them (top-1 per keyword). The held-out
evaluation clips of the configuration are never loaded. One torch thread.

``--unrecorded K ...`` asks how the judge meets recorded motion of a keyword it knows only from
the synthetic generator (as the held-out CMU jumping, squatting and turning clips are): the
recorded training clips of those keywords are dropped (their synthetic ones stay), and their
inner validation clips are scored apart from the others'. ``--mirrored`` scores the left-right
mirror images of the inner validation clips instead (a wave with the other hand, a kick with
the other leg: a judge that depends on the side fails them). A variant's ``"ensemble": N``
trains N judges (seeds seed, seed + 1, …) and scores their mean keyword probabilities beside
the first judge alone.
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
from inner_split import inner_split, training_styles  # noqa: E402

from e2h.config import deep_merge, load_config  # noqa: E402
from e2h.formats.skeleton import JOINT_INDEX, mirror_points  # noqa: E402
from e2h.motion.dataset import generator_clips, training_keywords  # noqa: E402
from e2h.motion.generate.training_set import training_clips  # noqa: E402
from e2h.motion.judge.features import judge_features, judge_joint_names  # noqa: E402
from e2h.motion.judge.model import Judge, JudgeSizes, JudgeTraining  # noqa: E402
from e2h.motion.judge.training import train_judge_ensemble  # noqa: E402
from e2h.motion.settings import FeaturesSettings, JudgeSettings  # noqa: E402
from e2h.motion.sources import generation_keywords, motion_clips  # noqa: E402
from e2h.paths import WorkflowPaths  # noqa: E402
from e2h.robot.spec import robot_spec_from_config  # noqa: E402
from e2h.settings import from_config  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="default")
    parser.add_argument("--config-json", default="{}")
    parser.add_argument("--workdir", type=Path, required=True)
    parser.add_argument("--inner-styles", nargs="*", default=None)
    parser.add_argument("--variants", default="[{}]", help="JSON list of motion.judge overrides")
    parser.add_argument("--unrecorded", nargs="*", default=[],
                        help="keywords whose recorded training clips are dropped")
    parser.add_argument("--mirrored", action="store_true",
                        help="score the mirror images of the inner validation clips")
    args = parser.parse_args()
    os.chdir(args.workdir)
    torch.set_num_threads(1)
    config = load_config(overrides=deep_merge({"preset": args.preset},
                                              json.loads(args.config_json)))
    paths = WorkflowPaths.from_config(config)
    seed = int(config["seed"])
    library = [paths.motion_library_clip(c) for c in sorted(motion_clips(
        config, paths.synth_motion_dir))]
    features = from_config(FeaturesSettings, config)
    clips = training_clips(generation_keywords(config), library, features,
                           float(config["motion"]["synth"]["duration_s"]), seed)
    unrecorded = set(args.unrecorded)
    train, val, inner = inner_split(clips, training_styles(library), seed, args.inner_styles,
                                    unrecorded)
    print(f"inner validation styles {sorted(inner)}: {len(val)} recorded clips; "
          f"training on {len(train)} clips ({sum(c.recorded for c in train)} recorded); "
          f"known only from the synthetic generator: {sorted(unrecorded)}")
    names = judge_joint_names(tuple(robot_spec_from_config(config).keypoints))
    idx = [JOINT_INDEX[n] for n in names]
    val_points = [(mirror_points(c.joints[:, idx], names) if args.mirrored else c.joints[:, idx],
                   c.keyword) for c in val]
    words = training_keywords(generation_keywords(config), clips)
    base = from_config(JudgeSettings, config)
    for variant in json.loads(args.variants):
        variant = dict(variant)
        synthetic = variant.pop("judge_synthetic", "all")
        members = int(variant.pop("ensemble", 1))
        fixed = {k: variant.pop(k) for k in list(variant) if k not in base.__dict__}
        settings = JudgeSettings(**(base.__dict__ | variant))
        mine = generator_clips(train, synthetic)
        data = [(c.joints[:, idx], c.keyword) for c in mine]
        n_features = judge_features(data[0][0][:3], names).shape[1]
        sizes = JudgeSizes.from_settings(settings, n_features, len(words))
        start = time.process_time()
        judge, _ = train_judge_ensemble(data, names, words, sizes,
                                        JudgeTraining.from_settings(settings, **fixed), seed,
                                        members)
        cpu = time.process_time() - start
        label = json.dumps(variant | fixed | {"judge_synthetic": synthetic})
        single = Judge(judge.members[:1], judge.names, judge.keywords)   # member 0 alone
        scored = [("single", single)] + ([(f"ensemble of {members}", judge)]
                                         if members > 1 else [])
        for what, scorer in scored:
            probs = np.stack([scorer.judge(points)[1] for points, _ in val_points])
            report(f"{label} {what}", cpu, probs, val_points, words, unrecorded)


def report(label: str, cpu: float, probs: np.ndarray, val_points: list, words: list[str],
           unrecorded: set[str]) -> None:
    """Print one line: top-1 of the recorded-trained and synthetic-only keywords' clips, per
    keyword, and the mistakes."""
    hits: dict[str, list[bool]] = {}
    mistakes: dict[str, list[str]] = {}
    for p, (_, keyword) in zip(probs, val_points, strict=True):
        predicted = words[int(np.argmax(p))]
        hits.setdefault(keyword, []).append(predicted == keyword)
        if predicted != keyword:
            mistakes.setdefault(keyword, []).append(predicted)
    per = {k: float(np.mean(v)) for k, v in sorted(hits.items())}
    apart = {"recorded-trained": [h for k, v in hits.items() if k not in unrecorded
                                  for h in v],
             "synthetic-only": [h for k, v in hits.items() if k in unrecorded for h in v]}
    top1 = {name: float(np.mean(v)) for name, v in apart.items() if v}
    print(f"{label}\t{cpu:.0f} s CPU\t"
          + " ".join(f"{name} top-1 {v:.3f} ({len(apart[name])})" for name, v in top1.items())
          + "\t" + " ".join(f"{k}:{v:.2f}" for k, v in per.items())
          + "\tmistakes " + json.dumps({k: sorted(v) for k, v in mistakes.items()}),
          flush=True)


if __name__ == "__main__":
    main()
