"""``e2h report subject | summary | ui``: the per-subject and the across-subject HTML reports
(each parses its arguments, calls one library function and logs one MLflow run), and the MLflow
UI opened on the runs (``ui``, by hand)."""

from __future__ import annotations

import argparse
from pathlib import Path

from e2h.cli_args import add_config_argument, config_from_json
from e2h.report.subject import build_subject_report
from e2h.report.summary import build_summary_report
from e2h.report.ui import serve
from e2h.tracking import RunKey, log_run


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("summary", help="assemble the across-subject HTML report")
    add_config_argument(p)
    p.add_argument("--accuracy-table", required=True, type=Path)
    p.add_argument("--closed-loop-summary", required=True, type=Path)
    p.add_argument("--closed-loop-curve", required=True, type=Path)
    p.add_argument("--generation-eval", required=True, type=Path)
    p.add_argument("--control-evals", required=True, type=Path, nargs="+")
    p.add_argument("--subjects", required=True, nargs="+")
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(func=_run_summary_report)

    p = subparsers.add_parser("ui", help="MLflow's UI on this run's results, opened on the runs "
                              "(prints the address to open)")
    p.add_argument("--config-json", type=config_from_json, dest="config", default=None,
                   help="the workflow's config (tracking, results_dir); default: the schema's, "
                        "i.e. results/mlflow.db under the working directory")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (loopback)")
    p.add_argument("--port", type=int, default=5000)
    p.set_defaults(func=_run_ui)

    p = subparsers.add_parser("subject", help="assemble the per-subject HTML report")
    add_config_argument(p)
    p.add_argument("--subject", required=True)
    p.add_argument("--fragments", required=True, nargs="+", type=Path)
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(func=_run_subject_report)


def _run_subject_report(args: argparse.Namespace) -> int:
    sections = build_subject_report(args.subject, args.fragments, args.out)
    log_run(args.config, RunKey("report", subject=args.subject),
            params={"sections": ",".join(sections)}, artifacts=[args.out])
    return 0


def _run_summary_report(args: argparse.Namespace) -> int:
    out = build_summary_report(args.accuracy_table, args.closed_loop_summary,
                               args.closed_loop_summary.with_suffix(".md"),
                               args.closed_loop_curve, args.generation_eval, args.control_evals,
                               args.subjects, args.out)
    log_run(args.config, RunKey("summary_report"), params={"subjects": ",".join(args.subjects)},
            artifacts=[out])
    return 0


def _run_ui(args: argparse.Namespace) -> int:
    serve(args.config, args.host, args.port)  # does not return: the process becomes the UI
    return 0
