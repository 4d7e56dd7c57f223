"""``e2h live run | replay``: the live loop over LSL, and a recording played as its streams.

``e2h live run --subject 01`` decodes the subject's live EEG stream (``live.stream``) at every cue
of the marker stream and drives the robot, with the feedback page on loopback (its address is
printed). ``--replay <recording>`` first starts ``e2h live replay`` on that recording of the
subject (in its own process), so the whole live path runs on one machine without hardware; with
``--intent`` the replay holds only that keyword's trials, one per ``--interval-s``, and one
episode per ``--strategies`` entry runs on it, unattended (``live.respond: simulated``).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from e2h.cli_args import config_from_json
from e2h.config import load_config
from e2h.live.replay import Faults
from e2h.live.run import live_episodes, replay_recording
from e2h.live.settings import LiveSettings
from e2h.settings import as_dict, from_config
from e2h.tracking import RunKey, log_run, standalone_invocation

log = logging.getLogger(__name__)


def _config_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config-json", type=config_from_json, dest="config", default=None,
                   help="the workflow's config as JSON or @file (a hand-written one is "
                        "completed with the schema defaults); default: config.yaml")


def _config(args: argparse.Namespace) -> dict:
    return args.config if args.config is not None else load_config()


def _replay_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--intent", default=None, help="replay only this keyword's trials")
    p.add_argument("--interval-s", type=float, default=12.0,
                   help="seconds between replayed cues with --intent")
    p.add_argument("--max-trials", type=int, default=None)
    p.add_argument("--stall-at-s", type=float, default=None, help="fault: the EEG stalls then")
    p.add_argument("--stall-s", type=float, default=2.0)
    p.add_argument("--drop-at-s", type=float, default=None, help="fault: samples dropped then")
    p.add_argument("--drop-s", type=float, default=0.2)
    p.add_argument("--unknown-cue-at-s", type=float, default=None,
                   help="fault: a marker that is no keyword then")


def _faults(args: argparse.Namespace) -> Faults:
    return Faults(stall_at_s=args.stall_at_s, stall_s=args.stall_s, drop_at_s=args.drop_at_s,
                  drop_s=args.drop_s, unknown_cue_at_s=args.unknown_cue_at_s)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("replay", help="play a BIDS recording as LSL EEG + marker streams")
    _config_argument(p)
    p.add_argument("--subject", required=True)
    p.add_argument("--recording", required=True, help="e.g. ses-01_task-silentspeech_run-01")
    _replay_arguments(p)
    p.set_defaults(func=run_replay)

    p = subparsers.add_parser("run", help="the live loop: LSL EEG → decoder → robot, with the "
                              "feedback page on loopback")
    _config_argument(p)
    p.add_argument("--subject", required=True)
    p.add_argument("--replay", default=None, metavar="RECORDING",
                   help="first play this recording of the subject as the streams")
    p.add_argument("--strategies", nargs="+", default=None,
                   help="one episode per strategy (default: live.strategy)")
    p.add_argument("--out-dir", type=Path, required=True)
    p.add_argument("--hold-s", type=float, default=0.5,
                   help="seconds the page shows each episode's summary before going on")
    _replay_arguments(p)
    p.set_defaults(func=run_live)


def run_replay(args: argparse.Namespace) -> int:
    replay_recording(_config(args), args.subject, args.recording, args.intent, args.interval_s,
                     args.max_trials, _faults(args))
    return 0


def run_live(args: argparse.Namespace) -> int:
    config = _config(args)
    settings = from_config(LiveSettings, config)
    with standalone_invocation(config, "e2h live run"):
        metrics = live_episodes(config, args.subject, args.out_dir,
                                args.strategies or [settings.strategy], replay=args.replay,
                                intent=args.intent, interval_s=args.interval_s,
                                max_trials=args.max_trials, faults=_faults(args),
                                hold_s=args.hold_s)
        log_run(config, RunKey("live", subject=args.subject, vocab=settings.vocab),
                params=as_dict(settings) | {"replay": args.replay or "", "intent": args.intent},
                metrics=metrics, artifacts=sorted(args.out_dir.glob("*.tsv"))
                + sorted(args.out_dir.glob("*.json")))
    return 0
