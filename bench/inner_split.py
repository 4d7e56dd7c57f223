"""The inner validation split of the benches that choose a recipe on training data only: the
recorded training clips of a few whole styles (takes) held out once more."""

from __future__ import annotations

from collections.abc import Collection, Sequence
from pathlib import Path

import numpy as np

from e2h.formats.motion_clip import load_clip
from e2h.motion.dataset import Clip


def training_styles(library: Sequence[Path]) -> dict[str, str]:
    """The style of every library clip of the ``train`` split, by clip name."""
    styles = {}
    for path in library:
        clip = load_clip(path)
        if clip.provenance.get("split") == "train":
            styles[clip.name] = clip.provenance.get("style", "")
    return styles


def style_of(name: str, styles: dict[str, str]) -> str:
    """The style of a training clip (a segment ``<clip>_s<k>`` has its clip's)."""
    base = name.rsplit("_s", 1)[0] if name not in styles else name
    return styles.get(base, "")


def inner_split(clips: Sequence[Clip], styles: dict[str, str], seed: int,
                chosen: Collection[str] | None = None, unrecorded: Collection[str] = ()
                ) -> tuple[list[Clip], list[Clip], set[str]]:
    """(training clips, inner validation clips, inner styles): the recorded clips of the
    ``chosen`` styles (empty or None: 3 of the recorded styles other than "normal", a draw of
    ``seed``) are the validation clips; the recorded clips of ``unrecorded`` keywords are left
    out of training too."""
    recorded = sorted({style_of(c.name, styles) for c in clips if c.recorded} - {"", "normal"})
    inner = {str(s) for s in (chosen or np.random.default_rng(seed).choice(recorded, 3,
                                                                          replace=False))}
    val = [c for c in clips if c.recorded and style_of(c.name, styles) in inner]
    train = [c for c in clips if not (c.recorded and (style_of(c.name, styles) in inner
                                                      or c.keyword in unrecorded))]
    return train, val, inner
