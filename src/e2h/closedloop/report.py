"""The closed-loop section of a subject's report: results, success vs budget, and renders of the
robot's attempts in one example episode (MuJoCo offscreen playback of the executed
trajectories). :func:`closed_loop_fragment` is the ``e2h closedloop report`` action.

MuJoCo must find an OpenGL platform for the renders (``MUJOCO_GL``, set by the command before
this module is imported); without one the section says the renders were skipped."""

from __future__ import annotations

import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from PIL import Image

from e2h.closedloop.settings import ClosedLoopReportSettings
from e2h.closedloop.summary import (
    plot_success_curves,
    read_results,
    report_table,
    report_table_caption,
    summary_rows,
)
from e2h.control.render import NoGLError, check_gl
from e2h.control.settings import ControlSettings
from e2h.reporting import ReportFragment
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec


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
    """One line on an attempt: decoded keyword, clip, what the robot did, verdict, seconds."""
    verdict = ("accepted" if attempt["outcome"] == "success"
               else f"rejected ({attempt['outcome'].replace('_', ' ')})")
    robot = "fell" if attempt["fell"] else f"judged as {attempt['judged'] or 'n/a'}"
    seconds = sum(attempt[k] for k in ("protocol_s", "decode_s", "generation_s", "execution_s"))
    return (f"Attempt {attempt['index'] + 1} for intent '{intent}': decoded "
            f"'{attempt['decoded']}' → clip {attempt['clip'] or 'none'}; robot {robot}; "
            f"{verdict}; {seconds:.1f} s.")


def closed_loop_fragment(result_paths: Sequence[Path], trajectories: Path,
                         report: ClosedLoopReportSettings, control: ControlSettings,
                         spec: RobotSpec, out: Path) -> None:
    """The subject's closed-loop report fragment in ``out``: the results table, success vs
    budget, and the example episode's attempts rendered from the executed trajectories in
    ``trajectories`` (``report.attempts`` attempts, ``report.frames`` frames each, at the
    ``control.render`` size)."""
    results = read_results(result_paths)
    fragment = ReportFragment("Closed loop", order=80)
    budget = results[0]["budget_s"]
    rows = summary_rows(results)
    fragment.add_table(report_table(rows, per_subject=False), "closed_loop",
                       "Closed-loop results",
                       caption=report_table_caption(rows, budget, per_subject=False))
    with tempfile.TemporaryDirectory() as tmp:
        curve = Path(tmp) / "curve.png"
        plot_success_curves(results, curve)
        fragment.add_image_file(curve, "success_vs_budget", "Success vs time budget",
                                caption="Share of episodes that succeeded within each budget "
                                        "(dashed: naive, solid: feedback-aware).")
        chosen = example_episode(results)
        if chosen is not None:
            add_attempt_renders(fragment, chosen, trajectories, report, control, spec,
                                Path(tmp))
    fragment.save(out)


def add_attempt_renders(fragment: ReportFragment, chosen: tuple[dict, dict, str],
                        trajectories: Path, report: ClosedLoopReportSettings,
                        control: ControlSettings, spec: RobotSpec, tmp: Path) -> None:
    """Frame strips of the example episode's attempts, or a note when no GL is available."""
    result, episode, controller = chosen
    n_attempts, n_frames = int(report.attempts), int(report.frames)
    model = RobotModel.load(spec, float(control.env.sim_dt)).model
    try:
        check_gl(model)
    except NoGLError as err:
        fragment.add_text(f"<p>Robot renders skipped: {err}</p>", "renders", "Robot attempts")
        return
    render = control.render
    renderer = mujoco.Renderer(model, height=int(render.height), width=int(render.width))
    try:
        for attempt in episode["attempts"][:n_attempts]:
            caption = attempt_caption(attempt, episode["intent"])
            if not attempt["clip"]:
                fragment.add_text(f"<p>{caption} (no generated clip of this motion)</p>",
                                  f"attempt{attempt['index']}", f"Attempt {attempt['index'] + 1}")
                continue
            path = trajectories / attempt["file"]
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
