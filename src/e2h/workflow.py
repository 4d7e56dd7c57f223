"""What the Snakefile needs to know at DAG build: subjects, recordings, the job configs.

The top layer beside :mod:`e2h.cli`: the rules import this module (and the light clip-listing
modules of the stages), never a stage's ``commands``. Everything here is cheap to import, so
``snakemake -n`` stays fast: no torch, MNE, MuJoCo or MLflow.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from e2h.config import ConfigError
from e2h.eeg.io import find_recordings, list_subjects, recording_label
from e2h.paths import SYNTH_TASK, WorkflowPaths, synthetic_subjects


def recordings(config: Mapping[str, Any], subject: str) -> list[str]:
    """Recording labels (``ses-01_task-x_run-01``) of a subject, known at DAG build."""
    paths = WorkflowPaths.from_config(config)
    if paths.is_synthetic:
        eeg = config["synth"]["eeg"]
        return [f"ses-{s:02d}_task-{SYNTH_TASK}_run-{r:02d}"
                for s in range(1, eeg["n_sessions"] + 1)
                for r in range(1, eeg["runs_per_session"] + 1)]
    return [recording_label(p)
            for p in find_recordings(paths.bids_root, subject, config["eeg"]["task"])]


def subjects(config: Mapping[str, Any]) -> list[str]:
    """Subjects to process: ``eeg.subjects`` if set, else every subject of the dataset."""
    wanted = config["eeg"]["subjects"]
    paths = WorkflowPaths.from_config(config)
    if paths.is_synthetic:
        found = synthetic_subjects(config["synth"]["eeg"]["n_subjects"])
    else:
        found = list_subjects(paths.bids_root)
    if wanted is None:
        return found
    missing = sorted(set(wanted) - set(found))
    if missing:
        raise ConfigError(f"config key eeg.subjects: {missing} not in the dataset ({found})")
    return list(wanted)
