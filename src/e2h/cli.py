"""``e2h <command> ...``: the entry points that Snakemake rules call.

Each stage module contributes its commands through a ``register(subparsers)`` function; the list
below is the only place that names them.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import signal
import sys
import time

# When the job's process got here (the console script imports this module first): the start
# of the MLflow run(s) the command logs.
STARTED = time.time()

COMMAND_MODULES = (
    "e2h.synth.commands",
    "e2h.eeg.commands",
    "e2h.eeg.preprocess_commands",
    "e2h.decode.commands",
    "e2h.decode.report",
    "e2h.motion.commands",
    "e2h.control.commands",
    "e2h.motion.generate_commands",
    "e2h.closedloop.commands",
    "e2h.closedloop.report",
    "e2h.report",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="e2h", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def _exit_on_sigterm(signum: int, frame) -> None:
    raise SystemExit(128 + signum)


def main(argv: list[str] | None = None) -> int:
    from e2h.tracking import mark_job_start

    mark_job_start(STARTED if argv is None else None)
    # SIGTERM (scancel, a killed snakemake's jobs) ends the command through SystemExit, so the
    # atomic writers' cleanup runs and no temporary file is left beside an output.
    if argv is None:
        signal.signal(signal.SIGTERM, _exit_on_sigterm)
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(asctime)s %(name)s %(levelname)s: %(message)s")
    from e2h.errors import E2HInputError

    try:
        return int(args.func(args) or 0)
    except E2HInputError as err:
        print(f"e2h {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
