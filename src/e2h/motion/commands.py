"""``e2h motion import | retarget | retarget-summary``: the motion library and retargeting."""

from __future__ import annotations

import argparse
import csv
import json
import logging
from pathlib import Path

from e2h.cli_args import add_config_argument
from e2h.io_utils import atomic_path, write_json
from e2h.paths import WorkflowPaths

log = logging.getLogger(__name__)

SUMMARY_COLUMNS = ("clip", "keyword", "n_frames", "kp_err_mean_cm", "kp_err_max_cm",
                   "joint_limit_violations", "velocity_limit_violations", "skating_cm",
                   "penetration_max_cm", "float_contact_cm", "contact_fraction",
                   "throughput_fps")


def register(subparsers: argparse._SubParsersAction) -> None:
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

    p = subparsers.add_parser("retarget-summary", help="per-clip metrics → summary table")
    add_config_argument(p)
    p.add_argument("--metrics", required=True, type=Path, nargs="+")
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(func=run_retarget_summary)


def _batch(config: dict, label: str) -> tuple[WorkflowPaths, dict, list[str]]:
    """(paths, clip sources, the clip names of batch ``label``): the batching the DAG uses."""
    from e2h.errors import E2HInputError
    from e2h.motion.sources import clip_batches, motion_clips

    paths = WorkflowPaths.from_config(config)
    clips = motion_clips(config, paths.synth_motion_dir)
    batches = clip_batches(clips, int(config["motion"]["batch_size"]))
    if label not in batches:
        raise E2HInputError(paths.motion_dir, "--batch",
                            f"{label!r} is not a batch of this config ({', '.join(batches)})")
    return paths, clips, batches[label]


def run_import_motion(args: argparse.Namespace) -> int:
    from e2h.formats.motion_clip import save_clip
    from e2h.motion.io import read_amass, read_bvh

    motion = args.config.get("motion") or {}
    paths, clips, names = _batch(args.config, args.batch)
    frames = 0
    for name in names:
        source = clips[name]
        if source.kind == "amass":
            clip = read_amass(source.path, keyword=source.keyword,
                              smpl_model_dir=motion.get("smpl_model_dir"))
        else:
            clip = read_bvh(source.path, keyword=source.keyword,
                            joint_map=motion.get("bvh_joint_map"),
                            stature_m=float(motion.get("bvh_stature_m", 1.55)),
                            up_axis=motion.get("bvh_up_axis", "y"))
        clip.name = name
        save_clip(clip, paths.motion_library_clip(name))
        log.info("%s: %d frames at %.0f fps (%s)", name, clip.n_frames, clip.fps, clip.source)
        frames += clip.n_frames
    from e2h.tracking import RunKey, log_run

    log_run(args.config, RunKey("import_motion", extra=(("batch", args.batch),)),
            params={"batch": args.batch, "source": motion.get("source", "synthetic"),
                    "clips": " ".join(names),
                    "inputs": " ".join(str(clips[n].path) for n in names),
                    "outputs": " ".join(str(paths.motion_library_clip(n)) for n in names)},
            metrics={"n_clips": len(names), "n_frames": frames})
    return 0


def run_retarget(args: argparse.Namespace) -> int:
    from e2h.motion.retarget import retarget_settings
    from e2h.robot.model import RobotModel
    from e2h.robot.spec import robot_spec_from_config

    settings = retarget_settings(args.config)
    robot = RobotModel.load(robot_spec_from_config(args.config))
    paths, _, names = _batch(args.config, args.batch)
    for name in names:
        retarget_one(args.config, settings, robot, paths.motion_library_clip(name),
                     paths.robot_clip(name), paths.retarget_metrics(name),
                     paths.retarget_figure(name))
    return 0


def retarget_one(config: dict, settings: dict, robot, clip_path: Path, out: Path,
                 metrics_path: Path, figure: Path) -> None:
    """Retarget one human clip: robot clip, metrics json, figure strip and its MLflow run."""
    from e2h.formats.motion_clip import load_clip
    from e2h.motion.evaluate import clip_metrics, figure_strip
    from e2h.motion.retarget import retarget_clip
    from e2h.robot.clip import RobotClip
    from e2h.tracking import RunKey, log_run

    human = load_clip(clip_path)
    result = retarget_clip(human, robot, settings)
    result.clip.save(out)
    saved = RobotClip.load(out, robot)
    metrics = clip_metrics(saved, robot)
    metrics["throughput_fps"] = human.n_frames / max(result.ik_seconds, 1e-9)
    metrics["scale"] = float(saved.extras["scale"])
    payload = {"clip": human.name, "keyword": human.keyword, "robot": saved.robot,
               "source": human.source, **metrics}
    write_json(metrics_path, payload)
    figure_strip(human.joints, saved, robot, figure,
                 n_panels=int(settings["figure_frames"]),
                 title=f"{human.name} ({human.keyword}): human (top) / {saved.robot} (bottom)")
    log.info("%s: %s", human.name, {k: round(v, 3) for k, v in metrics.items()})
    log_run(config, RunKey(stage="retarget", keyword=human.keyword,
                           extra=(("clip", human.name),)),
            params={k: v for k, v in settings.items()} | {"robot": saved.robot,
                                                            "source": human.source},
            metrics=metrics, artifacts=[metrics_path, figure])


def run_retarget_summary(args: argparse.Namespace) -> int:
    from e2h.errors import E2HInputError
    from e2h.tracking import RunKey, log_run

    rows = []
    for path in args.metrics:
        try:
            rows.append(json.loads(Path(path).read_text()))
        except (OSError, json.JSONDecodeError) as err:
            raise E2HInputError(path, "<file>", f"not a readable metrics json ({err})") from None
    rows.sort(key=lambda r: r["clip"])
    with atomic_path(args.out) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, delimiter="\t", lineterminator="\n")
        writer.writerow(SUMMARY_COLUMNS)
        for row in rows:
            writer.writerow([_fmt(row[c]) for c in SUMMARY_COLUMNS])
    summary = _aggregate(rows)
    log.info("retarget summary over %d clips: %s", len(rows), summary)
    log_run(args.config, RunKey(stage="retarget_summary"), params={"n_clips": len(rows)},
            metrics=summary, artifacts=[args.out])
    return 0


def _fmt(value) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _aggregate(rows: list[dict]) -> dict[str, float]:
    """Frame-weighted means (errors, skating), maxima and totals over clips."""
    import numpy as np

    frames = np.array([r["n_frames"] for r in rows], dtype=float)
    def col(name: str) -> np.ndarray:
        return np.array([r[name] for r in rows], dtype=float)

    return {
        "n_clips": float(len(rows)), "n_frames": float(frames.sum()),
        "kp_err_mean_cm": float(np.average(col("kp_err_mean_cm"), weights=frames)),
        "kp_err_max_cm": float(col("kp_err_max_cm").max()),
        "worst_clip_kp_err_mean_cm": float(col("kp_err_mean_cm").max()),
        "joint_limit_violations": float(col("joint_limit_violations").sum()),
        "velocity_limit_violations": float(col("velocity_limit_violations").sum()),
        "skating_cm": float(np.average(col("skating_cm"), weights=frames)),
        "penetration_max_cm": float(col("penetration_max_cm").max()),
        "throughput_fps": float(frames.sum() / (frames / col("throughput_fps")).sum()),
    }
