"""Distillation: behaviour cloning reproduces the optimiser's actions, DAgger labels the
student's states, the distilled policy is an ordinary policy folder that keeps the robot up on
its clip (no fine-tuning here: that is train_policy, tested in test_train.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from e2h.control.distill import Student, distill_policy, expert_data
from e2h.control.evaluate import evaluate
from e2h.control.experts import optimise_references
from e2h.control.policy import load_policy
from e2h.control.reference import load_references
from e2h.control.settings import ControlSettings, DistillSettings, OptimiserSettings, PpoSettings
from e2h.robot.model import RobotModel
from e2h.robot.spec import tienkung_lite


@pytest.fixture(scope="module")
def distilled(tmp_path_factory, clip_writer):
    root = tmp_path_factory.mktemp("distill")
    clip = clip_writer(root / "waving_00.npz", seconds=1.0, arm_amplitude=0.5)
    settings = ControlSettings(
        optimiser=OptimiserSettings(horizon_s=0.3, n_knots=3, samples=6),
        distill=DistillSettings(bc_epochs=60, dagger_rounds=1, dagger_episodes=1,
                                dagger_epochs=20, dagger_max_s=0.3, finetune_timesteps=0),
        ppo=PpoSettings(n_envs=1, n_steps=64, batch_size=64, net_arch=(64, 64)))
    optimise_references([clip], tienkung_lite(), settings, 5, None, root / "opt",
                        root / "opt.tsv")
    experts = [root / "opt" / "waving_00.npz"]
    summary = distill_policy(settings, tienkung_lite(), 5, [clip], experts, root / "policy")
    return root, clip, experts, settings, summary


def test_behaviour_cloning_fits_the_optimiser(distilled):
    root, _, experts, _, summary = distilled
    info = summary["distill"]
    assert info["bc_pairs"] == len(expert_data(experts)[0])
    assert info["bc_loss"][-1] < 0.5 * info["bc_loss"][0]
    dagger = info["dagger"][0]
    assert dagger["labels"] > 0 and dagger["pairs"] == info["bc_pairs"] + dagger["labels"]
    assert set(dagger["student_fall_rate"]) == {"waving_00"}
    assert (root / "policy" / "distilled" / "policy.zip").is_file()
    saved = json.loads((root / "policy" / "train.json").read_text())
    assert saved["obs_normalized"] and saved["distill"]["dagger"][0]["round"] == 0


def test_distilled_policy_is_a_policy_folder_that_stays_up(distilled):
    root, clip, experts, settings, _ = distilled
    spec = tienkung_lite()
    policy, _, _ = load_policy(root / "policy", spec, settings.env, release=False)
    obs, actions = expert_data(experts)
    predicted = np.array([policy.predict(o)[0] for o in obs])
    assert np.abs(predicted - np.clip(actions, -1, 1)).mean() < 0.2
    robot = RobotModel.load(spec, settings.env.sim_dt)
    refs = load_references([clip], robot, settings.env.policy_dt)
    rows = evaluate(refs, settings, spec, policy=policy, episodes=1, randomize=False)
    mine = [r for r in rows if r["controller"] == "policy"]
    assert mine[0]["fall"] == 0.0


def test_student_normalisation_matches_the_saved_statistics(distilled):
    root, _, experts, _, _ = distilled
    norm = np.load(root / "policy" / "distilled" / "obs_norm.npz")
    obs, _ = expert_data(experts)
    np.testing.assert_allclose(norm["mean"], obs.mean(axis=0), rtol=1e-5, atol=1e-6)
    student = Student(None, norm["mean"], norm["var"], float(norm["count"]), 0)
    z = student.normalize(obs)
    assert np.abs(z).max() <= 10.0 and abs(float(z.mean())) < 0.5
