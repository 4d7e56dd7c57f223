"""The MLflow backend: tracking URI, experiment, the SQLite writer lock, searching runs."""

from __future__ import annotations

import fcntl
import logging
import math
import os
import subprocess
from collections.abc import Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from e2h.config import REPO_ROOT, schema_default
from e2h.settings import from_config, section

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

@section("tracking")
@dataclass(frozen=True, kw_only=True)
class TrackingSettings:
    """Where runs go: ``uri`` (null → SQLite under results/), ``experiment``, ``artifact_root``
    (null → results/mlartifacts); ``deferred``: a ``snakemake`` job's run waits in the journal
    until the invocation ends (:mod:`e2h.tracking.journal`)."""

    uri: str | None = None
    experiment: str = "e2h"
    artifact_root: str | None = None
    deferred: bool = True


def tracking_settings(config: Mapping[str, Any] | None) -> TrackingSettings:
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
    configured = tracking_settings(config).uri
    if configured:
        return str(configured)
    return f"sqlite:///{results_dir(config) / 'mlflow.db'}"


def results_dir(config: Mapping[str, Any] | None) -> Path:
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
def backend_lock(uri: str):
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


def mlflow_client(uri: str):
    logging.getLogger("alembic").setLevel(logging.WARNING)
    # heavy: MLflow takes seconds to import; the CLI imports this module for every command
    # (mark_job_start), `e2h --help` and the Snakefile's hooks included.
    from mlflow.tracking import MlflowClient

    return MlflowClient(tracking_uri=uri)


def artifact_root(config: Mapping[str, Any] | None = None) -> str:
    """Artefact location of a new experiment: ``tracking.artifact_root`` or results/mlartifacts."""
    configured = tracking_settings(config).artifact_root
    if configured:
        return str(configured)
    return (results_dir(config) / "mlartifacts").as_uri()


def experiment_id(client, config: Mapping[str, Any] | None) -> str:
    """The E2H experiment of ``config`` (see :func:`ensure_experiment`)."""
    return ensure_experiment(client, experiment_name(config), artifact_root(config))


def ensure_experiment(client, name: str, artifact_location: str) -> str:
    """The experiment ``name`` (created at ``artifact_location``, or restored if deleted),
    marked as model development."""
    experiment = client.get_experiment_by_name(name)
    if experiment is None:
        return client.create_experiment(name, artifact_location=artifact_location,
                                        tags={EXPERIMENT_KIND_TAG: EXPERIMENT_KIND})
    if experiment.lifecycle_stage == "deleted":
        client.restore_experiment(experiment.experiment_id)
    if experiment.tags.get(EXPERIMENT_KIND_TAG) != EXPERIMENT_KIND:
        client.set_experiment_tag(experiment.experiment_id, EXPERIMENT_KIND_TAG, EXPERIMENT_KIND)
    return experiment.experiment_id


def find_runs(config: Mapping[str, Any] | None, key: Any = None, **tags: str) -> list:
    """Active runs of the E2H experiment, filtered by run key (a :class:`RunKey`) and/or tags."""
    mlflow = mlflow_client(tracking_uri(config))
    experiment = mlflow.get_experiment_by_name(experiment_name(config))
    if experiment is None:
        return []
    clauses = [f"tags.`{RUN_KEY_TAG}` = '{key.name}'"] if key else []
    clauses += [f"tags.`{k}` = '{v}'" for k, v in tags.items()]
    return mlflow.search_runs([experiment.experiment_id], " and ".join(clauses),
                              max_results=10_000)


def experiment_name(config: Mapping[str, Any] | None) -> str:
    return tracking_settings(config).experiment


def finite(value: Any) -> bool:
    return isinstance(value, int | float) and math.isfinite(float(value))
