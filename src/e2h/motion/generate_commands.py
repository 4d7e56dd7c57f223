"""Motion generation commands: ``e2h motion training-set | train-motion-tokenizer |
train-motion-lm | train-motion-judge | generate-motion | evaluate-motion-generation |
judge-motion | import-generated-motion``."""

from __future__ import annotations

import argparse
import csv
import logging
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from e2h.cli_args import add_config_argument, config_from_json
from e2h.io_utils import atomic_path, write_json

log = logging.getLogger(__name__)

TABLE_COLUMNS = ("set", "n_clips", "r_precision_top1", "r_precision_top2", "r_precision_top3",
                 "fid", "diversity", "multimodality", "judge_top1", "mpjpe_cm",
                 "mpjpe_root_relative_cm")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("training-set", help="synthetic training clips (+ the "
                              "training share of the library) for the generation models")
    add_config_argument(p)
    p.add_argument("--library", type=Path, nargs="*", default=[], help="library clip npz files")
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(func=run_training_set)

    for name, func, helptext in (
            ("train-tokenizer", run_train_tokenizer, "train the VQ-VAE motion tokenizer"),
            ("train-lm", run_train_lm, "train the keyword/text → motion-token LM"),
            ("train-judge", run_train_judge, "train the motion judge (library only)")):
        p = subparsers.add_parser(name, help=helptext)
        add_config_argument(p)
        p.add_argument("--training-set", required=True, type=Path)
        if name == "train-lm":
            p.add_argument("--tokenizer", required=True, type=Path)
        p.add_argument("--out", required=True, type=Path, help="model file (.pt)")
        p.add_argument("--summary", required=True, type=Path, help="summary json")
        p.add_argument("--threads", type=int, default=1)
        p.set_defaults(func=func)

    p = subparsers.add_parser("generate", help="K clips per keyword (or for --text) → "
                              "human clips and their retargeted robot clips")
    add_config_argument(p)
    p.add_argument("--tokenizer", required=True, type=Path)
    p.add_argument("--lm", required=True, type=Path)
    p.add_argument("--out-dir", required=True, type=Path)
    p.add_argument("--robot-out-dir", type=Path, help="retarget the clips into this folder")
    p.add_argument("--text", help="free text instead of every keyword's canonical description")
    p.add_argument("--threads", type=int, default=1)
    p.set_defaults(func=run_generate)

    p = subparsers.add_parser("evaluate-generation", help="real vs VQ reconstruction vs "
                              "generated: R-precision, FID, diversity, MM, MPJPE; robot clips")
    add_config_argument(p)
    p.add_argument("--training-set", required=True, type=Path)
    p.add_argument("--tokenizer", required=True, type=Path)
    p.add_argument("--judge", required=True, type=Path)
    p.add_argument("--library", required=True, type=Path, nargs="+")
    p.add_argument("--generated", required=True, type=Path, nargs="+")
    p.add_argument("--robot-library", type=Path, nargs="*", default=[])
    p.add_argument("--robot-generated", type=Path, nargs="*", default=[])
    p.add_argument("--out", required=True, type=Path, help="table (tsv; a .md and .json beside)")
    p.add_argument("--threads", type=int, default=1)
    p.set_defaults(func=run_evaluate)

    p = subparsers.add_parser("judge", help="keyword the judge sees in each clip (TSV: "
                              "file, predicted, top-3, probabilities, true keyword)")
    p.add_argument("paths", type=Path, nargs="+", help="clip npz / AMASS npz / BVH / joints .npy"
                   " (robot clip npz with --robot)")
    p.add_argument("--robot", action="store_true", help="the clips are robot clips (qpos)")
    p.add_argument("--judge", type=Path, default=Path("results/motion/model/judge.pt"))
    p.add_argument("--config-json", type=config_from_json, dest="config", default={},
                   help="config sections (motion, robot) as JSON or @file.json; default: none")
    p.set_defaults(func=run_judge_motion)

    p = subparsers.add_parser("generation-report", help="report fragment: a generated "
                              "clip next to a library clip per keyword, and the eval table")
    p.add_argument("--generated", required=True, type=Path, nargs="+")
    p.add_argument("--library", required=True, type=Path, nargs="+")
    p.add_argument("--table", type=Path, help="generation_eval.md")
    p.add_argument("--out", required=True, type=Path, help="fragment folder")
    p.add_argument("--panels", type=int, default=6)
    p.set_defaults(func=run_generation_report)

    p = subparsers.add_parser("import-generated", help="a clip of an external "
                              "text-to-motion model (joints .npy, AMASS npz) → common clip")
    p.add_argument("--source", required=True, type=Path)
    p.add_argument("--keyword", required=True)
    p.add_argument("--name", required=True)
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(func=run_import_generated)


def _threads(n: int) -> None:
    import torch

    torch.set_num_threads(max(1, int(n)))


# --- the training set -------------------------------------------------------------------------

def run_training_set(args: argparse.Namespace) -> int:
    from e2h.motion.generate import training_clips
    from e2h.tracking import RunKey, log_run

    start = time.perf_counter()
    clips = training_clips(args.config, args.library)
    with atomic_path(args.out) as tmp:
        np.savez(tmp, joints=np.concatenate([c.joints for c in clips]).astype(np.float32),
                 lengths=np.array([len(c.joints) for c in clips]),
                 keywords=np.array([c.keyword for c in clips]),
                 names=np.array([c.name for c in clips]))
    seconds = time.perf_counter() - start
    log.info("%d training clips (%d frames) in %.1f s", len(clips),
             sum(len(c.joints) for c in clips), seconds)
    log_run(args.config, RunKey(stage="motion_training_set"),
            params={"n_library": len(args.library)},
            metrics={"n_clips": len(clips), "n_frames": sum(len(c.joints) for c in clips),
                     "seconds": seconds})
    return 0


def load_training_set(path: Path | str) -> list[tuple[np.ndarray, str, str]]:
    """(joints (T, 24, 3), keyword, name) of every clip in a training-set npz."""
    from e2h.formats.motion_clip import load_npz

    data = load_npz(path)
    for key in ("joints", "lengths", "keywords", "names"):
        if key not in data:
            from e2h.errors import E2HInputError

            raise E2HInputError(path, key, "missing key in motion training set")
    bounds = np.concatenate([[0], np.cumsum(data["lengths"])])
    return [(data["joints"][a:b].astype(np.float64), str(k), str(n))
            for a, b, k, n in zip(bounds[:-1], bounds[1:], data["keywords"], data["names"],
                                  strict=True)]


def _keywords(config: Mapping[str, Any], clips: Sequence[tuple[np.ndarray, str, str]]
              ) -> list[str]:
    from e2h.motion.generate import generation_keywords

    words = generation_keywords(config)
    return words + sorted({k for _, k, _ in clips} - set(words))


def _progress(name: str):
    def report(step: int, values: Mapping[str, float]) -> None:
        if step % 100 == 0:
            log.info("%s step %d: %s", name, step, {k: round(v, 4) for k, v in values.items()})
    return report


def _save(path: Path, state: dict) -> None:
    import torch

    with atomic_path(path) as tmp:
        torch.save(state, tmp)


# --- training ---------------------------------------------------------------------------------

def run_train_tokenizer(args: argparse.Namespace) -> int:
    from e2h.motion.features import Normalizer, feature_weights, joints_to_features, mpjpe
    from e2h.motion.generate import reconstruct, settings, tokenizer_sizes
    from e2h.motion.tokenizer import tokenizer_state, train_tokenizer
    from e2h.tracking import RunKey, log_run

    _threads(args.threads)
    clips = load_training_set(args.training_set)
    feats = [joints_to_features(j) for j, _, _ in clips]
    normalizer = Normalizer.fit(feats)
    norm = [normalizer.normalize(f).astype(np.float32) for f in feats]
    sizes, training = tokenizer_sizes(args.config, norm[0].shape[1])
    start = time.perf_counter()
    options = settings(args.config, "tokenizer")
    weights = feature_weights(float(options["root_weight"]), float(options["rotation_weight"]))
    model, history = train_tokenizer(norm, sizes, training, int(args.config["seed"]),
                                     _progress("tokenizer"), weights, normalizer)
    seconds = time.perf_counter() - start
    _save(args.out, tokenizer_state(model, training) | {"normalizer": normalizer.state()})
    errors = [reconstruct(model, normalizer, j) for j, _, _ in clips[:: max(1, len(clips) // 48)]]
    summary = {"sizes": sizes.__dict__, "training": training.__dict__, "train_seconds": seconds,
               "n_clips": len(clips), "final": {k: v[-1] for k, v in history.items() if v},
               "train_mpjpe_cm": 100 * float(np.mean([mpjpe(a, b) for a, b in errors])),
               "train_mpjpe_root_relative_cm": 100 * float(np.mean(
                   [mpjpe(a, b, root_relative=True) for a, b in errors]))}
    write_json(args.summary, summary)
    log.info("tokenizer: %s", summary)
    log_run(args.config, RunKey(stage="train_motion_tokenizer"),
            params=sizes.__dict__ | training.__dict__ | {
                "root_weight": options["root_weight"],
                "rotation_weight": options["rotation_weight"]},
            metrics={"train_seconds": seconds, "train_mpjpe_cm": summary["train_mpjpe_cm"],
                     "train_mpjpe_root_relative_cm": summary["train_mpjpe_root_relative_cm"]}
            | {f"final_{k}": v for k, v in summary["final"].items()},
            metric_history=history, artifacts=[args.summary])
    return 0


def run_train_lm(args: argparse.Namespace) -> int:
    from e2h.motion.generate import code_sequences, lm_sizes, load_tokenizer
    from e2h.motion.lm import MotionVocabulary, lm_state, train_lm
    from e2h.tracking import RunKey, log_run

    _threads(args.threads)
    clips = load_training_set(args.training_set)
    tokenizer, normalizer = load_tokenizer(args.tokenizer)
    start = time.perf_counter()
    pairs = [(k, code_sequences(tokenizer, normalizer, j)) for j, k, _ in clips]
    vocab = MotionVocabulary.build(_keywords(args.config, clips), tokenizer.sizes.n_codes)
    sizes, training = lm_sizes(args.config, vocab.size)
    model, history = train_lm(pairs, vocab, sizes, training, int(args.config["seed"]),
                              _progress("lm"))
    seconds = time.perf_counter() - start
    _save(args.out, lm_state(model, vocab, training))
    lengths = [len(s[0]) for _, s in pairs]
    summary = {"sizes": sizes.__dict__, "training": training.__dict__, "train_seconds": seconds,
               "n_pairs": len(pairs), "vocab_words": len(vocab.words),
               "codes_per_clip_mean": float(np.mean(lengths)),
               "final": {k: v[-1] for k, v in history.items() if v}}
    write_json(args.summary, summary)
    log.info("lm: %s", summary)
    log_run(args.config, RunKey(stage="train_motion_lm"),
            params=sizes.__dict__ | training.__dict__,
            metrics={"train_seconds": seconds} | {f"final_{k}": v
                                                  for k, v in summary["final"].items()},
            metric_history=history, artifacts=[args.summary])
    return 0


def judge_sizes(config: Mapping[str, Any], n_features: int, n_keywords: int):
    from e2h.motion.generate import settings
    from e2h.motion.judge import JudgeSizes, JudgeTraining

    s = settings(config, "judge")
    return (JudgeSizes(n_features=n_features, n_keywords=n_keywords, width=int(s["width"]),
                       embed_dim=int(s["embed_dim"]), n_layers=int(s["n_layers"])),
            JudgeTraining(steps=int(s["steps"]), batch_size=int(s["batch_size"]),
                          lr=float(s["lr"]), augment_copies=int(s["augment_copies"])))


def judge_names(config: Mapping[str, Any]) -> tuple[str, ...]:
    from e2h.motion.judge import judge_joint_names
    from e2h.robot.spec import robot_spec_from_config

    return judge_joint_names(tuple(robot_spec_from_config(config).keypoints))


def run_train_judge(args: argparse.Namespace) -> int:
    from e2h.formats.skeleton import JOINT_INDEX
    from e2h.motion.judge import judge_features, train_judge
    from e2h.tracking import RunKey, log_run

    _threads(args.threads)
    clips = load_training_set(args.training_set)
    names = judge_names(args.config)
    idx = [JOINT_INDEX[n] for n in names]
    keywords = _keywords(args.config, clips)
    data = [(j[:, idx], k) for j, k, _ in clips]
    n_features = judge_features(data[0][0][:3], names).shape[1]
    sizes, training = judge_sizes(args.config, n_features, len(keywords))
    start = time.perf_counter()
    judge, history = train_judge(data, names, keywords, sizes, training,
                                 int(args.config["seed"]), _progress("judge"))
    seconds = time.perf_counter() - start
    _save(args.out, judge.state(training))
    summary = {"sizes": sizes.__dict__, "training": {k: v for k, v in training.__dict__.items()},
               "train_seconds": seconds, "n_clips": len(data), "joints": list(names),
               "keywords": keywords, "final": {k: v[-1] for k, v in history.items() if v}}
    write_json(args.summary, summary)
    log.info("judge: %s", summary)
    log_run(args.config, RunKey(stage="train_motion_judge"),
            params=sizes.__dict__ | {"steps": training.steps, "lr": training.lr},
            metrics={"train_seconds": seconds} | {f"final_{k}": v
                                                  for k, v in summary["final"].items()},
            metric_history=history, artifacts=[args.summary])
    return 0


# --- generation -------------------------------------------------------------------------------

def run_generate(args: argparse.Namespace) -> int:
    from e2h.formats.motion_clip import save_clip
    from e2h.motion.generate import (
        MotionGenerator,
        description,
        generated_clip,
        generation_keywords,
        keyword_seed,
        settings,
    )
    from e2h.tracking import RunKey, log_run

    _threads(args.threads)
    generator = MotionGenerator.load(args.tokenizer, args.lm)
    options = settings(args.config, "generate")
    count = int(options["clips_per_keyword"])
    seed = int(args.config["seed"])
    if args.text:
        try:
            keyword = generator.vocab.match(args.text)
        except Exception as err:
            _rename(err, args.lm)
        jobs = [(keyword, args.text, keyword_seed(seed, 10_000))]
    else:
        jobs = [(k, description(k), keyword_seed(seed, i))
                for i, k in enumerate(generation_keywords(args.config))]
    robot = retarget = None
    if args.robot_out_dir:
        from e2h.motion.retarget import retarget_clip, retarget_settings
        from e2h.robot.model import RobotModel
        from e2h.robot.spec import robot_spec_from_config

        robot = RobotModel.load(robot_spec_from_config(args.config))
        retarget = retarget_settings(args.config)
    timings = {"lm_decode_s": 0.0, "retarget_s": 0.0}
    frames = []
    for keyword, text, kw_seed in jobs:
        start = time.perf_counter()
        samples = generator.generate(text, count, kw_seed, options)
        timings["lm_decode_s"] += time.perf_counter() - start
        for k, joints in enumerate(samples):
            name = f"{keyword}_{k}"
            clip = generated_clip(joints, keyword, name, text)
            save_clip(clip, args.out_dir / f"{name}.npz")
            frames.append(clip.n_frames)
            if robot is not None:
                start = time.perf_counter()
                retarget_clip(clip, robot, retarget).clip.save(args.robot_out_dir / f"{name}.npz")
                timings["retarget_s"] += time.perf_counter() - start
    metrics = timings | {"n_clips": len(frames), "frames_mean": float(np.mean(frames)),
                         "frames_min": float(np.min(frames)), "frames_max": float(np.max(frames))}
    log.info("generated %d clips: %s", len(frames), metrics)
    log_run(args.config, RunKey(stage="generate_motion"), params=dict(options), metrics=metrics)
    return 0


def _rename(err: Exception, path: Path):
    """Re-raise an UnknownTextError naming the LM file whose vocabulary refused the text."""
    from e2h.motion.lm import UnknownTextError

    if isinstance(err, UnknownTextError):
        raise UnknownTextError(path, err.field, err.problem) from None
    raise err


def run_generation_report(args: argparse.Namespace) -> int:
    from e2h.formats.motion_clip import load_clip
    from e2h.motion.figures import generation_fragment

    generated: dict[str, list[Path]] = {}
    for path in sorted(args.generated):
        generated.setdefault(load_clip(path).keyword, []).append(path)
    library: dict[str, Path] = {}
    for path in sorted(args.library):
        library.setdefault(load_clip(path).keyword, path)
    generation_fragment(generated, library, args.table, args.out, n_panels=args.panels)
    log.info("generation report: %d keywords -> %s", len(generated), args.out)
    return 0


def run_import_generated(args: argparse.Namespace) -> int:
    from e2h.formats.motion_clip import save_clip
    from e2h.motion.generate import load_external_clip

    clip = load_external_clip(args.source, args.keyword, args.name)
    save_clip(clip, args.out)
    log.info("%s: %d frames (%s)", args.name, clip.n_frames, clip.source)
    return 0


# --- evaluation -------------------------------------------------------------------------------

def _set_metrics(judge, emb: np.ndarray, probs: np.ndarray, labels: np.ndarray,
                 reference: np.ndarray, seed: int) -> dict[str, float]:
    from e2h.motion.judge import diversity, fid, multimodality, r_precision, top1_accuracy

    rng = np.random.default_rng(seed)
    protos = judge.model.prototypes.numpy().astype(np.float64)
    r = r_precision(emb, labels, protos, rng)
    return {"n_clips": float(len(emb)), "r_precision_top1": r[1], "r_precision_top2": r[2],
            "r_precision_top3": r[3], "fid": fid(reference, emb), "diversity": diversity(emb, rng),
            "multimodality": multimodality(emb, labels, rng),
            "judge_top1": top1_accuracy(probs, labels)}


def _judge_all(judge, points: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    out = [judge.judge(p) for p in points]
    return np.stack([e for e, _ in out]), np.stack([p for _, p in out])


def _labels(judge, keywords: Sequence[str], where: str) -> np.ndarray:
    index = {k: i for i, k in enumerate(judge.keywords)}
    unknown = sorted(set(keywords) - set(index))
    if unknown:
        raise ValueError(f"{where}: keywords {unknown} unknown to the judge "
                         f"({', '.join(judge.keywords)})")
    return np.array([index[k] for k in keywords])


def _per_keyword(labels: np.ndarray, probs: np.ndarray, keywords: Sequence[str]
                 ) -> dict[str, float]:
    return {keywords[k]: float((probs[labels == k].argmax(1) == k).mean())
            for k in np.unique(labels)}


def run_evaluate(args: argparse.Namespace) -> int:
    from e2h.formats.motion_clip import load_clip
    from e2h.formats.skeleton import JOINT_INDEX
    from e2h.motion.evaluate import clip_metrics
    from e2h.motion.features import mpjpe
    from e2h.motion.generate import library_clip, load_tokenizer, reconstruct, split_library
    from e2h.motion.judge import Judge, load_robot_points
    from e2h.robot.clip import RobotClip
    from e2h.robot.model import RobotModel
    from e2h.robot.spec import robot_spec_from_config
    from e2h.tracking import RunKey, log_run

    _threads(args.threads)
    seed = int(args.config["seed"])
    from e2h.motion.generate import load_torch

    judge = Judge.from_state(load_torch(args.judge))
    idx = [JOINT_INDEX[n] for n in judge.names]
    tokenizer, normalizer = load_tokenizer(args.tokenizer)
    _, held = split_library(args.config, args.library)
    if not held:
        raise ValueError("no held-out library clips: lower motion.features."
                         "library_train_fraction")
    real = [library_clip(p) for p in held]
    train = load_training_set(args.training_set)
    train_emb, _ = _judge_all(judge, [j[:, idx] for j, _, _ in train])
    real_emb, real_probs = _judge_all(judge, [c.joints[:, idx] for c in real])
    real_labels = _labels(judge, [c.keyword for c in real], "library")
    pairs = [reconstruct(tokenizer, normalizer, c.joints) for c in real]
    rec_emb, rec_probs = _judge_all(judge, [b[:, idx] for _, b in pairs])
    generated = [load_clip(p) for p in args.generated]
    gen_emb, gen_probs = _judge_all(judge, [c.joints[:, idx] for c in generated])
    gen_labels = _labels(judge, [c.keyword for c in generated], "generated")
    rows = {
        "real (held-out library)": _set_metrics(judge, real_emb, real_probs, real_labels,
                                                real_emb, seed)
        | {"fid": _fid_floor(train_emb, real_emb)},
        "VQ reconstruction": _set_metrics(judge, rec_emb, rec_probs, real_labels, real_emb, seed)
        | {"mpjpe_cm": 100 * float(np.mean([mpjpe(a, b) for a, b in pairs])),
           "mpjpe_root_relative_cm": 100 * float(np.mean([mpjpe(a, b, root_relative=True)
                                                          for a, b in pairs]))},
        "generated": _set_metrics(judge, gen_emb, gen_probs, gen_labels, real_emb, seed),
    }
    extra: dict[str, Any] = {"judge_per_keyword": {
        "real": _per_keyword(real_labels, real_probs, judge.keywords),
        "generated": _per_keyword(gen_labels, gen_probs, judge.keywords)}}
    robot = None
    if args.robot_library or args.robot_generated:
        robot = RobotModel.load(robot_spec_from_config(args.config))
    for name, paths in (("robot library", args.robot_library),
                        ("robot generated", args.robot_generated)):
        if not paths:
            continue
        clips = [load_robot_points(p, judge.names, robot) for p in paths]
        emb, probs = _judge_all(judge, [c.points for c in clips])
        labels = _labels(judge, [c.keyword for c in clips], name)
        rows[name] = _set_metrics(judge, emb, probs, labels, real_emb, seed)
        extra["judge_per_keyword"][name.replace(" ", "_")] = _per_keyword(labels, probs,
                                                                          judge.keywords)
    for name, paths in (("retarget_generated", args.robot_generated),
                        ("retarget_library", args.robot_library)):
        if not paths:
            continue
        per_clip = [clip_metrics(RobotClip.load(p, robot), robot) for p in paths]
        extra[name] = {k: float(np.mean([m[k] for m in per_clip])) for k in per_clip[0]}
        extra[name]["joint_limit_violations"] = float(
            sum(m["joint_limit_violations"] for m in per_clip))
    _write_table(args.out, rows)
    write_json(args.out.with_suffix(".json"), {"rows": rows, **extra,
                                               "n_training_clips": len(train)})
    log.info("generation evaluation:\n%s", _markdown(rows))
    flat = {f"{_slug(s)}_{k}": v for s, r in rows.items() for k, v in r.items()}
    for name in ("retarget_generated", "retarget_library"):
        flat |= {f"{name}_{k}": v for k, v in (extra.get(name) or {}).items()}
    log_run(args.config, RunKey(stage="evaluate_motion_generation"), metrics=flat,
            artifacts=[args.out, args.out.with_suffix(".md"), args.out.with_suffix(".json")])
    return 0


def _fid_floor(train_emb: np.ndarray, real_emb: np.ndarray) -> float:
    """FID between the training clips and the held-out clips: the real-data floor."""
    from e2h.motion.judge import fid

    return fid(real_emb, train_emb)


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text.split(" (")[0]).strip("_")


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return "" if np.isnan(value) else f"{value:.4g}"
    return str(value)


def _write_table(path: Path, rows: Mapping[str, Mapping[str, float]]) -> None:
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, delimiter="\t", lineterminator="\n")
        writer.writerow(TABLE_COLUMNS)
        for name, row in rows.items():
            writer.writerow([name] + [_fmt(row.get(c, float("nan"))) for c in TABLE_COLUMNS[1:]])
    with atomic_path(path.with_suffix(".md")) as tmp:
        tmp.write_text(_markdown(rows) + "\n")


def _markdown(rows: Mapping[str, Mapping[str, float]]) -> str:
    head = "| " + " | ".join(TABLE_COLUMNS) + " |"
    lines = [head, "|" + " --- |" * len(TABLE_COLUMNS)]
    for name, row in rows.items():
        lines.append("| " + " | ".join([name] + [_fmt(row.get(c, float("nan")))
                                                 for c in TABLE_COLUMNS[1:]]) + " |")
    return "\n".join(lines)


# --- judge-motion -----------------------------------------------------------------------------

def run_judge_motion(args: argparse.Namespace) -> int:
    from e2h.motion.generate import load_torch
    from e2h.motion.judge import Judge, load_human_points, load_robot_points

    judge = Judge.from_state(load_torch(args.judge))
    robot = None
    if args.robot:
        from e2h.robot.model import RobotModel
        from e2h.robot.spec import robot_spec_from_config

        robot = RobotModel.load(robot_spec_from_config(args.config))
    writer = csv.writer(sys.stdout, delimiter="\t", lineterminator="\n")
    writer.writerow(["file", "predicted", "top3", "probabilities", "true_keyword"])
    for path in args.paths:
        if args.robot:
            clip = load_robot_points(path, judge.names, robot)
        else:
            clip = load_human_points(path, judge.names, args.config.get("motion"))
        _, probs = judge.judge(clip.points)
        order = np.argsort(-probs)
        writer.writerow([str(path), judge.keywords[order[0]],
                         ",".join(judge.keywords[i] for i in order[:3]),
                         ",".join(f"{judge.keywords[i]}:{probs[i]:.3f}" for i in order[:3]),
                         clip.keyword])
    sys.stdout.flush()
    return 0
