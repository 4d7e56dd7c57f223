"""Release checkpoints: ``resources/policies/{policy}/policy.zip`` + ``manifest.json``.

The manifest records the command, commit, config hash, robot, observation/action spec, training
steps and the eval table the policy had when released. A release is used only when its robot and
observation spec equal the running configuration's; otherwise it is refused with a message
naming the manifest field.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from e2h.errors import E2HInputError

REQUIRED = ("robot", "obs_spec", "command", "commit", "config_hash", "timesteps", "eval")


def read_manifest(path: Path | str) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise E2HInputError(path, "<file>", "release manifest does not exist")
    try:
        manifest = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise E2HInputError(path, "<file>", f"not JSON ({err})") from None
    for key in REQUIRED:
        if key not in manifest:
            raise E2HInputError(path, key, "missing")
    return manifest


def check_release(path: Path | str, robot: str, obs_spec: Mapping[str, Any]) -> dict[str, Any]:
    """The manifest, if the release matches the robot and the observation spec; else an error."""
    manifest = read_manifest(path)
    if manifest["robot"] != robot:
        raise E2HInputError(path, "robot", f"release is for {manifest['robot']!r}, the config's "
                                           f"robot is {robot!r}")
    theirs = manifest["obs_spec"]
    for key, value in obs_spec.items():
        if theirs.get(key) != value:
            raise E2HInputError(path, f"obs_spec.{key}", f"release has {theirs.get(key)!r}, this "
                                                         f"config needs {value!r}")
    return manifest
