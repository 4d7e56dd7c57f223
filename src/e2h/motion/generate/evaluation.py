"""The generation-evaluation protocol: real vs VQ reconstruction vs generated (vs robot clips).

Sets, each judged by the motion judge (:mod:`e2h.motion.judge`, trained on the training set
only): the held-out library clips ("real"; its FID is the floor, training clips vs held out;
where the library mixes recorded and synthetic clips, also its recorded part alone),
their VQ round trips through the tokenizer (plus the MPJPE to the reference, global and
root-relative, cm), the generated clips, and, when given, the robot clips of the library and of
the generated clips (keypoints by forward kinematics). Per set: R-precision top 1–3, FID to the
real set (``fid``: the set's clips weighted to the real set's keyword mix, as the text-to-motion
protocol's one generated motion per test description has it; ``fid_unmatched``: unweighted),
diversity, multimodality, the judge's top-1 accuracy (:mod:`e2h.motion.generate.metrics`,
each set from a fresh generator of the config seed) and the share of frozen clips (one pose
held for at least half the clip, :func:`~e2h.motion.generate.metrics.frozen_share`: a judge
may name such a clip as its keyword).

Outputs: ``generation_eval.tsv`` (:data:`TABLE_COLUMNS`, one row per set), the same as markdown
(``.md``) and a ``.json`` with the rows, the judge's per-keyword accuracy per set, the mean
retargeting metrics of the robot clips and the number of training clips.
"""

from __future__ import annotations

import csv
import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from e2h.formats.motion_clip import load_clip
from e2h.formats.skeleton import JOINT_INDEX
from e2h.io_utils import atomic_path, write_json
from e2h.motion.dataset import library_clip, load_training_set, split_library
from e2h.motion.generate.codes import load_tokenizer, reconstruct
from e2h.motion.generate.features import mpjpe
from e2h.motion.generate.metrics import (
    diversity,
    fid,
    frozen_share,
    keyword_matched_weights,
    multimodality,
    r_precision,
    top1_accuracy,
)
from e2h.motion.judge import Judge, load_robot_points
from e2h.motion.judge.features import FPS
from e2h.motion.retarget import clip_metrics
from e2h.motion.settings import FeaturesSettings
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel

log = logging.getLogger(__name__)

TABLE_COLUMNS = ("set", "n_clips", "r_precision_top1", "r_precision_top2", "r_precision_top3",
                 "fid", "fid_unmatched", "diversity", "multimodality", "judge_top1",
                 "frozen_share", "mpjpe_cm", "mpjpe_root_relative_cm")
# The columns the HTML reports show (the rest stay in the TSV; all of them fit 1280 px).
REPORT_COLUMNS = ("set", "n_clips", "r_precision_top1", "r_precision_top3", "fid", "diversity",
                  "multimodality", "judge_top1", "mpjpe_root_relative_cm")


def fids(reference: np.ndarray, reference_labels: np.ndarray, emb: np.ndarray,
         labels: np.ndarray) -> dict[str, float]:
    """``fid``: the set's embeddings (N, E) against the reference (M, E), its clips weighted to
    the reference's keyword mix (:func:`keyword_matched_weights`); ``fid_unmatched``: every
    clip weighing the same (the set's own mix)."""
    weights = keyword_matched_weights(labels, reference_labels)
    return {"fid": fid(reference, emb, weights_b=weights) if weights.sum() > 0 else float("nan"),
            "fid_unmatched": fid(reference, emb)}


def set_metrics(judge: Judge, emb: np.ndarray, probs: np.ndarray, labels: np.ndarray,
                reference: np.ndarray, reference_labels: np.ndarray, seed: int
                ) -> dict[str, float]:
    """The table's metrics of one set: embeddings (N, E), probabilities (N, K), keyword labels
    (N,), FIDs (:func:`fids`) against the ``reference`` embeddings (M, E) with keyword labels
    (M,)."""
    rng = np.random.default_rng(seed)
    protos = judge.prototypes
    r = r_precision(emb, labels, protos, rng)
    return {"n_clips": float(len(emb)), "r_precision_top1": r[1], "r_precision_top2": r[2],
            "r_precision_top3": r[3]} | fids(reference, reference_labels, emb, labels) | {
            "diversity": diversity(emb, rng), "multimodality": multimodality(emb, labels, rng),
            "judge_top1": top1_accuracy(probs, labels)}


def judge_all(judge: Judge, points: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Embeddings (N, E) and probabilities (N, K) of keypoint sequences (T_i, J, 3)."""
    out = [judge.judge(p) for p in points]
    return np.stack([e for e, _ in out]), np.stack([p for _, p in out])


def keyword_labels(judge: Judge, keywords: Sequence[str], where: str) -> np.ndarray:
    """The judge's indices of ``keywords``.

    Raises:
        ValueError: a keyword the judge does not know (naming the set ``where``).
    """
    index = {k: i for i, k in enumerate(judge.keywords)}
    unknown = sorted(set(keywords) - set(index))
    if unknown:
        raise ValueError(f"{where}: keywords {unknown} unknown to the judge "
                         f"({', '.join(judge.keywords)})")
    return np.array([index[k] for k in keywords])


def per_keyword(labels: np.ndarray, probs: np.ndarray, keywords: Sequence[str]
                ) -> dict[str, float]:
    """The judge's top-1 accuracy per keyword present in ``labels``."""
    return {keywords[k]: float((probs[labels == k].argmax(1) == k).mean())
            for k in np.unique(labels)}


def evaluate_generation(training_set: Path, tokenizer_path: Path, judge_path: Path,
                        library: Sequence[Path], generated: Sequence[Path],
                        robot_library: Sequence[Path], robot_generated: Sequence[Path],
                        features: FeaturesSettings, seed: int, robot: RobotModel | None,
                        out: Path) -> dict[str, float]:
    """Run the protocol of the module docstring and write its three files (``out`` and the
    ``.md``/``.json`` beside it); returns the metrics flat (``<set>_<metric>``, then
    ``retarget_<generated|library>_<metric>``) for MLflow.

    Raises:
        ValueError: no held-out library clip, or a keyword the judge does not know.
    """
    judge = Judge.load(judge_path)
    idx = [JOINT_INDEX[n] for n in judge.names]
    tokenizer, normalizer = load_tokenizer(tokenizer_path)
    _, held = split_library(library, features.library_train_fraction, seed)
    if not held:
        raise ValueError("no held-out library clips: lower motion.features."
                         "library_train_fraction")
    real = [library_clip(p) for p in held]
    train = load_training_set(training_set)
    train_emb, _ = judge_all(judge, [c.joints[:, idx] for c in train])
    real_emb, real_probs = judge_all(judge, [c.joints[:, idx] for c in real])
    real_labels = keyword_labels(judge, [c.keyword for c in real], "library")
    pairs = [reconstruct(tokenizer, normalizer, c.joints) for c in real]
    rec_emb, rec_probs = judge_all(judge, [b[:, idx] for _, b in pairs])
    gen_clips = [load_clip(p) for p in generated]
    gen_emb, gen_probs = judge_all(judge, [c.joints[:, idx] for c in gen_clips])
    gen_labels = keyword_labels(judge, [c.keyword for c in gen_clips], "generated")
    train_labels = keyword_labels(judge, [c.keyword for c in train], "training set")
    rows = {
        # the real set's FID is the floor: training clips vs held-out clips
        "real (held-out library)": set_metrics(judge, real_emb, real_probs, real_labels,
                                               real_emb, real_labels, seed)
        | fids(real_emb, real_labels, train_emb, train_labels)
        | {"frozen_share": frozen_share([c.joints for c in real], FPS)},
        "VQ reconstruction": set_metrics(judge, rec_emb, rec_probs, real_labels, real_emb,
                                         real_labels, seed)
        | {"frozen_share": frozen_share([b for _, b in pairs], FPS),
           "mpjpe_cm": 100 * float(np.mean([mpjpe(a, b) for a, b in pairs])),
           "mpjpe_root_relative_cm": 100 * float(np.mean([mpjpe(a, b, root_relative=True)
                                                          for a, b in pairs]))},
        "generated": set_metrics(judge, gen_emb, gen_probs, gen_labels, real_emb, real_labels,
                                 seed)
        | {"frozen_share": frozen_share([c.joints for c in gen_clips], FPS)},
    }
    recorded = np.array([c.recorded for c in real])
    if recorded.any() and not recorded.all():   # the motion-capture part of the real set
        rows["recorded (held-out library)"] = set_metrics(
            judge, real_emb[recorded], real_probs[recorded], real_labels[recorded], real_emb,
            real_labels, seed) | {"frozen_share": frozen_share(
                [c.joints for c, r in zip(real, recorded, strict=True) if r], FPS)}
    extra: dict[str, Any] = {"judge_per_keyword": {
        "real": per_keyword(real_labels, real_probs, judge.keywords),
        "generated": per_keyword(gen_labels, gen_probs, judge.keywords)}}
    for name, paths in (("robot library", robot_library), ("robot generated", robot_generated)):
        if not paths:
            continue
        clips = [load_robot_points(p, judge.names, robot) for p in paths]
        emb, probs = judge_all(judge, [c.points for c in clips])
        labels = keyword_labels(judge, [c.keyword for c in clips], name)
        rows[name] = set_metrics(judge, emb, probs, labels, real_emb, real_labels, seed) | {
            "frozen_share": frozen_share([c.points for c in clips], FPS)}
        extra["judge_per_keyword"][name.replace(" ", "_")] = per_keyword(labels, probs,
                                                                         judge.keywords)
    for name, paths in (("retarget_generated", robot_generated),
                        ("retarget_library", robot_library)):
        if not paths:
            continue
        per_clip = [clip_metrics(RobotClip.load(p, robot), robot) for p in paths]
        extra[name] = {k: float(np.mean([m[k] for m in per_clip])) for k in per_clip[0]}
        extra[name]["joint_limit_violations"] = float(
            sum(m["joint_limit_violations"] for m in per_clip))
    write_table(out, rows)
    write_json(out.with_suffix(".json"), {"rows": rows, **extra, "n_training_clips": len(train)})
    log.info("generation evaluation:\n%s", markdown(rows))
    flat = {f"{_slug(s)}_{k}": v for s, r in rows.items() for k, v in r.items()}
    for name in ("retarget_generated", "retarget_library"):
        flat |= {f"{name}_{k}": v for k, v in (extra.get(name) or {}).items()}
    return flat


# --- the table --------------------------------------------------------------------------------

def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text.split(" (")[0]).strip("_")


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return "" if np.isnan(value) else f"{value:.4g}"
    return str(value)


def write_table(path: Path, rows: Mapping[str, Mapping[str, float]]) -> None:
    """The rows as a TSV (:data:`TABLE_COLUMNS`, ``%.4g``, empty for NaN or absent) and as
    markdown beside it (``.md``), atomically."""
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, delimiter="\t", lineterminator="\n")
        writer.writerow(TABLE_COLUMNS)
        for name, row in rows.items():
            writer.writerow([name] + [_fmt(row.get(c, float("nan"))) for c in TABLE_COLUMNS[1:]])
    with atomic_path(path.with_suffix(".md")) as tmp:
        tmp.write_text(markdown(rows) + "\n")


def markdown(rows: Mapping[str, Mapping[str, float]]) -> str:
    """The rows as a markdown table."""
    head = "| " + " | ".join(TABLE_COLUMNS) + " |"
    lines = [head, "|" + " --- |" * len(TABLE_COLUMNS)]
    for name, row in rows.items():
        lines.append("| " + " | ".join([name] + [_fmt(row.get(c, float("nan")))
                                                 for c in TABLE_COLUMNS[1:]]) + " |")
    return "\n".join(lines)
