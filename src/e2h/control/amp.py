"""Adversarial motion priors on stable-baselines3 PPO: discriminator, LSGAN loss with gradient
penalty, replay buffer of policy transitions, and :class:`AMPPPO`.

**How the style reward meets PPO.** SB3's ``OnPolicyAlgorithm.collect_rollouts`` computes returns
and advantages (``rollout_buffer.compute_returns_and_advantage``) *before* it calls the callback's
``on_rollout_end``, so a callback can only relabel rewards by recomputing GAE a second time. We
instead subclass at the two seams SB3 offers for it: the rollout buffer class (a constructor
argument of PPO) and the env wrapper.

* :class:`AMPRecorder` (a ``VecEnvWrapper``) copies each step's ``info["amp_obs"]`` (the AMP
  feature pair (s, s′), computed in the env *before* any auto-reset, so terminal transitions are
  right) into the rollout buffer at the row being filled.
* :class:`AMPRolloutBuffer` overrides ``compute_returns_and_advantage``: it first adds
  ``style_weight · max(0, 1 − ¼(D(s, s′) − 1)²)`` to the stored task rewards — one batched
  discriminator pass per rollout — then runs SB3's GAE unchanged.
* :class:`AMPPPO` (a ``PPO`` subclass) wires both and, in ``train()``, first updates the
  discriminator on the new rollout (pushed into the replay buffer) against expert pairs, then runs
  PPO's own update: the lock-step of amp-rsl-rl's ``AMPPPO.update``.

Comparison. *amp-rsl-rl* (``algorithms/amp_ppo.py``) does the same thing inside its own PPO: its
rollout storage holds AMP observations, the discriminator reward is mixed into the task reward
before GAE (``lerp`` with a task weight), the discriminator's LSGAN loss + gradient penalty is one
more term of the PPO update, with a replay buffer (``storage/replay_buffer.py``) and expert state
pairs from a motion loader — our layout follows it file for file (amp.py ≈ discriminator.py +
replay_buffer.py + amp_ppo.py, expert.py ≈ motion_loader.py). *LocoMuJoCo*'s single-file AMP
(JAX) keeps the env, PPO and discriminator in one training function and relabels the whole rollout
batch before computing GAE — the order we reproduce. *imitation*'s ``AdversarialTrainer``
(GAIL/AIRL, on SB3) wraps the venv in a ``RewardVecEnvWrapper`` that replaces rewards at
``step`` time from the current reward net, one batch per env step, and trains the discriminator
with a logistic loss on (s, a, s′) between ``learn`` calls; we keep SB3's PPO untouched like it
does, but relabel once per rollout (cheaper than a net call per step; measured by
``bench/env_throughput.py``) and use AMP's state-only, least-squares formulation, which
imitation does not provide. What we reuse: SB3's PPO, rollout buffer, GAE and VecEnvs as they are.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from torch import nn

from e2h.control.rewards import style_reward
from e2h.control.settings import AmpSettings
from e2h.settings import as_dict


class Discriminator(nn.Module):
    """MLP D(s, s′) → scalar on normalised AMP feature pairs (mean/std are fixed buffers)."""

    def __init__(self, in_dim: int, hidden: Sequence[int] = (256, 256),
                 mean: np.ndarray | None = None, std: np.ndarray | None = None):
        super().__init__()
        layers: list[nn.Module] = []
        width = in_dim
        for h in hidden:
            layers += [nn.Linear(width, int(h)), nn.ReLU()]
            width = int(h)
        self.trunk = nn.Sequential(*layers)
        self.head = nn.Linear(width, 1)
        self.register_buffer("mean", torch.as_tensor(
            np.zeros(in_dim) if mean is None else mean, dtype=torch.float32))
        self.register_buffer("std", torch.as_tensor(
            np.ones(in_dim) if std is None else std, dtype=torch.float32))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.trunk((x - self.mean) / self.std)).squeeze(-1)

    @torch.no_grad()
    def style(self, pairs: np.ndarray) -> np.ndarray:
        d = self(torch.as_tensor(pairs, dtype=torch.float32)).numpy()
        return style_reward(d)


def feature_stats(expert: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mean = expert.mean(axis=0)
    std = expert.std(axis=0) + 1e-2
    return mean.astype(np.float32), std.astype(np.float32)


def lsgan_loss(disc: Discriminator, expert: torch.Tensor, policy: torch.Tensor,
               grad_penalty: float) -> tuple[torch.Tensor, dict[str, float]]:
    """½E_data[(D−1)²] + ½E_π[(D+1)²] + λ_GP·E_data[‖∇ₓD‖²]."""
    expert = expert.clone().requires_grad_(True)
    d_expert = disc(expert)
    d_policy = disc(policy)
    loss = 0.5 * ((d_expert - 1.0) ** 2).mean() + 0.5 * ((d_policy + 1.0) ** 2).mean()
    grad = torch.autograd.grad(d_expert.sum(), expert, create_graph=True)[0]
    gp = grad.pow(2).sum(dim=-1).mean()
    total = loss + grad_penalty * gp
    return total, {"disc_loss": loss.item(), "grad_penalty": gp.item(),
                   "d_expert": d_expert.mean().item(), "d_policy": d_policy.mean().item()}


class ReplayBuffer:
    """Ring buffer of policy AMP pairs for the discriminator."""

    def __init__(self, dim: int, capacity: int, rng: np.random.Generator):
        self.data = np.zeros((int(capacity), dim), dtype=np.float32)
        self.size = 0
        self.head = 0
        self.rng = rng

    def add(self, batch: np.ndarray) -> None:
        batch = np.asarray(batch, np.float32)[-len(self.data):]
        idx = (self.head + np.arange(len(batch))) % len(self.data)
        self.data[idx] = batch
        self.head = int((self.head + len(batch)) % len(self.data))
        self.size = min(len(self.data), self.size + len(batch))

    def sample(self, n: int) -> np.ndarray:
        if self.size == 0:
            raise ValueError("replay buffer is empty")
        return self.data[self.rng.integers(0, self.size, int(n))]


def train_discriminator(disc: Discriminator, optimizer: torch.optim.Optimizer,
                        expert: np.ndarray, policy: ReplayBuffer | np.ndarray, *,
                        steps: int, batch_size: int, grad_penalty: float,
                        rng: np.random.Generator) -> dict[str, float]:
    """``steps`` minibatch updates; returns the mean of the logged quantities."""
    logs: list[dict[str, float]] = []
    for _ in range(int(steps)):
        e = expert[rng.integers(0, len(expert), batch_size)]
        p = (policy.sample(batch_size) if isinstance(policy, ReplayBuffer)
             else policy[rng.integers(0, len(policy), batch_size)])
        loss, stats = lsgan_loss(disc, torch.as_tensor(e), torch.as_tensor(p), grad_penalty)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        logs.append(stats)
    return {k: float(np.mean([s[k] for s in logs])) for k in logs[0]} if logs else {}


class AMPRolloutBuffer(RolloutBuffer):
    """Rollout buffer that also stores AMP pairs and mixes the style reward in before GAE."""

    def __init__(self, *args, amp_dim: int = 0, **kwargs):
        self.amp_dim = int(amp_dim)
        self.style_fn: Callable[[np.ndarray], np.ndarray] | None = None
        self.style_weight = 0.0
        self.last_style: np.ndarray | None = None
        self.last_task: np.ndarray | None = None
        super().__init__(*args, **kwargs)

    def reset(self) -> None:
        self.amp_obs = np.zeros((self.buffer_size, self.n_envs, self.amp_dim), dtype=np.float32)
        super().reset()

    def compute_returns_and_advantage(self, last_values, dones) -> None:
        if self.style_fn is not None and self.style_weight:
            flat = self.amp_obs.reshape(-1, self.amp_dim)
            style = self.style_fn(flat).reshape(self.buffer_size, self.n_envs)
            self.last_task = self.rewards.copy()
            self.last_style = style
            self.rewards = self.rewards + self.style_weight * style.astype(np.float32)
        super().compute_returns_and_advantage(last_values, dones)


class AMPRecorder(VecEnvWrapper):
    """Copies ``info["amp_obs"]`` of every env step into the rollout buffer row being filled."""

    def __init__(self, venv: VecEnv):
        super().__init__(venv)
        self.buffer: AMPRolloutBuffer | None = None

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        buf = self.buffer
        if buf is not None and not buf.full:
            buf.amp_obs[buf.pos] = np.stack([info["amp_obs"] for info in infos])
        return obs, rewards, dones, infos


class AMPPPO(PPO):
    """PPO whose rewards get the AMP style term and whose update also trains the discriminator.

    Args:
        expert: (N, 2F) expert AMP pairs (from :func:`e2h.control.expert.expert_pairs`).
        amp: the ``control.amp`` settings (None: the defaults).
        amp_seed: seed of the discriminator's init and minibatch sampling.
        Other arguments go to :class:`stable_baselines3.PPO`.
    """

    def __init__(self, policy, env: VecEnv, expert: np.ndarray,
                 amp: AmpSettings | None = None, amp_seed: int = 0, **kwargs):
        cfg = amp if amp is not None else AmpSettings()
        recorder = AMPRecorder(env)
        expert = np.asarray(expert, np.float32)
        super().__init__(policy, recorder, rollout_buffer_class=AMPRolloutBuffer,
                         rollout_buffer_kwargs={"amp_dim": expert.shape[1]}, **kwargs)
        torch.manual_seed(amp_seed)
        self.amp_settings = cfg
        self.amp_cfg = as_dict(cfg)     # saved in policy.zip as plain data (the settings used)
        self.amp_rng = np.random.default_rng(amp_seed)
        self.expert = expert
        mean, std = feature_stats(expert)
        self.discriminator = Discriminator(expert.shape[1], cfg.hidden, mean, std)
        self.disc_optimizer = torch.optim.Adam(self.discriminator.parameters(),
                                               lr=float(cfg.learning_rate),
                                               weight_decay=float(cfg.weight_decay))
        self.replay = ReplayBuffer(expert.shape[1], int(cfg.replay_size), self.amp_rng)
        recorder.buffer = self.rollout_buffer
        self.rollout_buffer.style_fn = self.discriminator.style
        self.rollout_buffer.style_weight = float(cfg.style_weight)
        self.amp_history: list[dict[str, float]] = []

    def train(self) -> None:
        buf = self.rollout_buffer
        self.replay.add(buf.amp_obs.reshape(-1, buf.amp_dim))
        steps = int(self.amp_settings.epochs) * max(
            1, (buf.buffer_size * buf.n_envs) // int(self.amp_settings.batch_size))
        stats = train_discriminator(self.discriminator, self.disc_optimizer, self.expert,
                                    self.replay, steps=steps,
                                    batch_size=int(self.amp_settings.batch_size),
                                    grad_penalty=float(self.amp_settings.grad_penalty),
                                    rng=self.amp_rng)
        if buf.last_style is not None:
            stats["style_reward"] = float(buf.last_style.mean())
            stats["task_reward"] = float(buf.last_task.mean())
        for key, value in stats.items():
            self.logger.record(f"amp/{key}", value)
        self.amp_history.append(stats | {"timesteps": float(self.num_timesteps)})
        super().train()

    def _excluded_save_params(self) -> list[str]:
        return super()._excluded_save_params() + [
            "discriminator", "disc_optimizer", "replay", "expert", "amp_rng", "amp_history",
            "amp_settings", "rollout_buffer_class", "rollout_buffer_kwargs"]
