"""``e2h motion <action>``: the motion library, retargeting, generation and the judge.

Actions: ``import | retarget | retarget-summary`` (library and retargeting), ``training-set |
train-tokenizer | train-lm | train-judge | generate | evaluate-generation | generation-report
| import-generated`` (generation) and ``judge``. Each parses its arguments, builds the settings
it needs, calls one library function and logs its MLflow run. The libraries behind the actions
load torch or mujoco; they are imported by the action that needs them, so ``import`` and the
summary jobs do not pay for torch.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from e2h.cli_args import add_config_argument, config_from_json
from e2h.config import config_hash
from e2h.motion.library import import_clips, library_summary
from e2h.motion.release import install_release, make_release
from e2h.motion.settings import (
    FeaturesSettings,
    GenerateSettings,
    JudgeSettings,
    LMSettings,
    MotionSettings,
    RetargetSettings,
    TokenizerSettings,
)
from e2h.motion.sources import batch_clips, generation_keywords, motion_clips
from e2h.paths import WorkflowPaths
from e2h.robot.spec import robot_spec_from_config
from e2h.settings import as_dict, from_config
from e2h.tracking import RunKey, log_run

if TYPE_CHECKING:
    from e2h.robot.model import RobotModel

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    _register_library(subparsers)
    _register_generation(subparsers)


def _register_library(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("import", help="AMASS npz or BVH → common motion clips, "
                              "one batch of the configured motion source")
    add_config_argument(p)
    p.add_argument("--batch", required=True,
                   help="batch label (bNNN) of e2h.motion.sources.clip_batches")
    p.set_defaults(func=run_import_motion)

    p = subparsers.add_parser("retarget", help="retarget one batch of human clips to the robot")
    add_config_argument(p)
    p.add_argument("--batch", required=True,
                   help="batch label (bNNN) of e2h.motion.sources.clip_batches")
    p.set_defaults(func=run_retarget)

    p = subparsers.add_parser("library-summary", help="per keyword the recorded and synthetic "
                              "clips of the library, and each clip's provenance and split")
    add_config_argument(p)
    p.add_argument("--library", required=True, type=Path, nargs="+", help="library clip npz")
    p.add_argument("--out", required=True, type=Path, help="library_summary.tsv")
    p.add_argument("--clips-out", required=True, type=Path, help="library_clips.tsv")
    p.set_defaults(func=run_library_summary)

    p = subparsers.add_parser("retarget-summary", help="per-clip metrics → summary table")
    add_config_argument(p)
    p.add_argument("--metrics", required=True, type=Path, nargs="+")
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(func=run_retarget_summary)


def _register_generation(subparsers: argparse._SubParsersAction) -> None:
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

    p = subparsers.add_parser("install-release", help="copy the motion release's models "
                              "into the run's model folder (motion.model: release)")
    add_config_argument(p)
    p.add_argument("--release-dir", required=True, type=Path)
    p.add_argument("--model-dir", required=True, type=Path)
    p.set_defaults(func=run_install_release)

    p = subparsers.add_parser("release", help="copy trained motion models to a release folder "
                              "with their manifest (command, commit, config hash, sources + "
                              "licences, eval tables)")
    add_config_argument(p)
    p.add_argument("--model-dir", required=True, type=Path)
    p.add_argument("--generation-eval", required=True, type=Path, help="generation_eval.json")
    p.add_argument("--judge-eval", required=True, type=Path, help="judge_eval.json")
    p.add_argument("--library-clips", required=True, type=Path, help="library_clips.tsv")
    p.add_argument("--train-command", required=True, help="the command that trained them")
    p.add_argument("--commit", help="the commit that trained them (default: HEAD)")
    p.add_argument("--out-dir", required=True, type=Path)
    p.set_defaults(func=run_release)

    p = subparsers.add_parser("evaluate-judge", help="the judge on the held-out library "
                              "clips: a verdict per clip, top-1 per keyword (recorded, synthetic)")
    add_config_argument(p)
    p.add_argument("--judge", required=True, type=Path)
    p.add_argument("--library", required=True, type=Path, nargs="+")
    p.add_argument("--out", required=True, type=Path, help="table (tsv; a .md and .json beside)")
    p.set_defaults(func=run_evaluate_judge)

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
    """torch's threads for this job (``--threads``)."""
    from e2h.motion.models import set_threads  # heavy: torch, for the actions with a model

    set_threads(n)


def _robot(config: dict[str, Any]) -> RobotModel:
    """The configured robot (the ``robot`` section; its nulls: the built-in Tien Kung Lite)."""
    from e2h.robot.model import RobotModel  # heavy: mujoco, for the actions with a robot

    return RobotModel.load(robot_spec_from_config(config))


# --- the library and retargeting --------------------------------------------------------------

def run_import_motion(args: argparse.Namespace) -> int:
    config = args.config
    motion = from_config(MotionSettings, config)
    paths = WorkflowPaths.from_config(config)
    clips = motion_clips(config, paths.synth_motion_dir)
    names = batch_clips(clips, motion.batch_size, args.batch, paths.motion_dir)
    frames = import_clips(clips, names, motion, paths)
    log_run(config, RunKey("import_motion", extra=(("batch", args.batch),)),
            params={"batch": args.batch, "source": motion.source, "clips": " ".join(names),
                    "inputs": " ".join(str(clips[n].path) for n in names),
                    "outputs": " ".join(str(paths.motion_library_clip(n)) for n in names)},
            metrics={"n_clips": len(names), "n_frames": frames})
    return 0


def run_library_summary(args: argparse.Namespace) -> int:
    totals = library_summary(args.library, args.out, args.clips_out)
    log_run(args.config, RunKey(stage="library_summary"), metrics=totals,
            artifacts=[args.out, args.clips_out])
    return 0


def run_retarget(args: argparse.Namespace) -> int:
    from e2h.motion.retarget.batch import retarget_batch  # heavy: mujoco

    config = args.config
    settings = from_config(RetargetSettings, config)
    robot = _robot(config)
    paths = WorkflowPaths.from_config(config)
    names = batch_clips(motion_clips(config, paths.synth_motion_dir),
                        from_config(MotionSettings, config).batch_size, args.batch,
                        paths.motion_dir)

    def logged(clip) -> None:
        log_run(config, RunKey(stage="retarget", keyword=clip.keyword,
                               extra=(("clip", clip.name),)),
                params=as_dict(settings) | {"robot": clip.robot, "source": clip.source},
                metrics=clip.metrics, artifacts=list(clip.artifacts))

    retarget_batch(names, paths, robot, settings, on_clip=logged)
    return 0


def run_retarget_summary(args: argparse.Namespace) -> int:
    from e2h.motion.retarget.summary import write_summary  # heavy: mujoco (the package)

    n_clips, summary = write_summary(args.metrics, args.out)
    log.info("retarget summary over %d clips: %s", n_clips, summary)
    log_run(args.config, RunKey(stage="retarget_summary"), params={"n_clips": n_clips},
            metrics=summary, artifacts=[args.out])
    return 0


# --- generation: training ---------------------------------------------------------------------

def run_training_set(args: argparse.Namespace) -> int:
    from e2h.motion.generate.training_set import build_training_set  # heavy: torch

    config = args.config
    metrics = build_training_set(generation_keywords(config), args.library,
                                 from_config(FeaturesSettings, config),
                                 float(config["motion"]["synth"]["duration_s"]),
                                 int(config["seed"]), args.out)
    log_run(config, RunKey(stage="motion_training_set"),
            params={"n_library": len(args.library)}, metrics=metrics)
    return 0


def run_train_tokenizer(args: argparse.Namespace) -> int:
    from e2h.motion.generate.tokenizer_training import train_tokenizer_files  # heavy: torch

    _threads(args.threads)
    settings = from_config(TokenizerSettings, args.config)
    trained = train_tokenizer_files(args.training_set, settings, int(args.config["seed"]),
                                    args.out, args.summary,
                                    from_config(FeaturesSettings, args.config).generator_synthetic)
    summary = trained.summary
    log_run(args.config, RunKey(stage="train_motion_tokenizer"),
            params=trained.sizes.__dict__ | trained.training.__dict__ | {
                "root_weight": settings.root_weight,
                "rotation_weight": settings.rotation_weight},
            metrics={"train_seconds": trained.seconds,
                     "train_mpjpe_cm": summary["train_mpjpe_cm"],
                     "train_mpjpe_root_relative_cm": summary["train_mpjpe_root_relative_cm"]}
            | trained.final_metrics(),
            metric_history=trained.history, artifacts=[args.summary])
    return 0


def run_train_lm(args: argparse.Namespace) -> int:
    from e2h.motion.generate.lm_training import train_lm_files  # heavy: torch

    _threads(args.threads)
    trained = train_lm_files(args.training_set, args.tokenizer, generation_keywords(args.config),
                             from_config(LMSettings, args.config), int(args.config["seed"]),
                             args.out, args.summary,
                             from_config(FeaturesSettings, args.config).generator_synthetic)
    log_run(args.config, RunKey(stage="train_motion_lm"),
            params=trained.sizes.__dict__ | trained.training.__dict__,
            metrics={"train_seconds": trained.seconds} | trained.final_metrics(),
            metric_history=trained.history, artifacts=[args.summary])
    return 0


def run_train_judge(args: argparse.Namespace) -> int:
    from e2h.motion.judge.training import train_judge_files  # heavy: torch

    _threads(args.threads)
    trained = train_judge_files(args.training_set, generation_keywords(args.config),
                                tuple(robot_spec_from_config(args.config).keypoints),
                                from_config(JudgeSettings, args.config),
                                int(args.config["seed"]), args.out, args.summary)
    log_run(args.config, RunKey(stage="train_motion_judge"),
            params=trained.sizes.__dict__ | {"steps": trained.training.steps,
                                             "lr": trained.training.lr},
            metrics={"train_seconds": trained.seconds} | trained.final_metrics(),
            metric_history=trained.history, artifacts=[args.summary])
    return 0


# --- generation: sampling, evaluation, report -------------------------------------------------

def run_generate(args: argparse.Namespace) -> int:
    from e2h.motion.generate.sampling import generate_files  # heavy: torch

    _threads(args.threads)
    config = args.config
    options = from_config(GenerateSettings, config)
    robot = _robot(config) if args.robot_out_dir else None
    retarget = from_config(RetargetSettings, config) if args.robot_out_dir else None
    metrics = generate_files(args.tokenizer, args.lm, generation_keywords(config),
                             int(config["seed"]), options, args.out_dir, text=args.text,
                             robot=robot, retarget=retarget, robot_out_dir=args.robot_out_dir)
    log_run(config, RunKey(stage="generate_motion"), params=as_dict(options), metrics=metrics)
    return 0


def run_evaluate(args: argparse.Namespace) -> int:
    from e2h.motion.generate.evaluation import evaluate_generation  # heavy: torch

    _threads(args.threads)
    robot = _robot(args.config) if args.robot_library or args.robot_generated else None
    metrics = evaluate_generation(args.training_set, args.tokenizer, args.judge, args.library,
                                  args.generated, args.robot_library, args.robot_generated,
                                  from_config(FeaturesSettings, args.config),
                                  int(args.config["seed"]), robot, args.out)
    log_run(args.config, RunKey(stage="evaluate_motion_generation"), metrics=metrics,
            artifacts=[args.out, args.out.with_suffix(".md"), args.out.with_suffix(".json")])
    return 0


def run_install_release(args: argparse.Namespace) -> int:
    manifest = install_release(args.release_dir, args.model_dir, generation_keywords(args.config),
                               robot_spec_from_config(args.config).keypoints)
    log_run(args.config, RunKey(stage="install_motion_release"),
            params={"release_dir": str(args.release_dir), "commit": manifest["commit"],
                    "config_hash": manifest["config_hash"]})
    return 0


def run_release(args: argparse.Namespace) -> int:
    manifest = make_release(args.model_dir, {"generation": args.generation_eval,
                                             "judge_heldout": args.judge_eval},
                            args.library_clips, from_config(MotionSettings, args.config),
                            config_hash(args.config), args.train_command, args.commit,
                            args.out_dir)
    log.info("released %s → %s (commit %s)", args.model_dir, args.out_dir, manifest["commit"])
    return 0


def run_evaluate_judge(args: argparse.Namespace) -> int:
    from e2h.motion.judge.evaluation import judge_heldout  # heavy: torch

    totals = judge_heldout(args.judge, args.library,
                           from_config(FeaturesSettings, args.config).library_train_fraction,
                           int(args.config["seed"]), args.out)
    log_run(args.config, RunKey(stage="evaluate_motion_judge"), metrics=totals,
            artifacts=[args.out, args.out.with_suffix(".md"), args.out.with_suffix(".json")])
    return 0


def run_generation_report(args: argparse.Namespace) -> int:
    from e2h.motion.generate.figures import generation_report  # heavy: torch (the package)

    generation_report(args.generated, args.library, args.table, args.out, n_panels=args.panels)
    return 0


def run_import_generated(args: argparse.Namespace) -> int:
    from e2h.motion.generate.external import import_external_clip  # heavy: torch (package)

    import_external_clip(args.source, args.keyword, args.name, args.out)
    return 0


# --- the judge --------------------------------------------------------------------------------

def run_judge_motion(args: argparse.Namespace) -> int:
    from e2h.motion.judge.verdicts import judge_files  # heavy: torch

    config = args.config
    robot = _robot(config) if args.robot else None
    motion = from_config(MotionSettings, config) if "motion" in config else None
    judge_files(args.judge, args.paths, sys.stdout, robot=robot, motion=motion)
    return 0
