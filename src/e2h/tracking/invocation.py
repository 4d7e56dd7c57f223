"""One ``snakemake`` invocation = one parent run; every stage run of it is a child."""

from __future__ import annotations

import os
import sys
import uuid
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from datetime import UTC, datetime
from typing import Any

from e2h.config import config_hash
from e2h.tracking.store import (
    INVOCATION_ENV,
    INVOCATION_TAG,
    PARENT_TAG,
    backend_lock,
    experiment_id,
    experiment_name,
    git_commit,
    mlflow_client,
    tracking_uri,
)


def new_invocation_id() -> str:
    """A fresh invocation id: UTC time to the second plus 8 random hex digits."""
    return f"{datetime.now(UTC):%Y%m%dT%H%M%SZ}-{uuid.uuid4().hex[:8]}"


def _invocation_name(invocation: str, program: str = "snakemake") -> str:
    stamp = invocation.split("-", 1)[0]
    try:
        when = datetime.strptime(stamp, "%Y%m%dT%H%M%SZ").replace(tzinfo=UTC)
    except ValueError:
        return f"{program} {invocation}"
    return f"{program} {when:%Y-%m-%d %H:%M:%S} UTC"


def _parent_runs(client, experiment_id: str, invocation: str) -> list:
    return client.search_runs([experiment_id], f"tags.`{INVOCATION_TAG}` = '{invocation}' "
                              f"and tags.`e2h.role` = 'invocation'", max_results=10)


def find_or_create_parent(client, experiment: str, invocation: str, *, config_hash: str,
                           preset: str = "", params: Mapping[str, Any] | None = None,
                           program: str = "snakemake") -> str:
    """The parent run of ``invocation`` (created if there is none yet, tagged with the
    invocation's ``config_hash`` and ``preset``). Callers hold the backend lock, or are the one
    process of the invocation (the Snakefile's hooks)."""
    found = _parent_runs(client, experiment, invocation)
    if found:
        return found[0].info.run_id
    tags = {INVOCATION_TAG: invocation, "e2h.role": "invocation",
            "config_hash": config_hash, "git_commit": git_commit(), "preset": preset}
    run = client.create_run(experiment, run_name=_invocation_name(invocation, program), tags=tags)
    batch = [(k, str(v)[:6000]) for k, v in (params or {}).items()]
    if batch:
        from mlflow.entities import Param  # heavy: see store.mlflow_client

        client.log_batch(run.info.run_id, params=[Param(k, v) for k, v in batch])
    return run.info.run_id


def start_invocation(config: Mapping[str, Any], invocation: str | None = None,
                     command: Sequence[str] | None = None, program: str = "snakemake") -> str:
    """Create the parent run of this invocation of ``program`` (``E2H_INVOCATION``, or a new id
    that is then exported). Returns the parent's run id."""
    from e2h.tracking.runs import write_pending_runs  # runs imports this module

    invocation = invocation or os.environ.get(INVOCATION_ENV) or new_invocation_id()
    os.environ[INVOCATION_ENV] = invocation
    uri = tracking_uri(config)
    params = {"command": " ".join(command if command is not None else sys.argv)}
    with backend_lock(uri):
        mlflow = mlflow_client(uri)
        write_pending_runs(mlflow, config)  # left by an invocation that was killed
        return find_or_create_parent(mlflow, experiment_id(mlflow, config), invocation,
                                     config_hash=config_hash(config),
                                     preset=str(config.get("preset", "")), params=params,
                                     program=program)


def finish_invocation(config: Mapping[str, Any], success: bool,
                      invocation: str | None = None) -> str | None:
    """Write the runs its jobs deferred (see :mod:`e2h.tracking.journal`), then mark the
    invocation's parent run FINISHED (or FAILED); its run id, or None if there is no parent
    (e.g. no job logged)."""
    from e2h.tracking.runs import write_pending_runs  # runs imports this module

    invocation = invocation or os.environ.get(INVOCATION_ENV)
    if not invocation:
        return None
    uri = tracking_uri(config)
    with backend_lock(uri):
        mlflow = mlflow_client(uri)
        write_pending_runs(mlflow, config)
        experiment = mlflow.get_experiment_by_name(experiment_name(config))
        if experiment is None:
            return None
        found = _parent_runs(mlflow, experiment.experiment_id, invocation)
        if not found:
            return None
        run_id = found[0].info.run_id
        mlflow.set_terminated(run_id, "FINISHED" if success else "FAILED")
    return run_id


@contextmanager
def standalone_invocation(config: Mapping[str, Any], program: str) -> Iterator[None]:
    """Make a command run outside ``snakemake`` (``e2h live run``) its own invocation: a parent
    run named after ``program``, FINISHED or FAILED with the command, so its stage runs are
    children like every other. Inside a ``snakemake`` job (``E2H_INVOCATION`` set) it does
    nothing: the job's runs belong to that invocation."""
    if os.environ.get(INVOCATION_ENV):
        yield
        return
    invocation = new_invocation_id()
    start_invocation(config, invocation, program=program)
    success = False
    try:
        yield
        success = True
    finally:
        finish_invocation(config, success, invocation)
        os.environ.pop(INVOCATION_ENV, None)


def drop_empty_parents(client, experiment: str, parents: set[str]) -> None:
    """Delete former parents that re-runs left without an active child (unless still running)."""
    for parent_id in parents:
        children = client.search_runs([experiment], f"tags.`{PARENT_TAG}` = '{parent_id}'",
                                      max_results=1)
        if children:
            continue
        from mlflow.exceptions import MlflowException  # heavy: see store.mlflow_client

        try:
            parent = client.get_run(parent_id)
        except MlflowException:  # a parent id from elsewhere: nothing to clean up
            continue
        if parent.info.lifecycle_stage == "active" and parent.info.status != "RUNNING":
            client.delete_run(parent_id)
