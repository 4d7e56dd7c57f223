"""Scale-out: the SLURM profile dry-runs the paper preset with the expected jobs and resources,
and jobs log concurrently to an MLflow tracking server (`mlflow server` on loopback)."""

from __future__ import annotations

import math
import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections import Counter
from pathlib import Path

import pytest

from e2h_testing import REPO

# --- the SLURM profile ----------------------------------------------------------------------


def _dry_run_jobs(output: str) -> list[tuple[str, dict[str, str]]]:
    """(rule, resources) of every job a `snakemake -n` printed (its ``rule X:`` blocks)."""
    jobs = []
    for block in re.split(r"\n(?=\[[^\]]+\]\n(?:local)?rule )", output)[1:]:
        name = re.search(r"^(?:local)?rule (\S+):", block.split("\n", 1)[1]).group(1)
        line = re.search(r"^\s+resources: (.*)$", block, re.M)
        resources = dict(item.split("=", 1) for item in line.group(1).split(", ")) if line else {}
        jobs.append((name, resources))
    return jobs


@pytest.mark.slow  # a CLI dry run of the 376-job paper DAG
def test_slurm_profile_dry_runs_the_paper_preset(tmp_path):
    """`snakemake -n --workflow-profile workflow/profiles/slurm --config preset=paper` through
    the real executor plugin: job counts per rule follow the config, and every job carries
    the resources its sbatch request is made of (mem_mb, runtime, partition; gpu for decode)."""
    from e2h.config import load_config

    pytest.importorskip("snakemake_executor_plugin_slurm")
    done = subprocess.run(
        [sys.executable, "-m", "snakemake", "-n", "--snakefile", str(REPO / "Snakefile"),
         "--directory", str(tmp_path), "--workflow-profile",
         str(REPO / "workflow/profiles/slurm"), "--config", "preset=paper"],
        capture_output=True, text=True, timeout=900, cwd=REPO,
        env={**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}"
                                   f"{os.environ['PATH']}"})
    output = done.stdout + done.stderr
    assert done.returncode == 0, output[-3000:]
    assert "workflow/profiles/slurm" in output
    jobs = _dry_run_jobs(output)
    counts = Counter(name for name, _ in jobs)

    config = load_config(overrides={"preset": "paper"})
    eeg = config["synth"]["eeg"]
    subjects, runs = eeg["n_subjects"], eeg["n_sessions"] * eeg["runs_per_session"]
    clips = len(config["vocabulary"]["words"]) * config["motion"]["synth"][
        "variations_per_keyword"]
    batches = math.ceil(clips / config["motion"]["batch_size"])
    per_subject = ("synthesize_eeg", "dataset_report", "clean_subject", "validate_preprocessing",
                   "decode_features", "decoding_report", "subject_report")
    expected = {rule: subjects for rule in per_subject}
    expected |= {"preprocess_run": subjects * runs, "decode": subjects * 2,  # 6 and 24 words
                 "render_policy": len(config["vocabulary"]["subset6"]),
                 "closed_loop": subjects * 2 * len(config["closedloop"]["strategies"]),
                 "closed_loop_report": subjects, "fresh_trials": subjects}
    expected |= {rule: 1 for rule in (
        "synthesize_eeg_dataset", "preprocessing_table", "accuracy_table", "synthesize_motion",
        "retarget_summary", "motion_training_set", "train_motion_tokenizer", "train_motion_lm",
        "train_motion_judge", "generate_motion", "evaluate_motion_generation",
        "check_references", "feasible_references", "train_policy", "evaluate_policy",
        "execute_motions", "closed_loop_summary", "summary_report", "motion_generation_report",
        "all")}
    assert (subjects, runs, clips, batches) == (10, 24, 192, 12)
    assert {k: counts[k] for k in expected} == expected
    assert sum(n for k, n in counts.items() if k.startswith("import_motion_b")) == batches
    assert sum(n for k, n in counts.items() if k.startswith("retarget_b")) == batches

    for name, resources in jobs:
        if name == "all":
            continue
        assert resources.get("slurm_partition") == "compute", (name, resources)
        assert int(resources["runtime"]) >= 5, (name, resources)
        # decode's (and the closed loop's and its fresh trials') memory follows the size of
        # features.npz, known only once it exists
        assert resources["mem_mb"].isdigit() or (name in ("decode", "closed_loop", "fresh_trials")
                                                 and resources["mem_mb"] == "<TBD>"), name
        assert ("gpu" in resources) == (name == "decode"), (name, resources)
    runtime = {name: int(r["runtime"]) for name, r in jobs if name != "all"}
    # the paper-scale stages are long; decoding every decoder on 24 words the longest EEG job
    assert runtime["train_policy"] == 10 + math.ceil(
        config["control"]["ppo"]["total_timesteps"] / (400 * 60))
    assert max(int(r["runtime"]) for n, r in jobs if n == "decode") > runtime["decode_features"]


# --- MLflow server mode ---------------------------------------------------------------------

_CHILD = """
import sys, time
from pathlib import Path
from e2h.tracking import RunKey, log_run
import mlflow  # imported before the barrier, so both children log at the same moment
ready, go, subject = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
ready.touch()
deadline = time.time() + 300
while not go.exists() and time.time() < deadline:
    time.sleep(0.01)
log_run({"tracking": {"experiment": "e2h-server", "deferred": sys.argv[5] == "deferred"},
         "results_dir": sys.argv[4]},
        RunKey("decode", subject=subject, vocab="6"), metrics={"top1": float(subject)})
"""


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.fixture()
def mlflow_server(tmp_path):
    """`mlflow server` on a free loopback port with a SQLite store; its URI. Skips the test
    when the server does not answer /health within 300 s (its first start migrates the
    database)."""
    port = _free_port()
    log = open(tmp_path / "server.log", "w")
    server = subprocess.Popen(
        [sys.executable, "-m", "mlflow", "server", "--host", "127.0.0.1", "--port", str(port),
         "--workers", "1", "--backend-store-uri", f"sqlite:///{tmp_path / 'server.db'}",
         "--default-artifact-root", (tmp_path / "server-artifacts").as_uri()],
        stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    uri = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + 300
        while True:
            try:
                with urllib.request.urlopen(f"{uri}/health", timeout=2) as answer:
                    if answer.status == 200:
                        break
            except OSError:
                pass
            if server.poll() is not None or time.time() > deadline:
                tail = (tmp_path / "server.log").read_text()[-500:]
                pytest.skip(f"mlflow server did not start: {tail}")
            time.sleep(0.5)
        yield uri
    finally:  # the server and its workers (its own process group); its store is thrown away
        try:
            os.killpg(server.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        server.wait(timeout=20)
        log.close()


def _log_concurrently(tmp_path: Path, uri: str, subjects: list[str], env: dict,
                      mode: str) -> None:
    """One child process per subject; all released at once after each has imported MLflow;
    ``mode`` "deferred" or "immediate" (``tracking.deferred``)."""
    go = tmp_path / f"go-{'-'.join(subjects)}-{time.monotonic_ns()}"
    children = []
    for i, subject in enumerate(subjects):
        ready = go.with_name(f"{go.name}-ready{i}")
        children.append((ready, subprocess.Popen(
            [sys.executable, "-c", _CHILD, str(ready), str(go), subject, str(tmp_path), mode],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)))
    deadline = time.time() + 300
    while not all(r.exists() for r, _ in children) and time.time() < deadline:
        assert all(p.poll() is None for _, p in children), [p.communicate()[0] for _, p in
                                                            children if p.poll() is not None]
        time.sleep(0.05)
    go.touch()
    for _, child in children:
        out, _ = child.communicate(timeout=300)
        assert child.returncode == 0, out[-2000:]


@pytest.mark.slow  # ~30 s: a server start and three MLflow imports
@pytest.mark.parametrize("mode", ["immediate", "deferred"])
def test_concurrent_jobs_log_to_a_tracking_server(mlflow_server, tmp_path, monkeypatch, mode):
    """Jobs logging at once to a server keep one run per key; deferred (a cluster's jobs), their
    runs wait in the shared results folder's journal until the head ends the invocation."""
    from e2h.tracking import (
        INVOCATION_ENV,
        PARENT_TAG,
        find_runs,
        finish_invocation,
        start_invocation,
    )

    monkeypatch.setenv("MLFLOW_TRACKING_URI", mlflow_server)
    monkeypatch.setenv(INVOCATION_ENV, "")  # restored after the test
    config = {"tracking": {"experiment": "e2h-server", "deferred": mode == "deferred"},
              "results_dir": str(tmp_path)}
    parent = start_invocation(config, command=["snakemake", "--cores", "2"])
    env = {**os.environ, "MLFLOW_TRACKING_URI": mlflow_server}
    assert env[INVOCATION_ENV]

    # three jobs released at once: two log the same key, one another (a re-run racing a run)
    _log_concurrently(tmp_path, mlflow_server, ["1", "1", "2"], env, mode)
    if mode == "deferred":
        assert find_runs(config, stage="decode") == []
        assert len(list((tmp_path / "mlflow.journal").glob("*.json"))) == 3
        assert finish_invocation(config, success=True) == parent
    runs = find_runs(config, stage="decode")
    assert sorted(r.data.tags["subject"] for r in runs) == ["1", "2"]
    assert {r.data.tags[PARENT_TAG] for r in runs} == {parent}
    parents = find_runs(config, **{"e2h.role": "invocation"})
    assert [p.info.run_id for p in parents] == [parent]
