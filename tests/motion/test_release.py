"""Motion releases: made from trained models with their manifest, checked at DAG build,
installed into the run's model folder; a release that does not fit the run is refused with one
line naming what it lacks."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from e2h.config import ConfigError, load_config
from e2h.errors import E2HInputError
from e2h.motion.release import (
    DEFAULT_DIR,
    MODEL_FILES,
    check_release,
    install_release,
    make_release,
    read_manifest,
)
from e2h.motion.settings import MotionSettings, SourceSettings
from e2h.robot.spec import robot_spec_from_config
from e2h.settings import from_config

JOINTS = ["pelvis", "left_knee", "right_knee", "left_ankle", "right_ankle", "left_shoulder",
          "right_shoulder"]


def _models(folder: Path, keywords: list[str]) -> Path:
    folder.mkdir(parents=True)
    for model in ("tokenizer", "lm", "judge"):
        (folder / f"{model}.pt").write_bytes(b"weights of " + model.encode())
        summary = {"sizes": {"width": 8}, "training": {"steps": 3}, "train_seconds": 1.0}
        if model == "judge":
            summary |= {"keywords": keywords, "joints": JOINTS}
        (folder / f"{model}.json").write_text(json.dumps(summary))
    return folder


def _release(tmp_path: Path, keywords: list[str]) -> Path:
    data = tmp_path / "mocap"
    data.mkdir()
    (data / "LICENSE").write_text("\nAttribution-NonCommercial 4.0 International\n\n...")
    (data / "SOURCE.md").write_text("# some mocap\nterms here\n")
    models = _models(tmp_path / "model", keywords)
    evals = {}
    for name in ("generation", "judge_heldout"):
        evals[name] = tmp_path / f"{name}.json"
        evals[name].write_text(json.dumps({"rows": {"a": 1}}))
    table = tmp_path / "library_clips.tsv"
    table.write_text("clip\tsource\tsplit\nm_a\tmocap\ttrain\nm_b\tmocap\theldout\n"
                     "walking_00\tsynthetic\t\n")
    motion = MotionSettings(sources=(SourceSettings(kind="bvh", name="mocap", root=str(data),
                                                    held_out=("sad",)),
                                     SourceSettings(kind="synthetic", name="synthetic")))
    out = tmp_path / "release"
    manifest = make_release(models, evals, table, motion, "abc123", "snakemake ...", "f00",
                            out)
    assert sorted(p.name for p in out.iterdir()) == sorted([*MODEL_FILES, "manifest.json"])
    assert read_manifest(out / "manifest.json") == json.loads(json.dumps(manifest))
    return out


def test_a_release_records_command_commit_sources_licences_and_evals(tmp_path):
    manifest = read_manifest(_release(tmp_path, ["walking", "running"]) / "manifest.json")
    assert manifest["command"] == "snakemake ..." and manifest["commit"] == "f00"
    assert manifest["config_hash"] == "abc123" and manifest["keywords"] == ["walking", "running"]
    mocap, synthetic = manifest["sources"]
    assert mocap["licence"] == "Attribution-NonCommercial 4.0 International"
    assert mocap["terms"].startswith("# some mocap")
    assert (mocap["clips_train"], mocap["clips_heldout"], mocap["held_out"]) == (1, 1, ["sad"])
    assert synthetic["clips_unsplit"] == 1 and "synthetic" in synthetic["licence"]
    assert set(manifest["eval"]) == {"generation", "judge_heldout"}
    assert manifest["budget"]["judge"]["training"] == {"steps": 3}


def test_check_release_names_what_the_release_lacks(tmp_path):
    with pytest.raises(ConfigError, match=r"motion.model: release, but .*tokenizer.pt does not "
                                          r"exist \(use motion.model: train"):
        check_release(MotionSettings(release_dir=str(tmp_path)), ["walking"])
    release = _release(tmp_path, ["walking", "running"])
    motion = MotionSettings(release_dir=str(release))
    assert check_release(motion, ["walking"])["commit"] == "f00"
    with pytest.raises(ConfigError, match=r"knows no motion 'flying' \(its keywords: walking, "
                                          r"running\); use motion.model: train"):
        check_release(motion, ["walking", "flying"])


def test_install_copies_the_models_and_checks_the_robot(tmp_path):
    release = _release(tmp_path, ["walking"])
    model_dir = tmp_path / "results" / "model"
    install_release(release, model_dir, ["walking"], JOINTS + ["left_wrist"])
    for name in MODEL_FILES:
        assert (model_dir / name).read_bytes() == (release / name).read_bytes()
    with pytest.raises(E2HInputError, match=r"manifest.json: judge_joints: the robot has no "
                                            r"keypoints \['right_shoulder'\]"):
        install_release(release, tmp_path / "other", ["walking"], JOINTS[:-1])
    assert not (tmp_path / "other").exists()
    with pytest.raises(E2HInputError, match=r"manifest.json: keywords: no motion 'running'"):
        install_release(release, tmp_path / "other", ["running"], JOINTS)


def test_the_committed_release_fits_the_default_configuration():
    """The default (motion.model: release) generates every keyword of the 24-word vocabulary
    with the committed models, whose judge reads the default robot's keypoints."""
    config = load_config(overrides={})
    motion = from_config(MotionSettings, config)
    assert motion.model == "release"
    manifest = check_release(motion, config["vocabulary"]["words"])
    keypoints = set(robot_spec_from_config(config).keypoints)
    assert set(manifest["judge_joints"]) <= keypoints
    size = sum((DEFAULT_DIR / n).stat().st_size for n in MODEL_FILES)
    assert size < 8 * 2**20, f"the committed release is {size / 2**20:.1f} MB"
    licences = {s["name"]: s["licence"] for s in manifest["sources"]}
    assert "CC BY-NC 4.0" in licences["bandai"]
