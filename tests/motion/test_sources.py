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
    resolved_sources,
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


def _legacy(motion: MotionSettings):
    return recorded_clips(resolved_sources(motion)[0])


def test_recorded_sources_name_the_missing_key(tmp_path):
    with pytest.raises(ConfigError, match=r"motion.amass_root: required"):
        _legacy(MotionSettings(source="amass"))
    with pytest.raises(ConfigError, match=r"motion.bvh_index: .*INDEX.tsv does not exist"):
        _legacy(MotionSettings(source="bvh", bvh_root=str(tmp_path)))
    (tmp_path / "INDEX.tsv").write_text("file\tkeyword\na b.bvh\twalking\nc.bvh\trunning\n")
    with pytest.raises(ConfigError, match=r"INDEX.tsv: row 2 file: .*a b.bvh does not exist"):
        _legacy(MotionSettings(source="bvh", bvh_root=str(tmp_path)))
    for name in ("a b.bvh", "c.bvh"):
        (tmp_path / name).write_text("")
    clips = _legacy(MotionSettings(source="bvh", bvh_root=str(tmp_path)))
    assert list(clips) == ["a-b", "c"] and clips["a-b"].path == tmp_path / "a b.bvh"
    assert clips["c"].provenance == {"source": tmp_path.name, "kind": "bvh", "file": "c.bvh",
                                     "content": "", "style": "", "split": ""}


# --- several sources ----------------------------------------------------------------------------

def _folder(root: Path, rows: list[tuple[str, str, str, str]]) -> Path:
    """A BVH folder with an INDEX.tsv of (file, content, style, keyword) rows (empty files)."""
    root.mkdir(parents=True, exist_ok=True)
    lines = ["file\tcontent\tstyle\tkeyword"] + ["\t".join(r) for r in rows]
    (root / "INDEX.tsv").write_text("\n".join(lines) + "\n")
    for row in rows:
        (root / row[0]).write_text("")
    return root


def _mixed(tmp_path: Path, **extra) -> dict:
    bandai = _folder(tmp_path / "bandai", [
        ("walk_happy_001.bvh", "walk", "happy", "walking"),
        ("walk_sad_001.bvh", "walk", "sad", "walking"),
        ("dash_sad_001.bvh", "dash", "sad", "running"),
        ("guide_sad_001.bvh", "guide", "sad", "")])
    cmu = _folder(tmp_path / "cmu", [("13_32_jumping.bvh", "", "", "jumping")])
    sources = [{"kind": "bvh", "name": "bandai", "root": str(bandai), "held_out": ["sad"]},
               {"kind": "bvh", "name": "cmu", "root": str(cmu), "held_out": "all"},
               {"kind": "synthetic"}]
    return load_config(overrides={"preset": "tiny", "motion": {"sources": sources, **extra}})


def test_recorded_clips_are_used_where_they_exist_and_synthetic_fills_the_rest(tmp_path):
    config = _mixed(tmp_path)
    clips = motion_clips(config, tmp_path / "synth")
    keywords = config["motion"]["synth"]["keywords"]
    recorded = {n: c for n, c in clips.items() if not c.synthetic}
    assert sorted(recorded) == ["bandai_dash_sad_001", "bandai_walk_happy_001",
                                "bandai_walk_sad_001", "cmu_13_32_jumping"]
    synthetic = {c.keyword for c in clips.values() if c.synthetic}
    assert synthetic == set(keywords) - {"walking", "running", "jumping"}
    assert all(c.path.parent == tmp_path / "synth" for c in clips.values() if c.synthetic)
    walk = recorded["bandai_walk_sad_001"]
    assert walk.provenance == {"source": "bandai", "kind": "bvh", "file": "walk_sad_001.bvh",
                               "content": "walk", "style": "sad", "split": "heldout"}
    assert recorded["bandai_walk_happy_001"].provenance["split"] == "train"
    assert recorded["cmu_13_32_jumping"].provenance["split"] == "heldout"


def test_content_keywords_replace_the_index_keyword(tmp_path):
    config = _mixed(tmp_path)
    config["motion"]["sources"][0]["content_keywords"] = {"walk": "dancing"}
    clips = motion_clips(config, tmp_path / "synth")
    bandai = {n: c.keyword for n, c in clips.items() if c.source == "bandai"}
    assert bandai == {"bandai_walk_happy_001": "dancing", "bandai_walk_sad_001": "dancing"}


@pytest.mark.parametrize(("row", "field"), [
    (("missing.bvh", "walk", "happy", "walking"), r"row 3 file: .*missing.bvh does not exist"),
    (("x.bvh", "fly", "happy", "flying"), r"row 3 keyword: 'flying' is no motion keyword"),
])
def test_a_bad_index_row_names_the_file_row_and_field(tmp_path, row, field):
    root = _folder(tmp_path / "b", [("ok.bvh", "walk", "happy", "walking"), row])
    if row[0] == "missing.bvh":
        (root / "missing.bvh").unlink()
    config = load_config(overrides={"preset": "tiny", "motion": {
        "sources": [{"root": str(root)}, {"kind": "synthetic"}]}})
    with pytest.raises(ConfigError, match=field) as err:
        motion_clips(config, tmp_path)
    assert str(root / "INDEX.tsv") in str(err.value) and "\n" not in str(err.value)


def test_sources_need_unique_names_and_roots(tmp_path):
    root = _folder(tmp_path / "b", [("ok.bvh", "walk", "happy", "walking")])
    with pytest.raises(ConfigError, match=r"two sources named 'b'"):
        motion_clips(load_config(overrides={"preset": "tiny", "motion": {
            "sources": [{"root": str(root)}, {"root": str(root)}]}}), tmp_path)
    with pytest.raises(ConfigError, match=r"motion.sources\[0\].root: required"):
        motion_clips(load_config(overrides={"preset": "tiny", "motion": {
            "sources": [{"kind": "bvh"}]}}), tmp_path)


def test_without_the_synthetic_source_a_word_without_recorded_clips_stops(tmp_path):
    root = _folder(tmp_path / "b", [("ok.bvh", "walk", "happy", "walking")])
    config = load_config(overrides={"preset": "tiny", "motion": {
        "sources": [{"root": str(root)}]}})
    with pytest.raises(ConfigError, match=r"vocabulary.motion: word .* has no motion; the motion "
                                          r"sources cover: walking"):
        motion_clips(config, tmp_path)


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
