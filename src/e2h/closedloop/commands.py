"""The closed-loop stage's commands: ``e2h closedloop execute | closed-loop | closed-loop-summary``.

Each logs one MLflow run (:func:`e2h.tracking.log_run`).
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from e2h.cli_args import add_config_argument
from e2h.errors import E2HInputError
from e2h.io_utils import atomic_path, write_json
from e2h.robot.clip import RobotClip

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("execute", help="execute every generated robot clip with "
                              "the control policy in MuJoCo and judge the executed motion")
    add_config_argument(p)
    p.add_argument("--clips", required=True, type=Path, nargs="+",
                   help="generated robot clips (results/motion/robot_generated/*.npz)")
    p.add_argument("--policy", required=True, nargs="+", metavar="NAME=DIR",
                   help="policy folders (policy.zip [+ manifest.json for a release])")
    p.add_argument("--release", action="store_true", help="the policy folders are releases")
    p.add_argument("--judge", required=True, type=Path)
    p.add_argument("--tokenizer", required=True, type=Path)
    p.add_argument("--lm", required=True, type=Path)
    p.add_argument("--out-dir", required=True, type=Path, help="executed trajectories (npz)")
    p.add_argument("--table", required=True, type=Path, help="executions.tsv")
    p.add_argument("--latency", required=True, type=Path, help="generation latency json")
    p.set_defaults(func=run_execute_motions)

    p = subparsers.add_parser("episodes", help="closed-loop episodes of one subject × "
                              "vocabulary × strategy, for every configured decoder")
    add_config_argument(p)
    p.add_argument("--subject", required=True)
    p.add_argument("--vocab", required=True, choices=("6", "24"))
    p.add_argument("--strategy", required=True)
    p.add_argument("--decoder-dirs", required=True, type=Path, nargs="+",
                   help="decoder folders (predictions.tsv, model.pt), named by the decoder")
    p.add_argument("--features", required=True, type=Path, help="the subject's features.npz")
    p.add_argument("--executions", required=True, type=Path, help="executions.tsv")
    p.add_argument("--latency", required=True, type=Path, help="generation latency json")
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(func=run_closed_loop)

    p = subparsers.add_parser("summary", help="success within the budget per "
                              "subject, vocabulary, strategy and decoder (+ mean)")
    add_config_argument(p)
    p.add_argument("--results", required=True, type=Path, nargs="+")
    p.add_argument("--out", required=True, type=Path, help="summary.tsv")
    p.add_argument("--markdown", required=True, type=Path)
    p.add_argument("--curve", required=True, type=Path, help="success vs budget (png)")
    p.set_defaults(func=run_closed_loop_summary)


# --- execute-motions -------------------------------------------------------------------------

def _named_dirs(values: Sequence[str], flag: str) -> dict[str, Path]:
    out = {}
    for value in values:
        name, sep, folder = value.partition("=")
        if not sep or not name or not folder:
            raise SystemExit(f"{flag}: expected NAME=DIR, got {value!r}")
        out[name] = Path(folder)
    return out


def clip_keyword(path: Path) -> str:
    """The ``keyword`` field of a robot clip npz."""
    return RobotClip.load(path, require=("keyword",)).keyword


def policy_assignment(motions: Sequence[str], policies: Mapping[str, Sequence[str]]
                      ) -> tuple[dict[str, str], dict[str, bool]]:
    """motion keyword → (the policy that executes it, whether that policy trained on it).

    The policy trained on a keyword executes it; keywords no policy trained on go to the first
    policy (``multi`` when one policy executes several keywords)."""
    default = next(iter(policies))
    policy_of, trained = {}, {}
    for motion in motions:
        owner = next((p for p, words in policies.items() if motion in words), None)
        policy_of[motion] = owner or default
        trained[motion] = owner is not None
    return policy_of, trained


def run_execute_motions(args: argparse.Namespace) -> int:
    import torch

    from e2h.closedloop.executions import (
        EXECUTION_COLUMNS,
        generation_latency,
        measure_executions,
    )
    from e2h.control import clips as cp
    from e2h.control.commands import _sim_robot, _write_tsv, load_policy
    from e2h.control.env import TienKungEnv
    from e2h.control.reference import load_references
    from e2h.control.settings import seed_of
    from e2h.motion.generate import MotionGenerator, load_torch, settings
    from e2h.motion.judge import Judge
    from e2h.robot.model import RobotModel
    from e2h.robot.spec import robot_spec_from_config
    from e2h.tracking import RunKey, log_run

    torch.set_num_threads(1)
    config = args.config
    dirs = _named_dirs(args.policy, "--policy")
    models = {name: load_policy(folder, config, args.release)[0] for name, folder in dirs.items()}
    policy_words = {p: w for p, w in cp.policies(config).items() if p in models}
    if not policy_words:
        raise SystemExit(f"--policy: none of {sorted(models)} is a configured policy "
                         f"({sorted(cp.policies(config))})")
    clips: dict[str, list[Path]] = {}
    for path in args.clips:
        clips.setdefault(clip_keyword(path), []).append(path)
    policy_of, trained = policy_assignment(sorted(clips), policy_words)
    settings_, spec, sim = _sim_robot(config)
    dt = sim.sim_dt * int(settings_["env"]["decimation"])
    randomize = bool(settings_["eval"]["randomize"])
    judge = Judge.from_state(load_torch(args.judge))
    kinematics = RobotModel.load(robot_spec_from_config(config))
    options = config.get("closedloop", {})
    start = time.perf_counter()
    args.out_dir.mkdir(parents=True, exist_ok=True)
    rows = measure_executions(
        clips, models, policy_of, trained,
        make_env=lambda refs: TienKungEnv(references=refs, settings=settings_, spec=spec,
                                          randomize=randomize, random_start=False),
        load_refs=lambda paths: load_references(paths, sim, dt), judge=judge,
        robot_kinematics=kinematics, out_dir=args.out_dir,
        rollouts=int(options.get("rollouts_per_clip", 2)), seed=seed_of(config, 23),
        robot_name=spec.name)
    execute_s = time.perf_counter() - start
    generator = MotionGenerator.load(args.tokenizer, args.lm)
    latency = generation_latency(generator, sorted(clips), int(config["seed"]),
                                 settings(config, "generate"))
    _write_tsv(args.table, EXECUTION_COLUMNS, rows)
    write_json(args.latency, {"generation_s": latency, "unit": "s per clip, LM + decoder, "
                              "one thread, one sample timed per keyword"})
    accepted = [not r["fell"] and r["judged"] == r["keyword"] for r in rows]
    metrics = {"executions": float(len(rows)), "seconds": execute_s,
               "fall_rate": float(np.mean([r["fell"] for r in rows])),
               "accepted_rate": float(np.mean(accepted)),
               "generation_s_mean": float(np.mean(list(latency.values())))}
    for keyword in sorted(clips):
        mine = [a for a, r in zip(accepted, rows, strict=True) if r["keyword"] == keyword]
        metrics[f"accepted.{keyword}"] = float(np.mean(mine))
    log.info("executions: %s", {k: round(v, 3) for k, v in metrics.items()})
    log_run(config, RunKey("execute_motions"), params={"policies": ",".join(sorted(models)),
                                                        "release": args.release},
            metrics=metrics, artifacts=[args.table, args.latency])
    return 0


# --- closed-loop -----------------------------------------------------------------------------

def attempt_timing(config: Mapping[str, Any], decode_s: float):
    """The attempt's fixed parts: ``closedloop.protocol`` keys, falling back to the synthetic
    protocol's fixation, cue and silent-speech window (``synth.eeg.protocol``)."""
    from e2h.closedloop.episode import AttemptTiming

    configured = (config.get("closedloop") or {}).get("protocol") or {}
    synth = ((config.get("synth") or {}).get("eeg") or {}).get("protocol") or {}
    fallback = {"fixation_s": synth.get("fixation_s", 1.5), "cue_s": synth.get("cue_s", 0.5),
                "thinking_s": synth.get("speech_s", 1.5)}
    values = {k: float(configured.get(k) if configured.get(k) is not None else v)
              for k, v in fallback.items()}
    return AttemptTiming(decode_s=float(decode_s), **values)


def episode_seed(seed: int, subject: str, vocab: str, decoder: str, index: int) -> int:
    """Per-episode seed, the same for every strategy (common random numbers: strategies meet
    the same trials and executions as long as they make the same choices)."""
    import zlib

    return int(zlib.crc32(f"{seed}/{subject}/{vocab}/{decoder}/{index}".encode()))


def run_decoder_episodes(pool, decoder: str, subject: str, vocab: str, strategy, executions,
                         timing, config: Mapping[str, Any]) -> list:
    from e2h.closedloop.episode import run_episode
    from e2h.config import word_motions

    options = config["closedloop"]
    motion_of = word_motions(config)
    episodes = []
    index = 0
    for _ in range(int(options["episodes_per_intent"])):
        for intent in pool.intents():
            rng = np.random.default_rng(episode_seed(int(config["seed"]), subject, vocab,
                                                     decoder, index))
            index += 1
            episodes.append(run_episode(intent, pool.keywords, motion_of,
                                        pool.sampler(intent, rng), strategy, executions,
                                        timing, float(options["budget_s"]), rng))
    return episodes


def run_closed_loop(args: argparse.Namespace) -> int:
    import torch

    from e2h.closedloop.executions import ExecutionTable
    from e2h.closedloop.metrics import budget_grid, success_curve, summarize
    from e2h.closedloop.strategies import make_strategy
    from e2h.closedloop.trials import TrialPool
    from e2h.decode.settings import DecoderSettings
    from e2h.decode.train import as_feature_set, inference_seconds
    from e2h.settings import from_config
    from e2h.tracking import RunKey, log_run

    torch.set_num_threads(1)
    config = args.config
    options = config["closedloop"]
    strategy = make_strategy(args.strategy, options.get("feedback_aware"))
    try:
        latency = json.loads(args.latency.read_text())["generation_s"]
    except (OSError, json.JSONDecodeError, KeyError) as err:
        raise E2HInputError(args.latency, "generation_s", f"unreadable ({err})") from None
    tables = {c: ExecutionTable.read(args.executions, latency, c) for c in options["controllers"]}
    budgets = budget_grid(float(options["budget_s"]))
    payload: dict[str, Any] = {"subject": args.subject, "vocab": args.vocab,
                               "strategy": args.strategy, "budget_s": float(options["budget_s"]),
                               "budgets_s": budgets.tolist(), "runs": []}
    metrics: dict[str, float] = {}
    features = as_feature_set(args.features)
    for folder in args.decoder_dirs:
        decoder = folder.name
        pool = TrialPool.from_predictions(folder / "predictions.tsv")
        state = torch.load(folder / "model.pt", weights_only=True)
        seconds = inference_seconds(features, decoder, args.vocab,
                                    from_config(DecoderSettings, config),
                                    subset6=config["vocabulary"]["subset6"],
                                    seed=int(config["seed"]), state=state)
        timing = attempt_timing(config, seconds)
        for controller, executions in tables.items():
            episodes = run_decoder_episodes(pool, decoder, args.subject, args.vocab, strategy,
                                            executions, timing, config)
            summary = summarize(episodes)
            payload["runs"].append({
                "decoder": decoder, "controller": controller, "summary": summary,
                "timing": timing.__dict__ | {"protocol_s": timing.protocol_s},
                "success_curve": success_curve(episodes, budgets).tolist(),
                "episodes": [e.to_dict() for e in episodes]})
            metrics |= {f"{decoder}.{controller}.{k}": v for k, v in summary.items()}
            log.info("sub-%s vocab-%s %s %s %s: success %.3f, attempts %.2f, attempt top-1 "
                     "%.3f", args.subject, args.vocab, args.strategy, decoder, controller,
                     summary["success_rate"], summary["mean_attempts"], summary["attempt_top1"])
    write_json(args.out, payload)
    log_run(config, RunKey("closed_loop", subject=args.subject, vocab=args.vocab,
                           extra=(("strategy", args.strategy),)),
            params={"strategy": args.strategy, "budget_s": options["budget_s"],
                    "episodes_per_intent": options["episodes_per_intent"],
                    "decoders": ",".join(f.name for f in args.decoder_dirs),
                    "controllers": ",".join(tables)},
            metrics=metrics, artifacts=[args.out])
    return 0


# --- closed-loop-summary ---------------------------------------------------------------------

SUMMARY_COLUMNS = ("subject", "vocab", "n_words", "strategy", "decoder", "controller", "episodes",
                   "success_rate", "attempt_top1", "first_attempt_top1", "mean_attempts",
                   "mean_time_to_success_s", "mean_attempt_s", "mean_protocol_s",
                   "mean_decode_s", "mean_generation_s", "mean_execution_s", "fail_decoding",
                   "fail_fell", "fail_wrong_motion", "fail_no_motion",
                   "exec_success_given_decoded", "wrong_decode_share_of_successes")
PAPER_SUCCESS = {"6": 0.5234, "24": 0.3822}


def summary_rows(results: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per subject × vocabulary × strategy × decoder × controller, plus a ``mean``
    subject row per condition."""
    rows = []
    for result in results:
        for run in result["runs"]:
            n_words = len({e["intent"] for e in run["episodes"]})
            rows.append({"subject": result["subject"], "vocab": result["vocab"],
                         "n_words": n_words, "strategy": result["strategy"],
                         "decoder": run["decoder"], "controller": run["controller"]}
                        | run["summary"])
    condition = ("vocab", "strategy", "decoder", "controller")
    means = []
    for key in sorted({tuple(r[c] for c in condition) for r in rows}):
        mine = [r for r in rows if tuple(r[c] for c in condition) == key]
        mean = dict(zip(condition, key, strict=True)) | {"subject": "mean",
                                                         "n_words": mine[0]["n_words"]}
        for column in SUMMARY_COLUMNS[6:]:
            values = np.array([r.get(column, np.nan) for r in mine], float)
            mean[column] = (float(np.nanmean(values)) if np.isfinite(values).any()
                            else float("nan"))
        means.append(mean)
    order = {"naive": 0, "feedback_aware": 1}
    return sorted(rows + means, key=lambda r: (r["vocab"] != "6", r["controller"] != "policy",
                                               r["decoder"], order.get(r["strategy"], 9),
                                               r["subject"] == "mean", r["subject"]))


def paper_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, str]]:
    """The paper's layout: one row per vocabulary × decoder × strategy, success within the
    budget per subject (columns) and their mean, next to the mean per-attempt top-1, the mean
    attempt time and the paper's success rate."""
    subjects = sorted({r["subject"] for r in rows if r["subject"] != "mean"})
    out = []
    condition = ("vocab", "decoder", "controller", "strategy")
    for mean in (r for r in rows if r["subject"] == "mean"):
        mine = {r["subject"]: r for r in rows if r["subject"] != "mean"
                and all(r[c] == mean[c] for c in condition)}
        row = {"words": f"{mean['n_words']} ({mean['vocab']})", "decoder": mean["decoder"],
               "robot": mean["controller"], "strategy": mean["strategy"]}
        row |= {f"sub-{s}": _pct(mine[s]["success_rate"]) if s in mine else "" for s in subjects}
        row |= {"mean": _pct(mean["success_rate"]),
                "decoder top-1": _pct(mean["first_attempt_top1"]),
                "all-attempt top-1": _pct(mean["attempt_top1"]),
                "attempts": f"{mean['mean_attempts']:.1f}",
                "attempt (s)": f"{mean['mean_attempt_s']:.1f}",
                "fell / wrong motion": f"{_pct(mean['fail_fell'])} / "
                                       f"{_pct(mean['fail_wrong_motion'])}",
                "accepted after a wrong decode": _pct(
                    mean["wrong_decode_share_of_successes"]),
                "paper": _pct(PAPER_SUCCESS[mean["vocab"]]) if mean["vocab"] in PAPER_SUCCESS
                else ""}
        out.append(row)
    return out


def _pct(value: float) -> str:
    return "n/a" if not np.isfinite(value) else f"{100 * value:.1f} %"


def summary_markdown(rows: Sequence[Mapping[str, Any]], budget_s: float) -> str:
    table = paper_table(rows)
    lines = [f"Success within {budget_s:g} s per subject and mean. Decoder top-1: first "
             "attempts (the decoder's held-out accuracy); all-attempt top-1: every attempt's "
             "keyword, after the strategy; fell / wrong motion: failed attempts by robot cause, "
             "as shares of all attempts; accepted after a wrong decode: share of successes "
             "whose accepted clip was another keyword's. Paper: 52.34 % (6 words), 38.22 % "
             "(24 words).", ""]
    if table:
        lines.append("| " + " | ".join(table[0]) + " |")
        lines.append("|" + "---|" * len(table[0]))
        lines += ["| " + " | ".join(row.values()) + " |" for row in table]
    return "\n".join(lines) + "\n"


def read_summary_rows(path: Path) -> list[dict[str, Any]]:
    """summary.tsv back as rows (subject and vocabulary as text)."""
    import pandas as pd

    table = pd.read_csv(path, sep="\t", dtype={"subject": str, "vocab": str})
    return table.to_dict("records")


def plot_success_curves(results: Sequence[Mapping[str, Any]], path: Path) -> None:
    """Mean success vs budget per vocabulary × decoder × controller × strategy (paper values
    as markers)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    vocabs = sorted({r["vocab"] for r in results}, key=int)
    fig, axes = plt.subplots(1, len(vocabs), figsize=(5.5 * len(vocabs), 4), squeeze=False)
    for ax, vocab in zip(axes[0], vocabs, strict=True):
        curves: dict[tuple[str, str, str], list] = {}
        budgets = None
        for r in results:
            if r["vocab"] != vocab:
                continue
            budgets = r["budgets_s"]
            for run in r["runs"]:
                curves.setdefault((run["decoder"], run["controller"], r["strategy"]),
                                  []).append(run["success_curve"])
        colours = {}
        for (decoder, controller, strategy), values in sorted(curves.items()):
            colour = colours.setdefault((decoder, controller), f"C{len(colours)}")
            ax.plot(budgets, 100 * np.mean(values, axis=0), color=colour,
                    ls="-" if strategy == "feedback_aware" else "--",
                    label=f"{decoder}, {controller}, {strategy}")
        if budgets is not None and vocab in PAPER_SUCCESS:
            ax.plot([budgets[-1]], [100 * PAPER_SUCCESS[vocab]], "k*", ms=10, label="paper")
        ax.set(title=f"vocabulary {vocab}", xlabel="time budget (s)",
               ylabel="episodes succeeded (%)", ylim=(0, 100))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90)
    plt.close(fig)


def run_closed_loop_summary(args: argparse.Namespace) -> int:
    import csv

    from e2h.tracking import RunKey, log_run

    results = []
    for path in args.results:
        try:
            results.append(json.loads(path.read_text()))
        except (OSError, json.JSONDecodeError) as err:
            raise E2HInputError(path, "<file>", f"not a closed-loop result ({err})") from None
    rows = summary_rows(results)
    with atomic_path(args.out) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, delimiter="\t", lineterminator="\n")
        writer.writerow(SUMMARY_COLUMNS)
        for row in rows:
            writer.writerow([f"{row[c]:.4g}" if isinstance(row[c], float) else row[c]
                             for c in SUMMARY_COLUMNS])
    budget = float(args.config["closedloop"]["budget_s"])
    with atomic_path(args.markdown) as tmp:
        tmp.write_text(summary_markdown(rows, budget))
    plot_success_curves(results, args.curve)
    metrics = {f"{r['decoder']}.{r['controller']}.{r['strategy']}.vocab{r['vocab']}.success":
               r["success_rate"] for r in rows if r["subject"] == "mean"}
    log_run(args.config, RunKey("closed_loop_summary"), metrics=metrics,
            artifacts=[args.out, args.markdown, args.curve])
    return 0
