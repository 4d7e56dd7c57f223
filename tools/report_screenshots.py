"""Screenshots of every section of an E2H HTML report, taken by headless Chromium.

Looks at a report as a user would when picking one section: a copy of the page shows only that
section (``mne.Report`` sections are ``div.section`` elements of ``#content``; the copy hides
the others with one CSS rule, as the report's own tag filter does) and the top of the window is
saved as a PNG.

    python tools/report_screenshots.py results/reports/sub-01.html --out docs/report_screenshots

Chromium comes from Debian's packages (``tools/install_chromium.sh``).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from e2h.reporting import section_ids


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    raise SystemExit("no Chromium found: run tools/install_chromium.sh")


def screenshot(browser: str, url: str, out: Path, width: int, height: int) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run([browser, "--headless=new", "--no-sandbox", "--disable-gpu",
                    "--hide-scrollbars", f"--window-size={width},{height}",
                    "--virtual-time-budget=8000", f"--screenshot={out}", url],
                   check=True, capture_output=True, timeout=120)


def only_section(html: str, section: str) -> str:
    style = f"<style>#content > .section:not(#{section}) {{display: none !important}}</style>"
    end = html.rfind("</body>")  # "</head>" also occurs inside the page's inlined scripts
    return html[:end] + style + html[end:]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reports", type=Path, nargs="+")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--width", type=int, default=1280)
    parser.add_argument("--height", type=int, default=1000)
    args = parser.parse_args(argv)
    browser = chromium()
    for report in args.reports:
        html = report.read_text()
        ids = section_ids(html)
        if not ids:
            print(f"{report}: no sections found", file=sys.stderr)
            return 1
        with tempfile.TemporaryDirectory() as tmp:
            for section in ids:
                page = Path(tmp) / f"{report.stem}_{section}.html"
                page.write_text(only_section(html, section))
                out = args.out / f"{report.stem}_{section}.png"
                screenshot(browser, page.as_uri(), out, args.width, args.height)
                print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
