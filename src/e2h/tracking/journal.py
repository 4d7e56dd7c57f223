"""Runs written when the invocation ends: a job's run kept as a record in a journal first.

Importing MLflow and opening its SQLite store costs a job about 3.5 CPU s, more than many of the
pipeline's jobs spend on their work. With ``tracking.deferred`` (the default) a job inside a
``snakemake`` invocation writes its run as a JSON record into the journal beside the store
(:func:`journal_dir`) and does not import MLflow at all; the invocation's end (the Snakefile's
``onsuccess``/``onerror``, through :func:`e2h.tracking.finish_invocation`) writes every pending
record to MLflow in one process. A record keeps what the run would have had: its span (the job's
own start and end), metrics, history, parameters, tags and the artefacts' paths. On a cluster the
journal lies in the results folder the jobs share, and only the head process talks to MLflow.

A record is deleted once its run is written, so an invocation that was killed leaves its records
for the next invocation to write (:func:`e2h.tracking.start_invocation` writes them first).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from e2h.io_utils import atomic_path

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ArtifactFile:
    """A file attached to a run, with the digest of its content when the job logged it (not its
    mtime: Snakemake touches every output after its job); no digest for a run written at once."""

    path: str
    size: int
    blake2b: str | None = None

    @classmethod
    def of(cls, path: Path | str, digest: bool = True) -> ArtifactFile:
        resolved = Path(path).resolve()
        return cls(str(resolved), resolved.stat().st_size,
                   _digest(resolved) if digest else None)

    def unchanged(self) -> bool:
        """Whether the file is still there as it was logged (a later job may have rewritten it)."""
        try:
            return (os.path.getsize(self.path) == self.size
                    and (self.blake2b is None or _digest(Path(self.path)) == self.blake2b))
        except OSError:
            return False


def _digest(path: Path) -> str:
    digest = hashlib.blake2b(digest_size=16)
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@dataclass(frozen=True)
class RunRecord:
    """One finished rule's run, before (deferred) or as it is written to MLflow.

    Times are seconds since the epoch; ``params`` are already strings; ``metrics`` hold finite
    floats only, ``metric_history`` every step (its non-finite values are skipped when the run
    is written). ``run_key`` is the run's name and its ``e2h.run_key`` tag.
    """

    uri: str
    experiment: str
    artifact_root: str
    config_hash: str
    run_key: str
    tags: dict[str, str]
    start: float
    end: float
    invocation: str | None = None
    params: dict[str, str] = field(default_factory=dict)
    metrics: dict[str, float] = field(default_factory=dict)
    metric_history: dict[str, list[float]] = field(default_factory=dict)
    artifacts: list[ArtifactFile] = field(default_factory=list)
    preset: str = ""

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, payload: Mapping[str, Any]) -> RunRecord:
        fields = dict(payload)
        fields["artifacts"] = [ArtifactFile(**a) for a in fields.get("artifacts", [])]
        return cls(**fields)


def journal_dir(uri: str, results_dir: Path) -> Path:
    """Where pending runs wait: beside a SQLite store (``mlflow.db`` → ``mlflow.db.journal/``),
    else ``<results_dir>/mlflow.journal/`` (a tracking server)."""
    if uri.startswith("sqlite:///"):
        db = Path(uri.removeprefix("sqlite:///"))
        return db.with_name(db.name + ".journal")
    return results_dir / "mlflow.journal"


def write_record(directory: Path, record: RunRecord) -> Path:
    """Add ``record`` to the journal (atomically: a reader never sees half a record)."""
    path = directory / f"{int(record.end * 1e9):020d}-{uuid.uuid4().hex[:12]}.json"
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(record.to_json(), sort_keys=True) + "\n")
    return path


def pending_records(directory: Path) -> list[tuple[Path, RunRecord]]:
    """The journal's records, oldest end first (temporary files of writers skipped)."""
    if not directory.is_dir():
        return []
    found = []
    for path in sorted(directory.glob("*.json")):
        if path.name.startswith("."):
            continue
        try:
            found.append((path, RunRecord.from_json(json.loads(path.read_text()))))
        except (json.JSONDecodeError, TypeError) as err:
            raise ValueError(f"{path}: not a run record of the MLflow journal ({err})") from err
    return found


def latest_per_key(records: Sequence[tuple[Path, RunRecord]]
                   ) -> tuple[list[tuple[Path, RunRecord]], list[Path]]:
    """(the newest record of each run key, the older records it supersedes): a rule re-run
    within one invocation keeps one run, as immediate logging would."""
    newest: dict[tuple[str, str, str], tuple[Path, RunRecord]] = {}
    superseded = []
    for path, record in records:  # oldest first: a later one replaces an earlier one
        slot = (record.uri, record.experiment, record.run_key)
        if slot in newest:
            superseded.append(newest[slot][0])
        newest[slot] = (path, record)
    return list(newest.values()), superseded
