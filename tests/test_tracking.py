"""MLflow helper: one active run per rule and wildcards, standard tags, URI precedence, one
parent run per snakemake invocation, runs that span their jobs, the experiment's kind."""

from __future__ import annotations

import os
import time
from collections import Counter

import pytest

from e2h.tracking import (
    EXPERIMENT_KIND_TAG,
    INVOCATION_ENV,
    INVOCATION_TAG,
    PARENT_TAG,
    RunKey,
    find_runs,
    finish_invocation,
    log_run,
    mark_job_start,
    new_invocation_id,
    standalone_invocation,
    start_invocation,
    tracking_uri,
)

CONFIG = {"seed": 1, "tracking": {"experiment": "e2h-test"}}


def test_rerun_replaces_the_run(mlflow_uri, tmp_path):
    artefact = tmp_path / "table.tsv"
    artefact.write_text("a\tb\n1\t2\n")
    key = RunKey("synthesize_eeg", subject="01")
    first = log_run(CONFIG, key, params={"n": 1}, metrics={"acc": 0.5}, artifacts=[artefact])
    second = log_run(CONFIG, key, params={"n": 2}, metrics={"acc": 0.6},
                     metric_history={"loss": [3.0, 2.0, 1.0]})
    runs = find_runs(CONFIG, key)
    assert [r.info.run_id for r in runs] == [second] and first != second
    run = runs[0]
    assert run.data.params["n"] == "2" and run.data.metrics["acc"] == 0.6
    for tag in ("stage", "subject", "config_hash", "git_commit"):
        assert tag in run.data.tags
    assert run.data.tags["stage"] == "synthesize_eeg" and run.data.tags["subject"] == "01"
    assert run.info.run_name == "synthesize_eeg/sub-01"


def test_distinct_wildcards_are_distinct_runs(mlflow_uri):
    log_run(CONFIG, RunKey("decode", subject="01", vocab="6"), metrics={"top1": 0.4})
    log_run(CONFIG, RunKey("decode", subject="01", vocab="24"), metrics={"top1": 0.2})
    log_run(CONFIG, RunKey("decode", subject="02", vocab="6"), metrics={"top1": 0.3})
    assert len(find_runs(CONFIG, stage="decode")) == 3
    assert len(find_runs(CONFIG, stage="decode", subject="01")) == 2
    assert find_runs(CONFIG, RunKey("decode", subject="01", vocab="6"))[0].data.tags["vocab"] == "6"


def test_tracking_uri_precedence(monkeypatch, tmp_path):
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    monkeypatch.chdir(tmp_path)
    assert tracking_uri(None) == f"sqlite:///{tmp_path / 'results' / 'mlflow.db'}"
    assert tracking_uri({"tracking": {}, "results_dir": "out"}) == \
        f"sqlite:///{tmp_path / 'out' / 'mlflow.db'}"
    assert tracking_uri({"tracking": {"uri": "http://mlflow:5000"}}) == "http://mlflow:5000"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", "sqlite:///x.db")
    assert tracking_uri({"tracking": {"uri": "http://mlflow:5000"}}) == "sqlite:///x.db"


def _experiment(uri: str, name: str = CONFIG["tracking"]["experiment"]):
    from mlflow.tracking import MlflowClient

    return MlflowClient(tracking_uri=uri).get_experiment_by_name(name)


def test_experiment_opens_on_its_runs(mlflow_uri, monkeypatch):
    """MLflow 3's UI picks an experiment's landing page from mlflow.experimentKind: without it,
    an experiment with no traces opens on the GenAI onboarding page instead of the runs."""
    from mlflow.tracking import MlflowClient

    monkeypatch.setenv(INVOCATION_ENV, "")  # no invocation; restored afterwards
    MlflowClient(tracking_uri=mlflow_uri).create_experiment("e2h-test")  # as before this change
    assert EXPERIMENT_KIND_TAG not in _experiment(mlflow_uri).tags
    log_run(CONFIG, RunKey("synthesize_eeg", subject="01"))
    assert _experiment(mlflow_uri).tags[EXPERIMENT_KIND_TAG] == "custom_model_development"


def test_a_run_spans_its_job_and_records_wall_time_and_memory(mlflow_uri, monkeypatch):
    monkeypatch.setenv(INVOCATION_ENV, "")  # no invocation; restored afterwards
    from e2h.tracking import job

    for name in ("_job_start", "_last_run_end"):  # restored after the test
        monkeypatch.setattr(job, name, getattr(job, name))
    started = time.time() - 30.0  # a job that has worked for 30 s before it logs
    mark_job_start(started)
    first = find_runs(CONFIG, RunKey("decode", subject="01", vocab="6"))  # nothing yet
    assert first == []
    run_a = log_run(CONFIG, RunKey("decode", subject="01", vocab="6"))
    run_b = log_run(CONFIG, RunKey("decode", subject="01", vocab="24"))
    a, b = (find_runs(CONFIG, RunKey("decode", subject="01", vocab=v))[0] for v in ("6", "24"))
    assert (a.info.run_id, b.info.run_id) == (run_a, run_b)
    assert abs(a.info.start_time - started * 1000) < 1
    assert a.info.end_time - a.info.start_time >= 30_000
    assert a.data.metrics["job_wall_s"] >= 30.0 and a.data.metrics["job_peak_rss_mb"] > 10
    # the second run of the same job starts where the first ended
    assert b.info.start_time == a.info.end_time and b.info.end_time >= b.info.start_time
    assert PARENT_TAG not in a.data.tags  # no snakemake invocation, no parent


def test_one_parent_run_per_invocation_and_reruns_keep_one_run_per_key(mlflow_uri, monkeypatch):
    monkeypatch.setenv(INVOCATION_ENV, "")  # no invocation; restored afterwards
    first = start_invocation(CONFIG, new_invocation_id(), command=["snakemake", "--cores", "2"])
    log_run(CONFIG, RunKey("decode", subject="01", vocab="6"))
    log_run(CONFIG, RunKey("decode", subject="01", vocab="24"))
    assert finish_invocation(CONFIG, success=True) == first
    runs = find_runs(CONFIG, stage="decode")
    assert len(runs) == 2 and {r.data.tags[PARENT_TAG] for r in runs} == {first}
    parent = find_runs(CONFIG, **{INVOCATION_TAG: os.environ[INVOCATION_ENV],
                                  "e2h.role": "invocation"})
    assert [p.info.run_id for p in parent] == [first]
    assert parent[0].info.status == "FINISHED" and parent[0].info.run_name.startswith("snakemake ")
    assert parent[0].data.params["command"] == "snakemake --cores 2"
    assert "stage" not in parent[0].data.tags  # stage searches see the stage runs only

    # a second invocation re-runs one rule: its run moves to the new parent, the old one stays
    second = start_invocation(CONFIG, new_invocation_id())
    assert second != first
    log_run(CONFIG, RunKey("decode", subject="01", vocab="6"))
    assert finish_invocation(CONFIG, success=False) == second
    parents = {r.data.tags["vocab"]: r.data.tags[PARENT_TAG]
               for r in find_runs(CONFIG, stage="decode")}
    assert parents == {"6": second, "24": first}
    assert len(find_runs(CONFIG, **{"e2h.role": "invocation"})) == 2

    # a third re-runs the other: the first parent has no child left and is deleted
    third = start_invocation(CONFIG, new_invocation_id())
    log_run(CONFIG, RunKey("decode", subject="01", vocab="24"))
    finish_invocation(CONFIG, success=True)
    remaining = {r.info.run_id: r.info.status
                 for r in find_runs(CONFIG, **{"e2h.role": "invocation"})}
    assert remaining == {second: "FAILED", third: "FINISHED"}
    assert len(find_runs(CONFIG, stage="decode")) == 2


def test_a_command_outside_snakemake_is_its_own_invocation(mlflow_uri, monkeypatch):
    monkeypatch.setenv(INVOCATION_ENV, "")  # no invocation; restored afterwards
    with standalone_invocation(CONFIG, "e2h live run"):
        log_run(CONFIG, RunKey("live", subject="01", vocab="6"))
    with pytest.raises(RuntimeError), standalone_invocation(CONFIG, "e2h live run"):
        log_run(CONFIG, RunKey("live", subject="02", vocab="6"))
        raise RuntimeError("the episode failed")
    assert INVOCATION_ENV not in os.environ
    parents = {r.info.run_id: r for r in find_runs(CONFIG, **{"e2h.role": "invocation"})}
    status = {r.data.tags["subject"]: parents[r.data.tags[PARENT_TAG]].info.status
              for r in find_runs(CONFIG, stage="live")}
    assert status == {"01": "FINISHED", "02": "FAILED"}
    assert all(p.info.run_name.startswith("e2h live run ") for p in parents.values())

    # inside a snakemake job the runs stay with that job's invocation
    outer = start_invocation(CONFIG, new_invocation_id())
    with standalone_invocation(CONFIG, "e2h live run"):
        log_run(CONFIG, RunKey("live", subject="03", vocab="6"))
    assert finish_invocation(CONFIG, success=True) == outer  # writes the job's deferred run
    assert find_runs(CONFIG, RunKey("live", subject="03", vocab="6"))[0].data.tags[PARENT_TAG] \
        == outer


def test_a_job_defers_its_run_without_importing_mlflow_and_the_invocation_writes_it(
        mlflow_uri, monkeypatch, tmp_path):
    """Inside an invocation a job's run waits in the journal (the job never imports MLflow); the
    invocation's end writes it with the job's own span, metrics and artefacts, the newest of a
    re-run key only, and leaves the journal empty."""
    import subprocess
    import sys

    monkeypatch.setenv(INVOCATION_ENV, "")  # no invocation; restored afterwards
    parent = start_invocation(CONFIG, new_invocation_id())
    table, figure = tmp_path / "table.tsv", tmp_path / "figure.txt"
    table.write_text("a\tb\n1\t2\n")
    figure.write_text("v1\n")
    job = f"""
import sys, time
from e2h.tracking import RunKey, log_run, mark_job_start
mark_job_start(time.time() - 5.0)
config = {CONFIG!r}
log_run(config, RunKey("decode", subject="02", vocab="6"), artifacts=[{str(figure)!r}],
        metrics={{"top1": 0.25, "bad": float("nan")}},
        metric_history={{"loss": [2.0, float("nan"), 1.0]}})
log_run(config, RunKey("decode", subject="01", vocab="6"), params={{"n": 1}},
        artifacts=[{str(table)!r}, {str(figure)!r}])
log_run(config, RunKey("decode", subject="01", vocab="6"), metrics={{"top1": 0.5}},
        artifacts=[{str(table)!r}])
assert not any(m == "mlflow" or m.startswith("mlflow.") for m in sys.modules), "imported"
"""
    subprocess.run([sys.executable, "-c", job], check=True, env=os.environ.copy())
    journal = tmp_path / "mlflow.db.journal"
    assert len(list(journal.glob("*.json"))) == 3
    assert find_runs(CONFIG, stage="decode") == []  # nothing written before the end
    figure.write_text("v2, rewritten by a later job\n")  # not the file sub-02's job logged
    os.utime(table, (time.time() + 60, time.time() + 60))  # Snakemake touches every output

    assert finish_invocation(CONFIG, success=True) == parent
    from mlflow.tracking import MlflowClient

    assert list(journal.glob("*.json")) == []
    runs = {r.data.tags["subject"]: r for r in find_runs(CONFIG, stage="decode")}
    assert set(runs) == {"01", "02"}
    first, second = runs["01"], runs["02"]
    assert first.data.metrics["top1"] == 0.5 and "n" not in first.data.params  # the re-run won
    assert first.data.tags[PARENT_TAG] == parent == second.data.tags[PARENT_TAG]
    assert second.data.metrics["top1"] == 0.25 and "bad" not in second.data.metrics
    assert second.data.metrics["job_wall_s"] >= 5.0
    assert second.info.end_time - second.info.start_time >= 5000  # the job's span, not the flush's
    assert first.info.start_time > second.info.end_time  # the re-run's own span
    history = MlflowClient(tracking_uri=mlflow_uri).get_metric_history(second.info.run_id, "loss")
    assert [(m.step, m.value) for m in history] == [(0, 2.0), (2, 1.0)]  # steps as logged

    client = MlflowClient(tracking_uri=mlflow_uri)
    assert [a.path for a in client.list_artifacts(first.info.run_id)] == ["table.tsv"]
    assert client.list_artifacts(second.info.run_id) == []  # rewritten since: not attached


def test_deferred_off_logs_at_once_inside_an_invocation(mlflow_uri, monkeypatch):
    monkeypatch.setenv(INVOCATION_ENV, "")  # no invocation; restored afterwards
    config = {**CONFIG, "tracking": {**CONFIG["tracking"], "deferred": False}}
    parent = start_invocation(config, new_invocation_id())
    run_id = log_run(config, RunKey("decode", subject="01", vocab="6"))
    [run] = find_runs(config, stage="decode")
    assert run.info.run_id == run_id and run.data.tags[PARENT_TAG] == parent


def tiny_run_tracking_problems(workdir) -> list[str]:
    """What is wrong with the MLflow record of a finished tiny run in ``workdir``: every stage
    run (the five formerly silent rules included) a child of a FINISHED invocation run, runs
    that span their jobs, the experiment marked as model development. Empty when all holds."""
    from e2h.config import load_config

    config = {"results_dir": str(workdir / "results")}
    runs = find_runs(config)
    parents = {r.info.run_id: r for r in runs if r.data.tags.get("e2h.role") == "invocation"}
    stage_runs = [r for r in runs if "stage" in r.data.tags]
    problems, stages, longest = [], Counter(), {}
    for run in stage_runs:
        stage = run.data.tags["stage"]
        stages[stage] += 1
        parent = parents.get(run.data.tags.get(PARENT_TAG))
        if parent is None or parent.info.status != "FINISHED":
            problems.append(f"{run.info.run_name}: no FINISHED parent")
        duration = (run.info.end_time - run.info.start_time) / 1000
        longest[stage] = max(longest.get(stage, 0.0), duration)
        wall = run.data.metrics.get("job_wall_s", 0.0)
        rss = run.data.metrics.get("job_peak_rss_mb", 0.0)
        # a run that spans its job includes the process's start-up and imports (≥ 0.4 s
        # measured; a light job that defers its run to the journal is under 1 s in all)
        if wall < 0.2 or rss < 50 or duration > wall + 1:
            problems.append(f"{run.info.run_name}: {duration:.2f} s, job {wall} s, {rss} MB")
    # a job's first run spans its start-up (a job with several runs splits its time among them)
    problems += [f"{stage}: longest run {d:.2f} s" for stage, d in longest.items() if d < 0.2]
    tiny = load_config(overrides={"preset": "tiny"})["synth"]["eeg"]
    n_runs = tiny["n_subjects"] * tiny["n_sessions"] * tiny["runs_per_session"]
    expected = {"preprocess_run": n_runs, "decode_features": tiny["n_subjects"],
                "import_motion": 2, "synthesize_motion": 1, "preprocessing_table": 1}
    found = {k: stages.get(k, 0) for k in expected}
    if found != expected:
        problems.append(f"runs of the formerly silent rules: {found}, expected {expected}")
    kind = _experiment(tracking_uri(config), "e2h").tags.get(EXPERIMENT_KIND_TAG)
    if kind != "custom_model_development":
        problems.append(f"experiment kind {kind!r}")
    return problems


@pytest.mark.slow
def test_tiny_run_is_one_parent_per_invocation_with_every_stage_as_child(tiny_run):
    assert tiny_run_tracking_problems(tiny_run) == []
