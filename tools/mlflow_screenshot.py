"""A screenshot of the MLflow UI as a new user lands on it through ``e2h report ui``.

Starts ``e2h report ui`` on a run's results, opens the address it prints in headless Chromium
with a fresh profile (nothing in localStorage, like a first visit), waits for the runs and saves
the window as a PNG:

    python tools/mlflow_screenshot.py results docs/reports/mlflow_new_user_1280px.png

Chromium comes from Debian's packages (``tools/install_chromium.sh``), Playwright from the dev
extras.
"""

from __future__ import annotations

import argparse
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


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def wait_until_up(port: int, seconds: float = 90.0) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=2)
            return
        except OSError:
            time.sleep(1)
    raise SystemExit(f"the MLflow UI did not answer on port {port} within {seconds:g} s")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="the run's results folder (mlflow.db)")
    parser.add_argument("out", type=Path, help="the PNG to write")
    parser.add_argument("--width", type=int, default=1280)
    parser.add_argument("--height", type=int, default=900)
    args = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright  # heavy: a browser driver, by hand only

    browser_path = next((shutil.which(b) for b in ("chromium", "chromium-browser")
                         if shutil.which(b)), None)
    if browser_path is None:
        raise SystemExit("no Chromium found: run tools/install_chromium.sh")
    config = {"preset": "default", "results_dir": str(args.results.resolve()), "tracking": {}}
    port = free_port()
    ui = subprocess.Popen([sys.executable, "-m", "e2h.cli", "report", "ui", "--config-json",
                           json.dumps(config), "--port", str(port)], stdout=subprocess.PIPE,
                          stderr=subprocess.DEVNULL, text=True, start_new_session=True)
    try:
        url = ui.stdout.readline().removeprefix("E2H runs: ").strip()
        wait_until_up(port)
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=browser_path, args=["--no-sandbox"])
            page = browser.new_context(viewport={"width": args.width,
                                                 "height": args.height}).new_page()
            page.goto(url)
            page.wait_for_selector(r"text=/(snakemake|e2h live run) [0-9]{4}-/", timeout=90_000)
            page.wait_for_timeout(2000)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(args.out))
            browser.close()
        print(f"{url} → {args.out}")
    finally:  # the UI and every worker it started (its own session)
        os.killpg(ui.pid, signal.SIGTERM)
    return 0


if __name__ == "__main__":
    sys.exit(main())
