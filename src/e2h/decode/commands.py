"""``e2h decode features | train | accuracy-table``: the decoder stage's entry points."""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

from e2h.cli_args import add_config_argument, config_from_json


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("features", help="cue-locked wavelet features of one subject")
    add_config_argument(p)
    p.add_argument("--raw", required=True, type=Path, help="cleaned raw FIF")
    p.add_argument("--events", required=True, type=Path, help="clean events TSV")
    p.add_argument("--out", required=True, type=Path, help="features.npz to write")
    p.set_defaults(func=run_features)

    p = subparsers.add_parser("train", help="cross-validate decoders on one subject × vocabulary")
    add_config_argument(p)
    p.add_argument("--features", required=True, type=Path)
    p.add_argument("--decoders", required=True, nargs="+",
                   help="decoders to train in turn (one result folder each under --out-root)")
    p.add_argument("--vocab", required=True, choices=["6", "24"])
    p.add_argument("--out-root", required=True, type=Path,
                   help="the vocabulary's folder; results go to OUT_ROOT/<decoder>/")
    p.add_argument("--subject", default=None,
                   help="subject label (default: from a sub-XX part of --features)")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    p.set_defaults(func=run_decode)

    p = subparsers.add_parser("accuracy-table", help="the paper's accuracy table")
    p.add_argument("--config-json", type=config_from_json, dest="config", default=None,
                   help="when given, the table is logged to MLflow (stage accuracy_table)")
    p.add_argument("--predictions", required=True, nargs="+", type=Path,
                   help="predictions.tsv files (each with metrics.json beside it)")
    p.add_argument("--oracle", type=Path, default=None, help="oracle_accuracy.tsv")
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("--rendered", type=Path, default=None,
                   help="also write the table as Markdown (mean ± sd column)")
    p.add_argument("--pooled-dir", type=Path, default=None,
                   help="also write confusion matrices pooled over subjects (tsv + png)")
    p.set_defaults(func=run_accuracy_table)


def run_features(args: argparse.Namespace) -> int:
    import mne

    from e2h.decode.features import build_features, read_clean_events
    from e2h.errors import E2HInputError
    from e2h.io_utils import atomic_path

    try:
        raw = mne.io.read_raw_fif(args.raw, preload=True, verbose="ERROR")
    except (OSError, ValueError) as err:
        raise E2HInputError(args.raw, "fif", f"cannot read ({err})") from None
    events = read_clean_events(args.events)
    features = build_features(raw, events, args.config["features"],
                              args.config["vocabulary"]["words"], source=args.events)
    with atomic_path(args.out) as tmp:
        features.save(tmp)
    from e2h.tracking import RunKey, log_run

    log_run(args.config, RunKey("decode_features", subject=subject_from_path(args.out)),
            params={"raw": args.raw, "events": args.events, "out": args.out,
                    "shape_X": "x".join(map(str, features.X.shape)),
                    "features_config": json.dumps(args.config["features"], sort_keys=True)},
            metrics={"n_trials": int(features.X.shape[0]), "n_channels": len(features.ch_names),
                     "n_bands": len(features.band_freqs), "n_keywords": len(features.keywords),
                     "size_mb": args.out.stat().st_size / 2**20})
    return 0


def subject_from_path(path: Path) -> str | None:
    match = re.search(r"sub-([A-Za-z0-9]+)", str(path))
    return match.group(1) if match else None


def run_decode(args: argparse.Namespace) -> int:
    """Every requested decoder in turn on one features file (imports and loading paid once)."""
    import matplotlib

    matplotlib.use("Agg")
    import torch

    from e2h.decode.features import FeatureSet
    from e2h.decode.train import DECODERS, uses_covariances
    from e2h.errors import E2HInputError

    torch.set_num_threads(max(1, args.threads))
    torch.use_deterministic_algorithms(True, warn_only=True)  # same seed → same predictions
    unknown = [d for d in args.decoders if d not in DECODERS]
    if unknown:
        raise E2HInputError(args.features, "--decoders",
                            f"{unknown} not among {', '.join(DECODERS)}")
    features = FeatureSet.load(
        args.features, covariances=any(uses_covariances(d, args.config) for d in args.decoders))
    subject = args.subject or subject_from_path(args.features) or "unknown"
    for decoder in args.decoders:
        decode_one(features, decoder, args.vocab, subject, args.config, args.features,
                   args.out_root / decoder)
    return 0


def decode_one(features, decoder: str, vocab: str, subject: str, config: dict,
               features_path: Path, out: Path) -> None:
    """Cross-validate one decoder, fit its final model, write its folder and its MLflow run."""
    import numpy as np
    import torch

    from e2h.decode import metrics as M
    from e2h.decode.train import fit_final, run_cross_validation
    from e2h.io_utils import atomic_path, write_json
    from e2h.tracking import RunKey, log_run

    result = run_cross_validation(features, decoder, vocab, config)
    summary = M.summarize(result.predictions)
    out.mkdir(parents=True, exist_ok=True)
    final_epochs = int(np.median(result.best_epochs)) if result.best_epochs else None
    state = fit_final(features, decoder, vocab, config,
                      epochs=max(1, final_epochs) if final_epochs else None)
    with atomic_path(out / "model.pt") as tmp:
        torch.save(state, tmp)
    with atomic_path(out / "predictions.tsv") as tmp:
        result.predictions.to_csv(tmp, sep="\t", index=False, float_format="%.6g")
    confusion = M.confusion_table(result.predictions)
    with atomic_path(out / "confusion.tsv") as tmp:
        confusion.to_csv(tmp, sep="\t")
    title = f"sub-{subject} vocab-{vocab} {decoder}"
    with atomic_path(out / "confusion.png") as tmp:
        M.plot_confusion(confusion, tmp, title)
    with atomic_path(out / "learning_curves.png") as tmp:
        M.plot_learning_curves(result.metric_history, tmp, title)
    payload = {"subject": subject, "vocab": vocab, "decoder": decoder,
               "split": result.split, "best_epochs": result.best_epochs,
               "final_epochs": final_epochs, "fit_seconds": result.fit_seconds,
               "keywords": result.keywords, **summary}
    write_json(out / "metrics.json", payload)
    log_run(config, RunKey("decode", subject=subject, vocab=vocab,
                           extra=(("decoder", decoder),)),
            params={"decoder": decoder, "split": result.split,
                    "features": str(features_path),
                    "decoder_config": json.dumps(config["decoder"], sort_keys=True),
                    "features_config": json.dumps(config.get("features", {}), sort_keys=True)},
            metrics={k: v for k, v in summary.items() if isinstance(v, int | float)}
            | {"fit_seconds": result.fit_seconds},
            metric_history=result.metric_history,
            artifacts=[out / n for n in ("predictions.tsv", "metrics.json", "confusion.tsv",
                                         "confusion.png", "learning_curves.png")])


def write_pooled_confusions(pooled: dict, folder: Path) -> None:
    """One confusion matrix (tsv + png) per (vocab, decoder), summed over subjects."""
    import pandas as pd

    from e2h.decode import metrics as M
    from e2h.io_utils import atomic_dir

    with atomic_dir(folder) as tmp:
        for (vocab, decoder), tables in sorted(pooled.items()):
            confusion = M.confusion_table(pd.concat(tables, ignore_index=True))
            stem = f"vocab-{vocab}_{decoder}"
            confusion.to_csv(tmp / f"{stem}.tsv", sep="\t")
            M.plot_confusion(confusion, tmp / f"{stem}.png",
                             f"{decoder}, {vocab} words, {len(tables)} subjects pooled")


def run_accuracy_table(args: argparse.Namespace) -> int:
    import pandas as pd

    from e2h.decode import metrics as M
    from e2h.errors import E2HInputError
    from e2h.io_utils import atomic_path

    rows, pooled = [], {}
    for path in args.predictions:
        meta_path = path.parent / "metrics.json"
        if not meta_path.is_file():
            raise E2HInputError(meta_path, "metrics.json", "missing beside the predictions")
        meta = json.loads(meta_path.read_text())
        try:
            predictions = pd.read_csv(path, sep="\t", dtype={"trial_id": str, "session": str})
        except (OSError, pd.errors.ParserError) as err:
            raise E2HInputError(path, "predictions", f"not a readable TSV ({err})") from None
        for column in ("true", "predicted", "fold"):
            if column not in predictions.columns:
                raise E2HInputError(path, column, "column missing")
        scores = M.summarize(predictions)
        pooled.setdefault((str(meta["vocab"]), meta["decoder"]), []).append(predictions)
        rows.append({"decoder": meta["decoder"], "subject": str(meta["subject"]),
                     "vocab": str(meta["vocab"]), "top1": scores["top1"],
                     "top3": scores["top3"], "n_classes": scores["n_classes"]})
    oracle = None
    if args.oracle is not None:
        oracle = pd.read_csv(args.oracle, sep="\t", dtype={"subject": str, "vocab": str})
        for column in ("subject", "vocab", "top1", "top3"):
            if column not in oracle.columns:
                raise E2HInputError(args.oracle, column, "column missing")
    table = M.accuracy_table(pd.DataFrame(rows), oracle)
    with atomic_path(args.out) as tmp:
        table.to_csv(tmp, sep="\t", index=False, float_format="%.4f")
    if args.rendered is not None:
        with atomic_path(args.rendered) as tmp:
            tmp.write_text(M.render_markdown(table))
    if args.pooled_dir is not None:
        write_pooled_confusions(pooled, args.pooled_dir)
    if args.config is not None:
        from e2h.tracking import RunKey, log_run

        means = pd.DataFrame(rows).groupby(["decoder", "vocab"])[["top1", "top3"]].mean()
        metrics = {f"{d}_vocab{v}_{m}_mean": float(means.loc[(d, v), m])
                   for d, v in means.index for m in ("top1", "top3")}
        artifacts = [args.out] + ([args.rendered] if args.rendered is not None else [])
        if args.pooled_dir is not None:
            artifacts += sorted(args.pooled_dir.glob("*.png"))
        log_run(args.config, RunKey("accuracy_table"), metrics=metrics, artifacts=artifacts)
    return 0

