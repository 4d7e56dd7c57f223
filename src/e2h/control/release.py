"""Release checkpoints: ``resources/policies/{policy}/policy.zip`` + ``manifest.json``.

The manifest records the command, commit, config hash, robot, observation/action spec, training
steps and the eval table the policy had when released. A release is used only when its robot and
observation spec equal the running configuration's; otherwise it is refused with a message
naming the manifest field. :func:`release_policy` makes a release from a trained policy folder.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from e2h import io_utils
from e2h.errors import E2HInputError
from e2h.io_utils import atomic_dir, write_json
from e2h.tracking import git_commit

REQUIRED = ("robot", "obs_spec", "command", "commit", "config_hash", "timesteps", "eval")


def read_manifest(path: Path | str) -> dict[str, Any]:
    """A release manifest with every :data:`REQUIRED` field; errors name the file and field."""
    return io_utils.read_manifest(path, REQUIRED, "release manifest")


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


def release_policy(policy_dir: Path, eval_path: Path, out_dir: Path, train_command: str,
                   commit: str | None, config_hash: str) -> dict[str, Any]:
    """Copy ``policy.zip`` (+ ``obs_norm.npz``, ``discriminator.pt``) of a trained policy folder
    to ``out_dir`` with its manifest: robot, observation spec, the command and commit that
    trained it (None: the checkout's HEAD), the config hash, steps, clips, the eval table of
    ``eval_path``. Returns the manifest."""
    train = json.loads((policy_dir / "train.json").read_text())
    try:
        evaluation = json.loads(eval_path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise E2HInputError(eval_path, "<file>", f"not a readable eval json ({err})") from None
    if "table" not in evaluation:
        raise E2HInputError(eval_path, "table", "missing")
    manifest = {"robot": train["robot"], "obs_spec": train["obs_spec"],
                "command": train_command, "commit": commit or git_commit(),
                "config_hash": config_hash, "timesteps": train["timesteps"],
                "clips": train["clips"], "eval": evaluation["table"],
                "obs_normalized": bool(train.get("obs_normalized", False)),
                "wall_s": train.get("wall_s"), "steps_per_s": train.get("steps_per_s"),
                "stopped_at_wall_budget": train.get("stopped_at_wall_budget"),
                "eval_clips_seen_in_training": evaluation.get("clips_seen_in_training")}
    with atomic_dir(out_dir) as tmp:
        for name in ("policy.zip", "obs_norm.npz", "discriminator.pt"):
            if (policy_dir / name).is_file():
                shutil.copy2(policy_dir / name, tmp / name)
        write_json(tmp / "manifest.json", manifest)
    return manifest
