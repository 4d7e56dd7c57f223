"""Report fragments: the files a stage writes for the per-subject HTML report.

Each stage writes a fragment folder: ``fragment.json`` plus the files it lists. A fragment is
plain files so that rules stay independent (Snakemake outputs must not be shared); the
``report`` stage (:mod:`e2h.report`) turns every fragment of a subject into sections of one
``mne.Report``::

    {"title": "Dataset", "order": 10,
     "items": [{"kind": "image", "file": "psd.png", "title": "PSD", "caption": "..."},
               {"kind": "html",  "file": "artefacts.html", "title": "Artefacts"}]}
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import pandas as pd

from e2h.io_utils import atomic_dir

MANIFEST = "fragment.json"
SECTION_ID = re.compile(r'<div class="accordion-item section" id="([A-Za-z0-9_]+)"')


def section_ids(html: str) -> list[str]:
    """Section ids of a saved ``mne.Report`` page, in page order (e.g. ``Closed_loop``)."""
    return list(dict.fromkeys(SECTION_ID.findall(html)))


def html_table(table: pd.DataFrame, float_format: str = "{:.3f}", na_rep: str = "NaN") -> str:
    """A table as report HTML. Column names are shown with spaces for underscores, so that
    long names wrap and a table of a dozen metrics fits the report's column of a 1280 px
    window (the TSV keeps the names)."""
    shown = table.rename(columns=lambda c: str(c).replace("_", " "))
    return shown.to_html(index=False, float_format=float_format.format, border=0,
                         classes="table table-sm", na_rep=na_rep)


@dataclass
class ReportFragment:
    """Collects figures and tables for one section of the per-subject report."""

    title: str
    order: int = 50
    items: list[dict[str, Any]] = field(default_factory=list)
    _files: dict[str, Any] = field(default_factory=dict)

    def _name(self, stem: str, suffix: str) -> str:
        return f"{len(self.items):02d}_{stem}{suffix}"

    def add_figure(self, fig, stem: str, title: str, caption: str = "") -> None:
        name = self._name(stem, ".png")
        self._files[name] = fig
        self.items.append({"kind": "image", "file": name, "title": title, "caption": caption})

    def add_image_file(self, path: Path | str, stem: str, title: str, caption: str = "") -> None:
        """Add a PNG another stage already wrote (its bytes are copied as they are)."""
        name = self._name(stem, ".png")
        self._files[name] = Path(path).read_bytes()
        self.items.append({"kind": "image", "file": name, "title": title, "caption": caption})

    def add_table(self, table: pd.DataFrame, stem: str, title: str, caption: str = "",
                  float_format: str = "{:.3f}", na_rep: str = "NaN") -> None:
        name = self._name(stem, ".html")
        html = html_table(table, float_format, na_rep)
        if caption:
            html = f"<p>{caption}</p>\n{html}"
        self._files[name] = html
        self.items.append({"kind": "html", "file": name, "title": title})

    def add_text(self, html: str, stem: str, title: str) -> None:
        name = self._name(stem, ".html")
        self._files[name] = html
        self.items.append({"kind": "html", "file": name, "title": title})

    def save(self, folder: Path | str) -> Path:
        """Write the fragment folder atomically (figures as PNG, closed after saving)."""
        folder = Path(folder)
        with atomic_dir(folder) as tmp:
            for name, content in self._files.items():
                if isinstance(content, str):
                    (tmp / name).write_text(content)
                elif isinstance(content, bytes):
                    (tmp / name).write_bytes(content)
                else:
                    content.savefig(tmp / name, dpi=90, bbox_inches="tight")
                    plt.close(content)
            (tmp / MANIFEST).write_text(json.dumps(
                {"title": self.title, "order": self.order, "items": self.items}, indent=2))
        return folder


def read_fragment(folder: Path | str) -> dict[str, Any]:
    folder = Path(folder)
    manifest = json.loads((folder / MANIFEST).read_text())
    manifest["folder"] = folder
    return manifest
