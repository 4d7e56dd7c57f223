"""``e2h control check-references | repair-references | optimise | feasible-references | train |
distill | evaluate | release | render``. Each parses its arguments, builds the settings, calls
one library function and logs one MLflow run (:func:`e2h.tracking.log_run`; ``release`` logs
none)."""

from __future__ import annotations

import os

# MuJoCo picks its OpenGL backend when it is first imported: offscreen EGL for `render`, unless
# the caller chose one.
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import logging
import sys
from pathlib import Path

from e2h.cli_args import add_config_argument
from e2h.config import config_hash
from e2h.control.feasibility import feasible_references
from e2h.control.physics_check import check_references
from e2h.control.release import release_policy
from e2h.control.render import NoGLError, render_policy
from e2h.control.repair import repair_references
from e2h.control.settings import ControlSettings
from e2h.robot.spec import RobotSpec, robot_spec_from_config
from e2h.settings import as_dict, from_config
from e2h.tracking import RunKey, log_run

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("check-references", help="physics check of robot clips (inverse "
                              "dynamics, contact wrenches as a QP: torques vs limits, unsupported "
                              "base wrench, contact geometry)")
    add_config_argument(p)
    p.add_argument("--clips", required=True, type=Path, nargs="+")
    p.add_argument("--out", required=True, type=Path, help="per-clip table (tsv)")
    p.add_argument("--out-json", required=True, type=Path)
    p.set_defaults(func=run_check_references)

    p = subparsers.add_parser("repair-references", help="physics check, then repair what a "
                              "simple transformation fixes (contacts, pelvis, time scaling) or "
                              "mark the clip infeasible with the reason")
    add_config_argument(p)
    p.add_argument("--clips", required=True, type=Path, nargs="+")
    p.add_argument("--out-dir", required=True, type=Path, help="one robot clip per input")
    p.add_argument("--table", required=True, type=Path, help="per-clip table (tsv)")
    p.set_defaults(func=run_repair_references)

    p = subparsers.add_parser("optimise", help="execute reference clips with the trajectory "
                              "optimiser (sampling MPC on the MuJoCo model): experts' "
                              "trajectories and actions, the per-clip table")
    add_config_argument(p)
    p.add_argument("--clips", required=True, type=Path, nargs="+")
    p.add_argument("--judge", type=Path, default=None, help="motion judge (judge.pt)")
    p.add_argument("--out-dir", required=True, type=Path, help="one executed clip per input")
    p.add_argument("--table", required=True, type=Path, help="per-clip table (tsv)")
    p.set_defaults(func=run_optimise)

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

    p = subparsers.add_parser("distill", help="distil a policy from the optimiser: behaviour "
                              "cloning, DAgger with the optimiser as teacher, PPO + AMP "
                              "fine-tuning")
    add_config_argument(p)
    p.add_argument("--name", required=True)
    p.add_argument("--clips", required=True, type=Path, nargs="+", help="training references")
    p.add_argument("--experts", required=True, type=Path, nargs="+",
                   help="the optimiser's executions of them (state-action data, AMP experts)")
    p.add_argument("--out-dir", required=True, type=Path)
    p.set_defaults(func=run_distill_policy)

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
    p.add_argument("--optimiser", type=Path, default=None, help="the optimiser's table of the "
                   "same clips (optimiser_eval.json): its rows beside the others")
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


def _settings(args: argparse.Namespace) -> tuple[ControlSettings, RobotSpec]:
    return from_config(ControlSettings, args.config), robot_spec_from_config(args.config)


def run_check_references(args: argparse.Namespace) -> int:
    control, spec = _settings(args)
    metrics = check_references(args.clips, spec, control.physics_check, control.env.sim_dt,
                               args.out, args.out_json)
    log_run(args.config, RunKey(stage="check_references"), params={"robot": spec.name},
            metrics=metrics, artifacts=[args.out, args.out_json])
    return 0


def run_repair_references(args: argparse.Namespace) -> int:
    control, spec = _settings(args)
    summary = repair_references(args.clips, spec, control.physics_check, control.repair,
                                control.env.sim_dt, args.out_dir, args.table)
    log_run(args.config, RunKey(stage="repair_references"), params=as_dict(control.repair),
            metrics=summary, artifacts=[args.table, args.table.with_suffix(".json")])
    return 0


def run_optimise(args: argparse.Namespace) -> int:
    # heavy: the judge needs torch (evaluate's imports), which check-references never loads
    from e2h.control.experts import optimise_references
    from e2h.motion.generate import load_torch
    from e2h.motion.judge import Judge

    control, spec = _settings(args)
    judge = Judge.from_state(load_torch(args.judge)) if args.judge else None
    summary = optimise_references(args.clips, spec, control, int(args.config["seed"]), judge,
                                  args.out_dir, args.table)
    log_run(args.config, RunKey(stage="optimise"), params=as_dict(control.optimiser),
            metrics=summary, artifacts=[args.table, args.table.with_suffix(".json")])
    return 0


def run_feasible_references(args: argparse.Namespace) -> int:
    control, spec = _settings(args)
    summary = feasible_references(args.clips, spec, control, args.out_dir, args.summary)
    log_run(args.config, RunKey(stage="feasible_references"),
            params=as_dict(control.feasibility), metrics=summary,
            artifacts=[args.summary, args.summary.with_suffix(".json")])
    return 0


def run_train_policy(args: argparse.Namespace) -> int:
    # heavy: torch + stable_baselines3, which check-references, feasible-references and release
    # never load
    from e2h.control.train import train_policy, training_log

    control, spec = _settings(args)
    # continue a stopped run from its checkpoint (absent → a fresh run)
    resume = args.out_dir / "checkpoint" if args.resume or control.ppo.resume else None
    summary = train_policy(control, spec, int(args.config["seed"]), args.clips, args.expert,
                           args.out_dir, total_timesteps=args.timesteps, resume_from=resume)
    log.info("%s: %d steps in %.0f s (%.0f steps/s), final success %s", args.name,
             summary["timesteps"], summary["wall_s"], summary["steps_per_s"],
             summary["curve"][-1]["success"] if summary["curve"] else "n/a")
    params, metrics, history = training_log(summary)
    log_run(args.config, RunKey(stage="train_policy", extra=(("policy", args.name),)),
            params=params, metrics=metrics, metric_history=history,
            artifacts=[args.out_dir / "train.json"])
    return 0


def run_distill_policy(args: argparse.Namespace) -> int:
    # heavy: torch + stable_baselines3 (see run_train_policy)
    from e2h.control.distill import distill_log, distill_policy
    from e2h.control.train import training_log

    control, spec = _settings(args)
    summary = distill_policy(control, spec, int(args.config["seed"]), args.clips, args.experts,
                             args.out_dir)
    params, metrics, history = training_log(summary)
    log_run(args.config, RunKey(stage="distill_policy", extra=(("policy", args.name),)),
            params=params | {f"distill.{k}": v for k, v in as_dict(control.distill).items()},
            metrics=metrics | distill_log(summary), metric_history=history,
            artifacts=[args.out_dir / "train.json"])
    return 0


def run_evaluate_policy(args: argparse.Namespace) -> int:
    # heavy: torch + stable_baselines3 (see run_train_policy)
    from e2h.control.evaluate import evaluate_policy

    control, spec = _settings(args)
    metrics, clips = evaluate_policy(
        args.name, args.clips, control, spec, int(args.config["seed"]),
        policy_dir=args.policy_dir, release=args.release, seen=args.seen,
        judge_path=args.judge, out_json=args.out, out_table=args.table,
        optimiser=args.optimiser)
    log_run(args.config, RunKey(stage="evaluate_policy", extra=(("policy", args.name),)),
            params={"release": args.release, "seen": args.seen, "clips": ",".join(clips)},
            metrics=metrics, artifacts=[args.out, args.table])
    return 0


def run_render_policy(args: argparse.Namespace) -> int:
    control, spec = _settings(args)
    try:
        summary = render_policy(args.clip, args.policy_dir, control, spec,
                                int(args.config["seed"]), args.out, args.strip)
    except NoGLError as err:
        print(f"e2h control render: error: {err}", file=sys.stderr)
        return 3
    log.info("%s on %s: %d frames, %.2f s, fell=%s", args.name, summary["clip"],
             summary["frames"], summary["seconds"], summary["fell"])
    log_run(args.config, RunKey(stage="render_policy", keyword=summary["keyword"],
                                extra=(("policy", args.name),)),
            params={"clip": summary["clip"]}, metrics={"seconds": summary["seconds"],
                                                       "fell": float(summary["fell"])},
            artifacts=[args.out, args.strip])
    return 0


def run_release_policy(args: argparse.Namespace) -> int:
    release_policy(args.policy_dir, args.eval, args.out_dir, args.train_command, args.commit,
                   config_hash(args.config))
    log.info("released %s → %s", args.policy_dir, args.out_dir)
    return 0
