"""Synthetic keyword motion library: procedural SMPL motions for the 24 vocabulary keywords.

Every clip is built from a few periodic joint-angle profiles on the neutral SMPL skeleton
(:mod:`e2h.formats.skeleton`) and written as an AMASS-format npz (``poses`` (T, 156) axis-angle,
``trans`` (T, 3) m z-up, ``betas``, ``gender``, ``mocap_framerate``, plus ``keyword``) under
``resources/synth_motion/``. Angles are in degrees in the table, in anatomical terms (flexion,
abduction, ...); :class:`Body` turns them into SMPL local rotations. The root trajectory is not
scripted: the lowest contact point (feet; knees and hands for crawling) is put on the floor each
frame and, while on the ground, the stance point is held still in the world, so the body moves by
pushing off its stance foot (no foot skating) and pivots about it when turning. Scripted flight
phases (running, jumping, hopping, skipping) lift the body on a ballistic arc.

| keyword | how it is made |
| --- | --- |
| walking | hips ±25° antiphase, swing knee 50°, counter arm swing; speed from the stance leg |
| running | 1.4 Hz, hips ±38°, swing knee 95°, arms bent 90°, 10° lean, 2 flights per cycle |
| jumping | countermovement: crouch (hip 60°, knee 90°), arms swing up, 0.2 m flight |
| dancing | step-touch side to side: alternating hip abduction, knee bounce, arms waving |
| battle | boxing stance, knees 25°, guard, alternating jabs with torso twist and bounce |
| cowboy | wide "horse-riding" stance (hip abd 20°, knees 40°) bouncing, lasso arm overhead |
| turning | small in-place steps while the root yaw turns 90° (style 1: 180°) over the clip |
| waving | one arm raised (abd 110°), elbow oscillating 40–90° at 2 Hz (mirror: other arm) |
| kicking | front kick: hip 0→80°, knee 90°→10° snap and back, guard arms; stance knee 10° |
| squatting | hips 0→90°, knees 0→110°, ankles 30° dorsiflexion, arms forward 80° for balance |
| sitting | sit down on an implied chair (hip 90°, knee 90°, lean 15°) and stand up again |
| clapping | arms forward 75°, horizontal adduction 0→17° at 2 Hz, elbows 35° |
| punching | staggered stance, alternating straight punches (shoulder 85°, elbow 110°→10°) |
| throwing | overhand: wind-up (abd 90°, elbow 90°, twist back), forward swing, trunk flexion |
| crawling | hands and knees: trunk pitched 80°, hips and shoulders ~90°, diagonal pairs alternate |
| climbing | ladder mime: alternate overhead reach-and-pull (shoulder 170°→100°), knee lift |
| swimming | front-crawl arms (shoulder −40°…180°, abducted on recovery), 20° trunk lean |
| bowing | trunk flexion 0→60° over the spine, hips 30°, neck 10°, hold, return |
| stretching | arms overhead with side bends ±25° (style 1: forward fold, trunk 50° + hips 50°) |
| skipping | step-hop: high swing knee (hip 60°), small 8 cm flight each step |
| hopping | one-leg hops on the stance leg (other knee 80° up), 10 cm flights (style 1: forward) |
| marching | high knees in place: hips 0→70°, knees 0→80°, bent arms swinging ±40° |
| spinning | fast turn on the spot (yaw 360° per 1.5–2 s), arms out 80°, small pivot steps |
| lunging | step forward (lift, plant), lunge down (front knee 80°, rear knee 80°), step back |

Variations (per clip, from the config seed): speed ×[0.8, 1.25], amplitude ×[0.8, 1.15], style
(variation index parity: an alternative form where the table says so, else phase-shifted
arms), mirror (left ↔ right, every other pair of variations), duration ×[0.9, 1.1].
Amplitudes are capped so joints stay in human ranges (:data:`HUMAN_ROTATION_LIMITS_DEG`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from e2h.formats.motion_clip import write_amass_npz
from e2h.formats.skeleton import (
    ANKLE_HEIGHT_M,
    FOOT_JOINT_HEIGHT_M,
    JOINT_INDEX,
    SMPL_JOINTS,
    SMPL_TO_ZUP,
    forward_kinematics,
)

FPS = 30.0

# Largest rotation (deg) of each joint's local SMPL rotation the generators may produce; the
# shoulder's includes the 90° that lowers the T-pose arm. Knees and elbows are hinges (checked
# for axis and sign in the tests).
HUMAN_ROTATION_LIMITS_DEG: dict[str, float] = {
    "pelvis": 360.0, "hip": 130.0, "knee": 150.0, "ankle": 50.0, "foot": 30.0,
    "spine1": 40.0, "spine2": 40.0, "spine3": 40.0, "neck": 45.0, "head": 45.0,
    "collar": 30.0, "shoulder": 185.0, "elbow": 150.0, "wrist": 60.0, "hand": 30.0,
}

# Height of each contact joint above the floor when touching it, metres.
CONTACT_OFFSETS = {"ankle": ANKLE_HEIGHT_M, "foot": FOOT_JOINT_HEIGHT_M, "knee": 0.05,
                   "wrist": 0.03}


@dataclass(frozen=True)
class Variation:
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


def _pos(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0)


def _ramp(t: np.ndarray, period: float) -> np.ndarray:
    """0 → 1 → 0 smooth bump repeating every ``period`` s (cosine)."""
    return 0.5 - 0.5 * np.cos(2 * np.pi * t / period)


# --- the 24 generators: (body, t seconds, variation) ------------------------------------------

def _walking(b: Body, t, v: Variation, hip=25.0, knee=50.0, freq=0.9) -> None:
    a, ph = v.amplitude, 2 * np.pi * freq * v.speed * t
    b.hip("left", flex=hip * a * np.sin(ph))
    b.hip("right", flex=-hip * a * np.sin(ph))
    b.knee("left", flex=5 + knee * a * _pos(np.cos(ph)))
    b.knee("right", flex=5 + knee * a * _pos(-np.cos(ph)))
    b.ankle("left", plantar=8 * np.sin(ph))
    b.ankle("right", plantar=-8 * np.sin(ph))
    arm = 20 * a + (8 if v.style else 0)
    b.shoulder("left", flex=-arm * np.sin(ph), abd=10)
    b.shoulder("right", flex=arm * np.sin(ph), abd=10)
    b.elbow("left", 15 + 10 * _pos(-np.sin(ph)))
    b.elbow("right", 15 + 10 * _pos(np.sin(ph)))
    b.spine(twist=4 * np.sin(ph))


def _running(b: Body, t, v: Variation) -> None:
    a, ph = v.amplitude, 2 * np.pi * 1.4 * v.speed * t
    b.hip("left", flex=38 * a * np.sin(ph) + 5)
    b.hip("right", flex=-38 * a * np.sin(ph) + 5)
    b.knee("left", flex=20 + 75 * a * _pos(np.cos(ph)))
    b.knee("right", flex=20 + 75 * a * _pos(-np.cos(ph)))
    b.ankle("left", plantar=10 * np.sin(ph))
    b.ankle("right", plantar=-10 * np.sin(ph))
    b.shoulder("left", flex=-35 * a * np.sin(ph), abd=12)
    b.shoulder("right", flex=35 * a * np.sin(ph), abd=12)
    b.elbow("left", 90)
    b.elbow("right", 90)
    b.pitch[:] = 10
    b.flight[:] = 0.05 * a * _pos(-np.cos(2 * ph))


def _jumping(b: Body, t, v: Variation) -> None:
    period = 1.4 / v.speed
    phase = (t % period) / period
    crouch = np.exp(-((phase - 0.3) / 0.12) ** 2) + np.exp(-((phase - 0.85) / 0.08) ** 2)
    b.hip("left", flex=60 * v.amplitude * crouch)
    b.hip("right", flex=60 * v.amplitude * crouch)
    b.knee("left", flex=5 + 85 * v.amplitude * crouch)
    b.knee("right", flex=5 + 85 * v.amplitude * crouch)
    b.ankle("left", plantar=-25 * crouch)
    b.ankle("right", plantar=-25 * crouch)
    b.spine(flex=20 * crouch)
    swing = np.where(phase < 0.3, -40 * crouch, 150 * np.exp(-((phase - 0.55) / 0.15) ** 2))
    for side in ("left", "right"):
        b.shoulder(side, flex=swing, abd=10)
        b.elbow(side, 20)
    in_air = (phase > 0.45) & (phase < 0.75)
    arc = np.sin(np.pi * (phase - 0.45) / 0.30)
    b.flight[:] = np.where(in_air, 0.2 * v.amplitude * arc, 0.0)
    if v.style:
        b.flight_speed[:] = np.where(in_air, 1.2, 0.0)


def _dancing(b: Body, t, v: Variation) -> None:
    a, ph = v.amplitude, 2 * np.pi * 0.8 * v.speed * t
    b.hip("left", abd=12 * a * _pos(np.sin(ph)), flex=10 * _pos(np.sin(ph)))
    b.hip("right", abd=12 * a * _pos(-np.sin(ph)), flex=10 * _pos(-np.sin(ph)))
    b.knee("left", flex=12 + 25 * _pos(np.sin(ph)) + 8 * _pos(np.sin(2 * ph)))
    b.knee("right", flex=12 + 25 * _pos(-np.sin(ph)) + 8 * _pos(np.sin(2 * ph)))
    b.spine(lateral=10 * a * np.sin(ph), twist=10 * np.sin(ph + v.style))
    b.shoulder("left", flex=30, abd=60 + 60 * a * _pos(np.sin(ph)))
    b.shoulder("right", flex=30, abd=60 + 60 * a * _pos(-np.sin(ph)))
    b.elbow("left", 40 + 30 * np.sin(2 * ph))
    b.elbow("right", 40 - 30 * np.sin(2 * ph))
    b.turn(15 * np.sin(0.5 * ph))


def _guard(b: Body) -> None:
    for side in ("left", "right"):
        b.shoulder(side, flex=50, abd=20, horiz=10)
        b.elbow(side, 115)


def _battle(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 1.5 * v.speed * t
    bounce = 5 * np.sin(2 * ph)
    b.hip("left", flex=25 + bounce)
    b.hip("right", flex=5 + bounce, abd=8)
    b.knee("left", flex=30 + 2 * bounce)
    b.knee("right", flex=30 + 2 * bounce)
    b.ankle("left", plantar=-10)
    b.ankle("right", plantar=-10)
    _guard(b)
    jab_l = _pos(np.sin(ph)) ** 3 * v.amplitude
    jab_r = _pos(-np.sin(ph)) ** 3 * v.amplitude
    b.shoulder("left", flex=50 + 35 * jab_l, abd=20 - 10 * jab_l, horiz=10 + 10 * jab_l)
    b.elbow("left", 115 - 100 * jab_l)
    b.shoulder("right", flex=50 + 35 * jab_r, abd=20 - 10 * jab_r, horiz=10 + 10 * jab_r)
    b.elbow("right", 115 - 100 * jab_r)
    b.spine(flex=10, twist=15 * (jab_r - jab_l))


def _cowboy(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 1.0 * v.speed * t
    bounce = 8 * v.amplitude * _pos(np.sin(2 * ph))
    for side in ("left", "right"):
        b.hip(side, flex=30 + bounce, abd=20, twist=-10)
        b.knee(side, flex=40 + 2 * bounce)
        b.ankle(side, plantar=-15 - 0.8 * bounce)
    b.shoulder("right", flex=150 + 20 * np.sin(ph), abd=30 + 25 * np.cos(ph))
    b.elbow("right", 35 + 15 * np.sin(ph))
    b.shoulder("left", flex=40, abd=15, horiz=15)
    b.elbow("left", 80)
    b.spine(flex=10, lateral=8 * np.sin(2 * ph))


def _turning(b: Body, t, v: Variation) -> None:
    _marching(b, t, Variation(speed=v.speed, amplitude=0.35 * v.amplitude, style=v.style))
    total = 90.0 if v.style == 0 else 180.0
    b.turn(total * np.clip(t / max(t[-1], 1e-6), 0, 1))


def _waving(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 2.0 * v.speed * t
    b.shoulder("right", flex=20, abd=110)
    b.elbow("right", 65 + 25 * v.amplitude * np.sin(ph))
    if v.style:
        b.spine(lateral=-5 * np.sin(0.25 * ph))
    b.neck(flex=-5)


def _kicking(b: Body, t, v: Variation) -> None:
    period = 1.6 / v.speed
    phase = (t % period) / period
    chamber = np.exp(-((phase - 0.45) / 0.15) ** 2)
    snap = np.exp(-((phase - 0.5) / 0.06) ** 2)
    b.hip("right", flex=85 * v.amplitude * chamber)
    b.knee("right", flex=10 + 90 * chamber * (1 - 0.9 * snap))
    b.ankle("right", plantar=20 * chamber)
    b.knee("left", flex=10)
    b.hip("left", flex=5)
    b.spine(flex=-10 * chamber)
    _guard(b)


def _squatting(b: Body, t, v: Variation) -> None:
    depth = v.amplitude * _ramp(t, 2.6 / v.speed)
    for side in ("left", "right"):
        b.hip(side, flex=90 * depth, abd=10)
        b.knee(side, flex=110 * depth)
        b.ankle(side, plantar=-30 * depth)
        b.shoulder(side, flex=80 * depth, abd=10)
    b.spine(flex=25 * depth)


def _sitting(b: Body, t, v: Variation) -> None:
    period = 3.5 / v.speed
    phase = (t % period) / period
    down = np.clip(1.6 * np.sin(np.pi * phase), 0, 1)
    for side in ("left", "right"):
        b.hip(side, flex=90 * down, abd=5)
        b.knee(side, flex=90 * down)
        b.ankle(side, plantar=-5 * down)
        b.shoulder(side, flex=15 * down + (20 if v.style else 0), abd=10)
        b.elbow(side, 20 + 30 * down)
    b.spine(flex=15 * down * v.amplitude)


def _clapping(b: Body, t, v: Variation) -> None:
    together = _pos(np.sin(2 * np.pi * 2.0 * v.speed * t)) ** 0.5
    for side in ("left", "right"):
        b.shoulder(side, flex=75 * v.amplitude, abd=0, horiz=17 * together)
        b.elbow(side, 35)


def _punching(b: Body, t, v: Variation) -> None:
    _battle(b, t, Variation(speed=0.7 * v.speed, amplitude=v.amplitude))
    b.hip("left", flex=20)
    b.hip("right", flex=-10, abd=5)
    b.knee("left", flex=20)
    b.knee("right", flex=15)


def _throwing(b: Body, t, v: Variation) -> None:
    period = 2.0 / v.speed
    phase = (t % period) / period
    wind = np.exp(-((phase - 0.35) / 0.12) ** 2)
    release = np.exp(-((phase - 0.6) / 0.08) ** 2)
    b.hip("left", flex=20)
    b.hip("right", flex=-10)
    b.knee("left", flex=15 + 10 * release)
    b.knee("right", flex=10)
    b.shoulder("right", flex=40 + 120 * wind * v.amplitude + 30 * release, abd=20 + 50 * wind)
    b.elbow("right", 20 + 80 * wind)
    b.shoulder("left", flex=50 * wind, abd=20)
    b.elbow("left", 30)
    b.spine(flex=-5 * wind + 25 * release, twist=-25 * wind + 25 * release)


def _crawling(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 0.6 * v.speed * t
    b.contacts = ("knee", "wrist", "ankle", "foot")
    b.pitch[:] = 80
    a = 10 * v.amplitude
    b.hip("left", flex=80 + a * np.sin(ph), abd=5)
    b.hip("right", flex=80 - a * np.sin(ph), abd=5)
    b.knee("left", flex=95)
    b.knee("right", flex=95)
    b.ankle("left", plantar=40)
    b.ankle("right", plantar=40)
    b.shoulder("left", flex=80 - a * np.sin(ph), abd=5)
    b.shoulder("right", flex=80 + a * np.sin(ph), abd=5)
    b.elbow("left", 5 + 20 * _pos(np.cos(ph + np.pi)))
    b.elbow("right", 5 + 20 * _pos(np.cos(ph)))
    b.neck(flex=-35)


def _climbing(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 0.6 * v.speed * t
    reach_l, reach_r = _pos(np.sin(ph)), _pos(-np.sin(ph))
    b.shoulder("left", flex=100 + 70 * reach_l, abd=15)
    b.shoulder("right", flex=100 + 70 * reach_r, abd=15)
    b.elbow("left", 90 - 60 * reach_l)
    b.elbow("right", 90 - 60 * reach_r)
    b.hip("right", flex=70 * v.amplitude * reach_l)
    b.knee("right", flex=5 + 85 * reach_l)
    b.hip("left", flex=70 * v.amplitude * reach_r)
    b.knee("left", flex=5 + 85 * reach_r)


def _swimming(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 0.7 * v.speed * t
    b.pitch[:] = 20
    for side, shift in (("left", 0.0), ("right", np.pi)):
        stroke = np.sin(ph + shift)
        b.shoulder(side, flex=70 + 105 * v.amplitude * stroke,
                   abd=20 + 30 * _pos(-np.cos(ph + shift)))
        b.elbow(side, 20 + 40 * _pos(np.cos(ph + shift)))
    b.spine(twist=10 * np.sin(ph))
    for side in ("left", "right"):
        b.hip(side, flex=-20)
        b.knee(side, flex=10)


def _bowing(b: Body, t, v: Variation) -> None:
    period = 3.0 / v.speed
    depth = np.clip(1.5 * _ramp(t, period), 0, 1) * v.amplitude
    b.spine(flex=60 * depth)
    for side in ("left", "right"):
        b.hip(side, flex=30 * depth)
        b.shoulder(side, flex=10 * depth if not v.style else 40 * depth, abd=5)
    b.neck(flex=10 * depth)


def _stretching(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 0.3 * v.speed * t
    if v.style == 0:
        for side in ("left", "right"):
            b.shoulder(side, flex=170, abd=5)
            b.elbow(side, 10)
        b.spine(lateral=25 * v.amplitude * np.sin(ph))
    else:
        fold = _ramp(t, 1 / (0.3 * v.speed)) * v.amplitude
        b.spine(flex=50 * fold)
        for side in ("left", "right"):
            b.hip(side, flex=50 * fold)
            b.shoulder(side, flex=170 - 110 * fold, abd=5)


def _skipping(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 0.9 * v.speed * t
    b.hip("left", flex=60 * v.amplitude * _pos(np.sin(ph)) - 10 * _pos(-np.sin(ph)))
    b.hip("right", flex=60 * v.amplitude * _pos(-np.sin(ph)) - 10 * _pos(np.sin(ph)))
    b.knee("left", flex=10 + 80 * _pos(np.sin(ph)))
    b.knee("right", flex=10 + 80 * _pos(-np.sin(ph)))
    b.shoulder("left", flex=-45 * np.sin(ph), abd=15)
    b.shoulder("right", flex=45 * np.sin(ph), abd=15)
    b.elbow("left", 70)
    b.elbow("right", 70)
    b.flight[:] = 0.08 * _pos(np.sin(2 * ph)) ** 2
    b.flight_speed[:] = 1.0


def _hopping(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 1.8 * v.speed * t
    b.hip("right", flex=30)
    b.knee("right", flex=80)
    crouch = _pos(np.cos(ph))
    b.hip("left", flex=10 + 20 * crouch)
    b.knee("left", flex=10 + 30 * crouch)
    b.ankle("left", plantar=-10 * crouch)
    b.shoulder("left", flex=20 + 20 * np.sin(ph), abd=30)
    b.shoulder("right", flex=20 - 20 * np.sin(ph), abd=30)
    b.flight[:] = 0.1 * v.amplitude * _pos(-np.cos(ph)) ** 2
    if v.style:
        b.flight_speed[:] = 0.6


def _marching(b: Body, t, v: Variation) -> None:
    ph = 2 * np.pi * 0.9 * v.speed * t
    a = v.amplitude
    b.hip("left", flex=70 * a * _pos(np.sin(ph)))
    b.hip("right", flex=70 * a * _pos(-np.sin(ph)))
    b.knee("left", flex=5 + 80 * a * _pos(np.sin(ph)))
    b.knee("right", flex=5 + 80 * a * _pos(-np.sin(ph)))
    b.ankle("left", plantar=15 * _pos(np.sin(ph)))
    b.ankle("right", plantar=15 * _pos(-np.sin(ph)))
    b.shoulder("left", flex=-40 * a * np.sin(ph), abd=10)
    b.shoulder("right", flex=40 * a * np.sin(ph), abd=10)
    b.elbow("left", 90)
    b.elbow("right", 90)


def _spinning(b: Body, t, v: Variation) -> None:
    _marching(b, t, Variation(speed=1.6 * v.speed, amplitude=0.6, style=v.style))
    for side in ("left", "right"):
        b.shoulder(side, flex=0, abd=80 * v.amplitude)
        b.elbow(side, 10)
    b.turn(360.0 * t / (1.8 / v.speed))


def _lunging(b: Body, t, v: Variation) -> None:
    period = 3.0 / v.speed
    phase = (t % period) / period
    lift = np.exp(-((phase - 0.15) / 0.07) ** 2) + np.exp(-((phase - 0.85) / 0.07) ** 2)
    out = np.clip(np.sin(np.pi * np.clip((phase - 0.15) / 0.7, 0, 1)) * 1.4, 0, 1)
    low = np.clip(np.sin(np.pi * np.clip((phase - 0.3) / 0.4, 0, 1)), 0, 1) * v.amplitude
    b.hip("right", flex=40 * lift + 35 * out + 25 * low)
    b.knee("right", flex=60 * lift + 10 * out + 70 * low)
    b.ankle("right", plantar=-10 * low)
    b.hip("left", flex=-15 * out - 5 * low)
    b.knee("left", flex=5 + 75 * low)
    b.ankle("left", plantar=30 * low)
    for side in ("left", "right"):
        b.shoulder(side, flex=10, abd=20)


GENERATORS: dict[str, Callable[[Body, np.ndarray, Variation], None]] = {
    "running": _running, "jumping": _jumping, "dancing": _dancing, "battle": _battle,
    "cowboy": _cowboy, "walking": _walking, "waving": _waving, "kicking": _kicking,
    "squatting": _squatting, "turning": _turning, "sitting": _sitting, "clapping": _clapping,
    "punching": _punching, "throwing": _throwing, "crawling": _crawling, "climbing": _climbing,
    "swimming": _swimming, "bowing": _bowing, "stretching": _stretching, "skipping": _skipping,
    "hopping": _hopping, "marching": _marching, "spinning": _spinning, "lunging": _lunging,
}


# --- from angles to a grounded clip -----------------------------------------------------------

def body_poses(body: Body) -> np.ndarray:
    """Axis-angle poses (T, 24, 3): the body's local rotations, root = z-up turn · yaw · lean."""
    rotvecs = Rotation.from_matrix(body.local.reshape(-1, 3, 3)).as_rotvec()
    poses = rotvecs.reshape(body.n, len(SMPL_JOINTS), 3)
    root = (Rotation.from_matrix(np.broadcast_to(SMPL_TO_ZUP, (body.n, 3, 3)))
            * Rotation.from_euler("YXZ", np.stack([body.yaw, body.pitch, body.roll], 1),
                                  degrees=True))
    poses[:, 0] = root.as_rotvec()
    return poses


def ground_trajectory(body: Body, poses: np.ndarray, fps: float,
                      hysteresis_m: float = 0.02) -> np.ndarray:
    """Root translation (T, 3) m: lowest contact point on the floor (plus scripted flight); the
    stance point stays still while grounded; ballistic horizontal motion in flight."""
    relative = forward_kinematics(poses, np.zeros((body.n, 3)))
    names = [f"{side}_{part}" for part in body.contacts for side in ("left", "right")]
    idx = [JOINT_INDEX[n] for n in names]
    offsets = np.array([CONTACT_OFFSETS[n.split("_", 1)[1]] for n in names])
    heights = relative[:, idx, 2] - offsets
    trans = np.zeros((body.n, 3))
    trans[:, 2] = -heights.min(axis=1) + body.flight
    heading = np.stack([np.cos(np.radians(body.yaw)), np.sin(np.radians(body.yaw))], 1)
    stance = int(heights[0].argmin())
    velocity = np.zeros(2)
    for t in range(1, body.n):
        airborne = body.flight[t] > 1e-4 or body.flight[t - 1] > 1e-4
        if airborne:
            step = velocity / fps + body.flight_speed[t] * heading[t] / fps
        else:
            lowest = int(heights[t].argmin())
            if heights[t, stance] - heights[t, lowest] > hysteresis_m:
                stance = lowest
            point = relative[:, idx[stance], :2]
            step = -(point[t] - point[t - 1])
            velocity = step * fps
        trans[t, :2] = trans[t - 1, :2] + step
        if airborne:
            stance = int(heights[t].argmin())
    return trans


def make_clip(keyword: str, variation: Variation, fps: float = FPS
              ) -> tuple[np.ndarray, np.ndarray]:
    """One synthetic clip: AMASS-style poses (T, 24, 3) rad and trans (T, 3) m, z up."""
    if keyword not in GENERATORS:
        raise KeyError(f"no synthetic motion for keyword {keyword!r} "
                       f"(known: {', '.join(sorted(GENERATORS))})")
    n_frames = max(2, int(round(variation.duration_s * fps)))
    t = np.arange(n_frames) / fps
    body = Body(n_frames, mirror=variation.mirror)
    GENERATORS[keyword](body, t, variation)
    poses = body_poses(body)
    return poses, ground_trajectory(body, poses, fps)


def variations(seed: int, keyword_index: int, count: int, duration_s: float) -> list[Variation]:
    """``count`` deterministic variations of one keyword (see the module docstring)."""
    rng = np.random.default_rng([seed, keyword_index])
    out = []
    for k in range(count):
        speed, amplitude, stretch = rng.uniform([0.8, 0.8, 0.9], [1.25, 1.15, 1.1])
        if k == 0:
            speed, amplitude, stretch = 1.0, 1.0, 1.0
        out.append(Variation(speed=float(speed), amplitude=float(amplitude), style=k % 2,
                             mirror=(k // 2) % 2 == 1, duration_s=duration_s * float(stretch)))
    return out


def library_keywords(config: Mapping[str, Any]) -> list[str]:
    """Motion keywords of the synthetic library: ``motion.synth.keywords``, else the motions
    the vocabulary's words map to (``vocabulary.motion``, identity by default)."""
    from e2h.config import word_motions

    synth = (config.get("motion") or {}).get("synth") or {}
    return list(synth.get("keywords") or dict.fromkeys(word_motions(config).values()))


def clip_names(config: Mapping[str, Any]) -> list[str]:
    """Names of the synthetic clips the config asks for: ``{keyword}_{k:02d}``."""
    synth = (config.get("motion") or {}).get("synth") or {}
    words = library_keywords(config)
    count = int(synth.get("variations_per_keyword", 2))
    return [f"{word}_{k:02d}" for word in words for k in range(count)]


def synthesize_library(config: Mapping[str, Any], out_dir: Path | str) -> list[Path]:
    """Write every synthetic clip of the config as ``out_dir/{keyword}_{k:02d}.npz`` (AMASS)."""
    out_dir = Path(out_dir)
    synth = (config.get("motion") or {}).get("synth") or {}
    words: Sequence[str] = library_keywords(config)
    count = int(synth.get("variations_per_keyword", 2))
    duration = float(synth.get("duration_s", 4.0))
    vocabulary = list(config["vocabulary"]["words"])
    written = []
    for word in words:
        index = vocabulary.index(word) if word in vocabulary else len(vocabulary)
        for k, variation in enumerate(variations(int(config["seed"]), index, count, duration)):
            poses, trans = make_clip(word, variation)
            path = out_dir / f"{word}_{k:02d}.npz"
            write_amass_npz(path, poses.reshape(len(poses), -1), trans, FPS, keyword=word)
            written.append(path)
    return written
