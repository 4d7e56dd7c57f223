"""The report across subjects: accuracy table, closed-loop summary, generation and control."""

from __future__ import annotations

from pathlib import Path

import mne
import pandas as pd

from e2h.closedloop.summary import paper_table, read_summary_rows
from e2h.io_utils import atomic_path

SUMMARY_SECTIONS = ("Decoding", "Closed loop", "Motion generation", "Control")


def _tsv_html(path: Path, float_format: str = "{:.3f}") -> str:
    """A TSV as an HTML table (floats formatted with ``float_format``)."""
    table = pd.read_csv(path, sep="\t", keep_default_na=False, na_values=["nan", "NaN"])
    return table.to_html(index=False, float_format=float_format.format, border=0,
                         classes="table table-sm", na_rep="NaN")


def build_summary_report(accuracy_table: Path, closed_loop_summary: Path,
                         closed_loop_markdown: Path, closed_loop_curve: Path,
                         generation_eval: Path, control_evals: list[Path], subjects: list[str],
                         out_html: Path) -> Path:
    """The across-subject report: the accuracy table, the closed-loop summary and curves, the
    motion-generation table and the control eval tables, one section each."""
    report = mne.Report(title="E2H — summary across subjects", verbose=False)
    links = " ".join(f'<a href="sub-{s}.html">sub-{s}</a>' for s in subjects)
    report.add_html(f"<p>Per-subject reports: {links}</p>", title="Subjects", section="Decoding",
                    tags=("decoding",))
    report.add_html(_tsv_html(accuracy_table), title="Accuracy table (held-out, per subject)",
                    section="Decoding", tags=("decoding",))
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
