"""Per-subject HTML report (an ``mne.Report``) assembled from stage *fragments*.

Each stage writes a fragment folder: ``fragment.json`` plus the files it lists. A fragment is
plain files so that rules stay independent (Snakemake outputs must not be shared); the
``subject_report`` rule turns every fragment of a subject into sections of one report::

    {"title": "Dataset", "order": 10,
     "items": [{"kind": "image", "file": "psd.png", "title": "PSD", "caption": "..."},
               {"kind": "html",  "file": "artefacts.html", "title": "Artefacts"}]}
"""

from __future__ import annotations

import argparse
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from e2h.cli_args import add_config_argument
from e2h.io_utils import atomic_dir, atomic_path

MANIFEST = "fragment.json"
SECTION_ID = re.compile(r'<div class="accordion-item section" id="([A-Za-z0-9_]+)"')


def section_ids(html: str) -> list[str]:
    """Section ids of a saved ``mne.Report`` page, in page order (e.g. ``Closed_loop``)."""
    return list(dict.fromkeys(SECTION_ID.findall(html)))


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
        html = table.to_html(index=False, float_format=float_format.format, border=0,
                             classes="table table-sm", na_rep=na_rep)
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
        import matplotlib.pyplot as plt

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


def build_subject_report(subject: str, fragment_dirs: list[Path], out_html: Path) -> Path:
    """Assemble one ``mne.Report`` from fragments (sorted by their ``order``) and save it."""
    import mne

    report = mne.Report(title=f"E2H — sub-{subject}", verbose=False)
    fragments = sorted((read_fragment(f) for f in fragment_dirs), key=lambda m: m["order"])
    for fragment in fragments:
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
    return out_html


SUMMARY_SECTIONS = ("Decoding", "Closed loop", "Motion generation", "Control")


def _tsv_html(path: Path, float_format: str = "{:.3f}") -> str:
    table = pd.read_csv(path, sep="\t", keep_default_na=False, na_values=["nan", "NaN"])
    return table.to_html(index=False, float_format=float_format.format, border=0,
                         classes="table table-sm", na_rep="NaN")


def build_summary_report(accuracy_table: Path, closed_loop_summary: Path,
                         closed_loop_markdown: Path, closed_loop_curve: Path,
                         generation_eval: Path, control_evals: list[Path], subjects: list[str],
                         out_html: Path) -> Path:
    """The across-subject report: the accuracy table, the closed-loop summary and curves, the
    motion-generation table and the control eval tables, one section each."""
    import mne

    report = mne.Report(title="E2H — summary across subjects", verbose=False)
    links = " ".join(f'<a href="sub-{s}.html">sub-{s}</a>' for s in subjects)
    report.add_html(f"<p>Per-subject reports: {links}</p>", title="Subjects", section="Decoding",
                    tags=("decoding",))
    report.add_html(_tsv_html(accuracy_table), title="Accuracy table (held-out, per subject)",
                    section="Decoding", tags=("decoding",))
    from e2h.closedloop.commands import paper_table, read_summary_rows

    note = closed_loop_markdown.read_text().splitlines()[0]
    paper = pd.DataFrame(paper_table(read_summary_rows(closed_loop_summary)))
    report.add_html(f"<p>{note}</p>" + paper.to_html(index=False, border=0,
                                                     classes="table table-sm"),
                    title="Closed-loop summary", section="Closed loop", tags=("closed-loop",))
    report.add_html(_tsv_html(closed_loop_summary), title="Closed-loop metrics (all columns)",
                    section="Closed loop", tags=("closed-loop",))
    report.add_image(closed_loop_curve, title="Success vs time budget (mean over subjects)",
                     section="Closed loop", tags=("closed-loop",))
    report.add_html(_tsv_html(generation_eval), title="Real vs reconstruction vs generated",
                    section="Motion generation", tags=("motion-generation",))
    for path in control_evals:
        report.add_html(_tsv_html(path), title=f"Policy {path.parent.name}: eval per keyword",
                        section="Control", tags=("control",))
    with atomic_path(out_html) as tmp:
        report.save(tmp, overwrite=True, open_browser=False, verbose=False)
    return out_html


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("summary-report", help="assemble the across-subject HTML report")
    add_config_argument(p)
    p.add_argument("--accuracy-table", required=True, type=Path)
    p.add_argument("--closed-loop-summary", required=True, type=Path)
    p.add_argument("--closed-loop-curve", required=True, type=Path)
    p.add_argument("--generation-eval", required=True, type=Path)
    p.add_argument("--control-evals", required=True, type=Path, nargs="+")
    p.add_argument("--subjects", required=True, nargs="+")
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(func=_run_summary_report)

    p = subparsers.add_parser("subject-report", help="assemble the per-subject HTML report")
    add_config_argument(p)
    p.add_argument("--subject", required=True)
    p.add_argument("--fragments", required=True, nargs="+", type=Path)
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(func=_run_subject_report)


def _run_subject_report(args: argparse.Namespace) -> int:
    from e2h.tracking import RunKey, log_run

    out = build_subject_report(args.subject, args.fragments, args.out)
    sections = [read_fragment(f)["title"] for f in args.fragments]
    log_run(args.config, RunKey("report", subject=args.subject),
            params={"sections": ",".join(sections)}, artifacts=[out])
    return 0



def _run_summary_report(args: argparse.Namespace) -> int:
    from e2h.tracking import RunKey, log_run

    out = build_summary_report(args.accuracy_table, args.closed_loop_summary,
                               args.closed_loop_summary.with_suffix(".md"),
                               args.closed_loop_curve, args.generation_eval, args.control_evals,
                               args.subjects, args.out)
    log_run(args.config, RunKey("summary_report"), params={"subjects": ",".join(args.subjects)},
            artifacts=[out])
    return 0
