"""Expert transitions for the discriminator: consecutive AMP state pairs (s, s′) of references.

The references are normally the dynamically feasible trajectories of
:mod:`e2h.control.feasibility` (robot clips at the control rate, ``source: feasible``); the
features are :func:`e2h.control.state.amp_state`, the same function the env applies to the
policy's states, so expert and policy pairs are comparable feature by feature.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from e2h.control.reference import Reference


def expert_pairs(references: Sequence[Reference]) -> np.ndarray:
    """(N, 2F) pairs of consecutive AMP states over all references (N = Σ (T − 1))."""
    pairs = [np.concatenate([r.amp[:-1], r.amp[1:]], axis=1) for r in references
             if r.n_frames >= 2]
    if not pairs:
        raise ValueError("no reference has two frames: no expert transitions")
    return np.concatenate(pairs).astype(np.float32)
