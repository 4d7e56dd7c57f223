"""The per-subject HTML report: one ``mne.Report`` assembled from every stage's fragments."""

from __future__ import annotations

import re
from pathlib import Path

import mne

from e2h.io_utils import atomic_path
from e2h.reporting import read_fragment


def build_subject_report(subject: str, fragment_dirs: list[Path], out_html: Path) -> list[str]:
    """Assemble one ``mne.Report`` from fragments (sorted by their ``order``) and save it to
    ``out_html``; returns the fragments' titles in the order given."""
    report = mne.Report(title=f"E2H — sub-{subject}", verbose=False)
    given = [read_fragment(f) for f in fragment_dirs]
    for fragment in sorted(given, key=lambda m: m["order"]):
        tag = re.sub(r"[^a-z0-9]+", "-", fragment["title"].lower()).strip("-")
        for item in fragment["items"]:
            path = fragment["folder"] / item["file"]
            if item["kind"] == "image":
                report.add_image(path, title=item["title"], caption=item.get("caption") or None,
                                 section=fragment["title"], tags=(tag,))
            else:
                report.add_html(path.read_text(), title=item["title"], section=fragment["title"],
                                tags=(tag,))
    with atomic_path(out_html) as tmp:
        report.save(tmp, overwrite=True, open_browser=False, verbose=False)
    return [fragment["title"] for fragment in given]
