"""How often the judge accepts generated clips as their keyword, with more samples than the DAG's
evaluation draws (`motion.generate.clips_per_keyword`, 2 by default: too few for a per-keyword
share).

Run by hand (one torch thread), on a model folder (tokenizer.pt, lm.pt, judge.pt: a run's
results/motion/model or the release in resources/motion):

    .venv/bin/python bench/generated_acceptance.py --model-dir resources/motion \\
        --clips-per-keyword 20 --seed 1 --out-dir /tmp/accept

Generates the clips of the 6-word subset (or --keywords) with the preset's sampling settings and
the given seed (pick one other than the run's, for samples the DAG never drew), and prints one
JSON line: per keyword the accepted share, the judge's three commonest verdicts, and how many
clips are frozen (``e2h.motion.generate.metrics.is_frozen``: in at least half the frames no
joint moves faster than 0.15 m/s: one pose held, which a judge may still accept) and how many
of those were accepted.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import torch  # noqa: E402

from e2h.config import deep_merge, load_config  # noqa: E402
from e2h.formats.motion_clip import load_clip  # noqa: E402
from e2h.formats.skeleton import JOINT_INDEX  # noqa: E402
from e2h.motion.generate.evaluation import judge_all  # noqa: E402
from e2h.motion.generate.metrics import is_frozen  # noqa: E402
from e2h.motion.generate.sampling import generate_files  # noqa: E402
from e2h.motion.judge import Judge  # noqa: E402
from e2h.motion.settings import GenerateSettings  # noqa: E402
from e2h.settings import from_config  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model-dir", type=Path, required=True)
    parser.add_argument("--clips-per-keyword", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out-dir", type=Path, required=True)
    parser.add_argument("--keywords", nargs="*", help="default: vocabulary.subset6")
    parser.add_argument("--preset", default="default")
    args = parser.parse_args()
    torch.set_num_threads(1)
    config = load_config(overrides=deep_merge(
        {"preset": args.preset},
        {"motion": {"generate": {"clips_per_keyword": args.clips_per_keyword}}}))
    keywords = args.keywords or list(config["vocabulary"]["subset6"])
    generate_files(args.model_dir / "tokenizer.pt", args.model_dir / "lm.pt", keywords,
                   args.seed, from_config(GenerateSettings, config), args.out_dir)
    judge = Judge.load(args.model_dir / "judge.pt")
    joints = [JOINT_INDEX[name] for name in judge.names]
    result = {}
    for keyword in keywords:
        clips = [load_clip(p) for p in sorted(args.out_dir.glob(f"{keyword}_*.npz"))]
        _, probs = judge_all(judge, [c.joints[:, joints] for c in clips])
        verdicts = [judge.keywords[i] for i in probs.argmax(axis=1)]
        frozen = [is_frozen(c.joints, c.fps) for c in clips]
        result[keyword] = {
            "accepted": round(verdicts.count(keyword) / len(verdicts), 3),
            "n": len(verdicts),
            "verdicts": collections.Counter(verdicts).most_common(3),
            "frozen": sum(frozen),
            "frozen_accepted": sum(f and v == keyword for f, v in zip(frozen, verdicts,
                                                                       strict=True))}
    mean = sum(r["accepted"] for r in result.values()) / len(result)
    print(json.dumps({"model_dir": str(args.model_dir), "seed": args.seed,
                      "mean_accepted": round(mean, 3), "per_keyword": result}))


if __name__ == "__main__":
    main()
