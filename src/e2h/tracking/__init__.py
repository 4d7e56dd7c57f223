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
reproduction. A parent left without children by re-runs of its rules is deleted. A command run
outside ``snakemake`` that logs a run (``e2h live run``) is its own invocation
(:func:`standalone_invocation`).

Logging happens in one call at the end of a job (:func:`log_run`), under a file lock when the
backend is SQLite, so parallel Snakemake jobs do not trip over SQLite's single writer. The run
still spans the work it records: it starts when the job's process started (``e2h.cli.main``
calls :func:`mark_job_start`) or, for the second and later runs of one job, when the previous
run ended; each run also carries the metrics ``job_wall_s`` and ``job_peak_rss_mb``.
"""

from e2h.tracking.invocation import (
    finish_invocation,
    new_invocation_id,
    standalone_invocation,
    start_invocation,
)
from e2h.tracking.job import job_resources, mark_job_start
from e2h.tracking.runs import RunKey, log_run
from e2h.tracking.store import (
    EXPERIMENT_KIND,
    EXPERIMENT_KIND_TAG,
    INVOCATION_ENV,
    INVOCATION_TAG,
    PARENT_TAG,
    RUN_KEY_TAG,
    STANDARD_TAGS,
    TrackingSettings,
    artifact_root,
    find_runs,
    git_commit,
    tracking_uri,
)

__all__ = ["EXPERIMENT_KIND", "EXPERIMENT_KIND_TAG", "INVOCATION_ENV", "INVOCATION_TAG",
           "PARENT_TAG", "RUN_KEY_TAG", "STANDARD_TAGS", "RunKey", "TrackingSettings",
           "artifact_root", "find_runs", "finish_invocation", "git_commit", "job_resources",
           "log_run", "mark_job_start", "new_invocation_id", "standalone_invocation",
           "start_invocation", "tracking_uri"]
