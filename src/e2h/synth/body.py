"""The body the synthetic motions are scripted on: joint-angle profiles (degrees, anatomical
terms: flexion, abduction, ...) of the neutral SMPL skeleton (:mod:`e2h.formats.skeleton`)
turned into SMPL local rotations, plus the root's lean, yaw and scripted flight; and the
variation a clip is drawn with."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from e2h.formats.skeleton import JOINT_INDEX, SMPL_JOINTS

# Largest rotation (deg) of each joint's local SMPL rotation the generators may produce; the
# shoulder's includes the 90° that lowers the T-pose arm. Knees and elbows are hinges (checked
# for axis and sign in the tests).
HUMAN_ROTATION_LIMITS_DEG: dict[str, float] = {
    "pelvis": 360.0, "hip": 130.0, "knee": 150.0, "ankle": 50.0, "foot": 30.0,
    "spine1": 40.0, "spine2": 40.0, "spine3": 40.0, "neck": 45.0, "head": 45.0,
    "collar": 30.0, "shoulder": 185.0, "elbow": 150.0, "wrist": 60.0, "hand": 30.0,
}


@dataclass(frozen=True)
class Variation:
    """How one clip of a keyword varies: speed and amplitude factors, the style (0/1: the
    alternative form), left ↔ right mirroring and the duration, s."""

    speed: float = 1.0
    amplitude: float = 1.0
    style: int = 0
    mirror: bool = False
    duration_s: float = 4.0


class Body:
    """Joint-angle profiles (degrees, anatomical) → SMPL local rotations for T frames."""

    def __init__(self, n_frames: int, mirror: bool = False):
        self.n = n_frames
        self.mirror = mirror
        self.local = np.zeros((n_frames, len(SMPL_JOINTS), 3, 3))
        self.local[:] = np.eye(3)
        self.yaw = np.zeros(n_frames)          # deg, about the vertical
        self.pitch = np.zeros(n_frames)        # deg, trunk lean forward (whole body)
        self.roll = np.zeros(n_frames)
        self.flight = np.zeros(n_frames)       # m above the ground-contact height
        self.flight_speed = np.zeros(n_frames)  # m/s forward during flight
        self.contacts = ("ankle", "foot")
        # Arms hang by default (T-pose lowered 80°).
        for side in ("left", "right"):
            self.shoulder(side, flex=0.0, abd=10.0)

    def _side(self, side: str) -> str:
        if self.mirror:
            return {"left": "right", "right": "left"}[side]
        return side

    def _set(self, joint: str, matrix: np.ndarray) -> None:
        self.local[:, JOINT_INDEX[joint]] = matrix

    @staticmethod
    def _euler(order: str, *angles: np.ndarray | float) -> np.ndarray:
        n = max(np.size(a) for a in angles)
        values = np.stack([np.broadcast_to(np.asarray(a, dtype=float), (n,)) for a in angles], 1)
        return Rotation.from_euler(order, values, degrees=True).as_matrix()

    def hip(self, side: str, flex=0.0, abd=0.0, twist=0.0) -> None:
        side = self._side(side)
        sign = 1.0 if side == "left" else -1.0
        self._set(f"{side}_hip", self._euler("XYZ", -np.asarray(flex), sign * np.asarray(twist),
                                             sign * np.asarray(abd)))

    def knee(self, side: str, flex=0.0) -> None:
        self._set(f"{self._side(side)}_knee", self._euler("X", np.asarray(flex)))

    def ankle(self, side: str, plantar=0.0) -> None:
        self._set(f"{self._side(side)}_ankle", self._euler("X", np.asarray(plantar)))

    def spine(self, flex=0.0, lateral=0.0, twist=0.0) -> None:
        """Trunk flexion (forward +), lateral bend (to the left +), twist (to the left +),
        spread evenly over spine1..3."""
        sign = -1.0 if self.mirror else 1.0
        rot = self._euler("XYZ", np.asarray(flex) / 3, sign * np.asarray(twist) / 3,
                          -sign * np.asarray(lateral) / 3)
        for joint in ("spine1", "spine2", "spine3"):
            self._set(joint, rot)

    def neck(self, flex=0.0) -> None:
        self._set("neck", self._euler("X", np.asarray(flex)))

    def shoulder(self, side: str, flex=0.0, abd=0.0, horiz=0.0) -> None:
        """Flexion (forward raise), abduction (sideways raise, 0 = arm down), horizontal
        adduction (towards the midline, applied about the vertical)."""
        side = self._side(side)
        sign = 1.0 if side == "left" else -1.0
        down = self._euler("XZ", -np.asarray(flex), -sign * (90.0 - np.asarray(abd)))
        self._set(f"{side}_shoulder", self._euler("Y", -sign * np.asarray(horiz)) @ down)

    def elbow(self, side: str, flex=0.0) -> None:
        side = self._side(side)
        sign = 1.0 if side == "left" else -1.0
        self._set(f"{side}_elbow", self._euler("Y", -sign * np.asarray(flex)))

    def turn(self, yaw_deg: np.ndarray) -> None:
        self.yaw = np.asarray(yaw_deg, dtype=float) * (-1.0 if self.mirror else 1.0)
