"""End to end through the snakemake CLI: the tiny preset, the real BIDS recording, bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from e2h.config import load_config
from e2h_testing import REPO

DEFAULT_DECODERS = load_config()["decoder"]["decoders"]

pytestmark = pytest.mark.slow


def _env(tmp_path: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
    env.pop("MLFLOW_TRACKING_URI", None)
    env["MPLBACKEND"] = "Agg"
    return env


def snakemake(workdir: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "Snakefile"),
           "--directory", str(workdir), "--cores", "2", *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=_env(workdir), timeout=1200)


def _eeg_targets(subjects, synthetic=True) -> list[str]:
    """The EEG side of `all` (the motion side has tests of its own)."""
    table = ["results/eeg/preprocess_validation.tsv"] if synthetic else []
    return [f"results/reports/sub-{s}.html" for s in subjects] + table


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("tiny")
    done = snakemake(workdir, *_eeg_targets(["01", "02"]), "--config", "preset=tiny")
    assert done.returncode == 0, done.stderr[-3000:]
    return workdir


def _active_runs(workdir: Path, **tags):
    from e2h.tracking import find_runs

    config = {"results_dir": str(workdir / "results")}
    return find_runs(config, **tags)


def test_tiny_workflow_outputs(tiny_run):
    oracle = pd.read_csv(tiny_run / "resources/synth_eeg/derivatives/synth/oracle_accuracy.tsv",
                         sep="\t", dtype={"subject": str})
    assert sorted(oracle["subject"].unique()) == ["01", "02"]
    assert set(oracle["vocab"].astype(str)) == {"6", "24"}
    html = (tiny_run / "results/reports/sub-01.html").read_text()
    for section in ("Power spectrum", "Evoked per keyword", "Time–frequency",
                    "Injected artefacts", "Oracle accuracy", "PSD before / after",
                    "ICA components", "Artefact metrics per run"):
        assert section in html
    for rule in ("synthesize_eeg", "dataset_report", "subject_report"):
        assert (tiny_run / "logs" / rule / "sub-01.log").is_file()
        assert (tiny_run / "benchmarks" / rule / "sub-01.tsv").is_file()


def test_tiny_workflow_tracks_one_run_per_rule_and_wildcards(tiny_run):
    assert len(_active_runs(tiny_run, stage="synthesize_eeg")) == 2
    assert len(_active_runs(tiny_run, stage="report")) == 2
    done = snakemake(tiny_run, *_eeg_targets(["01", "02"]), "--forcerun", "dataset_report",
                     "--config", "preset=tiny")
    assert done.returncode == 0, done.stderr[-3000:]
    runs = _active_runs(tiny_run, stage="data_report")
    assert sorted(r.data.tags["subject"] for r in runs) == ["01", "02"]
    assert "oracle_vocab6_top1" in runs[0].data.metrics
    assert len(_active_runs(tiny_run, stage="report")) == 2


def test_rerun_is_a_no_op(tiny_run):
    done = snakemake(tiny_run, *_eeg_targets(["01", "02"]), "-n", "--config", "preset=tiny")
    assert done.returncode == 0
    assert "Nothing to be done" in done.stdout + done.stderr


def test_real_bids_workflow(tmp_path, eegbci_root):
    config = {"eeg": {"bids_root": str(eegbci_root),
                      "keyword_map": {"left_fist": "left_fist", "right_fist": "right_fist"}},
              "vocabulary": {"words": ["left_fist", "right_fist", "rest"],
                             "subset6": ["left_fist", "right_fist"]}}
    configfile = tmp_path / "eegbci.yaml"
    configfile.write_text(json.dumps(config))
    done = snakemake(tmp_path, *_eeg_targets(["001"], synthetic=False),
                     "results/eeg/accuracy_table.tsv", "--configfile", str(configfile))
    assert done.returncode == 0, done.stderr[-3000:]
    html = (tmp_path / "results/reports/sub-001.html").read_text()
    assert "PowerLineFrequency 60.0 Hz" in html
    manifest = json.loads((tmp_path / "results/data/sub-001/report/fragment.json").read_text())
    assert [i["title"] for i in manifest["items"]][:3] == ["Power spectrum (raw)",
                                                           "Trials per keyword",
                                                           "Evoked per keyword"]
    assert not (tmp_path / "resources").exists()
    labels = pd.read_csv(tmp_path / "results/eeg/sub-001/ica_labels.tsv", sep="\t")
    assert (labels["ica_band_hz"] == "1-72").all()  # 160 Hz cannot carry 100 Hz
    events = pd.read_csv(tmp_path / "results/eeg/sub-001/sub-001_clean_events.tsv", sep="\t")
    assert set(events["keyword"]) == {"left_fist", "right_fist"}
    assert set(events["task"]) == {"motorexecution", "motorimagery"}
    assert "Preprocessing" in html and "ICA components" in html
    # The decoders ran on the real recording, in the same folds, left vs right fist.
    table = pd.read_csv(tmp_path / "results/eeg/accuracy_table.tsv", sep="\t")
    assert set(table["decoder"]) == set(DEFAULT_DECODERS) and "oracle" not in set(table["decoder"])
    for decoder in DEFAULT_DECODERS:
        metrics = json.loads((tmp_path / f"results/eeg/sub-001/vocab-24/{decoder}/metrics.json")
                             .read_text())
        assert metrics["n_classes"] == 2 and metrics["chance_top1"] == 0.5
        assert metrics["n_trials"] == len(events)
    assert "Decoding" in html


def test_bad_config_is_one_clear_line(tmp_path):
    done = snakemake(tmp_path, "-n", "--config", "synth={eeg: {sfreq: 100}}")
    assert done.returncode != 0
    lines = [ln for ln in (done.stdout + done.stderr).splitlines() if "config key" in ln]
    assert lines == ["config key synth.eeg.sfreq: 100 is less than the minimum of 250"]


def test_missing_events_tsv_is_one_clear_line(tmp_path, synth_dataset):
    import shutil

    root = tmp_path / "bids"
    shutil.copytree(synth_dataset["root"], root)
    victim = next(root.rglob("*_events.tsv"))
    victim.unlink()
    config = json.dumps({"vocabulary": synth_dataset["config"]["vocabulary"], "eeg": {},
                         "report": {}, "results_dir": str(tmp_path / "results")})
    done = subprocess.run(
        [sys.executable, "-m", "e2h.cli", "data-report", "--config-json", config,
         "--subject", "01", "--bids-root", str(root), "--out", str(tmp_path / "frag")],
        capture_output=True, text=True, env=_env(tmp_path), timeout=300)
    assert done.returncode == 2
    errors = [ln for ln in done.stderr.splitlines() if "error:" in ln]
    assert errors == [f"e2h data-report: error: {victim}: events.tsv: missing (needed for "
                      f"{victim.name.replace('_events.tsv', '_eeg.vhdr')})"]
    assert not (tmp_path / "frag").exists()
