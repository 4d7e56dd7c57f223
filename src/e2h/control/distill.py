"""A policy distilled from the experts: behaviour cloning on the optimiser's state–action data,
DAgger with the optimiser as the teacher on the states the student visits, then PPO (+ AMP)
fine-tuning (:func:`e2h.control.train.train_policy`, resumed from the distilled weights).

1. **Behaviour cloning** (``bc_epochs``): the SB3 policy's action mean regressed (MSE) on the
   optimiser's actions (:mod:`e2h.control.experts`: ``observations``/``actions`` of every
   training clip, the env's own), observations standardised by their statistics — the same
   ``obs_norm.npz`` the policy carries afterwards.
2. **DAgger** (``dagger_rounds``): the student runs the training references from random frames
   (reference-state initialisation) with start-state noise (``env.init_noise``), the training
   env's tighter early termination (``max_tilt_deg``, ``max_root_error_m`` of this section:
   the anchor's orientation and position error), and in round i executes the teacher's action
   with probability ``dagger_beta``ⁱ, else its own. The optimiser (:class:`~.optimiser.Planner`,
   warm-started from the inverse-dynamics feed-forward at the start frame) plans from every
   state visited and labels it; the labels join the data and BC runs again. Clips whose episodes
   fall get more episodes in the next round (``fail_weight``).
3. **PPO + AMP fine-tuning** (``finetune_timesteps``; AMP's expert pairs are the optimiser's
   executions): the clips sampled with the same failure weights, exploration from
   ``log_std_init`` (small: the student is already close), the training terminations as in 2.

Everything is written in ``out_dir`` as :func:`~e2h.control.train.train_policy` writes it
(``policy.zip``, ``obs_norm.npz``, ``discriminator.pt``, ``train.json``), with the BC loss, the
DAgger rounds (labels, student falls per clip) and the fine-tuning curve in ``train.json``;
``out_dir/distilled/`` keeps the policy before fine-tuning.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from e2h.control.env import TienKungEnv
from e2h.control.experts import feedforward_actions
from e2h.control.optimiser import Planner
from e2h.control.policy import OBS_CLIP
from e2h.control.reference import Reference, load_references
from e2h.control.settings import ControlSettings, derive_seed
from e2h.control.train import build_model, make_vec_env, train_policy
from e2h.io_utils import atomic_path, write_json
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec

log = logging.getLogger(__name__)

EPSILON = 1.0e-8          # VecNormalize's: (obs − mean) / sqrt(var + ε)


def expert_data(paths: Sequence[Path | str]) -> tuple[np.ndarray, np.ndarray]:
    """(observations (N, D), actions (N, n)) of the optimiser's executed clips."""
    obs, actions = [], []
    for path in paths:
        clip = RobotClip.load(path)
        if "observations" in clip.extras and len(clip.extras["actions"]):
            obs.append(np.asarray(clip.extras["observations"], np.float32))
            actions.append(np.asarray(clip.extras["actions"], np.float32))
    if not obs:
        raise ValueError("no optimiser execution with state-action data to distil from")
    return np.concatenate(obs), np.concatenate(actions)


class Student:
    """The SB3 policy behind fixed observation statistics, fitted by regression."""

    def __init__(self, model, mean: np.ndarray, var: np.ndarray, count: float, seed: int):
        self.model = model
        self.mean, self.var, self.count = mean, var, float(count)
        self.std = np.sqrt(var + EPSILON)
        self.rng = np.random.default_rng(seed)
        self.losses: list[float] = []

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        return np.clip((obs - self.mean) / self.std, -OBS_CLIP, OBS_CLIP).astype(np.float32)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.model.predict(self.normalize(obs), deterministic=True)[0]

    def fit(self, obs: np.ndarray, actions: np.ndarray, epochs: int, lr: float,
            batch: int) -> float:
        """MSE of the action mean on the data for ``epochs``; the last epoch's mean loss."""
        policy = self.model.policy
        policy.set_training_mode(True)
        optim = torch.optim.Adam(policy.parameters(), lr=lr)
        x = torch.as_tensor(self.normalize(obs))
        y = torch.as_tensor(np.clip(actions, -1.0, 1.0))
        loss_epoch = float("nan")
        for _ in range(int(epochs)):
            order = self.rng.permutation(len(x))
            total = 0.0
            for start in range(0, len(x), batch):
                idx = torch.as_tensor(order[start:start + batch])
                mean = policy.get_distribution(x[idx]).distribution.mean
                loss = ((mean - y[idx]) ** 2).mean()
                optim.zero_grad()
                loss.backward()
                optim.step()
                total += loss.item() * len(idx)
            loss_epoch = total / len(x)
            self.losses.append(loss_epoch)
        policy.set_training_mode(False)
        return loss_epoch

    def save(self, folder: Path) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        with atomic_path(folder / "policy.zip") as tmp:
            self.model.save(tmp)
        with atomic_path(folder / "obs_norm.npz") as tmp:
            np.savez(tmp, mean=self.mean, var=self.var, count=np.float64(self.count),
                     clip=np.float64(OBS_CLIP), epsilon=np.float64(EPSILON))


def training_settings(settings: ControlSettings) -> ControlSettings:
    """The control settings of the training envs: the distill section's tighter terminations."""
    cfg = settings.distill
    return dataclasses.replace(settings, env=dataclasses.replace(
        settings.env, max_tilt_deg=float(cfg.max_tilt_deg),
        max_root_error_m=float(cfg.max_root_error_m)))


def dagger_round(student: Student, refs: Sequence[Reference], spec: RobotSpec,
                 settings: ControlSettings, feeds: Sequence[np.ndarray], beta: float,
                 episodes: Sequence[int], seed: int) -> dict[str, Any]:
    """One round: ``episodes[c]`` student episodes of clip c, every visited state labelled by
    the optimiser. Returns the labelled data and per-clip falls."""
    cfg = settings.distill
    plain = dataclasses.replace(settings, randomization=dataclasses.replace(
        settings.randomization, enabled=False))
    env = TienKungEnv(references=refs, settings=plain, spec=spec, randomize=False,
                      random_start=True)
    rng = np.random.default_rng(seed)
    obs_out, act_out, falls, counts = [], [], np.zeros(len(refs)), np.zeros(len(refs))
    max_steps = int(round(float(cfg.dagger_max_s) / env.dt))
    for c, n_episodes in enumerate(episodes):
        for e in range(int(n_episodes)):
            obs, _ = env.reset(seed=int(rng.integers(2 ** 31)), options={"clip": c})
            planner = Planner(env, settings.optimiser, seed + 1000 * c + e, feeds[c])
            for _ in range(max_steps):
                teacher, _ = planner.plan()
                obs_out.append(obs)
                act_out.append(teacher.astype(np.float32))
                action = teacher if rng.random() < beta else student.act(obs)
                obs, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    falls[c] += bool(terminated)
                    break
            counts[c] += 1
    env.close()
    return {"obs": np.asarray(obs_out, np.float32), "actions": np.asarray(act_out),
            "fall_rate": (falls / np.maximum(counts, 1)).tolist()}


def distill_policy(settings: ControlSettings, spec: RobotSpec, seed: int,
                   clip_paths: Sequence[Path | str], expert_paths: Sequence[Path | str],
                   out_dir: Path | str) -> dict[str, Any]:
    """BC → DAgger → PPO (+ AMP) fine-tuning of the module docstring; returns the
    ``train.json`` summary (fine-tuning's, with ``distill`` added)."""
    torch.set_num_threads(1)
    out_dir = Path(out_dir)
    cfg = settings.distill
    train_settings = training_settings(settings)
    dt = float(settings.env.sim_dt) * int(settings.env.decimation)
    robot = RobotModel.load(spec, float(settings.env.sim_dt))
    refs = load_references(list(clip_paths), robot, dt)
    obs, actions = expert_data(expert_paths)
    seed = derive_seed(seed, 41)
    start = time.perf_counter()
    cpu = time.process_time()
    venv = make_vec_env(refs, train_settings, spec, 1, seed)
    model = build_model(venv, dataclasses.replace(settings, ppo=dataclasses.replace(
        settings.ppo, log_std_init=float(cfg.log_std_init))), seed, None)
    venv.close()
    student = Student(model, obs.mean(axis=0).astype(np.float64),
                      obs.var(axis=0).astype(np.float64), len(obs), seed)
    bc_loss = student.fit(obs, actions, int(cfg.bc_epochs), float(cfg.bc_lr),
                          int(cfg.bc_batch))
    log.info("behaviour cloning: %d pairs, loss %.4f", len(obs), bc_loss)
    feeds = [feedforward_actions(robot, r, settings) if settings.optimiser.warm_start
             == "inverse_dynamics" else np.zeros((r.n_frames, robot.n_joints)) for r in refs]
    weights = np.ones(len(refs))
    rounds = []
    for i in range(int(cfg.dagger_rounds)):
        beta = float(cfg.dagger_beta) ** (i + 1)
        episodes = np.maximum(1, np.round(weights * int(cfg.dagger_episodes))).astype(int)
        result = dagger_round(student, refs, spec, train_settings, feeds, beta, episodes,
                              derive_seed(seed, 43, i))
        obs = np.concatenate([obs, result["obs"]])
        actions = np.concatenate([actions, result["actions"]])
        loss = student.fit(obs, actions, int(cfg.dagger_epochs), float(cfg.bc_lr),
                           int(cfg.bc_batch))
        fall = np.asarray(result["fall_rate"])
        weights = 1.0 + float(cfg.fail_weight) * fall
        rounds.append({"round": i, "beta": beta, "labels": len(result["obs"]),
                       "pairs": len(obs), "loss": loss, "episodes": episodes.tolist(),
                       "student_fall_rate": dict(zip([r.name for r in refs], fall.tolist(),
                                                     strict=True))})
        log.info("DAgger round %d: beta %.2f, %d labels, student falls %s, loss %.4f", i, beta,
                 len(result["obs"]), np.round(fall, 2).tolist(), loss)
    distilled = out_dir / "distilled"
    student.save(distilled)
    distill_info = {"bc_pairs": int(len(obs) - sum(r["labels"] for r in rounds)),
                    "bc_loss": student.losses, "dagger": rounds,
                    "clip_weights": dict(zip([r.name for r in refs], weights.tolist(),
                                             strict=True)),
                    "wall_s": time.perf_counter() - start, "cpu_s": time.process_time() - cpu,
                    "settings": dataclasses.asdict(cfg)}
    write_json(distilled / "distill.json", distill_info)
    finetune = dataclasses.replace(train_settings, ppo=dataclasses.replace(
        settings.ppo, learning_rate=float(cfg.finetune_lr), normalize_obs=True))
    summary = train_policy(finetune, spec, seed, clip_paths, expert_paths, out_dir,
                           total_timesteps=int(cfg.finetune_timesteps), resume_from=distilled,
                           clip_weights=weights.tolist())
    summary["distill"] = distill_info
    summary["obs_normalized"] = True
    write_json(out_dir / "train.json", summary)
    return summary


def distill_log(summary: dict[str, Any]) -> dict[str, float]:
    """The distillation's numbers for MLflow (BC loss, DAgger labels and student falls)."""
    info = summary["distill"]
    out = {"bc_pairs": float(info["bc_pairs"]), "bc_loss": float(info["bc_loss"][-1])
           if info["bc_loss"] else float("nan"), "distill_cpu_s": float(info["cpu_s"])}
    for r in info["dagger"]:
        out[f"dagger{r['round']}_fall_rate"] = float(np.mean(list(
            r["student_fall_rate"].values())))
    return out

