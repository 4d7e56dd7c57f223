"""Tab-separated tables of the control and closed-loop stages (floats as ``%.4g``)."""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from e2h.io_utils import atomic_path


def write_tsv(path: Path, columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> None:
    """``rows`` as a TSV with ``columns`` in that order (a missing value is an empty cell),
    written atomically."""
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, delimiter="\t", lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([format_cell(row.get(c, "")) for c in columns])


def format_cell(value: Any) -> str:
    """A float as ``%.4g``, anything else as ``str``."""
    return f"{value:.4g}" if isinstance(value, float) else str(value)
