"""``e2h synth eeg`` (one subject), ``e2h synth eeg-dataset`` (dataset-level files) and
``e2h synth motion`` (the synthetic keyword motion library)."""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

from e2h.cli_args import add_config_argument
from e2h.settings import as_dict, from_config
from e2h.synth.motion import synthesize_library
from e2h.synth.settings import MotionSynthSettings, SynthEEGSettings
from e2h.tracking import RunKey, log_run
from e2h.vocabulary import VocabularySettings

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("eeg", help="generate one synthetic subject as BIDS")
    add_config_argument(p)
    p.add_argument("--subject", required=True, help="subject label, e.g. 01")
    p.add_argument("--bids-root", required=True, type=Path)
    p.add_argument("--truth-root", required=True, type=Path, help="derivatives/synth folder")
    p.set_defaults(func=run_synth_eeg)

    p = subparsers.add_parser("eeg-dataset",
                              help="dataset_description, participants, README, oracle table")
    add_config_argument(p)
    p.add_argument("--subjects", required=True, nargs="+")
    p.add_argument("--bids-root", required=True, type=Path)
    p.add_argument("--truth-root", required=True, type=Path)
    p.set_defaults(func=run_synth_dataset)

    p = subparsers.add_parser("motion", help="write the synthetic keyword motion library "
                              "(AMASS-format npz)")
    add_config_argument(p)
    p.add_argument("--out-dir", required=True, type=Path)
    p.set_defaults(func=run_synth_motion)


def run_synth_eeg(args: argparse.Namespace) -> int:
    # heavy: mne, mne_bids and sklearn, which `synth motion` never needs
    from e2h.synth.bids import folder_mb, synthesize_subject

    eeg = from_config(SynthEEGSettings, args.config)
    truth = synthesize_subject(eeg, from_config(VocabularySettings, args.config),
                               int(args.config["seed"]), args.subject, args.bids_root,
                               args.truth_root)
    bids_mb = folder_mb(args.bids_root / f"sub-{args.subject}")
    truth_mb = folder_mb(args.truth_root / f"sub-{args.subject}")
    log.info("sub-%s: %.1f s, BIDS %.1f MB, truth %.1f MB, oracle %s", args.subject,
             truth["generation_s"], bids_mb, truth_mb,
             {v: round(a["top1"], 3) for v, a in truth["oracle"].items()})
    metrics = {"generation_s": truth["generation_s"], "bids_mb": bids_mb, "truth_mb": truth_mb,
               "snr_db": truth["snr_db"], "n_trials": truth["n_trials"]}
    for vocab, acc in truth["oracle"].items():
        metrics[f"oracle_{vocab}_top1"] = acc["top1"]
        metrics[f"oracle_{vocab}_top3"] = acc["top3"]
    params = {k: v for k, v in as_dict(eeg).items() if not isinstance(v, dict)}
    params["bad_channels"] = ",".join(f"{b['name']}:{b['kind']}" for b in truth["bad_channels"])
    log_run(args.config, RunKey("synthesize_eeg", subject=args.subject), params=params,
            metrics=metrics,
            artifacts=[args.truth_root / f"sub-{args.subject}" / f"sub-{args.subject}_truth.json"])
    return 0


def run_synth_dataset(args: argparse.Namespace) -> int:
    # heavy: mne, mne_bids and sklearn, which `synth motion` never needs
    from e2h.synth.bids import write_dataset_files

    table = write_dataset_files(from_config(SynthEEGSettings, args.config),
                                from_config(VocabularySettings, args.config), args.bids_root,
                                args.truth_root, args.subjects)
    log.info("oracle accuracy:\n%s", table.to_string(index=False))
    means = table.groupby("vocab")[["top1", "top3"]].mean()
    metrics = {f"oracle_vocab{v}_{m}_mean": float(means.loc[v, m])
               for v in means.index for m in means.columns}
    log_run(args.config, RunKey("synthesize_eeg_dataset"), metrics=metrics,
            params={"subjects": ",".join(args.subjects)},
            artifacts=[args.truth_root / "oracle_accuracy.tsv"])
    return 0


def run_synth_motion(args: argparse.Namespace) -> int:
    synth = from_config(MotionSynthSettings, args.config)
    start = time.perf_counter()
    paths = synthesize_library(synth, from_config(VocabularySettings, args.config),
                               int(args.config["seed"]), args.out_dir)
    log.info("wrote %d synthetic clips to %s in %.1f s", len(paths), args.out_dir,
             time.perf_counter() - start)
    log_run(args.config, RunKey("synthesize_motion"),
            params={"out_dir": args.out_dir, "clips": " ".join(p.stem for p in paths),
                    "synth_config": json.dumps(as_dict(synth), sort_keys=True)},
            metrics={"n_clips": len(paths),
                     "size_mb": sum(p.stat().st_size for p in paths) / 2**20})
    return 0
