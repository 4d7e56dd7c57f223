"""Clip selection of the control stage (which policy trains and is evaluated on which clips).

Clip names of the synthetic library are ``{keyword}_{k:02d}``; ``k`` is the *variation*. Policies
train on ``control.train_variations`` and are evaluated on ``control.eval_variations`` (clips they
never saw); when no such clip exists (e.g. the tiny preset has one variation) evaluation falls
back to the training clips and the eval table says ``seen``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from e2h.config import word_motions
from e2h.control.settings import control_settings


def variation(clip: str) -> int:
    match = re.search(r"_(\d+)$", clip)
    return int(match.group(1)) if match else 0


def control_keywords(config: Mapping[str, Any]) -> list[str]:
    settings = control_settings(config)
    if settings["keywords"]:
        return list(settings["keywords"])
    motions = word_motions(config)  # the robot performs the motion a decoded word maps to
    return list(dict.fromkeys(motions[w] for w in config["vocabulary"]["subset6"]))


def policies(config: Mapping[str, Any]) -> dict[str, list[str]]:
    """Policy name → the keywords it executes (one multi-keyword policy, or one per keyword)."""
    words = control_keywords(config)
    if control_settings(config)["per_keyword"]:
        return {w: [w] for w in words}
    return {"multi": words}


def clip_split(config: Mapping[str, Any], clips: Mapping[str, Any]
               ) -> tuple[dict[str, list[str]], dict[str, list[str]], dict[str, bool]]:
    """Per policy: training clips, evaluation clips, and whether evaluation clips were seen."""
    settings = control_settings(config)
    train_v = set(settings["train_variations"])
    eval_v = set(settings["eval_variations"])
    train, evaluate, seen = {}, {}, {}
    for name, words in policies(config).items():
        mine = sorted(c for c, src in clips.items() if src.keyword in words)
        train[name] = [c for c in mine if variation(c) in train_v] or mine
        held = [c for c in mine if variation(c) in eval_v and c not in train[name]]
        evaluate[name] = held or train[name]
        seen[name] = not held
    return train, evaluate, seen


def render_clip(evaluate: list[str], clips: Mapping[str, Any], keyword: str) -> str:
    return next(c for c in evaluate if clips[c].keyword == keyword)
