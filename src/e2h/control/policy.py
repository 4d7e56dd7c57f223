"""A trained policy folder, loaded for use: the SB3 model behind its observation normalisation,
its discriminator, and the checks that it fits the running configuration.

A policy folder (``results/control/{policy}/`` or a release ``resources/policies/{policy}/``)
holds ``policy.zip`` (SB3 PPO), ``obs_norm.npz`` (when trained with ``ppo.normalize_obs``: the
running mean/variance the policy's input was standardised with, ``(obs − mean) / sqrt(var +
epsilon)`` clipped to ±``clip``; plain arrays, no pickle), ``discriminator.pt`` (AMP, a
``weights_only`` state_dict) and ``train.json`` — or, for a release, ``manifest.json``
(:mod:`e2h.control.release`), whose robot and observation spec must equal the config's.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from e2h.control.amp import Discriminator
from e2h.control.observation import observation_spec
from e2h.control.release import check_release
from e2h.control.settings import EnvSettings
from e2h.errors import E2HInputError
from e2h.io_utils import atomic_path
from e2h.robot.spec import RobotSpec

OBS_CLIP = 10.0


def save_obs_norm(venv: VecNormalize, path: Path | str) -> None:
    """The observation statistics of a VecNormalize as plain arrays (no pickle)."""
    rms = venv.obs_rms
    with atomic_path(path) as tmp:
        np.savez(tmp, mean=rms.mean, var=rms.var, count=np.float64(rms.count),
                 clip=np.float64(venv.clip_obs), epsilon=np.float64(venv.epsilon))


def load_obs_norm(path: Path | str) -> dict[str, np.ndarray]:
    """mean (D,), var (D,), count, clip, epsilon of :func:`save_obs_norm`; errors name the file."""
    try:
        with np.load(path, allow_pickle=False) as npz:
            norm = {k: np.asarray(npz[k], np.float64) for k in npz.files}
    except (OSError, ValueError) as err:
        raise E2HInputError(path, "<file>", f"not a readable npz ({err})") from None
    for key in ("mean", "var", "count", "clip", "epsilon"):
        if key not in norm:
            raise E2HInputError(path, key, "missing")
    return norm


class NormalizedPolicy:
    """A PPO model whose ``predict`` standardises raw env observations first (as in training)."""

    def __init__(self, model, norm: Mapping[str, np.ndarray] | None):
        self.model = model
        self.observation_space = model.observation_space
        self.action_space = model.action_space
        self.norm = None
        if norm is not None:
            self.norm = (norm["mean"], np.sqrt(norm["var"] + float(norm["epsilon"])),
                         float(norm["clip"]))

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self.norm is None:
            return obs
        mean, std, clip = self.norm
        return np.clip((obs - mean) / std, -clip, clip).astype(np.float32)

    def predict(self, obs: np.ndarray, deterministic: bool = True):
        return self.model.predict(self.normalize(obs), deterministic=deterministic)


def load_policy(policy_dir: Path, spec: RobotSpec, env: EnvSettings, release: bool
                ) -> tuple[NormalizedPolicy, Discriminator | None, dict[str, Any]]:
    """(policy, discriminator or None, manifest or train.json) of a policy folder; the policy is
    the SB3 model behind :class:`NormalizedPolicy` (``obs_norm.npz`` applied when the folder has
    one), so ``predict`` takes raw env observations.

    Raises:
        E2HInputError: the folder's robot or observation spec differs from ``spec`` / ``env``
            (naming the manifest field), or a file it needs is missing or unreadable.
    """
    obs_spec = observation_spec(env, spec.name, spec.n_joints)
    if release:
        info = check_release(policy_dir / "manifest.json", spec.name, obs_spec)
    else:
        path = policy_dir / "train.json"
        info = json.loads(path.read_text()) if path.is_file() else {}
        if info and info.get("obs_spec") != obs_spec:
            raise E2HInputError(path, "obs_spec", f"{info.get('obs_spec')} != {obs_spec}")
    zip_path = policy_dir / "policy.zip"
    if not zip_path.is_file():
        raise E2HInputError(zip_path, "<file>", "policy checkpoint does not exist")
    norm_path = policy_dir / "obs_norm.npz"
    if info.get("obs_normalized") and not norm_path.is_file():
        where = policy_dir / ("manifest.json" if release else "train.json")
        raise E2HInputError(where, "obs_normalized", f"the policy was trained on normalised "
                            f"observations, but {norm_path} (their statistics) is missing")
    norm = load_obs_norm(norm_path) if norm_path.is_file() else None
    model = NormalizedPolicy(PPO.load(str(zip_path), device="cpu"), norm)
    if norm is not None and norm["mean"].shape != model.observation_space.shape:
        raise E2HInputError(norm_path, "mean", f"shape {norm['mean'].shape}, the policy's "
                                               f"observation is {model.observation_space.shape}")
    disc = None
    disc_path = policy_dir / "discriminator.pt"
    if disc_path.is_file():
        state = torch.load(disc_path, weights_only=True)
        dims = [v.shape[0] for k, v in state.items() if k.endswith("weight") and "trunk" in k]
        disc = Discriminator(state["mean"].shape[0], dims)
        disc.load_state_dict(state)
        disc.eval()
    return model, disc, info
