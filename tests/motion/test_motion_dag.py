"""The motion stage's DAG: the README's own-motion examples build as written, the models are
installed or trained per motion.model, a missing release stops with one line."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from snakemake_interface_common.exceptions import WorkflowError

from dag import dry_run_jobs, rule_counts
from e2h_testing import CMU_BVH_ROOT, REPO, SHARED_DATA, readme_block

BANDAI_BVH_ROOT = SHARED_DATA / "bandai_bvh"


def test_readme_own_motion_example_builds_its_default_target_as_written(tmp_path):
    if not CMU_BVH_ROOT.is_dir():
        pytest.skip(f"CMU BVH clips not available at {CMU_BVH_ROOT}")
    config = yaml.safe_load(readme_block("my_motion.yaml"))
    assert config["motion"]["bvh_root"] == "../shared/data/cmu_bvh"
    config["motion"]["bvh_root"] = str(CMU_BVH_ROOT)
    counts = rule_counts(dry_run_jobs(tmp_path, config))
    assert "synthesize_motion" not in counts
    assert sum(n for name, n in counts.items() if name.startswith("import_motion_b")) == 1
    assert counts["install_motion_release"] == 1 and "train_motion_lm" not in counts
    assert counts["library_summary"] == 1 and counts["evaluate_motion_judge"] == 1


def test_readme_mocap_example_is_the_committed_sources_file():
    block = yaml.safe_load(readme_block("resources/motion/mocap_sources.yaml"))
    committed = yaml.safe_load((REPO / "resources/motion/mocap_sources.yaml").read_text())
    strip = [{k: v for k, v in s.items() if k != "licence"} for s in committed["motion"]["sources"]]
    assert block["motion"]["sources"] == strip


def test_the_mixed_mocap_library_builds_with_recorded_clips_first(tmp_path):
    if not (BANDAI_BVH_ROOT.is_dir() and CMU_BVH_ROOT.is_dir()):
        pytest.skip(f"Bandai / CMU BVH clips not available at {SHARED_DATA}")
    config = yaml.safe_load((REPO / "resources/motion/mocap_sources.yaml").read_text())
    for source in config["motion"]["sources"]:
        if "root" in source:
            source["root"] = str(SHARED_DATA / Path(source["root"]).name)
    counts = rule_counts(dry_run_jobs(tmp_path, config))
    # 156 Bandai clips with a keyword + 7 CMU + 2 synthetic clips of each of the 13 keywords
    # without recorded clips, in batches of 16
    assert sum(n for name, n in counts.items() if name.startswith("import_motion_b")) == 12
    assert counts["synthesize_motion"] == 1 and counts["install_motion_release"] == 1


def test_a_missing_motion_release_stops_the_dag_build_with_one_line(tmp_path):
    with pytest.raises(WorkflowError, match=r"config key motion\.model: release, but .* does "
                                            r"not exist \(use motion\.model: train"):
        dry_run_jobs(tmp_path, {"motion": {"model": "release", "release_dir": str(tmp_path)}})
