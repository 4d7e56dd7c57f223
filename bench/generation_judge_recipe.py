"""Choose the judge's recipe on training data only: an inner validation split by take.

Run by hand (after a mixed library is imported into <workdir>/results/motion/library, e.g. by
bench/generation_table.py or the workflow):

    .venv/bin/python bench/generation_judge_recipe.py --workdir W --config-json '{...}' \\
        --variants '[{}, {"augment_copies": 3}]'

The training clips of the configuration (synthetic training variations + the library's
training split, exactly what `e2h motion training-set` writes) are split once more: the
recorded clips of ``--inner-styles`` styles (default: 3 of the training styles other than
"normal", a seeded draw) are the inner validation set; every variant (``motion.judge``
overrides; ``judge_synthetic: fill`` also drops the synthetic training clips of keywords with
recorded ones) trains on the rest and is scored on them (top-1 per keyword). The held-out
evaluation clips of the configuration are never loaded. One torch thread.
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
from e2h.formats.motion_clip import load_clip  # noqa: E402
from e2h.formats.skeleton import JOINT_INDEX  # noqa: E402
from e2h.motion.dataset import generator_clips, training_keywords  # noqa: E402
from e2h.motion.generate.training_set import training_clips  # noqa: E402
from e2h.motion.judge.features import judge_features, judge_joint_names  # noqa: E402
from e2h.motion.judge.model import JudgeSizes, JudgeTraining  # noqa: E402
from e2h.motion.judge.training import train_judge  # noqa: E402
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
    args = parser.parse_args()
    os.chdir(args.workdir)
    torch.set_num_threads(1)
    config = load_config(overrides=deep_merge({"preset": args.preset},
                                              json.loads(args.config_json)))
    paths = WorkflowPaths.from_config(config)
    seed = int(config["seed"])
    library = [paths.motion_library_clip(c) for c in sorted(motion_clips(
        config, paths.synth_motion_dir))]
    style = {}
    for path in library:
        clip = load_clip(path)
        if clip.provenance.get("split") == "train":
            style[clip.name] = clip.provenance.get("style", "")
    features = from_config(FeaturesSettings, config)
    clips = training_clips(generation_keywords(config), library, features,
                           float(config["motion"]["synth"]["duration_s"]), seed)

    def style_of(name: str) -> str:
        base = name.rsplit("_s", 1)[0] if name not in style else name
        return style.get(base, "")

    styles = sorted({style_of(c.name) for c in clips if c.recorded} - {"", "normal"})
    inner = set(args.inner_styles or np.random.default_rng(seed).choice(styles, 3,
                                                                          replace=False))
    val = [c for c in clips if c.recorded and style_of(c.name) in inner]
    train = [c for c in clips if not (c.recorded and style_of(c.name) in inner)]
    print(f"inner validation styles {sorted(inner)}: {len(val)} recorded clips; "
          f"training on {len(train)} clips ({sum(c.recorded for c in train)} recorded)")
    names = judge_joint_names(tuple(robot_spec_from_config(config).keypoints))
    idx = [JOINT_INDEX[n] for n in names]
    words = training_keywords(generation_keywords(config), clips)
    base = from_config(JudgeSettings, config)
    rows = []
    for variant in json.loads(args.variants):
        variant = dict(variant)
        synthetic = variant.pop("judge_synthetic", "all")
        settings = JudgeSettings(**(base.__dict__ | variant))
        mine = generator_clips(train, synthetic)
        data = [(c.joints[:, idx], c.keyword) for c in mine]
        n_features = judge_features(data[0][0][:3], names).shape[1]
        sizes = JudgeSizes.from_settings(settings, n_features, len(words))
        start = time.process_time()
        judge, _ = train_judge(data, names, words, sizes, JudgeTraining.from_settings(settings),
                               seed)
        cpu = time.process_time() - start
        hits: dict[str, list[bool]] = {}
        for c in val:
            _, probs = judge.judge(c.joints[:, idx])
            hits.setdefault(c.keyword, []).append(words[int(np.argmax(probs))] == c.keyword)
        top1 = float(np.mean([h for v in hits.values() for h in v]))
        per = {k: float(np.mean(v)) for k, v in sorted(hits.items())}
        rows.append((json.dumps(variant | {"judge_synthetic": synthetic}), top1, per, cpu))
        print(f"{rows[-1][0]}\ttop-1 {top1:.3f}\t{cpu:.0f} s CPU\t"
              + " ".join(f"{k}:{v:.2f}" for k, v in per.items()), flush=True)


if __name__ == "__main__":
    main()
