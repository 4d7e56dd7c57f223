"""Training the judge: on library clips only (never on generated ones), with random crops and
speed changes, and, with ``augment_copies`` > 0, on changed copies of them
(:func:`~e2h.motion.judge.augment.augment_points`); with ``mirror``, on the left-right mirror
images of all of those too (:func:`~e2h.formats.skeleton.mirror_points`). With
``group_dropout`` > 0 each crop loses whole feature groups (a limb edge, the root channels, the
feet heights: :func:`~e2h.motion.judge.features.feature_groups`), each set to its training mean
with that chance, so that no single cue decides a keyword."""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from torch.nn import functional as F

from e2h.formats.skeleton import JOINT_INDEX, mirror_points
from e2h.io_utils import write_json
from e2h.motion.dataset import (
    balanced_draw,
    keyword_groups,
    load_training_set,
    training_keywords,
)
from e2h.motion.judge.augment import augment_points
from e2h.motion.judge.features import feature_groups, judge_features, judge_joint_names
from e2h.motion.judge.model import Judge, JudgeSizes, JudgeTraining, MotionJudge
from e2h.motion.models import Progress, TrainedModel, progress_logger, save_torch
from e2h.motion.settings import JudgeSettings

log = logging.getLogger(__name__)


def _speed_change(feats: np.ndarray, factor: float) -> np.ndarray:
    """Resample a feature sequence (T, F) in time by ``factor`` (>1 faster); velocity channels
    are not rescaled (the crop is re-timed, a cheap speed augmentation)."""
    n_out = max(2, int(round(len(feats) / factor)))
    t_in = np.arange(len(feats))
    t_out = np.linspace(0, len(feats) - 1, n_out)
    return np.stack([np.interp(t_out, t_in, feats[:, k]) for k in range(feats.shape[1])], 1)


def train_judge(clips: Sequence[tuple[np.ndarray, str]], names: Sequence[str],
                keywords: Sequence[str], sizes: JudgeSizes, training: JudgeTraining, seed: int,
                progress: Progress | None = None) -> tuple[Judge, dict[str, list[float]]]:
    """Train on (keypoints (T, J, 3), keyword) library clips; returns the judge and its history.

    Each batch draws a keyword uniformly, then one of its clips (or augmented or mirrored
    copies). The keyword prototypes are the mean embeddings of the (uncropped) training clips.
    """
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    keyword_index = {k: i for i, k in enumerate(keywords)}
    n_clips = len(clips)
    if training.augment_copies > 0:
        clips = list(clips) + [(augment_points(p, names, rng, training), k)
                               for _ in range(training.augment_copies) for p, k in clips[:n_clips]]
    if training.mirror:
        clips = list(clips) + [(mirror_points(p, names), k) for p, k in clips]
    feats = [judge_features(p, names) for p, _ in clips]
    labels = np.array([keyword_index[k] for _, k in clips])
    stacked = np.concatenate(feats)
    mean, std = stacked.mean(0), np.maximum(stacked.std(0), 1e-3)
    norm = [((f - mean) / std).astype(np.float32) for f in feats]
    model = MotionJudge(sizes)
    model.mean.copy_(torch.from_numpy(mean.astype(np.float32)))
    model.std.copy_(torch.from_numpy(std.astype(np.float32)))
    optimiser = torch.optim.AdamW(model.parameters(), lr=training.lr,
                                  weight_decay=training.weight_decay)
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimiser, lambda s: 0.5 * (1 + math.cos(math.pi * s / training.steps)))
    history: dict[str, list[float]] = {"loss": [], "accuracy": []}
    run_loss = run_acc = 0.0
    start = time.perf_counter()
    groups = keyword_groups(labels.tolist())
    groups_of = feature_groups(names)
    n_feature_groups = int(groups_of.max()) + 1
    model.train()
    for step in range(training.steps):
        picks = balanced_draw(groups, training.batch_size, rng)
        seqs = [_speed_change(norm[k], float(rng.uniform(*training.speed_range)))
                for k in picks]
        crop = min(int(rng.integers(training.min_crop, training.max_crop + 1)),
                   min(len(q) for q in seqs))
        batch = np.empty((training.batch_size, crop, sizes.n_features), dtype=np.float32)
        for i, seq in enumerate(seqs):
            begin = int(rng.integers(0, len(seq) - crop + 1))
            batch[i] = seq[begin:begin + crop]
        if training.group_dropout > 0:
            dropped = rng.random((training.batch_size, n_feature_groups))
            batch *= (dropped >= training.group_dropout)[:, groups_of][:, None, :]
        x = torch.from_numpy(batch)
        x = x + training.noise * torch.randn_like(x)
        y = torch.from_numpy(labels[picks])
        logits = model(x)
        loss = F.cross_entropy(logits, y)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
        schedule.step()
        run_loss += float(loss.detach())
        run_acc += float((logits.argmax(1) == y).float().mean())
        if (step + 1) % 10 == 0:
            history["loss"].append(run_loss / 10)
            history["accuracy"].append(run_acc / 10)
            run_loss = run_acc = 0.0
            if progress:
                progress(step + 1, {"loss": history["loss"][-1],
                                    "accuracy": history["accuracy"][-1],
                                    "elapsed_s": time.perf_counter() - start})
    model.eval()
    with torch.no_grad():   # prototypes from the clips as they are (not the augmented copies)
        emb = np.stack([model.embed(torch.from_numpy(f)[None])[0].numpy()
                        for f in norm[:n_clips]])
    labels = labels[:n_clips]
    protos = np.stack([emb[labels == i].mean(0) if (labels == i).any()
                       else np.zeros(sizes.embed_dim) for i in range(len(keywords))])
    model.prototypes.copy_(torch.from_numpy(protos.astype(np.float32)))
    return Judge((model,), tuple(names), tuple(keywords)), history


def train_judge_ensemble(clips: Sequence[tuple[np.ndarray, str]], names: Sequence[str],
                         keywords: Sequence[str], sizes: JudgeSizes, training: JudgeTraining,
                         seed: int, members: int
                         ) -> tuple[Judge, list[dict[str, list[float]]]]:
    """:func:`train_judge` ``members`` times, with seeds ``seed``, ``seed + 1``, …, as one
    judge (member 0 is the single judge of the same settings); returns it and each member's
    history."""
    trained, histories = [], []
    for member in range(int(members)):
        judge, history = train_judge(clips, names, keywords, sizes, training, seed + member,
                                     progress_logger(f"judge member {member}"))
        trained.extend(judge.members)
        histories.append(history)
    return Judge(tuple(trained), tuple(names), tuple(keywords)), histories


def train_judge_files(training_set: Path, keywords: Sequence[str], keypoints: Sequence[str],
                      settings: JudgeSettings, seed: int, out: Path, summary_path: Path
                      ) -> TrainedModel:
    """Train the judge on a training-set file and write the model file ``out`` and its summary
    json (sizes, training, seconds, clips, joints, keywords, final losses).

    With ``settings.ensemble`` N > 1 it trains N members (:func:`train_judge_ensemble`); the
    history and ``final`` are member 0's, ``member_final`` every member's.

    Args:
        keywords: the generation keywords (the clips' other keywords are appended).
        keypoints: the robot's keypoint joints (SMPL names); the judge sees those it has.
    """
    clips = load_training_set(training_set)
    names = judge_joint_names(tuple(keypoints))
    idx = [JOINT_INDEX[n] for n in names]
    words = training_keywords(keywords, clips)
    data = [(c.joints[:, idx], c.keyword) for c in clips]
    n_features = judge_features(data[0][0][:3], names).shape[1]
    sizes = JudgeSizes.from_settings(settings, n_features, len(words))
    training = JudgeTraining.from_settings(settings)
    start = time.perf_counter()
    judge, histories = train_judge_ensemble(data, names, words, sizes, training, seed,
                                            settings.ensemble)
    seconds = time.perf_counter() - start
    save_torch(out, judge.state(training))

    def final(history: dict[str, list[float]]) -> dict[str, float]:
        return {k: v[-1] for k, v in history.items() if v}

    summary = {"sizes": sizes.__dict__, "training": dict(training.__dict__),
               "ensemble": len(judge.members), "train_seconds": seconds, "n_clips": len(data),
               "joints": list(names), "keywords": words, "final": final(histories[0]),
               "member_final": [final(h) for h in histories]}
    write_json(summary_path, summary)
    log.info("judge: %s", summary)
    return TrainedModel(sizes, training, summary, histories[0], seconds)
