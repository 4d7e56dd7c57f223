"""The trajectory optimiser: it keeps the robot up on a slow clip and tracks it, its recorded
actions are the env's (replayed, they give the same trajectory), a diverging simulation is a
failed row and the next clip still runs, and the eval table puts its rows beside the others."""

from __future__ import annotations

import contextlib
import dataclasses
import json

import numpy as np
import pytest

from e2h.control.env import TienKungEnv
from e2h.control.evaluate import optimiser_rows
from e2h.control.experts import optimise_references
from e2h.control.reference import load_reference
from e2h.control.settings import ControlSettings, OptimiserSettings
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel
from e2h.robot.spec import tienkung_lite

SMALL = OptimiserSettings(horizon_s=0.3, n_knots=3, samples=6, iterations=1)


@pytest.fixture(scope="module")
def optimised(tmp_path_factory, clip_writer):
    root = tmp_path_factory.mktemp("optimiser")
    wave = clip_writer(root / "waving_00.npz", seconds=1.0, arm_amplitude=0.5)
    # a clip whose first frame spins the joints absurdly fast: the simulation blows up
    bad = RobotClip.load(wave)
    qvel = bad.qvel.copy()
    qvel[0, 6:] = 1.0e12
    bad = dataclasses.replace(bad, qvel=qvel, name="broken_00")
    bad.save(root / "broken_00.npz")
    settings = ControlSettings(optimiser=SMALL)
    with contextlib.chdir(root):            # MuJoCo logs the instability to MUJOCO_LOG.TXT here
        summary = optimise_references([root / "broken_00.npz", wave], tienkung_lite(),
                                      settings, seed=3, judge=None, out_dir=root / "out",
                                      table=root / "optimiser.tsv")
    return root, wave, settings, summary


def test_optimiser_keeps_a_slow_clip_up_and_tracks_it(optimised):
    root, _, _, summary = optimised
    rows = {r["clip"]: r for r in json.loads((root / "optimiser.json").read_text())["clips"]}
    wave = rows["waving_00"]
    assert wave["status"] == "ok" and not wave["fell"]
    assert wave["kp_err_cm"] < 3.0
    assert wave["cpu_s_per_clip_s"] > 0 and wave["physics_steps"] > 0
    assert summary["failed"] == 1.0


def test_diverged_run_is_a_failed_row(optimised):
    root, _, _, _ = optimised
    rows = {r["clip"]: r for r in json.loads((root / "optimiser.json").read_text())["clips"]}
    assert rows["broken_00"]["status"].startswith("failed: the simulation diverged")
    assert not (root / "out" / "broken_00.npz").exists()
    assert "failed" in (root / "optimiser.tsv").read_text()


def test_recorded_actions_replay_to_the_same_trajectory(optimised):
    root, wave, settings, _ = optimised
    executed = RobotClip.load(root / "out" / "waving_00.npz")
    actions = executed.extras["actions"]
    observations = executed.extras["observations"]
    assert executed.source == "optimised" and actions.shape == (executed.n_frames - 1, 20)
    assert np.abs(actions).max() <= 1.0
    robot = RobotModel.load(tienkung_lite(), settings.env.sim_dt)
    ref = load_reference(wave, robot, settings.env.policy_dt)
    env = TienKungEnv(references=[ref], settings=settings, randomize=False, random_start=False)
    obs, _ = env.reset(seed=0, options={"clip": 0, "frame": 0, "init_noise": 0.0})
    for t, action in enumerate(actions):
        np.testing.assert_allclose(obs, observations[t], atol=1e-6)
        obs, *_ = env.step(action)
        np.testing.assert_allclose(env.data.qpos, executed.qpos[t + 1], atol=1e-9)


def test_eval_rows_of_the_optimiser(optimised):
    root, _, _, _ = optimised
    rows = optimiser_rows(root / "optimiser.json", ["waving_00", "broken_00"])
    by_clip = {r["clip"]: r for r in rows}
    assert by_clip["waving_00"]["controller"] == "optimiser"
    assert by_clip["waving_00"]["fall"] == 0.0 and not by_clip["waving_00"]["randomized"]
    assert by_clip["broken_00"]["fall"] == 1.0 and np.isnan(by_clip["broken_00"]["kp_err_cm"])
    assert optimiser_rows(root / "optimiser.json", ["other_00"]) == []
