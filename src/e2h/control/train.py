"""Train a tracking policy: SB3 PPO (+ AMP when ``amp.enabled``) on the Tien Kung env.

Outputs in the policy folder: ``policy.zip`` (SB3 PPO zip; load with ``PPO.load``),
``discriminator.pt`` (state_dict, ``weights_only`` loadable), ``train.json`` (settings, the
observation spec, learning curve: success = episodes that reach the clip's end without a fall,
against environment steps and wall time). Training resumes from an earlier ``policy.zip`` with
``resume_from``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

from e2h.control.env import TienKungEnv, observation_spec
from e2h.control.expert import expert_pairs
from e2h.control.reference import Reference, load_references
from e2h.control.robot import SimRobot
from e2h.control.settings import control_settings, seed_of
from e2h.io_utils import atomic_path, write_json
from e2h.robot.spec import RobotSpec, robot_spec_from_config


def make_vec_env(references: Sequence[Reference], settings: Mapping[str, Any], spec: RobotSpec,
                 n_envs: int, seed: int, kind: str = "dummy",
                 randomize: bool | None = None) -> VecEnv:
    def factory(rank: int):
        def make():
            env = TienKungEnv(references=references, settings=settings, spec=spec,
                              randomize=randomize)
            env.reset(seed=seed + rank)
            env.action_space.seed(seed + rank)
            return Monitor(env, info_keywords=("fell",))
        return make

    fns = [factory(i) for i in range(int(n_envs))]
    venv = SubprocVecEnv(fns, start_method="fork") if kind == "subproc" else DummyVecEnv(fns)
    venv.seed(seed)
    return venv


class CurveCallback(BaseCallback):
    """Per rollout: steps, wall time, episodes finished, success (clip end without a fall)."""

    def __init__(self):
        super().__init__()
        self.rows: list[dict[str, float]] = []
        self._start = time.perf_counter()
        self._ends = 0
        self._falls = 0
        self._lengths: list[float] = []
        self._returns: list[float] = []

    def _on_step(self) -> bool:
        for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
            if done:
                self._ends += 1
                self._falls += bool(info.get("fell", False))
                episode = info.get("episode")
                if episode:
                    self._lengths.append(float(episode["l"]))
                    self._returns.append(float(episode["r"]))
        return True

    def _on_rollout_end(self) -> None:
        ends = max(self._ends, 1)
        self.rows.append({
            "timesteps": float(self.num_timesteps),
            "wall_s": time.perf_counter() - self._start,
            "episodes": float(self._ends),
            "success": 1.0 - self._falls / ends if self._ends else float("nan"),
            "ep_len": float(np.mean(self._lengths)) if self._lengths else float("nan"),
            "ep_return": float(np.mean(self._returns)) if self._returns else float("nan"),
        })
        self._ends = self._falls = 0
        self._lengths, self._returns = [], []


def _n_frames(path: Path | str) -> int:
    with np.load(path, allow_pickle=False) as npz:
        return len(npz["qpos"]) if "qpos" in npz.files else 0


def build_model(venv: VecEnv, settings: Mapping[str, Any], seed: int,
                expert: np.ndarray | None):
    ppo = settings["ppo"]
    kwargs = dict(
        n_steps=int(ppo["n_steps"]), batch_size=int(ppo["batch_size"]),
        n_epochs=int(ppo["n_epochs"]), learning_rate=float(ppo["learning_rate"]),
        gamma=float(ppo["gamma"]), gae_lambda=float(ppo["gae_lambda"]),
        clip_range=float(ppo["clip_range"]), ent_coef=float(ppo["ent_coef"]),
        policy_kwargs={"net_arch": {"pi": list(ppo["net_arch"]), "vf": list(ppo["net_arch"])},
                       "log_std_init": float(ppo["log_std_init"])},
        seed=seed, device="cpu", verbose=0)
    if expert is not None:
        from e2h.control.amp import AMPPPO

        return AMPPPO("MlpPolicy", venv, expert=expert, amp=settings["amp"], amp_seed=seed + 7,
                      **kwargs)
    return PPO("MlpPolicy", venv, **kwargs)


def train_policy(config: Mapping[str, Any], clip_paths: Sequence[Path | str],
                 expert_paths: Sequence[Path | str], out_dir: Path | str, *,
                 total_timesteps: int | None = None, resume_from: Path | str | None = None,
                 salt: int = 0) -> dict[str, Any]:
    torch.set_num_threads(1)
    settings = control_settings(config)
    spec = robot_spec_from_config(config)
    env_cfg = settings["env"]
    dt = float(env_cfg["sim_dt"]) * int(env_cfg["decimation"])
    loader = SimRobot.load(spec, float(env_cfg["sim_dt"]))
    references = load_references(list(clip_paths), loader, dt)
    seed = seed_of(config, 11, salt)
    use_amp = bool(settings["amp"]["enabled"])
    expert = None
    expert_source = "none"
    if use_amp:
        # feasible clips whose robot fell within the first 0.5 s keep no frames: skip them
        usable = [p for p in expert_paths if _n_frames(p) >= 3]
        experts = load_references(usable, loader, dt) if usable else []
        expert_source = "feasible"
        if not experts:
            experts, expert_source = references, "kinematic (no feasible frames)"
        expert = expert_pairs(experts)
    venv = make_vec_env(references, settings, spec, int(settings["ppo"]["n_envs"]), seed,
                        kind=str(settings["ppo"]["vec_env"]))
    model = build_model(venv, settings, seed, expert)
    if resume_from and Path(resume_from).is_file():
        model.set_parameters(str(resume_from), device="cpu")
    steps = int(total_timesteps or settings["ppo"]["total_timesteps"])
    curve = CurveCallback()
    start = time.perf_counter()
    model.learn(total_timesteps=steps, callback=curve, progress_bar=False)
    wall = time.perf_counter() - start
    venv.close()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with atomic_path(out_dir / "policy.zip") as tmp:
        model.save(tmp)
    amp_history = []
    if use_amp:
        with atomic_path(out_dir / "discriminator.pt") as tmp:
            torch.save(model.discriminator.state_dict(), tmp)
        amp_history = model.amp_history
    summary = {
        "robot": spec.name, "obs_spec": observation_spec(settings, spec.name, loader.n_joints),
        "clips": [r.name for r in references], "keywords": sorted({r.keyword for r in references}),
        "expert_source": expert_source, "expert_pairs": 0 if expert is None else len(expert),
        "amp": use_amp, "timesteps": int(model.num_timesteps), "wall_s": wall,
        "steps_per_s": model.num_timesteps / max(wall, 1e-9), "seed": seed,
        "settings": {k: settings[k] for k in ("env", "rewards", "amp", "ppo", "randomization")},
        "curve": curve.rows, "amp_history": amp_history,
    }
    write_json(out_dir / "train.json", summary)
    return summary
