"""What a live session leaves behind: BIDS-style events, the episodes, the latency table.

``events.tsv`` (BIDS columns ``onset``, ``duration``, ``trial_type`` first; onsets in s on the
LSL clock from the session's first cue) has one row per cue — attempted or skipped, with why —
and the attempt's decoded keyword, executed motion, verdict, answer, outcome and stage
latencies. ``episodes.json`` holds every episode in full; ``latency.tsv`` the median and 95th
percentile per stage over the session's attempts.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from e2h.io_utils import atomic_path
from e2h.live.loop import STAGES, EpisodeLog

EVENT_COLUMNS = ["onset", "duration", "trial_type", "episode", "strategy", "intent", "attempt",
                 "status", "detail", "decoded", "executed", "fell", "judged", "answer",
                 "outcome", "execution_s", "attempt_s"]
LATENCY_KEYS = (*STAGES, "window_complete_to_first_frame", "marker_to_first_frame")


def events_table(episodes: Sequence[EpisodeLog]) -> pd.DataFrame:
    """One row per cue of every episode (see the module docstring)."""
    rows = []
    first = min((r.cue_timestamp for e in episodes for r in e.records), default=0.0)
    for index, episode in enumerate(episodes):
        for r in episode.records:
            row = {"onset": round(r.cue_timestamp - first, 4), "duration": 0.0,
                   "trial_type": r.cue, "episode": index, "strategy": episode.strategy,
                   "intent": episode.intent or "", "attempt": r.attempt if r.attempt else "n/a",
                   "status": r.status, "detail": r.detail, "decoded": r.decoded,
                   "executed": r.executed, "fell": "n/a" if r.fell is None else r.fell,
                   "judged": r.judged, "answer": r.answer, "outcome": r.outcome,
                   "execution_s": round(r.execution_s, 3), "attempt_s": round(r.attempt_s, 3)}
            row |= {f"latency_{k}_ms": round(r.latency_ms.get(k, np.nan), 1)
                    for k in LATENCY_KEYS}
            rows.append(row)
    columns = EVENT_COLUMNS + [f"latency_{k}_ms" for k in LATENCY_KEYS]
    return pd.DataFrame(rows, columns=columns)


def latency_table(episodes: Sequence[EpisodeLog]) -> pd.DataFrame:
    """Median and 95th percentile (ms) of each stage over every attempt."""
    attempts = [r for e in episodes for r in e.attempts()]
    rows = []
    for key in LATENCY_KEYS:
        values = np.array([r.latency_ms[key] for r in attempts if key in r.latency_ms])
        rows.append({"stage": key, "n": len(values),
                     "median_ms": float(np.median(values)) if len(values) else np.nan,
                     "p95_ms": float(np.percentile(values, 95)) if len(values) else np.nan})
    return pd.DataFrame(rows)


def write_session(out_dir: Path, episodes: Sequence[EpisodeLog]) -> dict[str, Path]:
    """``events.tsv``, ``episodes.json`` and ``latency.tsv`` under ``out_dir`` (atomic)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {"events": out_dir / "events.tsv", "episodes": out_dir / "episodes.json",
             "latency": out_dir / "latency.tsv"}
    with atomic_path(paths["events"]) as tmp:
        events_table(episodes).to_csv(tmp, sep="\t", index=False, na_rep="n/a")
    with atomic_path(paths["latency"]) as tmp:
        latency_table(episodes).to_csv(tmp, sep="\t", index=False, float_format="%.1f")
    with atomic_path(paths["episodes"]) as tmp:
        tmp.write_text(json.dumps([e.to_dict() for e in episodes], indent=1, default=str))
    return paths
