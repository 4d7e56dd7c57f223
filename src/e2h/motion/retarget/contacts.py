"""Step 2 of retargeting: foot contacts of the scaled human, and planted-foot IK targets.

A foot is in contact when its sole is within ``contact_height_m`` of the ground and its
horizontal speed below ``contact_speed_mps``. Planted feet get IK targets on the floor; with
``foot_lock`` they are also held at the segment's mean horizontal position, which removes
skating inherited from the source.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from e2h.robot.model import SIDES


def contact_labels(soles: np.ndarray, targets: np.ndarray, keypoint_names: tuple[str, ...],
                   fps: float, height_m: float, speed_mps: float) -> np.ndarray:
    """(T, 2) bool foot contacts from sole heights (T, 2) and the scaled ankle/toe targets."""
    contacts = np.zeros(soles.shape, dtype=bool)
    for k, side in enumerate(SIDES):
        idx = [keypoint_names.index(f"{side}_{n}") for n in ("ankle", "foot")]
        foot = targets[:, idx, :2].mean(axis=1)
        speed = np.zeros(len(foot))
        if len(foot) > 1:
            step = np.linalg.norm(np.diff(foot, axis=0), axis=1) * fps
            speed[1:-1] = 0.5 * (step[1:] + step[:-1])
            speed[0], speed[-1] = step[0], step[-1]
        raw = (soles[:, k] < height_m) & (speed < speed_mps)
        # Drop one-frame blips either way (a 3-frame majority vote).
        padded = np.pad(raw.astype(int), 1, mode="edge")
        contacts[:, k] = (padded[:-2] + padded[1:-1] + padded[2:]) >= 2
    return contacts


def plant_feet(targets: np.ndarray, contacts: np.ndarray, keypoint_names: tuple[str, ...],
               sole_below: Mapping[str, float], lock_xy: bool = True) -> np.ndarray:
    """IK targets with planted feet on the floor (and, with ``lock_xy``, held still).

    In contact, a foot's ankle/toe targets move vertically so that the robot sole they imply
    (``sole_below[name]`` m under each keypoint, from the robot's rest geometry) touches z = 0;
    with ``lock_xy`` they are also held at the contact segment's mean x, y (no inherited skating).
    """
    planted = targets.copy()
    for k, side in enumerate(SIDES):
        idx = [keypoint_names.index(f"{side}_{n}") for n in ("ankle", "foot")]
        below = np.array([sole_below["ankle"], sole_below["foot"]])
        for start, stop in _segments(contacts[:, k]):
            segment = targets[start:stop][:, idx]
            sole = (segment[..., 2] - below).min(axis=1)
            planted[start:stop, idx, 2] = segment[..., 2] - sole[:, None]
            if lock_xy:
                planted[start:stop, idx, :2] = segment[..., :2].mean(axis=0)
    return planted


def _segments(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))
