"""Motion releases: the tokenizer, LM and judge trained by the pipeline, committed under
``resources/motion/`` with a manifest, so a run generates and judges with them without
training (``motion.model: release``; ``train`` trains them in the DAG).

A release folder holds :data:`MODEL_FILES` and ``manifest.json``: the command and commit that
trained it, the config hash, the models' keywords and judge joints, the data sources with
their licences and how many of their clips trained / were held out, the training budgets and
the evaluation tables the models had when released (:func:`make_release`). A release is used
only when it knows every keyword the run generates and its judge's joints are keypoints of the
configured robot; otherwise the DAG build (:func:`check_release`) or the install job
(:func:`install_release`) stops with one line naming the manifest field. Light on purpose:
imported when Snakemake builds the DAG.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from e2h import io_utils
from e2h.config import REPO_ROOT, ConfigError
from e2h.errors import E2HInputError
from e2h.io_utils import atomic_dir, atomic_path, write_json
from e2h.motion.settings import MotionSettings
from e2h.motion.sources import SYNTHETIC, resolved_sources
from e2h.tracking import git_commit

MODELS = ("tokenizer", "lm", "judge")
MODEL_FILES = tuple(f"{m}.{ext}" for m in MODELS for ext in ("pt", "json"))
REQUIRED = ("command", "commit", "config_hash", "keywords", "judge_joints", "sources", "eval")
DEFAULT_DIR = REPO_ROOT / "resources" / "motion"


def release_dir(motion: MotionSettings) -> Path:
    """``motion.release_dir``, or the release committed with the code (``resources/motion``,
    whatever the working directory of the run)."""
    return Path(motion.release_dir) if motion.release_dir else DEFAULT_DIR


def read_manifest(path: Path | str) -> dict[str, Any]:
    """A release manifest with every :data:`REQUIRED` field; errors name the file and field."""
    return io_utils.read_manifest(path, REQUIRED, "motion release manifest")


def check_release(motion: MotionSettings, keywords: Sequence[str]) -> dict[str, Any]:
    """The manifest of the configured release, if it has every model file and knows every
    generation keyword (at DAG build).

    Raises:
        ConfigError: one line naming ``motion.model`` and what the release lacks.
    """
    folder = release_dir(motion)
    missing = [f for f in (*MODEL_FILES, "manifest.json") if not (folder / f).is_file()]
    if missing:
        raise ConfigError(f"config key motion.model: release, but {folder / missing[0]} does "
                          f"not exist (use motion.model: train, or point motion.release_dir at "
                          f"a release)")
    try:
        manifest = read_manifest(folder / "manifest.json")
    except E2HInputError as err:
        raise ConfigError(f"config key motion.model: release, but {err}") from None
    unknown = [k for k in keywords if k not in manifest["keywords"]]
    if unknown:
        raise ConfigError(f"config key motion.model: release {folder} knows no motion "
                          f"{unknown[0]!r} (its keywords: {', '.join(manifest['keywords'])}); "
                          f"use motion.model: train")
    return manifest


def install_release(folder: Path, model_dir: Path, keywords: Sequence[str],
                    keypoints: Sequence[str]) -> dict[str, Any]:
    """Copy the release's model files into the run's model folder (what the training rules
    would have written), after checking its keywords and that its judge's joints are keypoints
    of the robot; returns the manifest.

    Raises:
        E2HInputError: naming the manifest field the run does not match.
    """
    manifest = read_manifest(folder / "manifest.json")
    unknown = [k for k in keywords if k not in manifest["keywords"]]
    if unknown:
        raise E2HInputError(folder / "manifest.json", "keywords",
                            f"no motion {unknown[0]!r}; use motion.model: train")
    lacking = [j for j in manifest["judge_joints"] if j not in set(keypoints)]
    if lacking:
        raise E2HInputError(folder / "manifest.json", "judge_joints",
                            f"the robot has no keypoints {lacking}; use motion.model: train")
    for name in MODEL_FILES:
        with atomic_path(model_dir / name) as tmp:
            shutil.copyfile(folder / name, tmp)
    return manifest


def source_records(motion: MotionSettings, library: Sequence[Mapping[str, str]]
                   ) -> list[dict[str, Any]]:
    """The manifest's ``sources``: per configured source its name, kind, root, split, licence
    (``licence``, else the first line of ``<root>/LICENSE``), terms (``<root>/SOURCE.md``) and
    its clips trained on / held out (``library``: rows of ``library_clips.tsv``)."""
    out = []
    for source in resolved_sources(motion):
        mine = [r for r in library if r["source"] == source.name]
        record: dict[str, Any] = {
            "name": source.name, "kind": source.kind, "root": source.root,
            "held_out": source.held_out, "held_out_by": source.held_out_by,
            "clips_train": sum(r["split"] == "train" for r in mine),
            "clips_heldout": sum(r["split"] == "heldout" for r in mine),
            "clips_unsplit": sum(r["split"] == "" for r in mine)}
        if source.kind == SYNTHETIC:
            record["licence"] = "synthetic (e2h's procedural library; no third-party data)"
        else:
            root = Path(source.root)
            licence = root / "LICENSE"
            first = next((ln.strip() for ln in licence.read_text().splitlines() if ln.strip()),
                         None) if licence.is_file() else None
            record["licence"] = source.licence or first
            terms = root / "SOURCE.md"
            record["terms"] = terms.read_text() if terms.is_file() else None
        out.append(record)
    return out


def make_release(model_dir: Path, evaluations: Mapping[str, Path], library_table: Path,
                 motion: MotionSettings, config_hash: str, command: str, commit: str | None,
                 out_dir: Path) -> dict[str, Any]:
    """Copy the trained models of ``model_dir`` to ``out_dir`` with their manifest: the
    ``command`` and ``commit`` (None: the checkout's HEAD) that trained them, the config hash,
    keywords, judge joints, sources (:func:`source_records`), budgets (the models' summaries)
    and the evaluation tables (``evaluations``: name → json file). Returns the manifest."""
    summaries = {}
    for model in MODELS:
        try:
            summaries[model] = json.loads((model_dir / f"{model}.json").read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise E2HInputError(model_dir / f"{model}.json", "<file>",
                                f"not a readable model summary ({err})") from None
    tables = {}
    for name, path in evaluations.items():
        try:
            tables[name] = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise E2HInputError(path, "<file>", f"not a readable eval json ({err})") from None
    with open(library_table) as handle:
        header, *lines = [ln.rstrip("\n").split("\t") for ln in handle]
    library = [dict(zip(header, ln, strict=True)) for ln in lines]
    manifest = {"command": command, "commit": commit or git_commit(),
                "config_hash": config_hash, "keywords": summaries["judge"]["keywords"],
                "judge_joints": summaries["judge"]["joints"],
                "sources": source_records(motion, library),
                "budget": {m: {"sizes": s.get("sizes"), "training": s.get("training"),
                               "train_seconds": s.get("train_seconds")}
                           for m, s in summaries.items()},
                "eval": tables}
    with atomic_dir(out_dir) as tmp:
        for name in MODEL_FILES:
            shutil.copy2(model_dir / name, tmp / name)
        write_json(tmp / "manifest.json", manifest)
    return manifest
