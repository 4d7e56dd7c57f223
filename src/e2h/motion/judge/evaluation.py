"""The judge on the held-out library clips: one verdict per clip and the top-1 per keyword.

Outputs (``results/motion/judge_eval.tsv`` and ``.md`` / ``.json`` beside it): per held-out
library clip its provenance (source, style), keyword, the judge's top 1 and top 3; the markdown
has the per-keyword table (clips, top-1, top-3) of the recorded clips (real motion capture) and
of the synthetic ones, and the totals; the json the same as numbers.
"""

from __future__ import annotations

import csv
import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from e2h.formats.motion_clip import load_clip
from e2h.formats.skeleton import JOINT_INDEX
from e2h.io_utils import atomic_path, write_json
from e2h.motion.dataset import split_library
from e2h.motion.judge.model import Judge

log = logging.getLogger(__name__)

VERDICT_COLUMNS = ("clip", "source", "kind", "style", "keyword", "predicted", "correct", "top3",
                   "probability")


def judge_heldout(judge_path: Path, library: Sequence[Path], fraction: float, seed: int,
                  out: Path) -> dict[str, float]:
    """Judge every held-out library clip (:func:`e2h.motion.dataset.split_library`), write the
    three files of the module docstring, return the totals (``recorded_top1``,
    ``recorded_clips``, ``recorded_keyword_mean_top1``, ``synthetic_top1``, ...).

    Raises:
        ValueError: no held-out clip.
    """
    judge = Judge.load(judge_path)
    idx = [JOINT_INDEX[n] for n in judge.names]
    _, held = split_library(library, fraction, seed)
    if not held:
        raise ValueError("no held-out library clips to judge")
    rows = []
    for path in held:
        clip = load_clip(path)
        _, probs = judge.judge(clip.joints[:, idx])
        order = np.argsort(-probs)
        prov = clip.provenance
        kind = prov.get("kind", "synthetic")
        rows.append({"clip": clip.name, "source": prov.get("source", "synthetic"),
                     "kind": "synthetic" if kind == "synthetic" else "recorded",
                     "style": prov.get("style", ""), "keyword": clip.keyword,
                     "predicted": judge.keywords[order[0]],
                     "correct": int(judge.keywords[order[0]] == clip.keyword),
                     "top3": ",".join(judge.keywords[i] for i in order[:3]),
                     "in_top3": clip.keyword in [judge.keywords[i] for i in order[:3]],
                     "probability": f"{probs[order[0]]:.3f}"})
    tables = {kind: per_keyword([r for r in rows if r["kind"] == kind])
              for kind in ("recorded", "synthetic")}
    totals = {}
    for kind, table in tables.items():
        chosen = [r for r in rows if r["kind"] == kind]
        if chosen:
            totals[f"{kind}_clips"] = float(len(chosen))
            totals[f"{kind}_top1"] = float(np.mean([r["correct"] for r in chosen]))
            totals[f"{kind}_top3"] = float(np.mean([r["in_top3"] for r in chosen]))
            totals[f"{kind}_keyword_mean_top1"] = float(np.mean([t["top1"]
                                                                 for t in table.values()]))
    with atomic_path(out) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, delimiter="\t", lineterminator="\n")
        writer.writerow(VERDICT_COLUMNS)
        for r in rows:
            writer.writerow([r[c] for c in VERDICT_COLUMNS])
    with atomic_path(out.with_suffix(".md")) as tmp:
        tmp.write_text(markdown(tables, totals) + "\n")
    write_json(out.with_suffix(".json"), {"totals": totals, "per_keyword": tables,
                                          "judge": str(judge_path)})
    log.info("judge on held-out clips: %s", totals)
    return totals


def per_keyword(rows: Sequence[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Per keyword: clips, top-1 and top-3 accuracy, and the mistakes (predicted keywords)."""
    out = {}
    for keyword in sorted({r["keyword"] for r in rows}):
        mine = [r for r in rows if r["keyword"] == keyword]
        wrong = sorted(r["predicted"] for r in mine if not r["correct"])
        out[keyword] = {"clips": len(mine), "top1": float(np.mean([r["correct"] for r in mine])),
                        "top3": float(np.mean([r["in_top3"] for r in mine])),
                        "mistakes": ",".join(wrong)}
    return out


def markdown(tables: dict[str, dict[str, dict[str, float]]], totals: dict[str, float]) -> str:
    """The per-keyword tables (recorded, synthetic) and the totals as markdown."""
    lines = []
    for kind, table in tables.items():
        if not table:
            continue
        lines += [f"**{kind} held-out clips**", "",
                  "| keyword | clips | top-1 | top-3 | judged instead |",
                  "| --- | --- | --- | --- | --- |"]
        lines += [f"| {k} | {v['clips']} | {v['top1']:.3f} | {v['top3']:.3f} | {v['mistakes']} |"
                  for k, v in table.items()]
        lines += [f"| **all** | {int(totals[f'{kind}_clips'])} | {totals[f'{kind}_top1']:.3f} | "
                  f"{totals[f'{kind}_top3']:.3f} | keyword mean top-1 "
                  f"{totals[f'{kind}_keyword_mean_top1']:.3f} |", ""]
    return "\n".join(lines)
