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

The keyword generators (and how each keyword is made) are in :mod:`e2h.synth.motion_generators`,
the body they script in :mod:`e2h.synth.body`.
"""

from __future__ import annotations

from pathlib import Path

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
from e2h.synth.body import Body, Variation
from e2h.synth.motion_generators import GENERATORS
from e2h.synth.settings import MotionSynthSettings
from e2h.vocabulary import VocabularySettings

__all__ = ["FPS", "GENERATORS", "Variation", "body_poses", "clip_names", "ground_trajectory",
           "library_keywords", "make_clip", "synthesize_library", "variations"]

FPS = 30.0

# Height of each contact joint above the floor when touching it, metres.
CONTACT_OFFSETS = {"ankle": ANKLE_HEIGHT_M, "foot": FOOT_JOINT_HEIGHT_M, "knee": 0.05,
                   "wrist": 0.03}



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



def library_keywords(synth: MotionSynthSettings, vocabulary: VocabularySettings) -> list[str]:
    """Motion keywords of the synthetic library: ``motion.synth.keywords``, else the motions
    the vocabulary's words map to (``vocabulary.motion``, identity by default)."""
    return list(synth.keywords or dict.fromkeys(vocabulary.word_motions().values()))


def clip_names(synth: MotionSynthSettings, vocabulary: VocabularySettings) -> list[str]:
    """Names of the synthetic clips the settings ask for: ``{keyword}_{k:02d}``."""
    return [f"{word}_{k:02d}" for word in library_keywords(synth, vocabulary)
            for k in range(int(synth.variations_per_keyword))]


def synthesize_library(synth: MotionSynthSettings, vocabulary: VocabularySettings, seed: int,
                       out_dir: Path | str) -> list[Path]:
    """Write every synthetic clip as ``out_dir/{keyword}_{k:02d}.npz`` (AMASS format); returns
    the paths in :func:`clip_names` order. A keyword's variations are drawn from ``seed`` and
    its index in ``vocabulary.words`` (past the end for a keyword that is not a word)."""
    out_dir = Path(out_dir)
    words = library_keywords(synth, vocabulary)
    count = int(synth.variations_per_keyword)
    duration = float(synth.duration_s)
    vocabulary_words = list(vocabulary.words)
    written = []
    for word in words:
        index = (vocabulary_words.index(word) if word in vocabulary_words
                 else len(vocabulary_words))
        for k, variation in enumerate(variations(int(seed), index, count, duration)):
            poses, trans = make_clip(word, variation)
            path = out_dir / f"{word}_{k:02d}.npz"
            write_amass_npz(path, poses.reshape(len(poses), -1), trans, FPS, keyword=word)
            written.append(path)
    return written
