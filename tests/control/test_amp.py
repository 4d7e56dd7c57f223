"""AMP pieces: the discriminator separates separable data, the replay buffer, the relabelling."""

from __future__ import annotations

import numpy as np
import torch
from gymnasium import spaces

from e2h.control.amp import (
    AMPRolloutBuffer,
    Discriminator,
    ReplayBuffer,
    feature_stats,
    lsgan_loss,
    train_discriminator,
)


def test_discriminator_separates_separable_data():
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    expert = rng.normal(1.0, 0.5, size=(2000, 8)).astype(np.float32)
    policy = rng.normal(-1.0, 0.5, size=(2000, 8)).astype(np.float32)
    disc = Discriminator(8, (16, 16), *feature_stats(expert))
    opt = torch.optim.Adam(disc.parameters(), lr=3e-3)
    replay = ReplayBuffer(8, 1000, rng)
    replay.add(policy)
    before = lsgan_loss(disc, torch.as_tensor(expert), torch.as_tensor(policy), 0.0)[1]
    stats = train_discriminator(disc, opt, expert, replay, steps=150, batch_size=64,
                                grad_penalty=1.0, rng=rng)
    with torch.no_grad():
        d_e = disc(torch.as_tensor(expert)).mean().item()
        d_p = disc(torch.as_tensor(policy)).mean().item()
    assert d_e > 0.5 and d_p < -0.5, (d_e, d_p)
    assert stats["disc_loss"] < before["disc_loss"]
    assert disc.style(expert).mean() > 0.8 > 0.2 > disc.style(policy).mean()


def test_gradient_penalty_is_the_squared_input_gradient():
    disc = Discriminator(3, ())              # linear: D(x) = w·(x − μ)/σ + b
    with torch.no_grad():
        disc.head.weight[:] = torch.tensor([[1.0, -2.0, 2.0]])
    x = torch.zeros(4, 3)
    _, stats = lsgan_loss(disc, x, x, 1.0)
    assert abs(stats["grad_penalty"] - 9.0) < 1e-5


def test_replay_buffer_keeps_the_newest_samples():
    buf = ReplayBuffer(2, 5, np.random.default_rng(0))
    buf.add(np.arange(8, dtype=np.float32).reshape(4, 2))
    buf.add(np.full((3, 2), 9.0, np.float32))
    assert buf.size == 5
    assert sorted(buf.data[:, 0].tolist()) == [4.0, 6.0, 9.0, 9.0, 9.0]   # the newest 5
    assert set(buf.sample(50)[:, 0].tolist()) <= {4.0, 6.0, 9.0}


def test_style_reward_is_added_before_advantages():
    obs_space = spaces.Box(-1, 1, (2,), np.float32)
    act_space = spaces.Box(-1, 1, (1,), np.float32)
    buf = AMPRolloutBuffer(4, obs_space, act_space, gamma=1.0, gae_lambda=1.0, n_envs=1,
                           amp_dim=3)
    buf.style_fn = lambda pairs: pairs[:, 0]          # style = first feature
    buf.style_weight = 0.5
    for t in range(4):
        buf.amp_obs[t] = [[float(t), 0.0, 0.0]]
        buf.add(np.zeros((1, 2)), np.zeros((1, 1)), np.array([1.0]), np.array([t == 0]),
                torch.zeros(1), torch.zeros(1))
    buf.compute_returns_and_advantage(torch.zeros(1), np.array([False]))
    np.testing.assert_allclose(buf.rewards[:, 0], 1.0 + 0.5 * np.arange(4))
    # returns with gamma = lambda = 1, zero values: suffix sums of the mixed rewards
    np.testing.assert_allclose(buf.returns[:, 0], [7.0, 6.0, 4.5, 2.5])
