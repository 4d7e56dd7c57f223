"""The optimiser as the expert, per clip: execute each reference with the sampling MPC of
:mod:`e2h.control.optimiser` and keep what the robot did.

For every clip: the reference at the control rate, the inverse-dynamics warm start (the physics
check's joint torques along it), then the receding-horizon loop in the env from the first frame
(randomisation off, no root assist, the env's fall test) to the clip's end or a fall. Written
per clip (``{out_dir}/{clip}.npz``, a robot clip with ``source: optimised``): the executed
``qpos``/``qvel``/``contacts`` at the control rate and, as extras, the ``actions`` (T−1, n)
in the env's residual action space and the ``observations`` (T−1, obs_dim) the env gave before
each action — the state–action pairs the policy is distilled from — plus ``fell``.
The table (one row per clip): fell, survival, world and root-relative keypoint error, joint
error, the motion judge's verdict on the executed keypoints, CPU seconds and CPU seconds per
clip-second, physics steps simulated, and ``status`` (``ok``, or ``failed: reason`` when the
simulation diverged — the run goes on with the next clip).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from e2h.control.env import TienKungEnv
from e2h.control.evaluate import judge_verdict
from e2h.control.optimiser import Planner
from e2h.control.physics_check import check_trajectory
from e2h.control.reference import Reference, load_reference
from e2h.control.settings import ControlSettings, derive_seed
from e2h.control.tables import write_tsv
from e2h.io_utils import write_json
from e2h.robot.clip import RobotClip
from e2h.robot.dynamics import InverseDynamics
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec

log = logging.getLogger(__name__)

EXPERT_COLUMNS = ("clip", "keyword", "status", "fell", "survival_s", "clip_s", "kp_err_cm",
                  "kp_err_local_cm", "joint_err_rad", "action_rate", "judged", "judge_prob",
                  "cpu_s",
                  "cpu_s_per_clip_s", "physics_steps", "samples", "iterations", "horizon_s")
WARM_STARTS = ("inverse_dynamics", "reference")
UNSTABLE = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
            mujoco.mjtWarning.mjWARN_BADQACC)


class Diverged(RuntimeError):
    """The simulation produced non-finite or unstable states."""


def feedforward_actions(robot: RobotModel, ref: Reference, settings: ControlSettings
                        ) -> np.ndarray:
    """(T, n) actions (residual units) whose servo targets produce the joint torques the
    physics check says the reference needs: ``target = q + (τ + k_v q̇) / k_p``, relative to
    the next frame the env's residual is taken around."""
    idyn = InverseDynamics(robot)
    check = check_trajectory(idyn, ref.qpos, 1.0 / ref.dt, ref.contacts, settings.physics_check)
    kp, kv = robot.servo_gains()
    q = ref.qpos[:, robot.joint_qpos]
    qd = check.qvel[:, robot.joint_dof]
    nxt = np.concatenate([q[1:], q[-1:]])
    offset = q - nxt + (check.joint_torques + kv * qd) / kp
    return offset / float(settings.env.action_scale)


def optimise_reference(ref: Reference, spec: RobotSpec, settings: ControlSettings, seed: int
                       ) -> dict[str, Any]:
    """Execute ``ref`` with the optimiser; the trajectory, actions, observations and metrics
    (raises :class:`Diverged` when the simulation becomes unstable)."""
    cfg = settings.optimiser
    if cfg.warm_start not in WARM_STARTS:
        raise ValueError(f"control.optimiser.warm_start: {cfg.warm_start!r} is not one of "
                         f"{WARM_STARTS}")
    plain = dataclasses.replace(settings, randomization=dataclasses.replace(
        settings.randomization, enabled=False))
    env = TienKungEnv(references=[ref], settings=plain, spec=spec, randomize=False,
                      random_start=False)
    obs, _ = env.reset(seed=seed, options={"clip": 0, "frame": 0, "init_noise": 0.0})
    robot = env.robot
    feed = feedforward_actions(robot, ref, settings) if cfg.warm_start == "inverse_dynamics" \
        else None
    planner = Planner(env, cfg, seed, feed)
    qpos, qvel, contacts = [env.data.qpos.copy()], [env.data.qvel.copy()], [env.contacts.copy()]
    actions, observations, keypoints = [], [], [env.data.site_xpos[robot.keypoint_sites].copy()]
    steps = 0
    fell = False
    start = time.process_time()
    while True:
        action, stats = planner.plan()
        action = action.astype(np.float32)        # executed as stored: replays are exact
        steps += stats.steps
        observations.append(obs)
        actions.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        bad = [w.name for w in UNSTABLE if env.data.warning[w].number > 0]
        if bad or not np.isfinite(env.data.qpos).all():
            raise Diverged(f"the simulation diverged at step {env.t} "
                           f"({', '.join(bad) or 'non-finite state'})")
        qpos.append(env.data.qpos.copy())
        qvel.append(env.data.qvel.copy())
        contacts.append(env.contacts.copy())
        keypoints.append(env.data.site_xpos[robot.keypoint_sites].copy())
        if terminated or truncated:
            fell = bool(terminated)
            break
    cpu = time.process_time() - start
    env.close()
    n = len(qpos)
    kps = np.asarray(keypoints)
    root = np.asarray(qpos)[:, 0:3]
    jq = robot.joint_qpos
    local = (kps - root[:, None]) - (ref.keypoints[:n] - ref.qpos[:n, None, 0:3])
    return {
        "qpos": np.asarray(qpos), "qvel": np.asarray(qvel), "contacts": np.asarray(contacts),
        "actions": np.asarray(actions), "observations": np.asarray(observations, np.float32),
        "keypoints": kps, "fell": fell, "survival_s": (n - 1) * ref.dt, "clip_s": ref.duration,
        "kp_err_cm": 100 * float(np.linalg.norm(kps[1:] - ref.keypoints[1:n], axis=-1).mean()),
        "kp_err_local_cm": 100 * float(np.linalg.norm(local[1:], axis=-1).mean()),
        "joint_err_rad": float(np.mean(np.sqrt(np.mean((np.asarray(qpos)[1:, jq]
                                                        - ref.qpos[1:n, jq]) ** 2, axis=1)))),
        "action_rate": (float(np.mean(np.linalg.norm(np.diff(actions, axis=0), axis=1)))
                        if len(actions) > 1 else 0.0),
        "cpu_s": cpu, "cpu_s_per_clip_s": cpu / max((n - 1) * ref.dt, 1e-9),
        "physics_steps": steps}


def optimise_references(clips: Sequence[Path], spec: RobotSpec, settings: ControlSettings,
                        seed: int, judge, out_dir: Path, table: Path) -> dict[str, float]:
    """:func:`optimise_reference` of every clip: ``out_dir/{clip}.npz`` and the table (+
    ``.json``; columns :data:`EXPERT_COLUMNS`); returns the run's metrics. ``judge``: an
    :class:`e2h.motion.judge.Judge` (None: no verdicts)."""
    robot = RobotModel.load(spec, float(settings.env.sim_dt))
    dt = robot.sim_dt * int(settings.env.decimation)
    refs = [load_reference(p, robot, dt) for p in clips]       # every clip checked first
    cfg = settings.optimiser
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    for index, (path, ref) in enumerate(zip(clips, refs, strict=True)):
        row: dict[str, Any] = {"clip": Path(path).stem, "keyword": ref.keyword,
                               "clip_s": ref.duration, "samples": cfg.samples,
                               "iterations": cfg.iterations, "horizon_s": cfg.horizon_s}
        try:
            result = optimise_reference(ref, spec, settings, derive_seed(seed, 31, index))
        except Diverged as err:
            row |= {"status": f"failed: {err}", "fell": True}
            log.warning("%s: %s", row["clip"], row["status"])
            rows.append(row)
            continue
        row |= {k: result[k] for k in ("fell", "survival_s", "kp_err_cm", "kp_err_local_cm",
                                       "joint_err_rad", "action_rate", "cpu_s",
                                       "cpu_s_per_clip_s", "physics_steps")} | {"status": "ok"}
        if judge is not None:
            row["judged"], row["judge_prob"] = judge_verdict(
                judge, result["keypoints"], robot.keypoint_names, dt, ref.keyword)
        RobotClip(qpos=result["qpos"], qvel=result["qvel"], contacts=result["contacts"],
                  fps=1.0 / dt, keyword=ref.keyword, robot=spec.name, name=ref.name,
                  source="optimised",
                  extras={"actions": result["actions"], "observations": result["observations"],
                          "fell": np.bool_(result["fell"])}).save(out_dir / f"{row['clip']}.npz")
        log.info("%s: fell=%s survival %.2f/%.2f s, keypoints %.1f cm, %.1f CPU s per clip-s",
                 row["clip"], row["fell"], row["survival_s"], ref.duration, row["kp_err_cm"],
                 row["cpu_s_per_clip_s"])
        rows.append(row)
    write_tsv(table, EXPERT_COLUMNS, rows)
    ok = [r for r in rows if r["status"] == "ok"]
    summary = {"n_clips": float(len(rows)), "failed": float(len(rows) - len(ok)),
               "fall_rate": float(np.mean([r["fell"] for r in rows])) if rows else float("nan"),
               "kp_err_cm": float(np.mean([r["kp_err_cm"] for r in ok])) if ok else float("nan"),
               "cpu_s": float(sum(r["cpu_s"] for r in ok)),
               "cpu_s_per_clip_s": (float(sum(r["cpu_s"] for r in ok)
                                          / max(sum(r["survival_s"] for r in ok), 1e-9))
                                    if ok else float("nan"))}
    write_json(table.with_suffix(".json"), {"summary": summary, "clips": rows,
                                            "settings": dataclasses.asdict(cfg)})
    return summary
