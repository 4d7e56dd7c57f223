"""The ``control`` config section merged over the defaults here (the schema holds the same
defaults and the descriptions; this copy lets library code and tests run on partial configs)."""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

DEFAULTS: dict[str, Any] = {
    "policy": "release",
    "release_dir": None,
    "keywords": None,
    "per_keyword": False,
    "train_variations": [0],
    "eval_variations": [1],
    "env": {
        "sim_dt": 0.005, "decimation": 4, "action_mode": "residual", "action_scale": 0.25,
        "ref_horizon": [1, 2, 5], "velocity_window": 10, "fall_height_m": 0.55,
        "max_tilt_deg": 60.0, "max_root_error_m": 0.6, "max_episode_s": 10.0,
        "init_noise": 0.02, "min_remaining_s": 0.5, "random_start": True,
    },
    "rewards": {
        "weights": {"joint_pos": 0.30, "joint_vel": 0.05, "keypoints": 0.20, "root": 0.15,
                    "action_rate": 0.05, "joint_vel_reg": 0.02, "joint_acc": 0.02,
                    "torque": 0.02},
        "scales": {"joint_pos": 2.0, "joint_vel": 0.02, "keypoints": 10.0, "root": 10.0,
                   "action_rate": 0.5, "joint_vel_reg": 0.005, "joint_acc": 1.0e-5,
                   "torque": 0.5},
    },
    "amp": {
        "enabled": True, "style_weight": 0.3, "hidden": [256, 256], "learning_rate": 1.0e-4,
        "grad_penalty": 5.0, "replay_size": 100000, "batch_size": 512, "epochs": 2,
        "weight_decay": 1.0e-4,
    },
    "ppo": {
        "total_timesteps": 20000, "n_envs": 2, "n_steps": 512, "batch_size": 256, "n_epochs": 5,
        "learning_rate": 3.0e-4, "gamma": 0.95, "gae_lambda": 0.95, "clip_range": 0.2,
        "ent_coef": 0.0, "net_arch": [256, 256], "log_std_init": -1.5, "vec_env": "dummy",
        "normalize_obs": True, "checkpoint_every": 0, "max_wall_s": None, "resume": False,
    },
    "randomization": {
        "enabled": False, "friction": [0.7, 1.3], "mass_scale": [0.9, 1.1],
        "motor_strength": [0.9, 1.1], "kp_scale": [0.9, 1.1], "obs_noise": 0.01,
        "push_interval_s": 4.0, "push_velocity": 0.3,
    },
    "feasibility": {"passes": 4, "root_kp": 2000.0, "root_kd": 200.0, "rot_kp": 400.0,
                    "rot_kd": 40.0, "ilc_gain": 0.5, "fall_margin_s": 0.3},
    "physics_check": {"friction": 1.0},
    "eval": {"episodes": 2, "randomize": True},
    "render": {"width": 320, "height": 240, "fps": 25, "max_seconds": 4.0},
}


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, value in (over or {}).items():
        if isinstance(value, Mapping) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def control_settings(config: Mapping[str, Any]) -> dict[str, Any]:
    """``config["control"]`` merged over :data:`DEFAULTS`."""
    return _merge(DEFAULTS, config.get("control") or {})


def seed_of(config: Mapping[str, Any], *salt: int) -> int:
    """A seed derived from ``config["seed"]`` and integer salts (stable across runs)."""
    import numpy as np

    return int(np.random.SeedSequence([int(config.get("seed", 0)), *salt]).generate_state(1)[0])
