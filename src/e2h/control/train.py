"""Train a tracking policy: SB3 PPO (+ AMP when ``amp.enabled``) on the Tien Kung env.

Outputs in the policy folder: ``policy.zip`` (SB3 PPO zip; load with ``PPO.load``),
``obs_norm.npz`` (when ``ppo.normalize_obs``: the running mean/variance of the observations that
the policy's input is standardised with, see :mod:`e2h.control.policy`), ``discriminator.pt``
(state_dict, ``weights_only`` loadable), ``train.json`` (settings, the observation spec, learning
curve: success = episodes that reach the clip's end without a fall, against environment steps and
wall time).

Long runs: every ``ppo.checkpoint_every`` environment steps the same files (and the curve so far)
are written atomically to ``{out}/checkpoint/``; ``ppo.max_wall_s`` stops training at a wall-time
budget (the summary says so). ``resume_from`` (a folder with ``policy.zip``, e.g. that
checkpoint) continues a run: weights, observation statistics, discriminator, step count and curve,
up to ``total_timesteps`` in all.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

from e2h.control.amp import AMPPPO
from e2h.control.env import TienKungEnv
from e2h.control.expert import expert_pairs
from e2h.control.observation import observation_spec
from e2h.control.policy import OBS_CLIP, load_obs_norm, save_obs_norm
from e2h.control.reference import Reference, load_references
from e2h.control.settings import ControlSettings, derive_seed
from e2h.io_utils import atomic_path, write_json
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec
from e2h.settings import as_dict


def make_vec_env(references: Sequence[Reference], settings: ControlSettings, spec: RobotSpec,
                 n_envs: int, seed: int, kind: str = "dummy",
                 randomize: bool | None = None,
                 clip_weights: Sequence[float] | None = None) -> VecEnv:
    """``n_envs`` Monitor-wrapped envs over ``references`` (env ``rank`` seeded ``seed + rank``),
    in one process (``dummy``) or one process each (``subproc``); ``clip_weights``: how often
    each reference starts an episode (None: uniformly)."""
    def factory(rank: int):
        def make():
            env = TienKungEnv(references=references, settings=settings, spec=spec,
                              randomize=randomize, clip_weights=clip_weights)
            env.reset(seed=seed + rank)
            env.action_space.seed(seed + rank)
            return Monitor(env, info_keywords=("fell",))
        return make

    fns = [factory(i) for i in range(int(n_envs))]
    venv = SubprocVecEnv(fns, start_method="fork") if kind == "subproc" else DummyVecEnv(fns)
    venv.seed(seed)
    return venv


class CurveCallback(BaseCallback):
    """Per rollout: steps, wall time, episodes finished, success (clip end without a fall).

    Also writes a checkpoint every ``checkpoint_every`` steps (``save`` is called with the step
    count) and stops training once ``max_wall_s`` seconds of wall time have passed."""

    def __init__(self, rows: Sequence[Mapping[str, float]] = (), wall_offset: float = 0.0,
                 max_wall_s: float | None = None, checkpoint_every: int = 0,
                 save=None):
        super().__init__()
        self.rows: list[dict[str, float]] = [dict(r) for r in rows]
        self._start = time.perf_counter() - float(wall_offset)
        self.max_wall_s = float(max_wall_s) if max_wall_s else None
        self.checkpoint_every = int(checkpoint_every or 0)
        self._save = save
        self._last_checkpoint = int(rows[-1]["timesteps"]) if rows else 0
        self.stopped_at_wall_budget = False
        self._ends = 0
        self._falls = 0
        self._lengths: list[float] = []
        self._returns: list[float] = []

    def _record(self) -> bool:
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

    def _on_rollout_start(self) -> None:
        # called after the previous rollout's update, so a checkpoint holds trained weights
        if (self._save is not None and self.checkpoint_every
                and self.num_timesteps - self._last_checkpoint >= self.checkpoint_every):
            self._save(self.rows)
            self._last_checkpoint = self.num_timesteps

    def _on_step(self) -> bool:
        self._record()
        if self.max_wall_s is not None and time.perf_counter() - self._start >= self.max_wall_s:
            self.stopped_at_wall_budget = True
            return False        # SB3 ends learn() here (the unfinished rollout is not trained on)
        return True


def _n_frames(path: Path | str) -> int:
    return RobotClip.load(path, min_frames=0).n_frames


def build_model(venv: VecEnv, settings: ControlSettings, seed: int,
                expert: np.ndarray | None):
    """SB3 PPO on ``venv`` with the ``ppo`` settings; :class:`~e2h.control.amp.AMPPPO` when
    expert AMP pairs (N, 2F) are given."""
    ppo = settings.ppo
    kwargs = dict(
        n_steps=int(ppo.n_steps), batch_size=int(ppo.batch_size),
        n_epochs=int(ppo.n_epochs), learning_rate=float(ppo.learning_rate),
        gamma=float(ppo.gamma), gae_lambda=float(ppo.gae_lambda),
        clip_range=float(ppo.clip_range), ent_coef=float(ppo.ent_coef),
        policy_kwargs={"net_arch": {"pi": list(ppo.net_arch), "vf": list(ppo.net_arch)},
                       "log_std_init": float(ppo.log_std_init)},
        seed=seed, device="cpu", verbose=0)
    if expert is not None:
        return AMPPPO("MlpPolicy", venv, expert=expert, amp=settings.amp, amp_seed=seed + 7,
                      **kwargs)
    return PPO("MlpPolicy", venv, **kwargs)


def _write_policy(folder: Path, model, venv: VecEnv, use_amp: bool) -> None:
    """policy.zip (+ obs_norm.npz, discriminator.pt) into ``folder``, each file atomically."""
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(folder / "policy.zip") as tmp:
        model.save(tmp)
    if isinstance(venv, VecNormalize):
        save_obs_norm(venv, folder / "obs_norm.npz")
    else:
        (folder / "obs_norm.npz").unlink(missing_ok=True)     # never a stale one from a run before
    if use_amp:
        with atomic_path(folder / "discriminator.pt") as tmp:
            torch.save(model.discriminator.state_dict(), tmp)


def train_policy(settings: ControlSettings, spec: RobotSpec, seed: int,
                 clip_paths: Sequence[Path | str], expert_paths: Sequence[Path | str],
                 out_dir: Path | str, *, total_timesteps: int | None = None,
                 resume_from: Path | str | None = None, salt: int = 0,
                 clip_weights: Sequence[float] | None = None) -> dict[str, Any]:
    """Train (or continue) a policy; returns the ``train.json`` summary.

    ``seed`` is the config's root seed (the run's seed derives from it and ``salt``);
    ``total_timesteps`` counts environment steps of the whole run, earlier runs resumed from
    included (None: ``ppo.total_timesteps``); ``resume_from`` is a folder holding ``policy.zip``
    (and ``obs_norm.npz``, ``discriminator.pt``, ``curve.json`` when the run wrote them), ignored
    when absent; ``clip_weights``: episode-start weights of the clips (None: uniform)."""
    torch.set_num_threads(1)
    env_cfg = settings.env
    ppo = settings.ppo
    dt = float(env_cfg.sim_dt) * int(env_cfg.decimation)
    loader = RobotModel.load(spec, float(env_cfg.sim_dt))
    references = load_references(list(clip_paths), loader, dt)
    seed = derive_seed(seed, 11, salt)
    use_amp = bool(settings.amp.enabled)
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
    venv = make_vec_env(references, settings, spec, int(ppo.n_envs), seed,
                        kind=str(ppo.vec_env), clip_weights=clip_weights)
    if ppo.normalize_obs:
        venv = VecNormalize(venv, norm_obs=True, norm_reward=False, clip_obs=OBS_CLIP,
                            gamma=float(ppo.gamma))
    model = build_model(venv, settings, seed, expert)
    out_dir = Path(out_dir)
    rows: list[dict[str, float]] = []
    wall_before = 0.0
    resumed_from = None
    resume = Path(resume_from) if resume_from else None
    if resume is not None and resume.is_dir() and (resume / "policy.zip").is_file():
        resumed_from = str(resume)
        model.set_parameters(str(resume / "policy.zip"), device="cpu")
        if isinstance(venv, VecNormalize) and (resume / "obs_norm.npz").is_file():
            norm = load_obs_norm(resume / "obs_norm.npz")
            venv.obs_rms.mean, venv.obs_rms.var = norm["mean"], norm["var"]
            venv.obs_rms.count = float(norm["count"])
        if use_amp and (resume / "discriminator.pt").is_file():
            model.discriminator.load_state_dict(torch.load(resume / "discriminator.pt",
                                                           weights_only=True))
        if (resume / "curve.json").is_file():
            done = json.loads((resume / "curve.json").read_text())
            rows = done["curve"]
            model.num_timesteps = int(done["timesteps"])
            wall_before = float(done["wall_s"])
    steps = int(ppo.total_timesteps if total_timesteps is None else total_timesteps)
    steps_before = int(model.num_timesteps)
    checkpoint_dir = out_dir / "checkpoint"
    wall_budget = ppo.max_wall_s

    def checkpoint(curve_rows: list[dict[str, float]]) -> None:
        _write_policy(checkpoint_dir, model, venv, use_amp)
        write_json(checkpoint_dir / "curve.json", {
            "timesteps": int(model.num_timesteps), "curve": curve_rows,
            "wall_s": wall_before + time.perf_counter() - start})

    curve = CurveCallback(rows, wall_offset=wall_before,
                          max_wall_s=None if wall_budget is None else float(wall_budget),
                          checkpoint_every=int(ppo.checkpoint_every), save=checkpoint)
    start = time.perf_counter()
    remaining = max(0, steps - int(model.num_timesteps))
    if remaining:
        model.learn(total_timesteps=remaining, callback=curve, progress_bar=False,
                    reset_num_timesteps=resumed_from is None)
    wall = wall_before + time.perf_counter() - start
    _write_policy(out_dir, model, venv, use_amp)
    if int(ppo.checkpoint_every) and remaining:
        checkpoint(curve.rows)              # the final state, so `resume` continues from here
    venv.close()
    amp_history = model.amp_history if use_amp else []
    summary = {
        "robot": spec.name, "obs_spec": observation_spec(env_cfg, spec.name, loader.n_joints),
        "clips": [r.name for r in references], "keywords": sorted({r.keyword for r in references}),
        "expert_source": expert_source, "expert_pairs": 0 if expert is None else len(expert),
        "amp": use_amp, "timesteps": int(model.num_timesteps), "wall_s": wall,
        "steps_per_s": (model.num_timesteps - steps_before) / max(wall - wall_before, 1e-9),
        "seed": seed, "obs_normalized": bool(ppo.normalize_obs),
        "total_timesteps": steps, "stopped_at_wall_budget": curve.stopped_at_wall_budget,
        "max_wall_s": wall_budget, "resumed_from": resumed_from,
        "settings": {k: as_dict(getattr(settings, k))
                     for k in ("env", "rewards", "amp", "ppo", "randomization")},
        "curve": curve.rows, "amp_history": amp_history,
    }
    write_json(out_dir / "train.json", summary)
    return summary


def training_log(summary: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, float],
                                                      dict[str, list[float]]]:
    """(params, metrics, metric histories) of a :func:`train_policy` summary for MLflow: the
    clips, AMP and its expert data, the PPO settings; steps, wall s, steps/s; the learning curve
    (success, episode length and return, wall s) and the discriminator's history per rollout."""
    history = {k: [r[k] for r in summary["curve"]] for k in ("success", "ep_len", "ep_return",
                                                              "wall_s")}
    for key in ("d_expert", "d_policy", "disc_loss", "style_reward"):
        if summary["amp_history"] and key in summary["amp_history"][0]:
            history[f"amp_{key}"] = [r[key] for r in summary["amp_history"]]
    params = {"clips": ",".join(summary["clips"]), "amp": summary["amp"],
              "expert_source": summary["expert_source"]} | {
        f"ppo.{k}": v for k, v in summary["settings"]["ppo"].items()}
    metrics = {"timesteps": summary["timesteps"], "wall_s": summary["wall_s"],
               "steps_per_s": summary["steps_per_s"]}
    return params, metrics, history
