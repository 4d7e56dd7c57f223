"""Dry-run DAG tests through the Snakemake API: what `all` schedules for each configuration."""

from __future__ import annotations

import pytest
from snakemake_interface_common.exceptions import WorkflowError

from dag import dry_run_jobs, rule_counts

EEG_RULES = {"synthesize_eeg", "synthesize_eeg_dataset", "dataset_report", "preprocess_run",
             "clean_subject", "validate_preprocessing", "preprocessing_table", "decoding_report",
             "subject_report"}


def _eeg_rules(counts):
    return {k: v for k, v in counts.items() if k in EEG_RULES}


def test_default_dag(tmp_path):
    counts = rule_counts(dry_run_jobs(tmp_path))
    assert _eeg_rules(counts) == {"synthesize_eeg": 3, "synthesize_eeg_dataset": 1,
                                  "dataset_report": 3, "preprocess_run": 6, "clean_subject": 3,
                                  "validate_preprocessing": 3, "preprocessing_table": 1,
                                  "decoding_report": 3, "subject_report": 3}
    assert counts["all"] == 1
    assert counts["retarget"] > 0  # the motion stage is part of `all`
    # decoding: 3 subjects x 2 vocabularies x the configured decoders, one accuracy table
    assert counts["eeg_features"] == 3 and counts["accuracy_table"] == 1
    assert counts["decode"] == 3 * 2 * 7
    # motion generation: one training set, three models, one generation job, one evaluation
    for rule in ("motion_training_set", "train_motion_tokenizer", "train_motion_lm",
                 "train_motion_judge", "generate_motion", "evaluate_motion_generation"):
        assert counts[rule] == 1, rule


def test_tiny_dag_and_override_on_top_of_preset(tmp_path):
    jobs = dry_run_jobs(tmp_path, {"preset": "tiny", "synth": {"eeg": {"n_subjects": 4}}})
    subjects = sorted(w["subject"] for name, w in jobs if name == "synthesize_eeg")
    assert subjects == ["01", "02", "03", "04"]


def test_subject_selection(tmp_path):
    jobs = dry_run_jobs(tmp_path, {"preset": "tiny", "eeg": {"subjects": ["02"]}})
    assert sorted(w["subject"] for name, w in jobs if name == "subject_report") == ["02"]


def test_real_bids_dag_has_no_synthesis(tmp_path, eegbci_root):
    config = {"eeg": {"bids_root": str(eegbci_root),
                      "keyword_map": {"left_fist": "left_fist", "right_fist": "right_fist"}},
              "vocabulary": {"words": ["left_fist", "right_fist", "rest"],
                             "subset6": ["left_fist", "right_fist"]}}
    jobs = dry_run_jobs(tmp_path, config)
    counts = rule_counts(jobs)
    assert "synthesize_eeg" not in counts and "validate_preprocessing" not in counts
    assert counts["dataset_report"] == 1 and counts["subject_report"] == 1
    assert counts["decoding_report"] == 1
    runs = sorted(w["recording"] for name, w in jobs if name == "preprocess_run")
    assert runs == ["task-motorexecution_run-03", "task-motorexecution_run-07",
                    "task-motorimagery_run-04", "task-motorimagery_run-08"]


def test_bad_config_fails_at_dag_build(tmp_path):
    with pytest.raises(WorkflowError, match=r"config key synth\.eeg\.n_subjects"):
        dry_run_jobs(tmp_path, {"synth": {"eeg": {"n_subjects": -1}}})
