"""The report stage: the per-subject report from fragments, the across-subject summary report."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
from PIL import Image

from e2h.cli import main
from e2h.closedloop.summary import (
    SUMMARY_COLUMNS,
    summary_markdown,
    summary_rows,
    write_summary_tsv,
)
from e2h.report.subject import build_subject_report
from e2h.reporting import ReportFragment, section_ids

CONFIG = {"seed": 1,
          "vocabulary": {"words": ["walking", "waving"], "subset6": ["walking", "waving"]}}


def _fragment(folder, title, order, text):
    fragment = ReportFragment(title, order=order)
    fragment.add_text(f"<p>{text}</p>", "note", f"{title} note")
    return fragment.save(folder)


def test_subject_report_orders_the_sections_and_names_them(tmp_path):
    late = _fragment(tmp_path / "closedloop", "Closed loop", 80, "loop results")
    early = _fragment(tmp_path / "dataset", "Dataset", 10, "dataset summary")
    out = tmp_path / "sub-01.html"
    assert build_subject_report("01", [late, early], out) == ["Closed loop", "Dataset"]
    html = out.read_text()
    assert section_ids(html) == ["Dataset", "Closed_loop"]     # by order, not as given
    assert "loop results" in html and "dataset summary" in html


def test_subject_command_logs_the_sections(tmp_path, mlflow_uri):
    from e2h.tracking import find_runs

    fragment = _fragment(tmp_path / "dataset", "Dataset", 10, "dataset summary")
    out = tmp_path / "sub-02.html"
    assert main(["report", "subject", "--config-json", json.dumps(CONFIG), "--subject", "02",
                 "--fragments", str(fragment), "--out", str(out)]) == 0
    assert out.is_file()
    runs = find_runs(CONFIG, stage="report")
    assert len(runs) == 1 and runs[0].data.params["sections"] == "Dataset"


def _closed_loop_result(subject: str, success: float) -> dict:
    summary = dict.fromkeys(SUMMARY_COLUMNS[6:], 0.1) | {"success_rate": success,
                                                         "episodes": 4.0}
    return {"subject": subject, "vocab": "6", "strategy": "naive", "budget_s": 180.0,
            "budgets_s": [0.0, 180.0],
            "runs": [{"decoder": "conformer", "controller": "policy", "summary": summary,
                      "success_curve": [0.0, success],
                      "episodes": [{"intent": w, "attempts": []} for w in ("a", "b")]}]}


def test_summary_command_holds_every_section_and_the_paper_table(tmp_path, mlflow_uri):
    accuracy = tmp_path / "accuracy_table.tsv"
    pd.DataFrame({"decoder": ["conformer"], "metric": ["top1"], "sub-01": [0.5]}).to_csv(
        accuracy, sep="\t", index=False)
    rows = summary_rows([_closed_loop_result("01", 0.25), _closed_loop_result("02", 0.75)])
    closed = tmp_path / "summary.tsv"
    write_summary_tsv(rows, closed)
    closed.with_suffix(".md").write_text(summary_markdown(rows, 180.0))
    curve = tmp_path / "curve.png"
    Image.fromarray(np.zeros((8, 8, 3), np.uint8)).save(curve)
    generation = tmp_path / "generation_eval.tsv"
    pd.DataFrame({"set": ["real"], "fid": [0.0]}).to_csv(generation, sep="\t", index=False)
    control = tmp_path / "multi" / "eval.tsv"
    control.parent.mkdir()
    pd.DataFrame({"controller": ["policy"], "fall_rate": [0.0]}).to_csv(control, sep="\t",
                                                                         index=False)
    out = tmp_path / "summary.html"
    assert main(["report", "summary", "--config-json", json.dumps(CONFIG), "--accuracy-table",
                 str(accuracy), "--closed-loop-summary", str(closed), "--closed-loop-curve",
                 str(curve), "--generation-eval", str(generation), "--control-evals",
                 str(control), "--subjects", "01", "02", "--out", str(out)]) == 0
    html = out.read_text()
    assert section_ids(html) == ["Decoding", "Closed_loop", "Motion_generation", "Control"]
    # one row per condition: the mean, each subject's success in one cell (in sub-NN order)
    assert "25.0 % · 75.0 %" in html and "50.0 %" in html and "sub-01, sub-02" in html
    assert 'href="sub-02.html"' in html and "Policy multi" in html
