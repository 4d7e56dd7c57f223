"""Argument helpers shared by the stage command modules."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from e2h.config import ConfigError, resolve_config, validate_config


def add_config_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config-json", required=True, type=config_from_json, dest="config",
                        help="the configuration sections this job needs, as JSON (or @file.json)")


def config_from_json(text: str) -> dict[str, Any]:
    """The job's configuration from JSON text or ``@file.json``.

    A job's config file (written by ``stage_config`` at DAG build, from the validated config; it
    always carries ``preset``) is taken as it is: exactly the sections its rule passed, so a
    command that reads a section its rule forgot fails instead of silently using defaults. A
    config written by hand (no ``preset`` key) is completed like a workflow config: the default
    preset under it, validated, schema defaults filled.
    """
    if text.startswith("@"):
        text = Path(text[1:]).read_text()
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise argparse.ArgumentTypeError(f"--config-json is not JSON: {err}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError("--config-json must be a JSON object")
    if "preset" in value:
        return value
    try:
        return validate_config(resolve_config(value))
    except ConfigError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
