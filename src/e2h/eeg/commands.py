"""``e2h eeg dataset-report | preprocess-run | clean-subject | validate | validation-table``:
the dataset section of the report and the commands of the preprocessing rules."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import matplotlib

from e2h.cli_args import add_config_argument, config_from_json
from e2h.eeg.clean import clean_subject
from e2h.eeg.dataset_report import build_dataset_fragment
from e2h.eeg.preprocess import preprocess_run
from e2h.eeg.settings import EEGSettings, PreprocessSettings, ReportSettings
from e2h.eeg.validate import validate_subject, validation_table
from e2h.paths import preprocess_outputs
from e2h.settings import from_config
from e2h.synth.eeg import SynthEEGSpec
from e2h.synth.settings import SynthEEGSettings
from e2h.tracking import RunKey, log_run
from e2h.vocabulary import VocabularySettings

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("dataset-report", help="dataset report fragment for one subject")
    add_config_argument(p)
    p.add_argument("--subject", required=True)
    p.add_argument("--bids-root", required=True, type=Path)
    p.add_argument("--truth-dir", type=Path, default=None,
                   help="derivatives/synth/sub-XX of a synthetic dataset")
    p.add_argument("--out", required=True, type=Path, help="fragment folder to write")
    p.set_defaults(func=run_data_report)

    p = subparsers.add_parser("preprocess-run", help="bad channels, line noise, reference: 1 run")
    add_config_argument(p)
    p.add_argument("--bids-root", required=True, type=Path)
    p.add_argument("--subject", required=True)
    p.add_argument("--recording", required=True, help="e.g. ses-01_task-silentspeech_run-01")
    p.add_argument("--out-fif", required=True, type=Path)
    p.add_argument("--out-events", required=True, type=Path)
    p.add_argument("--out-summary", required=True, type=Path)
    p.set_defaults(func=run_preprocess_run)

    p = subparsers.add_parser("clean-subject", help="ICA + ICLabel over a subject's runs, apply")
    add_config_argument(p)
    p.add_argument("--subject", required=True)
    p.add_argument("--runs", required=True, nargs="+", type=Path, help="preprocessed run FIFs")
    p.add_argument("--out-dir", required=True, type=Path, help="results/eeg/sub-XX")
    p.set_defaults(func=run_clean_subject)

    p = subparsers.add_parser("validate", help="metrics against synthetic truth")
    add_config_argument(p)
    p.add_argument("--subject", required=True)
    p.add_argument("--bids-root", required=True, type=Path)
    p.add_argument("--truth-dir", required=True, type=Path)
    p.add_argument("--eeg-dir", required=True, type=Path, help="results/eeg/sub-XX")
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("--fragment", required=True, type=Path)
    p.set_defaults(func=run_validate)

    p = subparsers.add_parser("validation-table", help="per-subject validation table")
    p.add_argument("--config-json", type=config_from_json, dest="config", default=None,
                   help="when given, the table is logged to MLflow (stage preprocessing_table)")
    p.add_argument("--inputs", required=True, nargs="+", type=Path)
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(func=run_table)


def run_preprocess_run(args: argparse.Namespace) -> int:
    summary = preprocess_run(args.bids_root, args.subject, args.recording,
                             from_config(EEGSettings, args.config),
                             from_config(PreprocessSettings, args.config),
                             from_config(VocabularySettings, args.config).words, args.out_fif,
                             args.out_events, args.out_summary)
    log_run(args.config, RunKey("preprocess_run", subject=args.subject,
                                extra=(("recording", args.recording),)),
            params={"recording": args.recording, "file": summary["file"],
                    "line_freq": summary["line_freq"],
                    "line_freqs_removed": summary["line_freqs_removed"],
                    "bad_channels": summary["bad_channels"],
                    "dropped_unplaced": summary["dropped_unplaced"],
                    "out_fif": args.out_fif, "out_events": args.out_events},
            metrics={"sfreq": summary["sfreq"], "n_channels": summary["n_channels"],
                     "duration_s": summary["duration_s"], "n_trials": summary["n_trials"],
                     "n_bad_channels": len(summary["bad_channels"]), "nan_s": summary["nan_s"],
                     **{f"time_{k}": v for k, v in summary["timings"].items()}},
            artifacts=[args.out_summary])
    return 0


def run_clean_subject(args: argparse.Namespace) -> int:
    matplotlib.use("Agg")
    cfg = from_config(PreprocessSettings, args.config)
    done = clean_subject(args.subject, args.runs, args.out_dir, cfg,
                         from_config(ReportSettings, args.config), int(args.config["seed"]))
    metrics = {f"excluded_{k.replace(' ', '_')}": v for k, v in done.counts.items()}
    metrics.update({"n_bad_channels": sum(len(b) for b in done.bads.values()),
                    "n_components": done.fitted.ica.n_components_, **done.timings})
    params = {"l_freq": cfg.l_freq, "h_freq": cfg.h_freq, "line_freq": done.line_freq,
              "ica_method": cfg.ica.method, "ica_band": f"{done.fitted.band}",
              "reject_threshold": cfg.ica.reject_threshold,
              "reject_classes": ",".join(cfg.ica.reject_classes),
              "bad_channels": json.dumps(done.bads)}
    out = preprocess_outputs(args.out_dir, args.subject)
    log_run(args.config, RunKey("preprocess", subject=args.subject), params=params,
            metrics=metrics, artifacts=[out["labels"], out["summary"]])
    return 0


def run_validate(args: argparse.Namespace) -> int:
    matplotlib.use("Agg")
    spec = SynthEEGSpec.from_settings(from_config(SynthEEGSettings, args.config),
                                      from_config(VocabularySettings, args.config).words,
                                      int(args.config["seed"]))
    result = validate_subject(args.subject, args.bids_root, args.truth_dir, args.eeg_dir,
                              from_config(EEGSettings, args.config),
                              from_config(PreprocessSettings, args.config), spec, args.out,
                              args.fragment)
    log_run(args.config, RunKey("validate_preprocessing", subject=args.subject),
            metrics={k: v for k, v in result["summary"].items() if k != "subject"},
            artifacts=[args.out])
    return 0


def run_table(args: argparse.Namespace) -> int:
    table = validation_table(args.inputs, args.out)
    print(table.to_string(index=False))
    if args.config is not None:
        means = table.drop(columns="subject").mean(numeric_only=True)
        log_run(args.config, RunKey("preprocessing_table"),
                params={"subjects": " ".join(table["subject"].astype(str)),
                        "inputs": " ".join(map(str, args.inputs)), "out": args.out},
                metrics={f"mean_{k}": float(v) for k, v in means.items()},
                artifacts=[args.out])
    return 0


def run_data_report(args: argparse.Namespace) -> int:
    matplotlib.use("Agg")
    fragment, metrics = build_dataset_fragment(
        from_config(EEGSettings, args.config), from_config(ReportSettings, args.config),
        from_config(VocabularySettings, args.config), args.subject, args.bids_root,
        args.truth_dir)
    out = fragment.save(args.out)
    log_run(args.config, RunKey("data_report", subject=args.subject), metrics=metrics,
            params={"bids_root": str(args.bids_root)},
            artifacts=sorted(out.glob("*.png")))
    return 0
