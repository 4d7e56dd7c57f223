"""Reward terms: bounded in [0, 1], 1 on perfect tracking, the right value on known errors."""

from __future__ import annotations

import numpy as np
import pytest

from e2h.control import rewards as R
from e2h.control.settings import RewardSettings

SCALES = RewardSettings().scales


def _state(rng, n=20, k=13):
    return dict(q=rng.normal(size=n), qd=rng.normal(size=n), kp=rng.normal(size=(k, 3)),
                root=rng.normal(size=3), quat=np.array([1.0, 0, 0, 0]))


def test_terms_are_bounded_on_random_states():
    rng = np.random.default_rng(0)
    for _ in range(50):
        a, b = _state(rng), _state(rng)
        scale = 10 ** rng.uniform(-3, 3)
        terms = R.tracking_terms(a["q"], b["q"], a["qd"], b["qd"], a["kp"], b["kp"], a["root"],
                                 b["root"], a["quat"], b["quat"], {k: scale for k in SCALES})
        terms |= R.regulariser_terms(rng.normal(size=20), rng.normal(size=20), a["qd"],
                                     100 * a["qd"], 200 * rng.normal(size=20), np.full(20, 50.0),
                                     {k: scale for k in SCALES})
        assert set(terms) == set(R.TERMS)
        assert all(0.0 <= v <= 1.0 for v in terms.values())


def test_perfect_tracking_and_still_robot_score_one():
    rng = np.random.default_rng(1)
    s = _state(rng)
    terms = R.tracking_terms(s["q"], s["q"], s["qd"], s["qd"], s["kp"], s["kp"], s["root"],
                             s["root"], s["quat"], s["quat"], SCALES)
    assert terms == pytest.approx({k: 1.0 for k in R.TRACKING_TERMS})
    zeros = np.zeros(20)
    regs = R.regulariser_terms(zeros, zeros, zeros, zeros, zeros, np.ones(20), SCALES)
    assert regs == pytest.approx({k: 1.0 for k in R.REGULARISER_TERMS})


def test_known_errors_give_the_exponential():
    n = 20
    q_ref = np.zeros(n)
    q = q_ref.copy()
    q[3] = 0.2                                   # one joint off by 0.2 rad
    kp_ref = np.zeros((13, 3))
    kp = kp_ref.copy()
    kp[:, 0] = 0.05                              # every keypoint 5 cm forward...
    root = np.array([0.05, 0.0, 0.0])           # ...and the root too: relative error is zero
    root_ref = np.zeros(3)
    turn_z = np.array([np.cos(0.05), 0, 0, np.sin(0.05)])   # 0.1 rad about z
    terms = R.tracking_terms(q, q_ref, np.zeros(n), np.zeros(n), kp, kp_ref, root, root_ref,
                             turn_z, np.array([1.0, 0, 0, 0]), SCALES)
    assert terms["joint_pos"] == pytest.approx(np.exp(-SCALES["joint_pos"] * 0.04))
    assert terms["keypoints"] == pytest.approx(np.exp(-SCALES["keypoints"] * 0.0))
    assert terms["root"] == pytest.approx(np.exp(-SCALES["root"] * (0.0025 + 0.1 * 0.01)))
    a = np.zeros(n)
    a[0] = 0.3
    regs = R.regulariser_terms(a, np.zeros(n), np.full(n, 0.5), np.zeros(n), np.full(n, 10.0),
                               np.full(n, 100.0), SCALES)
    assert regs["action_rate"] == pytest.approx(np.exp(-SCALES["action_rate"] * 0.3))
    assert regs["joint_vel_reg"] == pytest.approx(np.exp(-SCALES["joint_vel_reg"] * n * 0.25))
    assert regs["torque"] == pytest.approx(np.exp(-SCALES["torque"] * np.sqrt(n * 0.01)))


def test_style_reward_is_amps_least_squares_reward():
    d = np.array([1.0, 0.0, -1.0, -3.0, 3.0, 2.0])
    np.testing.assert_allclose(R.style_reward(d), [1.0, 0.75, 0.0, 0.0, 0.0, 0.75])


def test_weighted_sum_rejects_unknown_terms():
    assert R.weighted_sum({"joint_pos": 0.5, "torque": 1.0}, {"joint_pos": 2.0}) == 1.0
    with pytest.raises(ValueError, match="unknown reward terms"):
        R.weighted_sum({"joint_pos": 0.5}, {"joint_posture": 1.0})
