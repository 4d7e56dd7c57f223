"""Clip selection of the control stage (which policy trains and is evaluated on which clips).

Clip names of the synthetic library are ``{keyword}_{k:02d}``; ``k`` is the *variation*. Policies
train on ``control.train_variations`` and are evaluated on ``control.eval_variations`` (clips they
never saw); when no such clip exists (e.g. the tiny preset has one variation) evaluation falls
back to the training clips and the eval table says ``seen``.

Imported by ``workflow/rules/control.smk`` when the DAG is built: it stays light (no MuJoCo,
torch or SB3).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from e2h.control.settings import ControlSettings
from e2h.vocabulary import VocabularySettings


def variation(clip: str) -> int:
    """The ``k`` of a clip named ``{keyword}_{k}`` (0 when the name has no such suffix)."""
    match = re.search(r"_(\d+)$", clip)
    return int(match.group(1)) if match else 0


def control_keywords(control: ControlSettings, vocabulary: VocabularySettings) -> list[str]:
    """The motion keywords the policies execute: ``control.keywords``, else the motions of the
    6-word subset (the robot performs the motion a decoded word maps to)."""
    if control.keywords:
        return list(control.keywords)
    motions = vocabulary.word_motions()
    return list(dict.fromkeys(motions[w] for w in vocabulary.subset6))


def policies(control: ControlSettings, vocabulary: VocabularySettings) -> dict[str, list[str]]:
    """Policy name → the keywords it executes (one multi-keyword policy, or one per keyword)."""
    words = control_keywords(control, vocabulary)
    if control.per_keyword:
        return {w: [w] for w in words}
    return {"multi": words}


def clip_split(control: ControlSettings, vocabulary: VocabularySettings,
               clips: Mapping[str, Any]
               ) -> tuple[dict[str, list[str]], dict[str, list[str]], dict[str, bool]]:
    """Per policy: training clips, evaluation clips, and whether evaluation clips were seen.

    ``clips``: clip name → its source (anything with a ``keyword`` attribute)."""
    train_v = set(control.train_variations)
    eval_v = set(control.eval_variations)
    train, evaluate, seen = {}, {}, {}
    for name, words in policies(control, vocabulary).items():
        mine = sorted(c for c, src in clips.items() if src.keyword in words)
        train[name] = [c for c in mine if variation(c) in train_v] or mine
        held = [c for c in mine if variation(c) in eval_v and c not in train[name]]
        evaluate[name] = held or train[name]
        seen[name] = not held
    return train, evaluate, seen


def render_clip(evaluate: list[str], clips: Mapping[str, Any], keyword: str) -> str:
    """The first evaluation clip of ``keyword`` (the one a policy is rendered on), else (a
    keyword without an evaluation clip, e.g. a motion-capture library whose only clip of it is
    not named ``{keyword}_{k}``) its first clip."""
    return next((c for c in evaluate if clips[c].keyword == keyword), None) or next(
        c for c in sorted(clips) if clips[c].keyword == keyword)
