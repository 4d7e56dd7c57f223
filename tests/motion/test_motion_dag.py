"""The motion stage's DAG: the README's own-motion example builds as written (with the
committed release), the models are installed or trained per motion.model, a missing release
stops with one line."""

from __future__ import annotations

import pytest
import yaml
from snakemake_interface_common.exceptions import WorkflowError

from dag import dry_run_jobs, rule_counts
from e2h_testing import CMU_BVH_ROOT, readme_block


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


def test_a_missing_motion_release_stops_the_dag_build_with_one_line(tmp_path):
    with pytest.raises(WorkflowError, match=r"config key motion\.model: release, but .* does "
                                            r"not exist \(use motion\.model: train"):
        dry_run_jobs(tmp_path, {"motion": {"release_dir": str(tmp_path)}})
