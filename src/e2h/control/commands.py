"""``e2h control check-references | feasible-references | train | evaluate | release |
render``. Each logs one MLflow run (:func:`e2h.tracking.log_run`)."""

from __future__ import annotations

import argparse
import csv
import json
import logging
import os
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from e2h.cli_args import add_config_argument
from e2h.io_utils import atomic_path, write_json

log = logging.getLogger(__name__)

PHYSICS_COLUMNS = ("clip", "keyword", "n_frames", "peak_torque_ratio", "worst_joint",
                   "torque_over_limit_frac", "root_residual_mean_n", "root_residual_max_n",
                   "root_residual_over_weight", "flight_frac", "pulling_contact_frac",
                   "slipping_contact_frac", "zmp_outside_frac", "zmp_outside_max_cm", "diagnosis")
FEASIBLE_COLUMNS = ("clip", "keyword", "n_frames", "survived", "survival_s",
                    "open_loop_survived", "open_loop_survival_s", "kept_frames", "kept_fraction",
                    "joint_rmse_rad", "kp_err_cm", "kp_err_local_cm", "root_drift_max_cm",
                    "assist_force_first_pass_n")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("check-references", help="pinocchio physics check of robot clips "
                              "(RNEA torques vs limits, root wrench, ZMP vs support polygon)")
    add_config_argument(p)
    p.add_argument("--clips", required=True, type=Path, nargs="+")
    p.add_argument("--out", required=True, type=Path, help="per-clip table (tsv)")
    p.add_argument("--out-json", required=True, type=Path)
    p.set_defaults(func=run_check_references)

    p = subparsers.add_parser("feasible-references", help="execute robot clips with PD tracking "
                              "and an annealed root assist; keep the executed trajectories")
    add_config_argument(p)
    p.add_argument("--clips", required=True, type=Path, nargs="+")
    p.add_argument("--out-dir", required=True, type=Path)
    p.add_argument("--summary", required=True, type=Path, help="per-clip table (tsv)")
    p.set_defaults(func=run_feasible_references)

    p = subparsers.add_parser("train", help="train a tracking policy (SB3 PPO + AMP)")
    add_config_argument(p)
    p.add_argument("--name", required=True)
    p.add_argument("--clips", required=True, type=Path, nargs="+")
    p.add_argument("--expert", type=Path, nargs="*", default=[],
                   help="feasible references (expert data of the discriminator)")
    p.add_argument("--out-dir", required=True, type=Path)
    p.add_argument("--timesteps", type=int, default=None, help="override ppo.total_timesteps")
    p.add_argument("--resume", action="store_true", help="continue from out-dir/checkpoint/ "
                   "(as control.ppo.resume: true)")
    p.set_defaults(func=run_train_policy)

    p = subparsers.add_parser("evaluate", help="eval table per keyword: policy vs the "
                              "open-loop replay baseline")
    add_config_argument(p)
    p.add_argument("--name", required=True)
    p.add_argument("--clips", required=True, type=Path, nargs="+")
    p.add_argument("--policy-dir", type=Path, default=None,
                   help="folder with policy.zip (+ discriminator.pt; manifest.json if a release);"
                        " omitted → only the open-loop replay baseline")
    p.add_argument("--release", action="store_true", help="policy-dir is a release: check its "
                   "manifest against the config")
    p.add_argument("--seen", action="store_true", help="the clips were used in training")
    p.add_argument("--judge", type=Path, default=None, help="motion judge (results/motion/model/"
                   "judge.pt): is the executed motion judged as its keyword")
    p.add_argument("--out", required=True, type=Path, help="eval.json")
    p.add_argument("--table", required=True, type=Path, help="eval.tsv")
    p.set_defaults(func=run_evaluate_policy)

    p = subparsers.add_parser("release", help="copy a trained policy to a release folder "
                              "with its manifest (command, commit, config hash, specs, eval)")
    add_config_argument(p)
    p.add_argument("--policy-dir", required=True, type=Path)
    p.add_argument("--eval", required=True, type=Path, help="eval.json of the policy")
    p.add_argument("--out-dir", required=True, type=Path, help="resources/policies/{policy}")
    p.add_argument("--command", required=True, dest="train_command",
                   help="the command that trained it (recorded in the manifest)")
    p.add_argument("--commit", default=None, help="the commit that trained it (default: the "
                   "checkout's HEAD)")
    p.set_defaults(func=run_release_policy)

    p = subparsers.add_parser("render", help="offscreen render of a policy on one clip "
                              "(GIF + frame strip)")
    add_config_argument(p)
    p.add_argument("--name", required=True)
    p.add_argument("--clip", required=True, type=Path)
    p.add_argument("--policy-dir", required=True, type=Path)
    p.add_argument("--out", required=True, type=Path, help="GIF")
    p.add_argument("--strip", required=True, type=Path, help="PNG frame strip")
    p.set_defaults(func=run_render_policy)


def _write_tsv(path: Path, columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> None:
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, delimiter="\t", lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_fmt(row.get(c, "")) for c in columns])


def _fmt(value) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _sim_robot(config):
    from e2h.control.settings import control_settings
    from e2h.robot.model import RobotModel
    from e2h.robot.spec import robot_spec_from_config

    settings = control_settings(config)
    spec = robot_spec_from_config(config)
    sim = RobotModel.load(spec, float(settings["env"]["sim_dt"]))
    return settings, spec, sim


def run_check_references(args: argparse.Namespace) -> int:
    import numpy as np

    from e2h.control.physics_check import PinocchioRobot, check_clip, diagnosis
    from e2h.tracking import RunKey, log_run

    settings, spec, sim = _sim_robot(args.config)
    pr = PinocchioRobot(spec, sim)
    rows = []
    start = time.perf_counter()
    for path in args.clips:
        row = check_clip(path, pr, settings["physics_check"])
        row["diagnosis"] = diagnosis(row)
        log.info("%s: %s", row["clip"], row["diagnosis"])
        rows.append(row)
    wall = time.perf_counter() - start
    _write_tsv(args.out, PHYSICS_COLUMNS, rows)
    write_json(args.out_json, {"robot": spec.name, "mass_kg": pr.mass, "clips": rows})
    metrics = {"n_clips": float(len(rows)), "seconds": wall,
               "clips_over_torque_limit": float(sum(r["peak_torque_ratio"] > 1 for r in rows)),
               "peak_torque_ratio_max": float(max(r["peak_torque_ratio"] for r in rows)),
               "zmp_outside_frac_mean": float(np.nanmean([r["zmp_outside_frac"] for r in rows])),
               "root_residual_over_weight_max": float(max(r["root_residual_over_weight"]
                                                          for r in rows))}
    log_run(args.config, RunKey(stage="check_references"), params={"robot": spec.name},
            metrics=metrics, artifacts=[args.out, args.out_json])
    return 0


def run_feasible_references(args: argparse.Namespace) -> int:
    from e2h.control.feasibility import make_feasible, save_feasible, summarize
    from e2h.control.reference import load_reference
    from e2h.tracking import RunKey, log_run

    settings, spec, sim = _sim_robot(args.config)
    decimation = int(settings["env"]["decimation"])
    dt = sim.sim_dt * decimation
    rows = []
    for path in args.clips:
        ref = load_reference(path, sim, dt)
        result = make_feasible(sim, ref, settings, decimation)
        save_feasible(result, args.out_dir / f"{Path(path).stem}.npz", spec.name)
        log.info("%s: survived=%s (%.2f s of %.2f), open loop %.2f s, joint rmse %.3f rad",
                 ref.name, result.survived, result.metrics["survival_s"], ref.duration,
                 result.metrics["open_loop_survival_s"], result.metrics["joint_rmse_rad"])
        rows.append(result.metrics)
    _write_tsv(args.summary, FEASIBLE_COLUMNS, rows)
    summary = summarize(rows)
    write_json(args.summary.with_suffix(".json"), {"summary": summary, "clips": rows})
    log.info("feasibility: %s", summary)
    log_run(args.config, RunKey(stage="feasible_references"),
            params=dict(settings["feasibility"]), metrics=summary,
            artifacts=[args.summary, args.summary.with_suffix(".json")])
    return 0


def run_train_policy(args: argparse.Namespace) -> int:
    from e2h.control.settings import control_settings
    from e2h.control.train import train_policy
    from e2h.tracking import RunKey, log_run

    # continue a stopped run from its checkpoint (absent → a fresh run)
    resume = (args.out_dir / "checkpoint" if args.resume
              or control_settings(args.config)["ppo"]["resume"] else None)
    summary = train_policy(args.config, args.clips, args.expert, args.out_dir,
                           total_timesteps=args.timesteps, resume_from=resume)
    log.info("%s: %d steps in %.0f s (%.0f steps/s), final success %s", args.name,
             summary["timesteps"], summary["wall_s"], summary["steps_per_s"],
             summary["curve"][-1]["success"] if summary["curve"] else "n/a")
    history = {k: [r[k] for r in summary["curve"]] for k in ("success", "ep_len", "ep_return",
                                                              "wall_s")}
    for key in ("d_expert", "d_policy", "disc_loss", "style_reward"):
        if summary["amp_history"] and key in summary["amp_history"][0]:
            history[f"amp_{key}"] = [r[key] for r in summary["amp_history"]]
    log_run(args.config, RunKey(stage="train_policy", extra=(("policy", args.name),)),
            params={"clips": ",".join(summary["clips"]), "amp": summary["amp"],
                    "expert_source": summary["expert_source"]} | {
                f"ppo.{k}": v for k, v in summary["settings"]["ppo"].items()},
            metrics={"timesteps": summary["timesteps"], "wall_s": summary["wall_s"],
                     "steps_per_s": summary["steps_per_s"]},
            metric_history=history, artifacts=[args.out_dir / "train.json"])
    return 0


def load_policy(policy_dir: Path, config, release: bool):
    """(policy, discriminator or None, manifest or train.json) of a policy folder; the policy is
    the SB3 model behind :class:`e2h.control.train.NormalizedPolicy` (``obs_norm.npz`` applied
    when the folder has one), so ``predict`` takes raw env observations."""
    import torch
    from stable_baselines3 import PPO

    from e2h.control.amp import Discriminator
    from e2h.control.env import observation_spec
    from e2h.control.release import check_release
    from e2h.control.settings import control_settings
    from e2h.errors import E2HInputError
    from e2h.robot.spec import robot_spec_from_config

    spec = robot_spec_from_config(config)
    obs_spec = observation_spec(control_settings(config), spec.name, spec.n_joints)
    if release:
        info = check_release(policy_dir / "manifest.json", spec.name, obs_spec)
    else:
        path = policy_dir / "train.json"
        info = json.loads(path.read_text()) if path.is_file() else {}
        if info and info.get("obs_spec") != obs_spec:
            raise E2HInputError(path, "obs_spec", f"{info.get('obs_spec')} != {obs_spec}")
    zip_path = policy_dir / "policy.zip"
    if not zip_path.is_file():
        raise E2HInputError(zip_path, "<file>", "policy checkpoint does not exist")
    from e2h.control.train import NormalizedPolicy, load_obs_norm

    norm_path = policy_dir / "obs_norm.npz"
    if info.get("obs_normalized") and not norm_path.is_file():
        where = policy_dir / ("manifest.json" if release else "train.json")
        raise E2HInputError(where, "obs_normalized", f"the policy was trained on normalised "
                            f"observations, but {norm_path} (their statistics) is missing")
    norm = load_obs_norm(norm_path) if norm_path.is_file() else None
    model = NormalizedPolicy(PPO.load(str(zip_path), device="cpu"), norm)
    if norm is not None and norm["mean"].shape != model.observation_space.shape:
        raise E2HInputError(norm_path, "mean", f"shape {norm['mean'].shape}, the policy's "
                                               f"observation is {model.observation_space.shape}")
    disc = None
    disc_path = policy_dir / "discriminator.pt"
    if disc_path.is_file():
        state = torch.load(disc_path, weights_only=True)
        dims = [v.shape[0] for k, v in state.items() if k.endswith("weight") and "trunk" in k]
        disc = Discriminator(state["mean"].shape[0], dims)
        disc.load_state_dict(state)
        disc.eval()
    return model, disc, info


def run_evaluate_policy(args: argparse.Namespace) -> int:
    import torch

    from e2h.control.evaluate import TABLE_COLUMNS, evaluate, per_keyword
    from e2h.control.reference import load_references
    from e2h.control.settings import seed_of
    from e2h.tracking import RunKey, log_run

    torch.set_num_threads(1)
    settings, spec, sim = _sim_robot(args.config)
    model, disc, info = (load_policy(args.policy_dir, args.config, args.release)
                         if args.policy_dir else (None, None, {}))
    dt = sim.sim_dt * int(settings["env"]["decimation"])
    refs = load_references(args.clips, sim, dt)
    start = time.perf_counter()
    judge = None
    if args.judge is not None:
        from e2h.motion.generate import load_torch
        from e2h.motion.judge import Judge

        judge = Judge.from_state(load_torch(args.judge))
    rows = evaluate(refs, settings, spec, policy=model, disc=disc,
                    episodes=int(settings["eval"]["episodes"]), seed=seed_of(args.config, 13),
                    randomize=bool(settings["eval"]["randomize"]), judge=judge)
    table = per_keyword(rows)
    for row in table:
        row["clips"] = "seen" if args.seen else "held-out"
    payload = {"policy": args.name, "release": args.release, "clips_seen_in_training": args.seen,
               "randomized": bool(settings["eval"]["randomize"]),
               "timesteps": info.get("timesteps"), "table": table, "episodes": rows,
               "seconds": time.perf_counter() - start}
    write_json(args.out, payload)
    _write_tsv(args.table, (*TABLE_COLUMNS, "clips"), table)
    for row in table:
        log.info("%s", {k: (round(v, 3) if isinstance(v, float) else v) for k, v in row.items()})
    metrics = {}
    for row in table:
        for key in ("fall_rate", "kp_err_cm", "kp_dtw_cm", "joint_err_rad", "survival_s",
                    "judged"):
            metrics[f"{row['controller']}.{row['keyword']}.{key}"] = row[key]
    log_run(args.config, RunKey(stage="evaluate_policy", extra=(("policy", args.name),)),
            params={"release": args.release, "seen": args.seen,
                    "clips": ",".join(r.name for r in refs)},
            metrics=metrics, artifacts=[args.out, args.table])
    return 0


def run_render_policy(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    if "mujoco" in sys.modules and os.environ["MUJOCO_GL"] == "egl":
        log.debug("mujoco already imported; MUJOCO_GL=%s", os.environ["MUJOCO_GL"])
    from e2h.control.env import TienKungEnv
    from e2h.control.reference import load_reference
    from e2h.control.render import NoGLError, render_episode, save_gif, save_strip
    from e2h.control.settings import seed_of
    from e2h.tracking import RunKey, log_run

    settings, spec, sim = _sim_robot(args.config)
    model, _, _ = load_policy(args.policy_dir, args.config, release=(
        args.policy_dir / "manifest.json").is_file())
    dt = sim.sim_dt * int(settings["env"]["decimation"])
    ref = load_reference(args.clip, sim, dt)
    rcfg = settings["render"]
    env = TienKungEnv(references=[ref], settings=settings, spec=spec, render_mode="rgb_array",
                      randomize=False, random_start=False,
                      render_size=(int(rcfg["height"]), int(rcfg["width"])))
    try:
        frames, summary = render_episode(
            env, lambda obs: model.predict(obs, deterministic=True)[0], 0,
            seed_of(args.config, 17), int(rcfg["fps"]), float(rcfg["max_seconds"]))
    except NoGLError as err:
        print(f"e2h control render: error: {err}", file=sys.stderr)
        return 3
    finally:
        env.close()
    save_gif(frames, args.out, int(rcfg["fps"]))
    save_strip(frames, args.strip)
    log.info("%s on %s: %d frames, %.2f s, fell=%s", args.name, ref.name, len(frames),
             summary["seconds"], summary["fell"])
    log_run(args.config, RunKey(stage="render_policy", keyword=ref.keyword,
                                extra=(("policy", args.name),)),
            params={"clip": ref.name}, metrics={"seconds": summary["seconds"],
                                                "fell": float(summary["fell"])},
            artifacts=[args.out, args.strip])
    return 0


def run_release_policy(args: argparse.Namespace) -> int:
    import shutil

    from e2h.config import config_hash
    from e2h.errors import E2HInputError
    from e2h.io_utils import atomic_dir
    from e2h.tracking import git_commit

    train = json.loads((args.policy_dir / "train.json").read_text())
    try:
        evaluation = json.loads(args.eval.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise E2HInputError(args.eval, "<file>", f"not a readable eval json ({err})") from None
    if "table" not in evaluation:
        raise E2HInputError(args.eval, "table", "missing")
    manifest = {"robot": train["robot"], "obs_spec": train["obs_spec"],
                "command": args.train_command, "commit": args.commit or git_commit(),
                "config_hash": config_hash(args.config), "timesteps": train["timesteps"],
                "clips": train["clips"], "eval": evaluation["table"],
                "obs_normalized": bool(train.get("obs_normalized", False)),
                "wall_s": train.get("wall_s"), "steps_per_s": train.get("steps_per_s"),
                "stopped_at_wall_budget": train.get("stopped_at_wall_budget"),
                "eval_clips_seen_in_training": evaluation.get("clips_seen_in_training")}
    with atomic_dir(args.out_dir) as tmp:
        for name in ("policy.zip", "obs_norm.npz", "discriminator.pt"):
            if (args.policy_dir / name).is_file():
                shutil.copy2(args.policy_dir / name, tmp / name)
        write_json(tmp / "manifest.json", manifest)
    log.info("released %s → %s", args.policy_dir, args.out_dir)
    return 0
