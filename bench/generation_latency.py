"""Keyword → robot clip latency for a 4 s motion on one CPU thread.

Run by hand (after the workflow trained the models):
    .venv/bin/python bench/generation_latency.py [--models results/motion/model] [--repeats 5]

Times, per keyword prompt, median over ``--repeats``: LM sampling of exactly ``--tokens`` motion
tokens (30 = 120 frames = 4 s at 30 fps; min = max tokens, so the length is fixed), tokenizer
decoding + inverse features → joints + the common clip (root orientation by IK), and the
retargeting of that clip to the Tien Kung (IK, smoothing, grounding). Target of the issue:
LM + decoder ≤ 200 ms.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from e2h.config import load_config  # noqa: E402
from e2h.motion.generate import MotionGenerator, description, generated_clip  # noqa: E402
from e2h.motion.generate.lm import sample_codes  # noqa: E402
from e2h.motion.retarget import RetargetSettings, retarget_clip  # noqa: E402
from e2h.robot.model import RobotModel  # noqa: E402
from e2h.robot.spec import tienkung_lite  # noqa: E402
from e2h.settings import from_config  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", type=Path, default=Path("results/motion/model"))
    parser.add_argument("--keywords", nargs="+", default=["walking", "jumping", "waving"])
    parser.add_argument("--tokens", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    generator = MotionGenerator.load(args.models / "tokenizer.pt", args.models / "lm.pt")
    robot = RobotModel.load(tienkung_lite())
    settings = from_config(RetargetSettings, load_config())
    sizes = generator.lm.sizes
    print(f"LM d={sizes.d_model} layers={sizes.n_layers} vocab={sizes.vocab_size}; tokenizer "
          f"width={generator.tokenizer.sizes.width} codes={generator.tokenizer.sizes.n_codes}; "
          f"{args.tokens} tokens = {4 * args.tokens} frames; torch threads "
          f"{torch.get_num_threads()}")
    print("keyword\tlm_ms\tdecode_ms\tlm+decode_ms\tretarget_ms\ttotal_ms\tframes")
    totals = []
    for keyword in args.keywords:
        if keyword not in generator.vocab.keywords:
            continue
        text = description(keyword)
        lm_t, dec_t, ret_t = [], [], []
        for r in range(args.repeats):
            gen = torch.Generator().manual_seed(r)
            start = time.perf_counter()
            codes = sample_codes(generator.lm, generator.vocab, text, min_tokens=args.tokens,
                                 max_tokens=args.tokens, generator=gen)[0]
            lm_t.append(time.perf_counter() - start)
            start = time.perf_counter()
            clip = generated_clip(generator.decode(codes), keyword, f"{keyword}_bench", text)
            dec_t.append(time.perf_counter() - start)
            start = time.perf_counter()
            retarget_clip(clip, robot, settings)
            ret_t.append(time.perf_counter() - start)
        lm_ms, dec_ms, ret_ms = (1000 * float(np.median(t)) for t in (lm_t, dec_t, ret_t))
        totals.append(lm_ms + dec_ms)
        print(f"{keyword}\t{lm_ms:.1f}\t{dec_ms:.1f}\t{lm_ms + dec_ms:.1f}\t{ret_ms:.1f}\t"
              f"{lm_ms + dec_ms + ret_ms:.1f}\t{clip.n_frames}")
    print(f"median LM + decoder: {np.median(totals):.1f} ms (target <= 200 ms)")


if __name__ == "__main__":
    main()
