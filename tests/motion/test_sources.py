"""What the DAG knows at build time: clip sources, batches and generated clip names."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from e2h.config import ConfigError, load_config
from e2h.errors import E2HInputError
from e2h.motion.settings import GenerateSettings, MotionSettings
from e2h.motion.sources import (
    batch_clips,
    clip_batches,
    generated_names,
    motion_clips,
    recorded_clips,
)
from e2h.settings import from_config


def test_generated_names_follow_the_keywords_and_clips_per_keyword():
    config = load_config(overrides={"preset": "tiny", "motion": {"generate":
                                                                 {"clips_per_keyword": 2}}})
    words = config["motion"]["synth"]["keywords"]
    assert generated_names(config) == [f"{w}_{k}" for w in words for k in (0, 1)]


def test_synthetic_clips_and_their_batches(tmp_path):
    config = load_config(overrides={"preset": "tiny"})
    clips = motion_clips(config, tmp_path)
    assert all(c.kind == "amass" and c.path.parent == tmp_path for c in clips.values())
    assert {c.keyword for c in clips.values()} == set(config["motion"]["synth"]["keywords"])
    batches = clip_batches(clips, 4)
    assert list(batches) == [f"b{i:03d}" for i in range(len(batches))]
    assert sum(batches.values(), []) == sorted(clips)
    assert batch_clips(clips, 4, "b001", tmp_path) == batches["b001"]
    with pytest.raises(E2HInputError, match=r"--batch: 'b099' is not a batch of this config"):
        batch_clips(clips, 4, "b099", tmp_path)


def test_recorded_sources_name_the_missing_key(tmp_path):
    with pytest.raises(ConfigError, match=r"motion.amass_root: required"):
        recorded_clips(MotionSettings(source="amass"))
    with pytest.raises(ConfigError, match=r"motion.bvh_index: .*INDEX.tsv does not exist"):
        recorded_clips(MotionSettings(source="bvh", bvh_root=str(tmp_path)))
    (tmp_path / "INDEX.tsv").write_text("file\tkeyword\na b.bvh\twalking\nc.bvh\trunning\n")
    clips = recorded_clips(MotionSettings(source="bvh", bvh_root=str(tmp_path),
                                          keywords=("walking",)))
    assert list(clips) == ["a-b"] and clips["a-b"].path == tmp_path / "a b.bvh"


def test_settings_take_the_config_values():
    config = load_config(overrides={"preset": "tiny"})
    motion = from_config(MotionSettings, config)
    assert motion.batch_size == config["motion"]["batch_size"]
    assert motion.retarget.ik_iterations == config["motion"]["retarget"]["ik_iterations"]
    assert from_config(GenerateSettings, config) == motion.generate


def test_dag_build_helpers_load_no_heavy_library():
    """motion.smk and common.smk import these at DAG build."""
    code = ("import sys, e2h.motion.sources, e2h.motion.settings; "
            "print(','.join(m for m in ('torch', 'mujoco', 'mne', 'matplotlib', 'mlflow') "
            "if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == ""


MOTION = Path(__file__).resolve().parents[2] / "src" / "e2h" / "motion"
GENERATION_IMPORTS = ("from e2h.motion.generate", "import e2h.motion.generate")


@pytest.mark.parametrize("package", ["retarget", "judge"])
def test_retarget_and_judge_do_not_import_generation(package):
    """Inside the stage, generation sits on top: it uses retargeting and the judge, never the
    reverse (so the judge stays an independent evaluator)."""
    offenders = [f"{path.relative_to(MOTION)}: {line.strip()}"
                 for path in sorted((MOTION / package).glob("*.py"))
                 for line in path.read_text().splitlines()
                 if line.lstrip().startswith(GENERATION_IMPORTS)]
    assert offenders == []
