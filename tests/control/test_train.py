"""A tiny-budget PPO+AMP policy trains, saves (SB3 zip), loads and runs; feasibility; releases."""

from __future__ import annotations

import json

import numpy as np
import pytest
from stable_baselines3 import PPO

from e2h.cli import main
from e2h.control.env import TienKungEnv
from e2h.control.evaluate import dtw_distance, evaluate, per_keyword
from e2h.control.feasibility import make_feasible, save_feasible
from e2h.control.observation import observation_spec
from e2h.control.policy import NormalizedPolicy, load_obs_norm, load_policy
from e2h.control.reference import load_reference
from e2h.control.release import check_release
from e2h.control.settings import ControlSettings, EnvSettings
from e2h.control.train import train_policy
from e2h.errors import E2HInputError
from e2h.robot.model import RobotModel
from e2h.robot.spec import robot_spec_from_config, tienkung_lite
from e2h.settings import from_config

TINY = {"seed": 5, "robot": {},
        "vocabulary": {"words": ["waving", "clapping"], "subset6": ["waving", "clapping"]},
        "control": {"keywords": ["waving"],
                    "ppo": {"total_timesteps": 256, "n_envs": 2, "n_steps": 64,
                            "batch_size": 64, "n_epochs": 1, "net_arch": [32, 32]},
                    "amp": {"hidden": [32, 32], "batch_size": 64, "epochs": 1},
                    "feasibility": {"passes": 2}}}
CONTROL = from_config(ControlSettings, TINY)
SPEC = tienkung_lite()


def _train(config, clips, expert, out, **kwargs):
    return train_policy(from_config(ControlSettings, config), SPEC, config["seed"], clips,
                        expert, out, **kwargs)


def test_feasibility_keeps_an_executed_slow_motion(wave_clips, tmp_path):
    sim = RobotModel.load(tienkung_lite(), 0.005)
    ref = load_reference(wave_clips[0], sim, 0.02)
    result = make_feasible(sim, ref, CONTROL.feasibility, CONTROL.env)
    assert result.survived and result.metrics["open_loop_survived"]
    assert result.metrics["kept_frames"] == ref.n_frames
    assert 0.0 < result.metrics["joint_rmse_rad"] < 0.1
    assert [p["alpha"] for p in result.metrics["passes"]] == [1.0, 0.0]
    save_feasible(result, tmp_path / "waving_00.npz", "tienkung_lite")
    again = load_reference(tmp_path / "waving_00.npz", sim, 0.02)
    np.testing.assert_allclose(again.qpos, result.qpos)


def test_tiny_policy_trains_saves_loads_and_runs(wave_clips, tmp_path):
    sim = RobotModel.load(tienkung_lite(), 0.005)
    feasible = []
    for clip in wave_clips:
        result = make_feasible(sim, load_reference(clip, sim, 0.02), CONTROL.feasibility,
                               CONTROL.env)
        feasible.append(tmp_path / f"feasible_{clip.name}")
        save_feasible(result, feasible[-1], "tienkung_lite")
    summary = _train(TINY, wave_clips, feasible, tmp_path / "policy")
    assert summary["timesteps"] >= 256 and summary["amp"] and summary["expert_source"] == "feasible"
    assert summary["amp_history"] and np.isfinite(summary["amp_history"][-1]["disc_loss"])
    # observations are standardised with the running statistics saved beside the zip
    norm = load_obs_norm(tmp_path / "policy" / "obs_norm.npz")
    assert norm["mean"].shape == (TienKungEnv().observation_space.shape[0],)
    assert float(norm["count"]) >= 256 and (norm["var"] > 0).all()
    model = NormalizedPolicy(PPO.load(tmp_path / "policy" / "policy.zip", device="cpu"), norm)
    env = TienKungEnv(clip_paths=wave_clips)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    raw_action, _ = model.model.predict(obs, deterministic=True)
    assert not np.allclose(action, raw_action)      # the normalisation is applied, not skipped
    assert action.shape == (20,)
    rows = evaluate(env.references, CONTROL, SPEC, policy=model,
                    episodes=1, seed=1, randomize=False)
    table = per_keyword(rows)
    assert {(r["controller"], r["keyword"]) for r in table} == {
        (c, k) for c in ("open_loop", "policy") for k in ("waving", "clapping", "all")}
    base = next(r for r in table if r["controller"] == "open_loop" and r["keyword"] == "all")
    assert base["fall_rate"] == 0.0 and base["action_rate"] == 0.0
    assert 0 < base["peak_torque_ratio"] < 1
    # a release made from it has a manifest that the loader accepts for this config
    (tmp_path / "eval.json").write_text(json.dumps({"table": table}))
    assert main(["control", "release", "--config-json", json.dumps(TINY), "--policy-dir",
                 str(tmp_path / "policy"), "--eval", str(tmp_path / "eval.json"), "--out-dir",
                 str(tmp_path / "release"), "--command", "pytest"]) == 0
    loaded, disc, manifest = load_policy(tmp_path / "release", SPEC, CONTROL.env, release=True)
    assert manifest["timesteps"] == summary["timesteps"] and disc is not None
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], action)
    # resuming starts from the saved weights (same action before any new update)
    from e2h.control.train import build_model, make_vec_env

    venv = make_vec_env(env.references, CONTROL, SPEC, 1, seed=0)
    resumed = build_model(venv, CONTROL, 0, None)
    resumed.set_parameters(str(tmp_path / "policy" / "policy.zip"), device="cpu")
    np.testing.assert_allclose(resumed.predict(model.normalize(obs), deterministic=True)[0],
                               action, atol=1e-6)
    venv.close()


def test_checkpoint_wall_budget_and_resume(wave_clips, tmp_path):
    config = TINY | {"control": TINY["control"] | {
        "amp": TINY["control"]["amp"] | {"enabled": False},
        "ppo": TINY["control"]["ppo"] | {"checkpoint_every": 128, "total_timesteps": 512}}}
    first = _train(config | {"control": config["control"] | {"ppo": config["control"][
        "ppo"] | {"max_wall_s": 1e-6}}}, wave_clips, [], tmp_path / "p")
    # the wall budget stops it during the first rollout: no update, nothing checkpointed yet
    assert first["stopped_at_wall_budget"] and first["timesteps"] < 512
    full = _train(config, wave_clips, [], tmp_path / "p")
    assert not full["stopped_at_wall_budget"] and full["timesteps"] == 512
    checkpoint = tmp_path / "p" / "checkpoint"
    done = json.loads((checkpoint / "curve.json").read_text())
    assert done["timesteps"] == 512 and len(done["curve"]) == 4
    assert (checkpoint / "obs_norm.npz").is_file() and (checkpoint / "policy.zip").is_file()
    # resuming a finished run trains nothing more; a larger total continues from its step count
    again = _train(config, wave_clips, [], tmp_path / "q", resume_from=checkpoint)
    assert again["timesteps"] == 512 and again["resumed_from"] == str(checkpoint)
    more = _train(config | {"control": config["control"] | {"ppo": config["control"][
        "ppo"] | {"total_timesteps": 768}}}, wave_clips, [], tmp_path / "r",
        resume_from=checkpoint)
    assert more["timesteps"] == 768 and len(more["curve"]) == 6
    assert [r["timesteps"] for r in more["curve"]] == [128.0 * k for k in range(1, 7)]
    a = load_obs_norm(checkpoint / "obs_norm.npz")
    b = load_obs_norm(tmp_path / "r" / "obs_norm.npz")
    assert float(b["count"]) >= float(a["count"]) + 256     # the statistics carried on


def test_check_references_command_writes_the_table_and_logs(wave_clips, tmp_path, mlflow_uri):
    from e2h.tracking import find_runs

    out = tmp_path / "physics.tsv"
    assert main(["control", "check-references", "--config-json", json.dumps(TINY), "--clips",
                 *map(str, wave_clips), "--out", str(out), "--out-json",
                 str(tmp_path / "physics.json")]) == 0
    lines = out.read_text().splitlines()
    assert lines[0].startswith("clip\tkeyword") and len(lines) == 3
    assert all(line.endswith("\tok") for line in lines[1:])
    runs = find_runs(TINY, stage="check_references")
    assert len(runs) == 1 and runs[0].data.metrics["clips_over_torque_limit"] == 0.0


def test_dtw_forgives_lag_but_not_wrong_motion():
    t = np.linspace(0, 2 * np.pi, 80)
    ref = np.stack([np.sin(t), np.cos(t)], axis=1)
    lagged = np.stack([np.sin(t - 0.4), np.cos(t - 0.4)], axis=1)
    lagged[:10] = ref[0]
    still = np.zeros_like(ref)                 # standing still while the reference circles
    framewise = np.mean(np.linalg.norm(lagged - ref, axis=1))
    assert dtw_distance(lagged, ref) < 0.3 * framewise
    assert dtw_distance(still, ref) == pytest.approx(1.0)
    assert dtw_distance(ref, ref) == 0.0


def test_mismatched_release_is_refused(tmp_path):
    spec = observation_spec(EnvSettings(), "tienkung_lite", 20)
    manifest = {"robot": "tienkung_lite", "obs_spec": spec, "command": "e2h control train",
                "commit": "abc", "config_hash": "x", "timesteps": 1, "eval": []}
    path = tmp_path / "manifest.json"
    path.write_text(json.dumps(manifest))
    assert check_release(path, "tienkung_lite", spec)["commit"] == "abc"
    path.write_text(json.dumps(manifest | {"robot": "h1"}))
    with pytest.raises(E2HInputError, match="manifest.json: robot: release is for 'h1'"):
        check_release(path, "tienkung_lite", spec)
    path.write_text(json.dumps(manifest | {"obs_spec": spec | {"ref_horizon": [1, 3]}}))
    with pytest.raises(E2HInputError, match=r"obs_spec\.ref_horizon"):
        check_release(path, "tienkung_lite", spec)
    path.write_text(json.dumps({"robot": "tienkung_lite"}))
    with pytest.raises(E2HInputError, match="obs_spec: missing"):
        check_release(path, "tienkung_lite", spec)


class _RecordingJudge:
    """Stands in for e2h.motion.judge.Judge (names, keywords, judge()) to test the plumbing."""

    names = ("left_knee", "pelvis")
    keywords = ("waving", "clapping")

    def __init__(self):
        self.seen = []

    def judge(self, points):
        self.seen.append(points)
        return np.zeros(4), np.array([0.7, 0.3])


def test_judge_verdict_resamples_reorders_and_scores():
    from e2h.control.evaluate import judge_verdict

    judge = _RecordingJudge()
    names = ("pelvis", "head", "left_knee")
    t = np.arange(51) * 0.02                                  # 1 s at the 50 Hz policy rate
    keypoints = np.stack([np.stack([t, t, t], 1) * (k + 1) for k in range(3)], axis=1)
    assert judge_verdict(judge, keypoints, names, 0.02, "waving") == (1.0, 0.7)
    assert judge_verdict(judge, keypoints, names, 0.02, "clapping") == (0.0, pytest.approx(0.3))
    points = judge.seen[0]
    assert points.shape == (31, 2, 3)                         # 30 fps, the judge's joint order
    np.testing.assert_allclose(points[:, 0, 0], 3 * np.arange(31) / 30)    # left_knee = 3 t
    np.testing.assert_allclose(points[:, 1, 0], np.arange(31) / 30)        # pelvis = t
    assert judge_verdict(judge, keypoints[:5], names, 0.02, "waving") == (0.0, 0.0)  # too short
    assert all(np.isnan(judge_verdict(judge, keypoints, names, 0.02, "jumping")))


def test_full_preset_is_the_default_data_with_the_full_control_budget():
    from e2h.config import load_config

    default = load_config(overrides={"preset": "default"})
    full = load_config(overrides={"preset": "full"})
    # what a policy trains on is the same: the words, the robot, the motion library and its
    # retargeting (full differs in the control budget, the generation models' budget and the
    # EEG signal, which no control rule reads)
    trained_on = ("vocabulary", "robot", "seed")
    assert {k: full[k] for k in trained_on} == {k: default[k] for k in trained_on}
    library = [k for k in default["motion"] if k not in ("tokenizer", "lm", "judge", "model")]
    assert {k: full["motion"][k] for k in library} == {k: default["motion"][k] for k in library}
    assert {k: v for k, v in full.items() if k not in ("control", "preset", "synth", "motion")
            } == {k: v for k, v in default.items()
                  if k not in ("control", "preset", "synth", "motion")}
    ppo = full["control"]["ppo"]
    assert ppo["max_wall_s"] and ppo["checkpoint_every"] and ppo["normalize_obs"]
    assert ppo["total_timesteps"] > 50 * default["control"]["ppo"]["total_timesteps"]
    # the observation/action spec a release is checked against is the same in both
    assert full["control"]["env"] == default["control"]["env"]


def test_committed_release_matches_the_default_config_and_needs_its_obs_statistics(tmp_path):
    """The release the default DAG evaluates loads for the default config (same robot and
    observation spec) and acts on raw observations; without its obs_norm.npz it is refused."""
    import shutil

    from e2h.config import REPO_ROOT, load_config

    release = REPO_ROOT / "resources" / "policies" / "multi"
    config = load_config(overrides={"preset": "default"})
    spec = robot_spec_from_config(config)
    env_settings = from_config(ControlSettings, config).env
    policy, disc, manifest = load_policy(release, spec, env_settings, release=True)
    assert manifest["obs_normalized"] and disc is not None and policy.norm is not None
    env = TienKungEnv()
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step(policy.predict(obs, deterministic=True)[0])
    copy = tmp_path / "multi"
    copy.mkdir()
    for name in ("manifest.json", "policy.zip"):
        shutil.copy2(release / name, copy / name)
    with pytest.raises(E2HInputError, match=r"manifest\.json: obs_normalized: .*obs_norm\.npz"):
        load_policy(copy, spec, env_settings, release=True)


def test_feasible_and_evaluate_commands_write_their_tables_and_log(wave_clips, tmp_path,
                                                                   mlflow_uri):
    from e2h.tracking import find_runs

    summary = tmp_path / "feasible_summary.tsv"
    assert main(["control", "feasible-references", "--config-json", json.dumps(TINY),
                 "--clips", *map(str, wave_clips), "--out-dir", str(tmp_path / "feasible"),
                 "--summary", str(summary)]) == 0
    assert summary.read_text().splitlines()[0].startswith("clip\tkeyword\tn_frames\tsurvived")
    assert sorted(p.name for p in (tmp_path / "feasible").iterdir()) == sorted(
        p.name for p in wave_clips)
    run = find_runs(TINY, stage="feasible_references")[0]
    assert run.data.params["passes"] == "2" and run.data.metrics["survival_fraction"] == 1.0
    # without a policy folder: the open-loop baseline and the whole-body controller
    assert main(["control", "evaluate", "--config-json", json.dumps(TINY), "--name", "multi",
                 "--clips", *map(str, wave_clips), "--seen", "--out",
                 str(tmp_path / "eval.json"), "--table", str(tmp_path / "eval.tsv")]) == 0
    evaluation = json.loads((tmp_path / "eval.json").read_text())
    assert {r["controller"] for r in evaluation["table"]} == {"open_loop", "wbc"}
    assert len(evaluation["episodes"]) == 2 * 2 * 2      # controllers × clips × episodes
    assert all(line.endswith("\tseen") for line in
               (tmp_path / "eval.tsv").read_text().splitlines()[1:])
    run = find_runs(TINY, stage="evaluate_policy")[0]
    assert run.data.params["clips"] == "waving_00,clapping_00"
    assert run.data.metrics["open_loop.all.fall_rate"] == 0.0
