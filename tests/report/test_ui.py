"""``e2h report ui``: MLflow's UI opened on the E2H runs, as a new user with a fresh browser
profile sees it (the Chromium part skips without Chromium: tools/install_chromium.sh)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from e2h.report.ui import runs_url
from e2h.tracking import RunKey, log_run

BROWSERS = ("chromium", "chromium-browser", "google-chrome")


def test_runs_url_names_the_model_training_mode():
    assert runs_url("127.0.0.1", 5000, "3") == \
        "http://127.0.0.1:5000/#/experiments/3?workflowType=machine_learning"
    assert runs_url("127.0.0.1", 5000, None).endswith("#/experiments?workflowType=machine_learning")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _dom(browser: str, url: str, profile: Path) -> str:
    """The page's DOM after its scripts ran, in a fresh profile (nothing saved in localStorage)."""
    done = subprocess.run(
        [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", f"--user-data-dir={profile}", "--window-size=1280,900",
         "--virtual-time-budget=15000", "--dump-dom", url],
        capture_output=True, text=True, timeout=120)
    return done.stdout


@pytest.mark.slow  # ~30 s: an MLflow UI start and two page loads
def test_the_ui_opens_on_the_runs_for_a_new_user(tmp_path, monkeypatch):
    browser = next((shutil.which(b) for b in BROWSERS if shutil.which(b)), None)
    if browser is None:
        pytest.skip("no Chromium (tools/install_chromium.sh)")
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    config = {"preset": "tiny", "results_dir": str(tmp_path / "results"), "tracking": {}}
    log_run(config, RunKey("decode", subject="01", vocab="6"), metrics={"top1": 0.5})
    port = _free_port()
    ui = subprocess.Popen([sys.executable, "-m", "e2h.cli", "report", "ui", "--config-json",
                           json.dumps(config), "--port", str(port)],
                          stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                          start_new_session=True)
    try:
        url = ui.stdout.readline().removeprefix("E2H runs: ").strip()
        assert url.startswith(f"http://127.0.0.1:{port}/#/experiments/"), url
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=2)
                break
            except OSError:
                time.sleep(1)
        runs = _dom(browser, url, tmp_path / "profile-a")
        assert "decode/sub-01/vocab-6" in runs and "Send your first trace" not in runs
        # the same experiment without the mode: what `mlflow ui` alone shows a new user
        plain = _dom(browser, url.split("?")[0], tmp_path / "profile-b")
        assert "Send your first trace" in plain
    finally:  # the UI and every worker it started (its own session)
        os.killpg(ui.pid, signal.SIGTERM)
        try:
            ui.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(ui.pid, signal.SIGKILL)
