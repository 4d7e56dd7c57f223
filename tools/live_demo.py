"""The live loop on a replayed subject, with screenshots of its feedback page.

Runs ``e2h live run --replay`` (one unattended episode per strategy on a recording of the
subject, one cue of ``--intent`` every ``--interval-s``) in the current folder's workflow
results, opens each episode's page in headless Chromium and saves, per strategy, an attempt in
progress (the robot performing) and the episode's summary:

    cd <a finished default run>
    python /path/to/tools/live_demo.py /tmp/live_demo --subject 01 \\
        --recording ses-01_task-silentspeech_run-01 --intent running

The session's own outputs (events, attempts, latency, agreement) are under ``OUT/session``.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

PAGE_LINE = re.compile(r"E2H live page: (\S+)")


def watch(page, out: Path, strategy: str, seconds: float) -> list[str]:
    """Screenshots of one episode's page: the first attempt in progress, then the summary."""
    saved = []
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            phase = page.inner_text("#phase", timeout=2000)
        except Exception:  # the page went away: the episode ended before its summary showed
            break
        if not saved and "performs" in phase:
            page.wait_for_timeout(700)
            page.screenshot(path=str(out / f"{strategy}_attempt.png"))
            saved.append(f"{strategy}_attempt.png")
        if "episode over" in phase:
            page.wait_for_timeout(1000)
            page.screenshot(path=str(out / f"{strategy}_summary.png"), full_page=True)
            saved.append(f"{strategy}_summary.png")
            break
        time.sleep(0.25)
    return saved


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--subject", default="01")
    parser.add_argument("--recording", default="ses-01_task-silentspeech_run-01")
    parser.add_argument("--intent", default="running")
    parser.add_argument("--interval-s", type=float, default=12.0)
    parser.add_argument("--strategies", nargs="+", default=["naive", "feedback_aware"])
    args = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright  # heavy: a browser driver, by hand only

    browser_path = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser_path is None:
        raise SystemExit("no Chromium found: run tools/install_chromium.sh")
    args.out.mkdir(parents=True, exist_ok=True)
    command = [sys.executable, "-m", "e2h.cli", "live", "run", "--subject", args.subject,
               "--replay", args.recording, "--intent", args.intent, "--interval-s",
               str(args.interval_s), "--strategies", *args.strategies, "--out-dir",
               str(args.out / "session"), "--hold-s", "15"]
    with open(args.out / "live.log", "w") as log:
        live = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=log, text=True)
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=browser_path, args=["--no-sandbox"])
            strategies = iter(args.strategies)
            for line in live.stdout:
                found = PAGE_LINE.search(line)
                if not found:
                    continue
                context = browser.new_context(viewport={"width": 1280, "height": 900})
                page = context.new_page()
                page.goto(found.group(1))
                print(watch(page, args.out, next(strategies), seconds=400), flush=True)
                context.close()
            browser.close()
        return live.wait()


if __name__ == "__main__":
    sys.exit(main())
