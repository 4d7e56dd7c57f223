"""The retargeting summary: per-clip metrics jsons → one TSV row per clip, and the aggregate
over clips (frame-weighted means of errors and skating, maxima, totals)."""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from e2h.errors import E2HInputError
from e2h.io_utils import atomic_path

SUMMARY_COLUMNS = ("clip", "keyword", "n_frames", "kp_err_mean_cm", "kp_err_max_cm",
                   "joint_limit_violations", "velocity_limit_violations", "skating_cm",
                   "penetration_max_cm", "float_contact_cm", "contact_fraction",
                   "throughput_fps")


def read_metrics(paths: Sequence[Path | str]) -> list[dict[str, Any]]:
    """The per-clip metrics jsons, sorted by clip name.

    Raises:
        E2HInputError: a file that is not a readable json.
    """
    rows = []
    for path in paths:
        try:
            rows.append(json.loads(Path(path).read_text()))
        except (OSError, json.JSONDecodeError) as err:
            raise E2HInputError(path, "<file>", f"not a readable metrics json ({err})") from None
    rows.sort(key=lambda r: r["clip"])
    return rows


def write_summary(metrics_paths: Sequence[Path | str], out: Path) -> tuple[int, dict[str, float]]:
    """Write the summary TSV ``out`` (:data:`SUMMARY_COLUMNS`, floats as ``%.4g``); returns the
    number of clips and the aggregate (:func:`aggregate`)."""
    rows = read_metrics(metrics_paths)
    with atomic_path(out) as tmp, open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle, delimiter="\t", lineterminator="\n")
        writer.writerow(SUMMARY_COLUMNS)
        for row in rows:
            writer.writerow([_fmt(row[c]) for c in SUMMARY_COLUMNS])
    return len(rows), aggregate(rows)


def _fmt(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def aggregate(rows: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """Frame-weighted means (errors, skating), maxima and totals over clips; the throughput is
    total frames over total IK seconds."""
    frames = np.array([r["n_frames"] for r in rows], dtype=float)

    def col(name: str) -> np.ndarray:
        return np.array([r[name] for r in rows], dtype=float)

    return {
        "n_clips": float(len(rows)), "n_frames": float(frames.sum()),
        "kp_err_mean_cm": float(np.average(col("kp_err_mean_cm"), weights=frames)),
        "kp_err_max_cm": float(col("kp_err_max_cm").max()),
        "worst_clip_kp_err_mean_cm": float(col("kp_err_mean_cm").max()),
        "joint_limit_violations": float(col("joint_limit_violations").sum()),
        "velocity_limit_violations": float(col("velocity_limit_violations").sum()),
        "skating_cm": float(np.average(col("skating_cm"), weights=frames)),
        "penetration_max_cm": float(col("penetration_max_cm").max()),
        "throughput_fps": float(frames.sum() / (frames / col("throughput_fps")).sum()),
    }
