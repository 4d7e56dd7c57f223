"""``e2h decode features | train | accuracy-table | report``: the decoder stage's entry points."""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import matplotlib

from e2h.cli_args import add_config_argument, config_from_json
from e2h.config import ConfigError
from e2h.decode.feature_set import FeatureSet
from e2h.decode.features import write_features
from e2h.decode.registry import COVARIANCES, decoder_specs
from e2h.decode.report import build_decoding_fragment
from e2h.decode.settings import DecoderSettings, FeatureSettings
from e2h.decode.table import write_accuracy_table
from e2h.errors import E2HInputError
from e2h.settings import as_dict, from_config
from e2h.tracking import RunKey, log_run
from e2h.vocabulary import VocabularySettings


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

    p = subparsers.add_parser("report", help="decoding report fragment for one subject")
    add_config_argument(p)
    p.add_argument("--subject", required=True)
    p.add_argument("--decoder-dirs", required=True, nargs="+", type=Path,
                   help="decoder result folders (metrics.json + predictions.tsv)")
    p.add_argument("--oracle", type=Path, default=None, help="oracle_accuracy.tsv (synthetic)")
    p.add_argument("--out", required=True, type=Path, help="fragment folder to write")
    p.set_defaults(func=run_decoding_report)


def subject_from_path(path: Path) -> str | None:
    """The subject label of a ``sub-XX`` part of ``path``, if any."""
    match = re.search(r"sub-([A-Za-z0-9]+)", str(path))
    return match.group(1) if match else None


def run_features(args: argparse.Namespace) -> int:
    settings = from_config(FeatureSettings, args.config)
    features = write_features(args.raw, args.events, settings,
                              from_config(VocabularySettings, args.config).words, args.out)
    log_run(args.config, RunKey("decode_features", subject=subject_from_path(args.out)),
            params={"raw": args.raw, "events": args.events, "out": args.out,
                    "shape_X": "x".join(map(str, features.X.shape)),
                    "features_config": json.dumps(as_dict(settings), sort_keys=True)},
            metrics={"n_trials": int(features.X.shape[0]), "n_channels": len(features.ch_names),
                     "n_bands": len(features.band_freqs), "n_keywords": len(features.keywords),
                     "size_mb": args.out.stat().st_size / 2**20})
    return 0


def run_decode(args: argparse.Namespace) -> int:
    """Every requested decoder in turn on one features file (imports and loading paid once);
    one result folder and one MLflow run per decoder."""
    # heavy: torch and the models, which features, accuracy-table and report never need
    import torch

    from e2h.decode.results import train_decoder

    matplotlib.use("Agg")
    torch.set_num_threads(max(1, args.threads))
    torch.use_deterministic_algorithms(True, warn_only=True)  # same seed → same predictions
    settings = from_config(DecoderSettings, args.config)
    try:
        specs = decoder_specs(args.decoders)
    except ConfigError as err:  # before any decoder ran
        raise E2HInputError(args.features, "--decoders", str(err)) from None
    features = FeatureSet.load(
        args.features, covariances=any(s.input_of(settings) == COVARIANCES for s in specs))
    subject = args.subject or subject_from_path(args.features) or "unknown"
    subset6 = from_config(VocabularySettings, args.config).subset6
    decoder_config = json.dumps(as_dict(settings), sort_keys=True)
    features_config = json.dumps(as_dict(from_config(FeatureSettings, args.config)),
                                 sort_keys=True)
    for spec in specs:
        done = train_decoder(features, spec.name, args.vocab, subject, settings, subset6,
                             int(args.config["seed"]), args.out_root / spec.name)
        log_run(args.config, RunKey("decode", subject=subject, vocab=args.vocab,
                                    extra=(("decoder", spec.name),)),
                params={"decoder": spec.name, "split": done.result.split,
                        "features": str(args.features), "decoder_config": decoder_config,
                        "features_config": features_config},
                metrics={k: v for k, v in done.summary.items() if isinstance(v, int | float)}
                | {"fit_seconds": done.result.fit_seconds},
                metric_history=done.result.metric_history, artifacts=done.logged_files)
    return 0


def run_accuracy_table(args: argparse.Namespace) -> int:
    matplotlib.use("Agg")
    done = write_accuracy_table(args.predictions, args.out, args.oracle, args.rendered,
                                args.pooled_dir)
    if args.config is not None:
        means = done.scores.groupby(["decoder", "vocab"])[["top1", "top3"]].mean()
        metrics = {f"{d}_vocab{v}_{m}_mean": float(means.loc[(d, v), m])
                   for d, v in means.index for m in ("top1", "top3")}
        artifacts = [args.out] + ([args.rendered] if args.rendered is not None else [])
        if args.pooled_dir is not None:
            artifacts += sorted(args.pooled_dir.glob("*.png"))
        log_run(args.config, RunKey("accuracy_table"), metrics=metrics, artifacts=artifacts)
    return 0


def run_decoding_report(args: argparse.Namespace) -> int:
    matplotlib.use("Agg")
    fragment = build_decoding_fragment(args.subject, args.decoder_dirs, args.oracle)
    out = fragment.save(args.out)
    log_run(args.config, RunKey("decoding_report", subject=args.subject),
            params={"decoder_dirs": " ".join(str(d) for d in args.decoder_dirs),
                    "oracle": str(args.oracle) if args.oracle else ""},
            artifacts=sorted(out.iterdir()))
    return 0
