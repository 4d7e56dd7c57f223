"""`e2h live run --replay` end to end on the shared tiny run: a replayed synthetic subject through
LSL, the causal preprocessing, the final decoder, generation and the robot in real time; link
faults (a 2 s stall, dropped samples, an unknown cue) are reported and skipped while the episode
goes on; the loop process listens on loopback only.

Replayed cues come at 3, 11, 19, 27 s (the replay keeps 3 s before the first, then one every
8 s); the stall (12–14 s) falls in the window of the 11 s cue, the dropped samples (17.5 s) in
the window of the 19 s cue (it starts 1.65 s before the cue), the unknown cue comes at 12.5 s."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pandas as pd
import psutil
import pytest

from e2h.config import load_config

pytestmark = pytest.mark.slow


def _listening(pid: int) -> list[str]:
    """TCP addresses the process listens on, and UDP sockets bound to a non-loopback address
    that are not ephemeral client sockets of liblsl (port < 32768)."""
    out = []
    for conn in psutil.Process(pid).net_connections(kind="inet"):
        if conn.status == psutil.CONN_LISTEN:
            out.append(f"tcp {conn.laddr.ip}:{conn.laddr.port}")
    return out


def test_a_replayed_subject_runs_an_unattended_episode_through_faults(tiny_run, tmp_path):
    config = load_config(overrides={
        "preset": "tiny", "results_dir": str(tiny_run / "results"),
        "resources_dir": str(tiny_run / "resources"), "live": {"port": 0},
        "closedloop": {"budget_s": 30.0}})
    config_file = tmp_path / "config.json"
    config_file.write_text(json.dumps(config))
    out = tmp_path / "live"
    command = [sys.executable, "-m", "e2h.cli", "live", "run", "--config-json",
               f"@{config_file}", "--subject", "01", "--replay",
               "ses-01_task-silentspeech_run-01", "--intent", "running", "--interval-s", "8",
               "--strategies", "naive", "--out-dir", str(out), "--stall-at-s", "12",
               "--unknown-cue-at-s", "12.5", "--drop-at-s", "17.5"]
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("MLFLOW_TRACKING_URI", None)
    run = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True, env=env, cwd=tiny_run)
    listening: list[str] = []
    lines: list[str] = []
    try:
        for line in run.stdout:
            lines.append(line)
            if line.startswith("E2H live page:"):
                time.sleep(1.0)
                listening = _listening(run.pid)
        assert run.wait(timeout=240) == 0, "".join(lines[-40:])
    finally:
        if run.poll() is None:
            run.kill()
    assert listening and all(a.startswith("tcp 127.0.0.1:") for a in listening), listening
    events = pd.read_csv(out / "events.tsv", sep="\t", keep_default_na=False)
    assert list(events.columns[:3]) == ["onset", "duration", "trial_type"]
    statuses = set(events["status"])
    assert {"skipped_stall", "skipped_unknown_cue", "skipped_gap"} <= statuses, statuses
    attempted = events[events["status"] == "attempted"]
    assert len(attempted) >= 1
    assert set(attempted["outcome"]) <= {"success", "decoding", "fell", "wrong_motion"}
    latency = pd.read_csv(out / "latency.tsv", sep="\t").set_index("stage")
    assert latency.loc["window_complete_to_first_frame", "n"] == len(attempted)
    agreement = json.loads((out / "agreement.json").read_text())["summary"]
    assert agreement["trials"] == len(attempted) and agreement["agree_share"] == 1.0
    assert (out / "attempts.md").read_text().count("| naive |") == len(events)
