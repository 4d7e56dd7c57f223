"""One finished rule = one MLflow run, found again by its run key and replaced on re-runs."""

from __future__ import annotations

import logging
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from e2h.config import config_hash
from e2h.tracking.invocation import drop_empty_parents, find_or_create_parent
from e2h.tracking.job import job_resources, mark_run_end, run_span
from e2h.tracking.journal import (
    ArtifactFile,
    RunRecord,
    journal_dir,
    latest_per_key,
    pending_records,
    write_record,
)
from e2h.tracking.store import (
    INVOCATION_ENV,
    INVOCATION_TAG,
    PARENT_TAG,
    RUN_KEY_TAG,
    artifact_root,
    backend_lock,
    ensure_experiment,
    experiment_name,
    finite,
    git_commit,
    mlflow_client,
    results_dir,
    tracking_settings,
    tracking_uri,
)

log = logging.getLogger(__name__)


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


def log_run(
    config: Mapping[str, Any],
    key: RunKey,
    params: Mapping[str, Any] | None = None,
    metrics: Mapping[str, float] | None = None,
    metric_history: Mapping[str, Sequence[float]] | None = None,
    artifacts: Iterable[Path | str] = (),
    extra_tags: Mapping[str, str] | None = None,
) -> str | None:
    """Log one finished rule as an MLflow run, replacing any earlier run with the same key.

    The run is a child of the invocation's parent run when ``E2H_INVOCATION`` is set (as in
    every job of a ``snakemake`` run); it spans the job (see the module docstring) and gets
    the metrics ``job_wall_s`` and ``job_peak_rss_mb``. Inside an invocation with
    ``tracking.deferred`` the run goes to the journal and is written when the invocation ends
    (:mod:`e2h.tracking.journal`).

    Args:
        config: the effective configuration (its hash becomes the ``config_hash`` tag).
        key: stage and wildcards; ``key.name`` is the run name.
        params: flat parameters (values are stringified; MLflow caps each at 6000 chars).
        metrics: final scalar metrics; non-finite values are skipped.
        metric_history: per-step series, e.g. ``{"train_loss": [..per epoch..]}``.
        artifacts: files to attach (reports, tables, figures).
        extra_tags: more tags (they win over the standard ones).
    Returns:
        The new run id; None when the run was deferred to the journal.
    """
    start, end = run_span()
    invocation = os.environ.get(INVOCATION_ENV) or None
    deferred = bool(invocation) and tracking_settings(config).deferred
    hashed = config_hash(config)
    record = RunRecord(
        uri=tracking_uri(config), experiment=experiment_name(config),
        artifact_root=artifact_root(config), config_hash=hashed, run_key=key.name,
        tags={**key.tags(), "config_hash": hashed, "git_commit": git_commit(),
              **(extra_tags or {})},
        start=start, end=end, invocation=invocation,
        params={k: str(v)[:6000] for k, v in (params or {}).items()},
        metrics={k: float(v) for k, v in {**job_resources(), **(metrics or {})}.items()
                 if finite(v)},
        # non-finite values stay (JSON keeps NaN), so the finite ones keep their step numbers
        metric_history={name: [float(v) for v in series]
                        for name, series in (metric_history or {}).items()},
        # a digest only where the file is attached later, when it may have changed
        artifacts=[ArtifactFile.of(path, digest=deferred) for path in artifacts],
        preset=str(config.get("preset", "")))
    mark_run_end(end)
    if deferred:
        write_record(journal_dir(record.uri, results_dir(config)), record)
        return None
    with backend_lock(record.uri):
        return write_run(mlflow_client(record.uri), record)


def write_run(mlflow, record: RunRecord) -> str:
    """Create ``record``'s run (its parent found or created, earlier runs of its key deleted,
    former parents left childless deleted). The caller holds the backend lock."""
    from mlflow.entities import Metric, Param  # heavy: see store.mlflow_client

    experiment = ensure_experiment(mlflow, record.experiment, record.artifact_root)
    tags = dict(record.tags)
    if record.invocation:
        tags.setdefault(INVOCATION_TAG, record.invocation)
        tags.setdefault(PARENT_TAG, find_or_create_parent(
            mlflow, experiment, record.invocation, config_hash=record.config_hash,
            preset=record.preset))
    former_parents = set()
    locked = record.uri.startswith("sqlite:///")
    for old in mlflow.search_runs([experiment], f"tags.`{RUN_KEY_TAG}` = '{record.run_key}'",
                                  max_results=10_000):
        if not locked and old.info.status == "RUNNING":
            continue  # a concurrent writer's run in progress: _keep_one_run settles it
        mlflow.delete_run(old.info.run_id)
        former_parents.add(old.data.tags.get(PARENT_TAG))
    former_parents -= {None, tags.get(PARENT_TAG)}
    drop_empty_parents(mlflow, experiment, former_parents)
    run = mlflow.create_run(experiment, start_time=int(record.start * 1000),
                            run_name=record.run_key, tags=tags)
    run_id = run.info.run_id
    now = int(record.end * 1000)
    batch_metrics = [Metric(k, v, now, 0) for k, v in record.metrics.items()]
    for name, series in record.metric_history.items():
        batch_metrics += [Metric(name, v, now, step) for step, v in enumerate(series)
                          if finite(v)]
    batch_params = [Param(k, v) for k, v in record.params.items()]
    # MLflow caps a batch at 1000 metrics and 100 params.
    for first in range(0, len(batch_metrics), 1000):
        mlflow.log_batch(run_id, metrics=batch_metrics[first:first + 1000])
    for first in range(0, len(batch_params), 100):
        mlflow.log_batch(run_id, params=batch_params[first:first + 100])
    for artifact in record.artifacts:
        if artifact.unchanged():
            mlflow.log_artifact(run_id, artifact.path)
        else:
            log.warning("run %s: artefact %s changed or vanished since its job logged it; "
                        "not attached", record.run_key, artifact.path)
    mlflow.set_terminated(run_id, end_time=now)
    _keep_one_run(mlflow, experiment, record.run_key)
    return run_id


def write_pending_runs(mlflow, config: Mapping[str, Any] | None) -> int:
    """Write the journal's pending runs (see :mod:`e2h.tracking.journal`) to the store of
    ``mlflow``, the newest record of each run key only; each record is deleted once written.
    The caller holds the backend lock. Returns the number of runs written."""
    directory = journal_dir(tracking_uri(config), results_dir(config))
    newest, superseded = latest_per_key(pending_records(directory))
    for path in superseded:
        path.unlink(missing_ok=True)
    for path, record in newest:
        write_run(mlflow, record)
        path.unlink(missing_ok=True)
    if newest:
        log.info("MLflow: wrote %d runs deferred by this invocation's jobs", len(newest))
    return len(newest)


def _keep_one_run(client, experiment_id: str, run_key: str) -> None:
    """Without the SQLite lock (a tracking server), two jobs logging the same key at once can
    both create a run. Each writer, after logging, deletes every active run of the key but the
    greatest by (start time, run id): whatever the interleaving, the last writer to look sees
    every run, and all writers agree on the survivor, so exactly one remains."""
    runs = client.search_runs([experiment_id], f"tags.`{RUN_KEY_TAG}` = '{run_key}'",
                              max_results=10_000)
    if len(runs) < 2:
        return
    survivor = max(runs, key=lambda r: (r.info.start_time, r.info.run_id))
    for run in runs:
        # a run still RUNNING belongs to a writer that has not finished; it settles the key
        # itself when it does (it then sees this run finished)
        if run.info.run_id != survivor.info.run_id and run.info.status != "RUNNING":
            client.delete_run(run.info.run_id)
