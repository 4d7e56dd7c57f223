"""``e2h <stage> <action> ...``: the entry points that Snakemake rules call.

One command group per stage, named like its rule file (``workflow/rules/<stage>.smk``) and its
package (``src/e2h/<stage>/``). Each stage's ``commands`` module contributes its actions through
``register(subparsers)``; :data:`STAGES` is the only place that names the stages. Only the chosen
stage's commands are imported, so a job pays for its own stage's libraries alone.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import signal
import sys
import time

from e2h.errors import E2HInputError
from e2h.tracking import mark_job_start

# When the job's process got here (the console script imports this module first): the start
# of the MLflow run(s) the command logs.
STARTED = time.time()

# stage → one-line help. A stage's actions are registered by ``e2h.<stage>.commands``.
STAGES: dict[str, str] = {
    "synth": "synthetic data: EEG as BIDS, keyword motion as AMASS npz",
    "eeg": "EEG dataset report, preprocessing (line noise, reference, ICA + ICLabel)",
    "decode": "wavelet features, cross-validated keyword decoders, accuracy table",
    "motion": "motion library, retargeting, generation (tokenizer + LM), the motion judge",
    "control": "physics check, feasible references, AMP policies, evaluation, renders",
    "closedloop": "executions, closed-loop episodes, summary and report section",
    "report": "per-subject and across-subject HTML reports",
    "live": "the live loop: EEG over LSL → decoder → robot in real time, feedback page",
}


def build_parser(stage: str | None = None) -> argparse.ArgumentParser:
    """The parser with every stage listed; only ``stage``'s actions (all, when None) loaded."""
    parser = argparse.ArgumentParser(prog="e2h", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    stages = parser.add_subparsers(dest="stage", required=True, metavar="STAGE")
    for name, summary in STAGES.items():
        stage_parser = stages.add_parser(name, help=summary, description=summary)
        actions = stage_parser.add_subparsers(dest="action", required=True, metavar="ACTION")
        if stage is None or stage == name:
            importlib.import_module(f"e2h.{name}.commands").register(actions)
    return parser


def _requested_stage(argv: list[str]) -> str | None:
    """The stage named on the command line (the first word that is one), if any."""
    return next((word for word in argv if word in STAGES), None)


def _exit_on_sigterm(signum: int, frame) -> None:
    raise SystemExit(128 + signum)


def main(argv: list[str] | None = None) -> int:
    mark_job_start(STARTED if argv is None else None)
    # SIGTERM (scancel, a killed snakemake's jobs) ends the command through SystemExit, so the
    # atomic writers' cleanup runs and no temporary file is left beside an output.
    if argv is None:
        signal.signal(signal.SIGTERM, _exit_on_sigterm)
    words = sys.argv[1:] if argv is None else argv
    parser = build_parser(_requested_stage(words))
    args = parser.parse_args(words)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(asctime)s %(name)s %(levelname)s: %(message)s")
    try:
        return int(args.func(args) or 0)
    except E2HInputError as err:
        print(f"e2h {args.stage} {args.action}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
