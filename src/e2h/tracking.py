"""MLflow helpers: the one place that knows run names, tags and the tracking URI.

Every rule logs one MLflow run identified by its *run key* (stage + wildcards). Re-running a rule
replaces the earlier run with the same key: the old one is deleted, so the UI and searches show
one active run per key. Runs carry the tags ``stage``, ``subject``, ``vocab``, ``keyword``,
``config_hash`` and ``git_commit``.

One ``snakemake`` invocation is one *parent run* (run name ``snakemake <UTC time>``, tag
``e2h.invocation``): the Snakefile names the invocation in ``E2H_INVOCATION`` when it is parsed
(:func:`new_invocation_id`), creates the parent when the jobs start (:func:`start_invocation`)
and closes it as FINISHED or FAILED at the end (:func:`finish_invocation`); every stage run of
that invocation is its child (tag ``mlflow.parentRunId``), so the UI shows one row per
reproduction. A parent left without children by re-runs of its rules is deleted.

Logging happens in one call at the end of a job (:func:`log_run`), under a file lock when the
backend is SQLite, so parallel Snakemake jobs do not trip over SQLite's single writer. The run
still spans the work it records: it starts when the job's process started (``e2h.cli.main``
calls :func:`mark_job_start`) or, for the second and later runs of one job, when the previous
run ended; each run also carries the metrics ``job_wall_s`` and ``job_peak_rss_mb``.
"""

from __future__ import annotations

import fcntl
import logging
import math
import os
import resource
import subprocess
import sys
import time
import uuid
from collections.abc import Iterable, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from e2h.config import REPO_ROOT, config_hash, schema_default
from e2h.settings import from_config, section

log = logging.getLogger(__name__)

RUN_KEY_TAG = "e2h.run_key"
STANDARD_TAGS = ("stage", "subject", "vocab", "keyword")
INVOCATION_ENV = "E2H_INVOCATION"
INVOCATION_TAG = "e2h.invocation"
PARENT_TAG = "mlflow.parentRunId"
# MLflow 3's UI opens an experiment on the page of its kind; without this tag it infers the
# kind and, for an experiment without traces, lands on the GenAI onboarding ("Send your first
# trace") rather than on the runs. The values are the UI's ExperimentKind enum.
EXPERIMENT_KIND_TAG = "mlflow.experimentKind"
EXPERIMENT_KIND = "custom_model_development"

# When the job's process started (set by e2h.cli.main); falls back to this module's import.
_job_start: float = time.time()
# When the previous run of this process ended: the next run of the same job starts there.
_last_run_end: float | None = None


def mark_job_start(started: float | None = None) -> None:
    """Record when the job started (seconds since the epoch; now by default)."""
    global _job_start, _last_run_end
    _job_start = time.time() if started is None else float(started)
    _last_run_end = None


def job_resources() -> dict[str, float]:
    """``job_wall_s`` (since :func:`mark_job_start`) and ``job_peak_rss_mb`` of this process
    (or of its largest child, if that was larger)."""
    divisor = 2**20 if sys.platform == "darwin" else 2**10  # ru_maxrss: bytes on macOS, KiB
    peak = max(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
               resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
    return {"job_wall_s": round(time.time() - _job_start, 3),
            "job_peak_rss_mb": round(peak / divisor, 1)}


@dataclass(frozen=True)
class RunKey:
    """What identifies a run: the stage and the wildcards of the rule that produced it."""

    stage: str
    subject: str | None = None
    vocab: str | None = None
    keyword: str | None = None
    extra: tuple[tuple[str, str], ...] = field(default_factory=tuple)

    @property
    def name(self) -> str:
        parts = [self.stage]
        if self.subject is not None:
            parts.append(f"sub-{self.subject}")
        if self.vocab is not None:
            parts.append(f"vocab-{self.vocab}")
        if self.keyword is not None:
            parts.append(self.keyword)
        parts += [f"{k}-{v}" for k, v in self.extra]
        return "/".join(parts)

    def tags(self) -> dict[str, str]:
        values = {"stage": self.stage, "subject": self.subject, "vocab": self.vocab,
                  "keyword": self.keyword}
        tags = {k: str(v) for k, v in values.items() if v is not None}
        tags.update({k: str(v) for k, v in self.extra})
        tags[RUN_KEY_TAG] = self.name
        return tags


@section("tracking")
@dataclass(frozen=True, kw_only=True)
class TrackingSettings:
    """Where runs go: ``uri`` (null → SQLite under results/), ``experiment``, ``artifact_root``
    (null → results/mlartifacts)."""

    uri: str | None = None
    experiment: str = "e2h"
    artifact_root: str | None = None


def _settings(config: Mapping[str, Any] | None) -> TrackingSettings:
    """The config's ``tracking`` section. Every job's config carries it (``stage_config``); a
    config without one (library use, ``None``) logs where the schema's defaults say."""
    if config is None or "tracking" not in config:
        return TrackingSettings()
    return from_config(TrackingSettings, config)


def tracking_uri(config: Mapping[str, Any] | None = None) -> str:
    """``MLFLOW_TRACKING_URI`` if set, else ``tracking.uri``, else SQLite under results/."""
    env = os.environ.get("MLFLOW_TRACKING_URI")
    if env:
        return env
    configured = _settings(config).uri
    if configured:
        return str(configured)
    return f"sqlite:///{_results_dir(config) / 'mlflow.db'}"


def _results_dir(config: Mapping[str, Any] | None) -> Path:
    """``results_dir`` (a job's config always carries it; the schema default otherwise)."""
    given = (config or {}).get("results_dir")
    results = Path(given if given is not None else schema_default("results_dir"))
    return results if results.is_absolute() else Path.cwd() / results


def git_commit(repo: Path = REPO_ROOT) -> str:
    try:
        out = subprocess.run(["git", "-C", str(repo), "rev-parse", "--short=12", "HEAD"],
                             capture_output=True, text=True, timeout=10, check=True)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


@contextmanager
def _backend_lock(uri: str):
    """Serialise writers on a SQLite backend (a lock file beside the database)."""
    if not uri.startswith("sqlite:///"):
        yield
        return
    db = Path(uri.removeprefix("sqlite:///"))
    db.parent.mkdir(parents=True, exist_ok=True)
    with open(db.with_suffix(db.suffix + ".lock"), "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _client(uri: str):
    logging.getLogger("alembic").setLevel(logging.WARNING)
    # heavy: MLflow takes seconds to import; the CLI imports this module for every command
    # (mark_job_start), `e2h --help` and the Snakefile's hooks included.
    from mlflow.tracking import MlflowClient

    return MlflowClient(tracking_uri=uri)


def artifact_root(config: Mapping[str, Any] | None = None) -> str:
    """Artefact location of a new experiment: ``tracking.artifact_root`` or results/mlartifacts."""
    configured = _settings(config).artifact_root
    if configured:
        return str(configured)
    return (_results_dir(config) / "mlartifacts").as_uri()


def _experiment_id(client, config: Mapping[str, Any] | None) -> str:
    """The E2H experiment (created, or restored if deleted), marked as model development."""
    name = _experiment_name(config)
    experiment = client.get_experiment_by_name(name)
    if experiment is None:
        return client.create_experiment(name, artifact_location=artifact_root(config),
                                        tags={EXPERIMENT_KIND_TAG: EXPERIMENT_KIND})
    if experiment.lifecycle_stage == "deleted":
        client.restore_experiment(experiment.experiment_id)
    if experiment.tags.get(EXPERIMENT_KIND_TAG) != EXPERIMENT_KIND:
        client.set_experiment_tag(experiment.experiment_id, EXPERIMENT_KIND_TAG, EXPERIMENT_KIND)
    return experiment.experiment_id


def find_runs(config: Mapping[str, Any] | None, key: RunKey | None = None, **tags: str) -> list:
    """Active runs of the E2H experiment, filtered by run key and/or tag values."""
    uri = tracking_uri(config)
    client = _client(uri)
    experiment = client.get_experiment_by_name(_experiment_name(config))
    if experiment is None:
        return []
    clauses = [f"tags.`{RUN_KEY_TAG}` = '{key.name}'"] if key else []
    clauses += [f"tags.`{k}` = '{v}'" for k, v in tags.items()]
    return client.search_runs([experiment.experiment_id], " and ".join(clauses),
                              max_results=10_000)


def _experiment_name(config: Mapping[str, Any] | None) -> str:
    return _settings(config).experiment


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and math.isfinite(float(value))


# --- the invocation's parent run --------------------------------------------------------


def new_invocation_id() -> str:
    """A fresh invocation id: UTC time to the second plus 8 random hex digits."""
    return f"{datetime.now(UTC):%Y%m%dT%H%M%SZ}-{uuid.uuid4().hex[:8]}"


def _invocation_name(invocation: str) -> str:
    stamp = invocation.split("-", 1)[0]
    try:
        when = datetime.strptime(stamp, "%Y%m%dT%H%M%SZ").replace(tzinfo=UTC)
    except ValueError:
        return f"snakemake {invocation}"
    return f"snakemake {when:%Y-%m-%d %H:%M:%S} UTC"


def _parent_runs(client, experiment_id: str, invocation: str) -> list:
    return client.search_runs([experiment_id], f"tags.`{INVOCATION_TAG}` = '{invocation}' "
                              f"and tags.`e2h.role` = 'invocation'", max_results=10)


def _find_or_create_parent(client, experiment_id: str, config: Mapping[str, Any],
                           invocation: str, params: Mapping[str, Any] | None = None) -> str:
    """The parent run of ``invocation`` (created if there is none yet). Callers hold the
    backend lock, or are the one process of the invocation (the Snakefile's onstart)."""
    found = _parent_runs(client, experiment_id, invocation)
    if found:
        return found[0].info.run_id
    tags = {INVOCATION_TAG: invocation, "e2h.role": "invocation",
            "config_hash": config_hash(config), "git_commit": git_commit(),
            "preset": str(config.get("preset", ""))}
    run = client.create_run(experiment_id, run_name=_invocation_name(invocation), tags=tags)
    batch = [(k, str(v)[:6000]) for k, v in (params or {}).items()]
    if batch:
        from mlflow.entities import Param  # heavy: see _client

        client.log_batch(run.info.run_id, params=[Param(k, v) for k, v in batch])
    return run.info.run_id


def start_invocation(config: Mapping[str, Any], invocation: str | None = None,
                     command: Sequence[str] | None = None) -> str:
    """Create the parent run of this ``snakemake`` invocation (``E2H_INVOCATION``, or a new id
    that is then exported). Returns the parent's run id."""
    invocation = invocation or os.environ.get(INVOCATION_ENV) or new_invocation_id()
    os.environ[INVOCATION_ENV] = invocation
    uri = tracking_uri(config)
    params = {"command": " ".join(command if command is not None else sys.argv)}
    with _backend_lock(uri):
        client = _client(uri)
        experiment_id = _experiment_id(client, config)
        return _find_or_create_parent(client, experiment_id, config, invocation, params)


def finish_invocation(config: Mapping[str, Any], success: bool,
                      invocation: str | None = None) -> str | None:
    """Mark the invocation's parent run FINISHED (or FAILED); its run id, or None if there is
    no parent (e.g. no job logged)."""
    invocation = invocation or os.environ.get(INVOCATION_ENV)
    if not invocation:
        return None
    uri = tracking_uri(config)
    with _backend_lock(uri):
        client = _client(uri)
        experiment = client.get_experiment_by_name(_experiment_name(config))
        if experiment is None:
            return None
        found = _parent_runs(client, experiment.experiment_id, invocation)
        if not found:
            return None
        run_id = found[0].info.run_id
        client.set_terminated(run_id, "FINISHED" if success else "FAILED")
    return run_id


def _drop_empty_parents(client, experiment_id: str, parents: set[str]) -> None:
    """Delete former parents that re-runs left without an active child (unless still running)."""
    for parent_id in parents:
        children = client.search_runs([experiment_id], f"tags.`{PARENT_TAG}` = '{parent_id}'",
                                      max_results=1)
        if children:
            continue
        from mlflow.exceptions import MlflowException  # heavy: see _client

        try:
            parent = client.get_run(parent_id)
        except MlflowException:  # a parent id from elsewhere: nothing to clean up
            continue
        if parent.info.lifecycle_stage == "active" and parent.info.status != "RUNNING":
            client.delete_run(parent_id)


def log_run(
    config: Mapping[str, Any],
    key: RunKey,
    params: Mapping[str, Any] | None = None,
    metrics: Mapping[str, float] | None = None,
    metric_history: Mapping[str, Sequence[float]] | None = None,
    artifacts: Iterable[Path | str] = (),
    extra_tags: Mapping[str, str] | None = None,
) -> str:
    """Log one finished rule as an MLflow run, replacing any earlier run with the same key.

    The run is a child of the invocation's parent run when ``E2H_INVOCATION`` is set (as in
    every job of a ``snakemake`` run); it spans the job (see the module docstring) and gets
    the metrics ``job_wall_s`` and ``job_peak_rss_mb``.

    Args:
        config: the effective configuration (its hash becomes the ``config_hash`` tag).
        key: stage and wildcards; ``key.name`` is the run name.
        params: flat parameters (values are stringified; MLflow caps each at 6000 chars).
        metrics: final scalar metrics; non-finite values are skipped.
        metric_history: per-step series, e.g. ``{"train_loss": [..per epoch..]}``.
        artifacts: files to attach (reports, tables, figures).
        extra_tags: more tags (they win over the standard ones).
    Returns:
        The new run id.
    """
    global _last_run_end
    from mlflow.entities import Metric, Param  # heavy: see _client

    end = time.time()
    start = _last_run_end if _last_run_end is not None else _job_start
    metrics = {**job_resources(), **(metrics or {})}
    uri = tracking_uri(config)
    tags = key.tags() | {"config_hash": config_hash(config), "git_commit": git_commit()}
    invocation = os.environ.get(INVOCATION_ENV)
    with _backend_lock(uri):
        client = _client(uri)
        experiment_id = _experiment_id(client, config)
        if invocation:
            tags[INVOCATION_TAG] = invocation
            tags[PARENT_TAG] = _find_or_create_parent(client, experiment_id, config, invocation)
        tags.update(extra_tags or {})
        former_parents = set()
        locked = uri.startswith("sqlite:///")
        for old in client.search_runs([experiment_id], f"tags.`{RUN_KEY_TAG}` = '{key.name}'",
                                      max_results=10_000):
            if not locked and old.info.status == "RUNNING":
                continue  # a concurrent writer's run in progress: _keep_one_run settles it
            client.delete_run(old.info.run_id)
            former_parents.add(old.data.tags.get(PARENT_TAG))
        former_parents -= {None, tags.get(PARENT_TAG)}
        _drop_empty_parents(client, experiment_id, former_parents)
        run = client.create_run(experiment_id, start_time=int(start * 1000), run_name=key.name,
                                tags=tags)
        run_id = run.info.run_id
        now = int(end * 1000)
        batch_metrics = [Metric(k, float(v), now, 0) for k, v in metrics.items() if _finite(v)]
        for name, series in (metric_history or {}).items():
            batch_metrics += [Metric(name, float(v), now, step) for step, v in enumerate(series)
                              if _finite(v)]
        batch_params = [Param(k, str(v)[:6000]) for k, v in (params or {}).items()]
        # MLflow caps a batch at 1000 metrics and 100 params.
        for first in range(0, len(batch_metrics), 1000):
            client.log_batch(run_id, metrics=batch_metrics[first:first + 1000])
        for first in range(0, len(batch_params), 100):
            client.log_batch(run_id, params=batch_params[first:first + 100])
        for path in artifacts:
            client.log_artifact(run_id, str(path))
        client.set_terminated(run_id, end_time=now)
        _keep_one_run(client, experiment_id, key)
    _last_run_end = end
    return run_id


def _keep_one_run(client, experiment_id: str, key: RunKey) -> None:
    """Without the SQLite lock (a tracking server), two jobs logging the same key at once can
    both create a run. Each writer, after logging, deletes every active run of the key but the
    greatest by (start time, run id): whatever the interleaving, the last writer to look sees
    every run, and all writers agree on the survivor, so exactly one remains."""
    runs = client.search_runs([experiment_id], f"tags.`{RUN_KEY_TAG}` = '{key.name}'",
                              max_results=10_000)
    if len(runs) < 2:
        return
    survivor = max(runs, key=lambda r: (r.info.start_time, r.info.run_id))
    for run in runs:
        # a run still RUNNING belongs to a writer that has not finished; it settles the key
        # itself when it does (it then sees this run finished)
        if run.info.run_id != survivor.info.run_id and run.info.status != "RUNNING":
            client.delete_run(run.info.run_id)
