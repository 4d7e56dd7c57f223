"""Browsing the tracked runs: MLflow's UI started on this run's store, opened on the runs.

MLflow 3.18's UI has two modes, "GenAI" and "Model training", chosen by the ``workflowType``
query parameter, else by the browser's saved choice (localStorage ``mlflow.workflowType``), and a
fresh browser profile starts in GenAI mode. There, an experiment opens on its "Send your first
trace" onboarding page, whatever the experiment's ``mlflow.experimentKind`` tag says; the runs are
under "Model training". :func:`runs_url` is the address that opens the E2H experiment on its runs
in any browser profile; :func:`serve` prints it and starts the UI.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping
from typing import Any

from e2h.tracking.store import experiment_name, mlflow_client, tracking_uri

WORKFLOW_TYPE = "machine_learning"  # the UI's "Model training" mode (its runs table)


def runs_url(host: str, port: int, experiment_id: str | None) -> str:
    """The UI address of the experiment's runs (the experiments list when it has none yet)."""
    base = f"http://{host}:{port}/#/"
    if experiment_id is None:
        return f"{base}experiments?workflowType={WORKFLOW_TYPE}"
    return f"{base}experiments/{experiment_id}?workflowType={WORKFLOW_TYPE}"


def experiment_id(config: Mapping[str, Any] | None) -> str | None:
    """The id of the E2H experiment in the store of ``config`` (None before any run)."""
    experiment = mlflow_client(tracking_uri(config)).get_experiment_by_name(
        experiment_name(config))
    return None if experiment is None else experiment.experiment_id


def ui_command(config: Mapping[str, Any] | None, host: str, port: int) -> list[str]:
    """``mlflow ui`` on the store of ``config`` (loopback unless ``host`` says otherwise)."""
    return [sys.executable, "-m", "mlflow", "ui", "--backend-store-uri", tracking_uri(config),
            "--host", host, "--port", str(port)]


def serve(config: Mapping[str, Any] | None, host: str, port: int) -> None:
    """Print the runs' address, then become the UI (``exec``: stopping this process stops the
    UI and its workers, with no wrapper left between them and the signal)."""
    url = runs_url(host, port, experiment_id(config))
    print(f"E2H runs: {url}", flush=True)
    command = ui_command(config, host, port)
    os.execv(command[0], command)
