"""Step 5 of retargeting: the root shifted vertically so that planted feet touch the floor."""

from __future__ import annotations

import numpy as np

from e2h.robot.model import SIDES, RobotModel


def sole_heights(qpos: np.ndarray, robot: RobotModel) -> np.ndarray:
    """Lowest sole-corner height (T, 2) per foot (left, right), metres."""
    out = np.zeros((len(qpos), 2))
    for t, q in enumerate(qpos):
        robot.forward(q)
        for k, side in enumerate(SIDES):
            out[t, k] = robot.data.site_xpos[robot.sole_sites[side], 2].min()
    return out


def ground_offsets(soles: np.ndarray, contacts: np.ndarray) -> np.ndarray:
    """Vertical root shift (T,) m: planted feet touch z = 0 (interpolated between contact frames)
    and no sole goes below z = 0."""
    n_frames = len(soles)
    in_contact = contacts.any(axis=1)
    wanted = np.full(n_frames, np.nan)
    lowest_planted = np.where(contacts, soles, np.inf).min(axis=1)
    wanted[in_contact] = -lowest_planted[in_contact]
    if in_contact.any():
        t = np.arange(n_frames)
        offsets = np.interp(t, t[in_contact], wanted[in_contact])
    else:
        offsets = np.zeros(n_frames)
    return np.maximum(offsets, -soles.min(axis=1))
