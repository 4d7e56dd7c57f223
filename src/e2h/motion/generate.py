"""Keyword → human motion: training data, the trained models together, generation, evaluation.

Training data (:func:`training_clips`): synthetic keyword clips drawn for training
(``motion.features.train_variations_per_keyword`` per keyword, from their own random stream of
the config seed, so they never coincide with the library's clips) plus, when
``motion.features.library_train_fraction`` > 0, that fraction of the library clips per keyword
(AMASS/BVH data). The other library clips are held out (:func:`split_library`): the
evaluation's "real" set, never seen by the tokenizer, the LM or the judge.

Model files (``results/motion/model/``): ``tokenizer.pt`` (VQ-VAE + feature normaliser),
``lm.pt`` (transformer + vocabulary), ``judge.pt``; each a dict of plain values and tensors
(load with ``torch.load(..., weights_only=True)``) and a ``.json`` summary beside it.

Plug-in point for an external text-to-motion model (e.g. a real MotionGPT run elsewhere): put
its clips as joints ``.npy`` (T, 24, 3) m z-up SMPL order 30 fps, AMASS npz or common-format npz
per keyword; :func:`load_external_clip` turns them into common clips (``source: external``),
which retarget and judge like generated ones (``e2h motion import-generated``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from e2h.formats.motion_clip import MotionClip, load_clip
from e2h.motion.features import (
    FPS,
    Normalizer,
    features_to_joints,
    heading_angles,
    joints_to_clip,
    joints_to_features,
)
from e2h.motion.lm import (
    PREFIXES,
    LMSizes,
    LMTraining,
    MotionLM,
    MotionVocabulary,
    load_lm_state,
    phrases_for,
    sample_codes,
)
from e2h.motion.tokenizer import (
    DOWNSAMPLE,
    MotionTokenizer,
    TokenizerSizes,
    TokenizerTraining,
    load_tokenizer_state,
)

SEED_STREAM = 7919   # separates the training variations from the library's

DEFAULTS: dict[str, dict[str, Any]] = {   # the schema's defaults (workflow/schemas)
    "features": {"train_variations_per_keyword": 12, "library_train_fraction": 0.0},
    "tokenizer": {"width": 64, "code_dim": 64, "n_codes": 128, "depth": 2, "steps": 800,
                  "batch_size": 32, "window": 64, "lr": 2e-3, "beta": 0.02, "vel_weight": 0.5,
                  "ema_decay": 0.99, "root_weight": 1.0, "rotation_weight": 1.0,
                  "position_weight": 0.0},
    "lm": {"d_model": 128, "n_heads": 4, "n_layers": 3, "ffn_dim": 256, "max_len": 96,
           "dropout": 0.1, "steps": 800, "batch_size": 32, "lr": 1e-3},
    "judge": {"width": 96, "embed_dim": 32, "n_layers": 3, "steps": 600, "batch_size": 32,
              "lr": 2e-3, "augment_copies": 0},
    "generate": {"clips_per_keyword": 2, "temperature": 1.0, "top_k": 20, "min_tokens": 4,
                 "max_tokens": 60},
}


def settings(config: Mapping[str, Any], section: str) -> dict[str, Any]:
    """``motion.<section>`` merged over :data:`DEFAULTS`."""
    return DEFAULTS[section] | dict((config.get("motion") or {}).get(section) or {})


def generation_keywords(config: Mapping[str, Any]) -> list[str]:
    """The keywords motion is generated for: ``motion.synth.keywords``, else the motions the
    vocabulary's words map to (``vocabulary.motion``), as for the synthetic library."""
    from e2h.settings import from_config
    from e2h.synth.motion import library_keywords
    from e2h.synth.settings import MotionSynthSettings
    from e2h.vocabulary import VocabularySettings

    return library_keywords(from_config(MotionSynthSettings, config),
                            from_config(VocabularySettings, config))


def generated_names(config: Mapping[str, Any]) -> list[str]:
    """``{keyword}_{k}`` names of the generated clips (known at DAG build)."""
    count = int(settings(config, "generate")["clips_per_keyword"])
    return [f"{w}_{k}" for w in generation_keywords(config) for k in range(count)]


def description(keyword: str) -> str:
    """The canonical prompt of a keyword ("a person is running")."""
    return PREFIXES[1] + phrases_for(keyword)[0][0]


# --- data -------------------------------------------------------------------------------------

@dataclass
class Clip:
    joints: np.ndarray   # (T, 24, 3) m z-up, 30 fps
    keyword: str
    name: str


def synthetic_training_clips(config: Mapping[str, Any], keywords: Sequence[str]) -> list[Clip]:
    """``train_variations_per_keyword`` synthetic clips per keyword (own seed stream)."""
    from e2h.formats.skeleton import forward_kinematics
    from e2h.synth.motion import GENERATORS, Variation, make_clip

    count = int(settings(config, "features")["train_variations_per_keyword"])
    duration = float(((config.get("motion") or {}).get("synth") or {}).get("duration_s", 3.0))
    out = []
    for index, word in enumerate(keywords):
        if word not in GENERATORS:
            continue
        rng = np.random.default_rng([int(config["seed"]), SEED_STREAM, index])
        for k in range(count):
            speed, amplitude, stretch = rng.uniform([0.8, 0.8, 0.9], [1.25, 1.15, 1.1])
            variation = Variation(speed=float(speed), amplitude=float(amplitude), style=k % 2,
                                  mirror=(k // 2) % 2 == 1, duration_s=duration * float(stretch))
            poses, trans = make_clip(word, variation)
            out.append(Clip(forward_kinematics(poses, trans), word, f"train_{word}_{k:02d}"))
    return out


def split_library(config: Mapping[str, Any], paths: Sequence[Path | str]
                  ) -> tuple[list[Path], list[Path]]:
    """(training, held-out) library clip paths: ``library_train_fraction`` of each keyword's
    clips (a seeded draw by file name) train, the rest are held out."""
    fraction = float(settings(config, "features")["library_train_fraction"])
    by_keyword: dict[str, list[Path]] = {}
    for path in sorted(Path(p) for p in paths):
        by_keyword.setdefault(load_clip(path).keyword, []).append(path)
    train, held = [], []
    for index, (_, group) in enumerate(sorted(by_keyword.items())):
        order = np.random.default_rng([int(config["seed"]), SEED_STREAM + 1, index]).permutation(
            len(group))
        n_train = int(round(fraction * len(group)))
        train += [group[i] for i in order[:n_train]]
        held += [group[i] for i in order[n_train:]]
    return train, held


def library_clip(path: Path | str) -> Clip:
    clip = load_clip(path)
    return Clip(clip.joints, clip.keyword, clip.name)


def training_clips(config: Mapping[str, Any], library: Sequence[Path | str]) -> list[Clip]:
    """Synthetic training clips plus the training share of the library (see module doc)."""
    keywords = generation_keywords(config)
    clips = synthetic_training_clips(config, keywords)
    train, _ = split_library(config, library)
    clips += [library_clip(p) for p in train]
    if not clips:
        raise ValueError("no training clips: set motion.features.train_variations_per_keyword "
                         "> 0 or library_train_fraction > 0")
    return clips


# --- the trained models together --------------------------------------------------------------

def tokenizer_sizes(config: Mapping[str, Any], n_features: int) -> tuple[TokenizerSizes,
                                                                         TokenizerTraining]:
    s = settings(config, "tokenizer")
    sizes = TokenizerSizes(n_features=n_features, width=int(s["width"]),
                           code_dim=int(s["code_dim"]), n_codes=int(s["n_codes"]),
                           depth=int(s["depth"]))
    training = TokenizerTraining(steps=int(s["steps"]), batch_size=int(s["batch_size"]),
                                 window=int(s["window"]), lr=float(s["lr"]),
                                 beta=float(s["beta"]), vel_weight=float(s["vel_weight"]),
                                 ema_decay=float(s["ema_decay"]),
                                 position_weight=float(s["position_weight"]))
    return sizes, training


def lm_sizes(config: Mapping[str, Any], vocab_size: int) -> tuple[LMSizes, LMTraining]:
    s = settings(config, "lm")
    sizes = LMSizes(vocab_size=vocab_size, d_model=int(s["d_model"]), n_heads=int(s["n_heads"]),
                    n_layers=int(s["n_layers"]), ffn_dim=int(s["ffn_dim"]),
                    max_len=int(s["max_len"]), dropout=float(s["dropout"]))
    return sizes, LMTraining(steps=int(s["steps"]), batch_size=int(s["batch_size"]),
                             lr=float(s["lr"]))


def load_torch(path: Path | str) -> dict:
    """A model file (dict of plain values and tensors), read with ``weights_only=True``."""
    from e2h.errors import E2HInputError

    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise E2HInputError(path, "<file>", "does not exist") from None
    except (RuntimeError, OSError, EOFError) as err:
        raise E2HInputError(path, "<file>", f"not a readable model file ({err})") from None


def load_tokenizer(path: Path | str) -> tuple[MotionTokenizer, Normalizer]:
    state = load_torch(path)
    return load_tokenizer_state(state), Normalizer.from_state(state["normalizer"])


def code_sequences(tokenizer: MotionTokenizer, normalizer: Normalizer, joints: np.ndarray
                   ) -> list[list[int]]:
    """The clip's code sequences at the :data:`DOWNSAMPLE` phase offsets (LM training data)."""
    feats = normalizer.normalize(joints_to_features(joints)).astype(np.float32)
    out = []
    for offset in range(DOWNSAMPLE):
        part = feats[offset:]
        if len(part) >= DOWNSAMPLE:
            out.append(tokenizer.encode(torch.from_numpy(part)[None])[0].tolist())
    return out


def reconstruct(tokenizer: MotionTokenizer, normalizer: Normalizer, joints: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """(reference joints, VQ round-trip joints), both (T', 24, 3) with T' = the feature frames
    cropped to a multiple of 4, starting at the clip's first heading and position."""
    feats = joints_to_features(joints)
    n = (len(feats) // DOWNSAMPLE) * DOWNSAMPLE
    feats = feats[:n]
    codes = tokenizer.encode(torch.from_numpy(normalizer.normalize(feats).astype(np.float32))[None])
    recon = normalizer.denormalize(tokenizer.decode(codes)[0].numpy().astype(np.float64))
    theta0, pos0 = float(heading_angles(joints[:1])[0]), joints[0, 0, :2]
    return (features_to_joints(feats, heading0=theta0, position0=pos0),
            features_to_joints(recon, heading0=theta0, position0=pos0))


@dataclass
class MotionGenerator:
    """Tokenizer + normaliser + LM + vocabulary: text → joints."""

    tokenizer: MotionTokenizer
    normalizer: Normalizer
    lm: MotionLM
    vocab: MotionVocabulary

    @classmethod
    def load(cls, tokenizer_path: Path | str, lm_path: Path | str) -> MotionGenerator:
        tokenizer, normalizer = load_tokenizer(tokenizer_path)
        lm, vocab = load_lm_state(load_torch(lm_path))
        return cls(tokenizer, normalizer, lm, vocab)

    def decode(self, codes: Sequence[int]) -> np.ndarray:
        """Joints (4·len(codes), 24, 3) m z-up of a code sequence (heading 0 at the origin)."""
        feats = self.tokenizer.decode(torch.tensor([list(codes)], dtype=torch.long))[0]
        return features_to_joints(self.normalizer.denormalize(feats.numpy().astype(np.float64)))

    def generate(self, text: str, n_samples: int, seed: int, options: Mapping[str, Any]
                 ) -> list[np.ndarray]:
        """``n_samples`` joint sequences for ``text`` (same seed → same clips).

        Raises:
            UnknownTextError: the text matches no keyword of the LM's vocabulary.
        """
        generator = torch.Generator().manual_seed(int(seed))
        codes = sample_codes(self.lm, self.vocab, text, n_samples=n_samples,
                             temperature=float(options["temperature"]),
                             top_k=int(options["top_k"]) or None,
                             min_tokens=int(options["min_tokens"]),
                             max_tokens=int(options["max_tokens"]), generator=generator)
        return [self.decode(c) for c in codes]


def keyword_seed(seed: int, index: int) -> int:
    """Per-keyword sampling seed derived from the config seed."""
    return int(np.random.SeedSequence([int(seed), SEED_STREAM + 2, index]).generate_state(1)[0])


def generated_clip(joints: np.ndarray, keyword: str, name: str, text: str) -> MotionClip:
    return joints_to_clip(joints, FPS, keyword, name, source=f"generated: {text}")


def load_external_clip(path: Path | str, keyword: str, name: str) -> MotionClip:
    """A clip of an external text-to-motion model: joints ``.npy`` (T, 24, 3) m z-up SMPL order
    at 30 fps, AMASS npz (poses, trans, mocap_framerate) or a common-format clip npz."""
    from e2h.errors import E2HInputError
    from e2h.motion.io import read_amass

    path = Path(path)
    if path.suffix.lower() == ".npy":
        try:
            joints = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as err:
            raise E2HInputError(path, "<file>", f"not a readable .npy ({err})") from None
        if joints.ndim != 3 or joints.shape[1:] != (24, 3) or len(joints) < 2:
            raise E2HInputError(path, "joints", f"expected (T >= 2, 24, 3), got {joints.shape}")
        if not np.isfinite(joints).all():
            frame = int(np.argwhere(~np.isfinite(joints))[0][0])
            raise E2HInputError(path, f"joints frame {frame}", "non-finite value")
        return joints_to_clip(np.asarray(joints, dtype=np.float64), FPS, keyword, name,
                              source=f"external:{path}")
    from e2h.formats.motion_clip import load_npz

    if "poses" in load_npz(path):
        clip = read_amass(path, keyword=keyword)
    else:
        clip = load_clip(path)
        clip.keyword = keyword
    clip.name, clip.source = name, f"external:{path}"
    return clip
