"""When this job started and how much it used: the span and metrics of the runs it logs.

No MLflow here: the CLI marks the start of every command before it knows what it runs.
"""

from __future__ import annotations

import resource
import sys
import time

# When the job's process started (set by e2h.cli.main); falls back to this module's import.
_job_start: float = time.time()
# When the previous run of this process ended: the next run of the same job starts there.
_last_run_end: float | None = None


def mark_job_start(started: float | None = None) -> None:
    """Record when the job started (seconds since the epoch; now by default)."""
    global _job_start, _last_run_end
    _job_start = time.time() if started is None else float(started)
    _last_run_end = None


def run_span() -> tuple[float, float]:
    """(start, end) in seconds since the epoch of the run being logged now: it starts where the
    job started, or where this process's previous run ended."""
    start = _last_run_end if _last_run_end is not None else _job_start
    return start, time.time()


def mark_run_end(end: float) -> None:
    """The run that ends at ``end`` is logged: the next run of this job starts there."""
    global _last_run_end
    _last_run_end = end


def job_resources() -> dict[str, float]:
    """``job_wall_s`` (since :func:`mark_job_start`) and ``job_peak_rss_mb`` of this process
    (or of its largest child, if that was larger)."""
    divisor = 2**20 if sys.platform == "darwin" else 2**10  # ru_maxrss: bytes on macOS, KiB
    peak = max(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
               resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
    return {"job_wall_s": round(time.time() - _job_start, 3),
            "job_peak_rss_mb": round(peak / divisor, 1)}
