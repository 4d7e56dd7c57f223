"""Reward terms, each in [0, 1], and their weighted sum.

Tracking (DeepMimic-style exponentials of squared errors against the reference frame):
``joint_pos`` exp(-k‖q − q̂‖²), ``joint_vel`` exp(-k‖q̇ − q̂̇‖²), ``keypoints`` exp(-k·mean‖(p − r) −
(p̂ − r̂)‖²) (keypoints relative to the root), ``root`` exp(-k(‖r − r̂‖² + 0.1·θ²)) with θ the root
orientation error angle.

Regularisers (the paper's): ``action_rate`` exp(-k‖aₜ − aₜ₋₁‖), ``joint_vel_reg`` exp(-k‖q̇‖²),
``joint_acc`` exp(-k‖q̈‖²), ``torque`` exp(-k‖τ/τ_max‖) (torques normalised by the effort limits).

Style (AMP): ``max(0, 1 − ¼(D(s, s′) − 1)²)`` — :func:`style_reward`, mixed in by
:mod:`e2h.control.amp` after the rollout, with weight ``amp.style_weight``.

``k`` per term is ``rewards.scales``; the weights ``rewards.weights``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

TRACKING_TERMS = ("joint_pos", "joint_vel", "keypoints", "root")
REGULARISER_TERMS = ("action_rate", "joint_vel_reg", "joint_acc", "torque")
TERMS = TRACKING_TERMS + REGULARISER_TERMS


def quat_angle(q1: np.ndarray, q2: np.ndarray) -> float:
    """Rotation angle (rad, in [0, π]) between two unit quaternions (wxyz)."""
    dot = min(1.0, abs(float(q1 @ q2)))
    return 2.0 * math.acos(dot)


def _sq(v: np.ndarray) -> float:
    v = np.ravel(v)
    return float(v @ v)


def tracking_terms(q, q_ref, qd, qd_ref, keypoints, keypoints_ref, root_pos, root_pos_ref,
                   root_quat, root_quat_ref, scales: Mapping[str, float]) -> dict[str, float]:
    kp = (keypoints - root_pos) - (keypoints_ref - root_pos_ref)
    angle = quat_angle(root_quat, root_quat_ref)
    return {
        "joint_pos": math.exp(-scales["joint_pos"] * _sq(q - q_ref)),
        "joint_vel": math.exp(-scales["joint_vel"] * _sq(qd - qd_ref)),
        "keypoints": math.exp(-scales["keypoints"] * _sq(kp) / len(kp)),
        "root": math.exp(-scales["root"] * (_sq(root_pos - root_pos_ref) + 0.1 * angle ** 2)),
    }


def regulariser_terms(action, prev_action, qd, qdd, torque, effort,
                      scales: Mapping[str, float]) -> dict[str, float]:
    tau = np.asarray(torque) / np.asarray(effort)
    return {
        "action_rate": math.exp(-scales["action_rate"] * math.sqrt(_sq(action - prev_action))),
        "joint_vel_reg": math.exp(-scales["joint_vel_reg"] * _sq(qd)),
        "joint_acc": math.exp(-scales["joint_acc"] * _sq(qdd)),
        "torque": math.exp(-scales["torque"] * math.sqrt(_sq(tau))),
    }


def weighted_sum(terms: Mapping[str, float], weights: Mapping[str, float]) -> float:
    unknown = set(weights) - set(TERMS)
    if unknown:
        raise ValueError(f"unknown reward terms in control.rewards.weights: {sorted(unknown)}")
    return float(sum(weights.get(k, 0.0) * v for k, v in terms.items()))


def style_reward(d: np.ndarray) -> np.ndarray:
    """AMP's least-squares style reward ``max(0, 1 − ¼(D − 1)²)`` (1 at D = 1, 0 at D ≤ −1)."""
    d = np.asarray(d, dtype=float)
    return np.maximum(0.0, 1.0 - 0.25 * (d - 1.0) ** 2)
