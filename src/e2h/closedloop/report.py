"""The closed-loop section of a subject's report: results, success vs budget, and renders of the
robot's attempts in one example episode (MuJoCo offscreen playback of the executed
trajectories)."""

from __future__ import annotations

import argparse
import json
import logging
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from e2h.cli_args import add_config_argument
from e2h.robot.clip import RobotClip

log = logging.getLogger(__name__)

TABLE_COLUMNS = {"vocab": "vocabulary", "decoder": "decoder", "controller": "robot",
                 "strategy": "strategy", "success_rate": "success within budget",
                 "attempt_top1": "attempt top-1", "first_attempt_top1": "first-attempt top-1",
                 "mean_attempts": "attempts", "mean_time_to_success_s": "time to success (s)",
                 "mean_attempt_s": "attempt (s)", "fail_decoding": "failed: decoding",
                 "fail_fell": "failed: fell", "fail_wrong_motion": "failed: wrong motion"}
PERCENT_COLUMNS = ("success within budget", "attempt top-1", "first-attempt top-1",
                   "failed: decoding", "failed: fell", "failed: wrong motion")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("report", help="closed-loop section of a subject's "
                              "report (results, success vs budget, renders of attempts)")
    add_config_argument(p)
    p.add_argument("--subject", required=True)
    p.add_argument("--results", required=True, type=Path, nargs="+")
    p.add_argument("--trajectories", required=True, type=Path, help="executed trajectories")
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(func=run_closed_loop_report)


def example_episode(results: Sequence[Mapping[str, Any]]) -> tuple[dict, dict, str] | None:
    """(result, episode) to render: with the policy, the first decoder's episode with the most
    attempts (up to 3) among the first 50, in the smaller vocabulary under the feedback-aware
    strategy when it ran."""
    ordered = sorted(results, key=lambda r: (r["vocab"] != "6", r["strategy"] != "feedback_aware"))
    for result in ordered:
        for run in sorted(result["runs"], key=lambda r: r["controller"] != "policy"):
            episodes = [e for e in run["episodes"] if e["attempts"]]
            if episodes:
                best = max(episodes[:50], key=lambda e: (min(len(e["attempts"]), 3), e["success"]))
                return result, best, run["controller"]
    return None


def playback_frames(qpos: np.ndarray, model, renderer, n_frames: int) -> list[np.ndarray]:
    """``n_frames`` evenly spaced renders of a qpos trajectory (T, nq) (kinematic playback)."""
    import mujoco

    data = mujoco.MjData(model)
    camera = "track" if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "track") >= 0 else -1
    frames = []
    for t in np.linspace(0, len(qpos) - 1, min(n_frames, len(qpos))).round().astype(int):
        data.qpos[:] = qpos[t]
        mujoco.mj_forward(model, data)
        renderer.update_scene(data, camera=camera)
        frames.append(renderer.render().copy())
    return frames


def attempt_caption(attempt: Mapping[str, Any], intent: str) -> str:
    verdict = ("accepted" if attempt["outcome"] == "success"
               else f"rejected ({attempt['outcome'].replace('_', ' ')})")
    robot = "fell" if attempt["fell"] else f"judged as {attempt['judged'] or 'n/a'}"
    seconds = sum(attempt[k] for k in ("protocol_s", "decode_s", "generation_s", "execution_s"))
    return (f"Attempt {attempt['index'] + 1} for intent '{intent}': decoded "
            f"'{attempt['decoded']}' → clip {attempt['clip'] or 'none'}; robot {robot}; "
            f"{verdict}; {seconds:.1f} s.")


def subject_table(results: Sequence[Mapping[str, Any]]) -> pd.DataFrame:
    from e2h.closedloop.commands import summary_rows

    rows = [r | {"vocab": f"{r['n_words']} words ({r['vocab']})"}
            for r in summary_rows(results) if r["subject"] != "mean"]
    table = pd.DataFrame(rows)[list(TABLE_COLUMNS)].rename(columns=TABLE_COLUMNS)
    for column in PERCENT_COLUMNS:
        table[column] = (100 * table[column]).map("{:.0f} %".format)
    table["strategy"] = table["strategy"].str.replace("_", " ")
    return table


def run_closed_loop_report(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from e2h.closedloop.commands import plot_success_curves
    from e2h.reporting import ReportFragment

    results = [json.loads(p.read_text()) for p in args.results]
    fragment = ReportFragment("Closed loop", order=80)
    budget = results[0]["budget_s"]
    fragment.add_table(subject_table(results), "closed_loop", "Closed-loop results",
                       float_format="{:.1f}", na_rep="–",
                       caption=f"Episodes of every intent until the robot did the intended "
                               f"motion or {budget:g} s ran out (paper: 52.34 % for 6 words, "
                               f"38.22 % for 24). Failed attempts by first cause, as shares of "
                               f"all attempts.")
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        curve = Path(tmp) / "curve.png"
        plot_success_curves(results, curve)
        fragment.add_image_file(curve, "success_vs_budget", "Success vs time budget",
                                caption="Share of episodes that succeeded within each budget "
                                        "(dashed: naive, solid: feedback-aware).")
        chosen = example_episode(results)
        if chosen is not None:
            add_attempt_renders(fragment, chosen, args, Path(tmp))
    fragment.save(args.out)
    return 0


def add_attempt_renders(fragment, chosen: tuple[dict, dict, str], args: argparse.Namespace,
                        tmp: Path) -> None:
    """Frame strips of the example episode's attempts, or a note when no GL is available."""
    from PIL import Image

    from e2h.control.commands import _sim_robot
    from e2h.control.render import NoGLError, check_gl

    result, episode, controller = chosen
    options = args.config.get("closedloop", {}).get("report", {})
    n_attempts, n_frames = int(options.get("attempts", 3)), int(options.get("frames", 5))
    settings, _, sim = _sim_robot(args.config)
    model = sim.model
    try:
        check_gl(model)
    except NoGLError as err:
        fragment.add_text(f"<p>Robot renders skipped: {err}</p>", "renders", "Robot attempts")
        return
    import mujoco

    render = settings["render"]
    renderer = mujoco.Renderer(model, height=int(render["height"]), width=int(render["width"]))
    try:
        for attempt in episode["attempts"][:n_attempts]:
            caption = attempt_caption(attempt, episode["intent"])
            if not attempt["clip"]:
                fragment.add_text(f"<p>{caption} (no generated clip of this motion)</p>",
                                  f"attempt{attempt['index']}", f"Attempt {attempt['index'] + 1}")
                continue
            path = args.trajectories / attempt["file"]
            qpos = RobotClip.load(path).qpos
            frames = playback_frames(qpos, model, renderer, n_frames)
            strip = tmp / f"attempt{attempt['index']}.png"
            Image.fromarray(np.concatenate(frames, axis=1)).save(strip)
            fragment.add_image_file(strip, f"attempt{attempt['index']}",
                                    f"Attempt {attempt['index'] + 1}: {attempt['decoded']}",
                                    caption=f"{caption} (vocabulary {result['vocab']}, "
                                            f"{result['strategy']}, robot: {controller})")
    finally:
        renderer.close()
