"""``e2h eeg dataset-report | preprocess-run | clean-subject | validate | validation-table``:
the dataset section of the report and the commands of the preprocessing rules."""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

import numpy as np
import pandas as pd

from e2h.cli_args import add_config_argument, config_from_json
from e2h.errors import E2HInputError
from e2h.io_utils import atomic_path, write_json
from e2h.paths import preprocess_outputs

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


def _find_recording(bids_root: Path, subject: str, label: str, task):
    from e2h.eeg.io import find_recordings
    from e2h.eeg.preprocess import recording_label

    matches = [p for p in find_recordings(bids_root, subject, task)
               if recording_label(p) == label]
    if not matches:
        raise E2HInputError(bids_root / f"sub-{subject}", "recording",
                            f"no recording labelled {label}")
    return matches[0]


def run_preprocess_run(args: argparse.Namespace) -> int:
    from e2h.eeg.preprocess import preprocess_recording, save_preprocessed

    bids_path = _find_recording(args.bids_root, args.subject, args.recording,
                                args.config["eeg"].get("task"))
    run = preprocess_recording(bids_path, args.config)
    save_preprocessed(run, args.out_fif, args.out_events)
    write_json(args.out_summary, run.summary)
    from e2h.tracking import RunKey, log_run

    summary = run.summary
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


def _psd_before_after(psd_raw: dict, after, line_freq: float, fmax: float):
    import matplotlib.pyplot as plt

    from e2h.eeg.preprocess import median_psd_db

    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(psd_raw["freqs"], psd_raw["db"], label="raw recording (first run)")
    cleaned = median_psd_db(after.get_data(), after.info["sfreq"], fmax)
    ax.plot(cleaned["freqs"], cleaned["db"], label="cleaned (same run)")
    ax.axvline(line_freq, color="tab:red", ls="--", lw=0.8)
    ax.set(xlabel="Frequency (Hz)", ylabel="median PSD (dB µV²/Hz)", xlim=(0, fmax),
           title=f"Before / after preprocessing (mains {line_freq:g} Hz)")
    ax.legend()
    return fig


def _component_grid(ica, labels: pd.DataFrame):
    import matplotlib.pyplot as plt
    import mne

    n = ica.n_components_
    cols = 8
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(1.6 * cols, 1.8 * rows), squeeze=False)
    patterns = ica.get_components()
    for c, ax in enumerate(axes.flat):
        if c >= n:
            ax.axis("off")
            continue
        mne.viz.plot_topomap(patterns[:, c], ica.info, axes=ax, show=False, contours=0)
        row = labels.loc[c]
        mark = "✗ " if row["excluded"] else ""
        ax.set_title(f"{mark}IC{c} {row['label']}\n{row[row['label']]:.2f}", fontsize=6,
                     color="tab:red" if row["excluded"] else "k")
    fig.suptitle("ICA components with ICLabel (✗ = removed)", fontsize=9)
    return fig


def run_clean_subject(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import mne

    from e2h.eeg.ica import apply_ica, excluded_counts, fit_ica
    from e2h.reporting import ReportFragment
    from e2h.tracking import RunKey, log_run

    cfg = args.config["preprocess"]
    out = preprocess_outputs(args.out_dir, args.subject)
    summaries = [json.loads(f.with_name(f.name.replace("_proc-prep_raw.fif",
                                                       "_proc-prep_summary.json")).read_text())
                 for f in args.runs]
    events = [f.with_name(f.name.replace("_proc-prep_raw.fif", "_proc-prep_events.tsv"))
              for f in args.runs]
    started = time.perf_counter()
    fitted = fit_ica(args.runs, cfg["ica"], int(args.config["seed"]))
    fit_s = time.perf_counter() - started
    args.out_dir.mkdir(parents=True, exist_ok=True)
    with atomic_path(out["ica"]) as tmp:
        target = tmp.with_name(tmp.stem + "-ica.fif")
        fitted.ica.save(target, overwrite=True, verbose=False)
        target.replace(tmp)
    labels = fitted.labels.copy()
    labels["ica_band_hz"] = f"{fitted.band[0]:g}-{fitted.band[1]:g}"
    with atomic_path(out["labels"]) as tmp:
        labels.round(4).to_csv(tmp, sep="\t")
    t0 = time.perf_counter()
    applied = apply_ica(args.runs, events, fitted.ica, (cfg["l_freq"], cfg["h_freq"]),
                        out["clean"], out["events"])
    apply_s = time.perf_counter() - t0

    counts = excluded_counts(fitted.labels, cfg["ica"]["reject_classes"])
    bads = {s["recording"]: s["bad_channels"] for s in summaries}
    line_freq = summaries[0]["line_freq"]
    clean = mne.io.read_raw_fif(out["clean"], preload=False, verbose=False)
    first = clean.copy().crop(0, min(clean.times[-1], summaries[0]["duration_s"] - 1))
    fragment = ReportFragment(title="Preprocessing", order=20)
    fmax = min(float(args.config.get("report", {}).get("psd_fmax", 120.0)),
               clean.info["sfreq"] / 2)
    fragment.add_figure(_psd_before_after(summaries[0]["psd_raw"], first.load_data(verbose=False),
                                          line_freq, fmax),
                        "psd_before_after", "PSD before / after",
                        "Channel-median PSD of the first run as recorded and after bad-channel "
                        "interpolation, line-noise removal, average reference, band-pass and ICA.")
    fragment.add_table(pd.DataFrame([{"recording": r, "bad_channels": ", ".join(
        f"{c} ({why})" for c, why in b.items()) or "none"} for r, b in bads.items()]),
        "bad_channels", "Bad channels (detected, interpolated)")
    fragment.add_figure(_component_grid(fitted.ica, fitted.labels), "ica_components",
                        "ICA components", fitted.note or
                        f"ICA fitted on {fitted.band[0]:g}–{fitted.band[1]:g} Hz.")
    fragment.add_table(fitted.labels.reset_index().round(3), "ica_labels",
                       "ICLabel probabilities")
    fragment.add_table(pd.DataFrame([counts]), "excluded", "Components removed per class",
                       f"threshold {cfg['ica']['reject_threshold']}")
    fragment.save(out["report"])

    timings = {"fit_ica_s": fit_s, "apply_s": apply_s,
               **{f"{k}_total": sum(s["timings"][k] for s in summaries)
                  for k in summaries[0]["timings"]}}
    summary = {"subject": args.subject, "n_components": int(fitted.ica.n_components_),
               "excluded": fitted.ica.exclude, "excluded_by_class": counts,
               "ica_band_hz": list(fitted.band), "ica_note": fitted.note,
               "bad_channels": bads, "timings": timings, **applied}
    write_json(out["summary"], summary)
    metrics = {f"excluded_{k.replace(' ', '_')}": v for k, v in counts.items()}
    metrics.update({"n_bad_channels": sum(len(b) for b in bads.values()),
                    "n_components": fitted.ica.n_components_, **timings})
    params = {"l_freq": cfg["l_freq"], "h_freq": cfg["h_freq"], "line_freq": line_freq,
              "ica_method": cfg["ica"]["method"], "ica_band": f"{fitted.band}",
              "reject_threshold": cfg["ica"]["reject_threshold"],
              "reject_classes": ",".join(cfg["ica"]["reject_classes"]),
              "bad_channels": json.dumps(bads)}
    log_run(args.config, RunKey("preprocess", subject=args.subject), params=params,
            metrics=metrics, artifacts=[out["labels"], out["summary"]])
    log.info("sub-%s: removed %s, bad %s", args.subject, counts, bads)
    return 0


def run_validate(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import mne

    from e2h.eeg.io import find_recordings, read_recording
    from e2h.eeg.validate import run_metrics, source_matches, summarize
    from e2h.reporting import ReportFragment
    from e2h.synth.bids import clean_truth_raw
    from e2h.tracking import RunKey, log_run

    cfg = args.config
    out = preprocess_outputs(args.eeg_dir, args.subject)
    truth = json.loads((args.truth_dir / f"sub-{args.subject}_truth.json").read_text())
    artefacts = pd.read_csv(args.truth_dir / f"sub-{args.subject}_artefacts.tsv", sep="\t",
                            na_values="n/a")
    patterns = np.load(args.truth_dir / f"sub-{args.subject}_patterns.npz")
    topographies = {k: patterns[f"artefact_topography_{k}"] for k in
                    ("blink", "saccade", "muscle_left", "muscle_right", "cardiac")}
    good = [n for n in patterns["ch_names"]
            if n not in {b["name"] for b in truth["bad_channels"]}]
    clean = mne.io.read_raw_fif(out["clean"], preload=False, verbose=False)
    band = (cfg["preprocess"]["l_freq"], cfg["preprocess"]["h_freq"])
    per_run, offset = [], 0
    for bids_path in find_recordings(args.bids_root, args.subject, cfg["eeg"].get("task")):
        rec = read_recording(bids_path, cfg["eeg"], cfg["vocabulary"]["words"])
        raw = rec.raw.load_data(verbose=False).pick("eeg")
        n = raw.n_times
        cleaned = clean.get_data(start=offset, stop=offset + n, picks=raw.ch_names) * 1e6
        offset += n
        session, run = int(bids_path.session), int(bids_path.run)
        truth_raw = clean_truth_raw(cfg, args.subject, session, run, args.truth_dir)
        run_art = artefacts[(artefacts["session"] == session) & (artefacts["run"] == run)]
        metrics = run_metrics(raw, cleaned, truth_raw, run_art, good, rec.line_freq, band)
        per_run.append({"recording": f"ses-{session:02d}_run-{run:02d}", **metrics})
    ica = mne.preprocessing.read_ica(out["ica"], verbose=False)
    labels = pd.read_csv(out["labels"], sep="\t", index_col="component")
    matches = source_matches(ica, labels, topographies, list(patterns["ch_names"]))
    result = summarize(per_run, matches)
    result["summary"]["subject"] = args.subject
    write_json(args.out, result)

    fragment = ReportFragment(title="Preprocessing vs ground truth", order=25)
    fragment.add_table(pd.DataFrame(per_run), "validation_runs", "Artefact metrics per run",
                       "Line power in dB re 1 µV²/Hz at the mains; eye variance removed at "
                       "frontal channels during blinks/saccades; correlation with the "
                       "artefact-free signal (median over good channels).")
    fragment.add_table(pd.DataFrame(matches), "validation_sources",
                       "Injected sources vs ICA components",
                       "found = |r| ≥ 0.8 with the true topography and removed.")
    fragment.save(args.fragment)
    log_run(cfg, RunKey("validate_preprocessing", subject=args.subject),
            metrics={k: v for k, v in result["summary"].items() if k != "subject"},
            artifacts=[args.out])
    return 0


def run_table(args: argparse.Namespace) -> int:
    rows = [json.loads(p.read_text())["summary"] for p in args.inputs]
    table = pd.DataFrame(rows)
    first = ["subject", "line_db_before", "line_db_after", "line_reduction_db",
             "eye_variance_removed", "corr_before", "corr_after", "sources_found",
             "sources_total"]
    table = table[first + [c for c in table.columns if c not in first]]
    with atomic_path(args.out) as tmp:
        table.to_csv(tmp, sep="\t", index=False, float_format="%.4f")
    print(table.to_string(index=False))
    if args.config is not None:
        from e2h.tracking import RunKey, log_run

        means = table.drop(columns="subject").mean(numeric_only=True)
        log_run(args.config, RunKey("preprocessing_table"),
                params={"subjects": " ".join(table["subject"].astype(str)),
                        "inputs": " ".join(map(str, args.inputs)), "out": args.out},
                metrics={f"mean_{k}": float(v) for k, v in means.items()},
                artifacts=[args.out])
    return 0


def run_data_report(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from e2h.eeg.dataset_report import build_dataset_fragment
    from e2h.tracking import RunKey, log_run

    fragment, metrics = build_dataset_fragment(args.config, args.subject, args.bids_root,
                                               args.truth_dir)
    out = fragment.save(args.out)
    log_run(args.config, RunKey("data_report", subject=args.subject), metrics=metrics,
            params={"bids_root": str(args.bids_root)},
            artifacts=sorted(out.glob("*.png")))
    return 0
