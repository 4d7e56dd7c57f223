"""Evaluate controllers on reference clips: a policy, and the open-loop replay baseline.

Every episode starts at the clip's first frame (no reference-state initialisation, no noise) and
runs to the clip's end or a fall; randomisation follows ``eval.randomize``. Controllers:

* ``open_loop`` — the baseline to beat: the clip's joint angles as the position servos' targets
  (the residual env with a = 0), no policy and no root assist;
* ``policy`` — a trained SB3 PPO policy (deterministic actions);
* ``optimiser`` — when its table is given: the trajectory optimiser's executions of the same
  clips (:mod:`e2h.control.experts`, one deterministic run per clip, randomisation off, offline
  and slower than real time), read from that table, not simulated again.

Per episode: fall, survival time, joint RMSE (rad), keypoint error (cm, world positions, and
relative to the root), the keypoint dynamic-time-warping distance (cm per aligned frame, so a
policy that lags is not scored as one that does the wrong thing), action smoothness
(mean ‖aₜ − aₜ₋₁‖), peak |τ| / effort limit, the discriminator's mean D on the executed
transitions (when a discriminator is given), and — when a motion judge is given
(:mod:`e2h.motion.judge`, used as is) — whether the judge classifies the executed keypoint
trajectory (from the first frame to the end or the fall, resampled to the judge's 30 fps) as the
clip's keyword (``judged``; an episode shorter than the judge's minimum counts as not judged as
it), the judge's probability of that keyword (``judge_prob``), and the same verdict on the
reference clip itself (``ref_judged``: the ceiling the judge allows). Rows are aggregated per
keyword. :func:`evaluate_policy` is the ``e2h control evaluate`` action: load, evaluate, write
``eval.json`` and ``eval.tsv``.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from e2h.control.env import TienKungEnv
from e2h.control.policy import load_policy
from e2h.control.reference import Reference, load_references
from e2h.control.settings import ControlSettings, derive_seed
from e2h.control.tables import write_tsv
from e2h.control.wbc import WholeBodyController, wbc_settings
from e2h.errors import E2HInputError
from e2h.io_utils import write_json
from e2h.motion.generate import load_torch
from e2h.motion.judge import FPS, MIN_FRAMES, Judge
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec

log = logging.getLogger(__name__)

METRICS = ("fall", "survival_s", "joint_err_rad", "kp_err_cm", "kp_err_local_cm", "kp_dtw_cm",
           "action_rate", "peak_torque_ratio", "disc_score", "judged", "judge_prob", "ref_judged")


def judge_verdict(judge, keypoints: np.ndarray, keypoint_names: Sequence[str], dt: float,
                  keyword: str) -> tuple[float, float]:
    """(1.0 if the judge's top keyword is ``keyword`` else 0.0, its probability of ``keyword``)
    for world keypoints (T, K, 3) m sampled every ``dt`` s, in ``keypoint_names`` order; an
    episode too short for the judge gives (0.0, 0.0), a keyword the judge does not know NaNs."""
    if keyword not in judge.keywords:
        return float("nan"), float("nan")
    index = {n: k for k, n in enumerate(keypoint_names)}
    points = np.asarray(keypoints, float)[:, [index[n] for n in judge.names]]
    t_in = np.arange(len(points)) * dt
    t_out = np.arange(int(np.floor(t_in[-1] * FPS + 1e-9)) + 1) / FPS
    if len(t_out) < MIN_FRAMES:
        return 0.0, 0.0
    flat = points.reshape(len(points), -1)
    points = np.stack([np.interp(t_out, t_in, flat[:, k]) for k in range(flat.shape[1])],
                      axis=1).reshape(len(t_out), len(judge.names), 3)
    _, probs = judge.judge(points)
    k = judge.keywords.index(keyword)
    return float(int(np.argmax(probs)) == k), float(probs[k])


def dtw_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Mean per-step cost of the optimal DTW alignment of two (T, D) series (Euclidean cost)."""
    a = a.reshape(len(a), -1)
    b = b.reshape(len(b), -1)
    if len(a) == 0 or len(b) == 0:
        return float("nan")
    cost = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1)
    n, m = cost.shape
    acc = np.full((n + 1, m + 1), np.inf)
    steps = np.zeros((n + 1, m + 1))
    acc[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            options = (acc[i - 1, j - 1], acc[i - 1, j], acc[i, j - 1])
            k = int(np.argmin(options))
            prev = ((i - 1, j - 1), (i - 1, j), (i, j - 1))[k]
            acc[i, j] = cost[i - 1, j - 1] + options[k]
            steps[i, j] = steps[prev] + 1
    return float(acc[n, m] / steps[n, m])


def run_episode(env: TienKungEnv, act: Callable[[np.ndarray], np.ndarray], clip: int, seed: int,
                disc=None, judge=None) -> dict[str, Any]:
    """One episode of clip ``clip`` from its first frame (no init noise): the metrics of the
    module docstring (errors in rad and cm, times in s)."""
    obs, _ = env.reset(seed=seed, options={"clip": clip, "frame": 0, "init_noise": 0.0})
    ref: Reference = env.ref
    joint_err, kp_err, kp_local, actions, peak, amp = [], [], [], [], 0.0, []
    kps_local = []
    kps_world = [env.data.site_xpos[env.robot.keypoint_sites].copy()]
    fell = False
    steps = 0
    while True:
        action = act(obs)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        data, robot, t = env.data, env.robot, env.t
        keypoints = data.site_xpos[robot.keypoint_sites]
        joint_err.append(float(np.sqrt(np.mean(
            (data.qpos[robot.joint_qpos] - ref.qpos[t, robot.joint_qpos]) ** 2))))
        kp_err.append(float(np.mean(np.linalg.norm(keypoints - ref.keypoints[t], axis=1))))
        kp_local.append(float(np.mean(np.linalg.norm(
            (keypoints - data.qpos[0:3]) - (ref.keypoints[t] - ref.qpos[t, 0:3]), axis=1))))
        actions.append(np.clip(np.asarray(action, float), -1, 1))
        peak = max(peak, float(np.max(np.abs(info["torque"]) / env.effort)))
        amp.append(info["amp_obs"])
        kps_local.append(keypoints - data.qpos[0:3])
        kps_world.append(keypoints.copy())
        if terminated or truncated:
            fell = bool(terminated)
            break
    ref_local = ref.keypoints[1:steps + 1] - ref.qpos[1:steps + 1, None, 0:3]
    acts = np.asarray(actions)
    disc_score = float("nan")
    if disc is not None:
        with torch.no_grad():
            disc_score = float(disc(torch.as_tensor(np.asarray(amp), dtype=torch.float32)).mean())
    judged = judge_prob = ref_judged = float("nan")
    if judge is not None:
        names = env.robot.keypoint_names
        judged, judge_prob = judge_verdict(judge, np.asarray(kps_world), names, env.dt,
                                           ref.keyword)
        ref_judged, _ = judge_verdict(judge, ref.keypoints, names, env.dt, ref.keyword)
    return {
        "clip": ref.name, "keyword": ref.keyword, "fall": float(fell),
        "survival_s": steps * env.dt, "clip_s": ref.duration,
        "joint_err_rad": float(np.mean(joint_err)), "kp_err_cm": 100 * float(np.mean(kp_err)),
        "kp_err_local_cm": 100 * float(np.mean(kp_local)),
        "kp_dtw_cm": 100 * dtw_distance(np.asarray(kps_local), ref_local) / max(
            1, len(env.robot.keypoint_sites)) ** 0.5,
        "action_rate": float(np.mean(np.linalg.norm(np.diff(acts, axis=0), axis=1)))
        if len(acts) > 1 else 0.0,
        "peak_torque_ratio": peak, "disc_score": disc_score,
        "judged": judged, "judge_prob": judge_prob, "ref_judged": ref_judged,
    }


def evaluate(references: Sequence[Reference], settings: ControlSettings, spec: RobotSpec, *,
             policy=None, disc=None, episodes: int = 2, seed: int = 0,
             randomize: bool = True, judge=None, wbc: bool = False) -> list[dict[str, Any]]:
    """Rows (one per controller × clip × episode) for the open-loop baseline, the whole-body
    controller (when ``wbc``) and the policy; ``judge``: an :class:`e2h.motion.judge.Judge` for
    the keyword verdicts (None → NaN)."""
    rows = []
    baseline_settings = dataclasses.replace(
        settings, env=dataclasses.replace(settings.env, action_mode="residual"))
    baseline = TienKungEnv(references=references, settings=baseline_settings, spec=spec,
                           randomize=randomize, random_start=False)
    zeros = np.zeros(baseline.action_space.shape, np.float32)
    controllers = [("open_loop", baseline, lambda obs: zeros)]
    if wbc:
        wbc_env = TienKungEnv(references=references, settings=wbc_settings(settings), spec=spec,
                              randomize=randomize, random_start=False)
        tracker = WholeBodyController(wbc_env.robot, settings)
        controllers.append(("wbc", wbc_env, lambda obs: tracker.action(wbc_env)))
    if policy is not None:
        env = TienKungEnv(references=references, settings=settings, spec=spec,
                          randomize=randomize, random_start=False)
        if policy.observation_space.shape != env.observation_space.shape:
            raise ValueError(f"policy observation shape {policy.observation_space.shape} != "
                             f"env {env.observation_space.shape}")
        controllers.append(("policy", env,
                            lambda obs: policy.predict(obs, deterministic=True)[0]))
    for name, env, act in controllers:
        for c in range(len(references)):
            for e in range(int(episodes)):
                row = run_episode(env, act, c, seed + 1000 * c + e,
                                  disc=disc if name == "policy" else None, judge=judge)
                rows.append({"controller": name, "episode": e} | row)
        env.close()
    return rows


def per_keyword(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Mean of each metric per (controller, keyword), plus an ``all`` row per controller (the
    controllers in the order the rows first name them)."""
    out = []
    for controller in dict.fromkeys(r["controller"] for r in rows):
        mine = [r for r in rows if r["controller"] == controller]
        for keyword in sorted({r["keyword"] for r in mine}) + ["all"]:
            sel = [r for r in mine if keyword == "all" or r["keyword"] == keyword]
            row = {"controller": controller, "keyword": keyword, "episodes": len(sel),
                   "randomized": all(r.get("randomized", True) for r in sel)}
            for m in METRICS:
                values = np.array([r[m] for r in sel], float)
                row["fall_rate" if m == "fall" else m] = (float(np.nanmean(values))
                                                          if np.isfinite(values).any()
                                                          else float("nan"))
            out.append(row)
    return out


TABLE_COLUMNS = ("controller", "keyword", "episodes", "randomized", "fall_rate", "survival_s",
                 "joint_err_rad", "kp_err_cm", "kp_err_local_cm", "kp_dtw_cm", "action_rate",
                 "peak_torque_ratio", "disc_score", "judged", "judge_prob", "ref_judged")

# the columns the HTML reports show (the report's column of a 1280 px window holds about a
# dozen); the TSV keeps all of TABLE_COLUMNS
REPORT_COLUMNS = ("controller", "keyword", "episodes", "randomized", "fall_rate", "survival_s",
                  "kp_err_cm", "kp_err_local_cm", "peak_torque_ratio", "judged", "ref_judged",
                  "clips")

METRIC_KEYS = ("fall_rate", "kp_err_cm", "kp_dtw_cm", "joint_err_rad", "survival_s", "judged")


def optimiser_rows(path: Path, clips: Sequence[str]) -> list[dict[str, Any]]:
    """Episode rows (controller ``optimiser``) of the optimiser's per-clip table
    (``optimiser_eval.json`` of :mod:`e2h.control.experts`) for ``clips``: one deterministic
    execution each, without randomisation; a failed run counts as a fall."""
    try:
        table = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise E2HInputError(path, "<file>", f"not a readable optimiser table ({err})") from None
    if "clips" not in table:
        raise E2HInputError(path, "clips", "missing")
    rows = []
    for row in table["clips"]:
        if row["clip"] not in clips:
            continue
        ok = row.get("status") == "ok"
        out = {"controller": "optimiser", "episode": 0, "clip": row["clip"],
               "keyword": row["keyword"], "fall": float(bool(row.get("fell", True))),
               "survival_s": float(row.get("survival_s", 0.0)) if ok else 0.0,
               "clip_s": row.get("clip_s"), "randomized": False}
        for key in ("joint_err_rad", "kp_err_cm", "kp_err_local_cm", "kp_dtw_cm",
                    "action_rate", "peak_torque_ratio", "disc_score", "judged", "judge_prob",
                    "ref_judged"):
            value = row.get(key) if ok else None
            out[key] = float(value) if isinstance(value, (int, float)) else float("nan")
        rows.append(out)
    return rows


def evaluate_policy(name: str, clips: Sequence[Path], settings: ControlSettings,
                    spec: RobotSpec, seed: int, *, policy_dir: Path | None, release: bool,
                    seen: bool, judge_path: Path | None, out_json: Path, out_table: Path,
                    optimiser: Path | None = None) -> tuple[dict[str, float], list[str]]:
    """Evaluate the open-loop baseline and (when ``policy_dir`` is given) the policy on
    ``clips``; write ``eval.json`` (table, every episode) and ``eval.tsv`` (per keyword).

    ``seed``: the config's root seed; ``release``: the folder is a release (its manifest is
    checked); ``seen``: the clips were trained on (the table says so). Returns the metrics per
    controller and keyword (``{controller}.{keyword}.{metric}``) and the evaluated clip names.
    """
    torch.set_num_threads(1)
    sim = RobotModel.load(spec, float(settings.env.sim_dt))
    model, disc, info = (load_policy(policy_dir, spec, settings.env, release)
                         if policy_dir else (None, None, {}))
    dt = sim.sim_dt * int(settings.env.decimation)
    refs = load_references(clips, sim, dt)
    start = time.perf_counter()
    judge = Judge.from_state(load_torch(judge_path)) if judge_path is not None else None
    rows = evaluate(refs, settings, spec, policy=model, disc=disc,
                    episodes=int(settings.eval.episodes), seed=derive_seed(seed, 13),
                    randomize=bool(settings.eval.randomize), judge=judge,
                    wbc=bool(settings.eval.wbc))
    for row in rows:
        row["randomized"] = bool(settings.eval.randomize)
    if optimiser is not None:          # beside the model-based controllers, before the policy
        first_policy = next((i for i, r in enumerate(rows) if r["controller"] == "policy"),
                            len(rows))
        rows[first_policy:first_policy] = optimiser_rows(optimiser, [r.name for r in refs])
    table = per_keyword(rows)
    for row in table:
        row["clips"] = "seen" if seen else "held-out"
    payload = {"policy": name, "release": release, "clips_seen_in_training": seen,
               "randomized": bool(settings.eval.randomize),
               "timesteps": info.get("timesteps"), "table": table, "episodes": rows,
               "seconds": time.perf_counter() - start}
    write_json(out_json, payload)
    write_tsv(out_table, (*TABLE_COLUMNS, "clips"), table)
    for row in table:
        log.info("%s", {k: (round(v, 3) if isinstance(v, float) else v) for k, v in row.items()})
    metrics = {f"{row['controller']}.{row['keyword']}.{key}": row[key]
               for row in table for key in METRIC_KEYS}
    return metrics, [r.name for r in refs]
