"""The ``motion`` config section and its subsections as typed settings (the schema's defaults).

:class:`MotionSettings` mirrors ``motion`` (sources, readers, batching) with the subsections
nested; each subsection is also a section of its own, so a command builds just the one it needs
(``from_config(RetargetSettings, config)``). ``motion.synth`` (the synthetic library) is
:class:`e2h.synth.settings.MotionSynthSettings`, nested here. Light on purpose:
:mod:`e2h.motion.sources` imports it when Snakemake builds the DAG.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from e2h.settings import section
from e2h.synth.settings import MotionSynthSettings


@section("motion.retarget")
@dataclass(frozen=True, kw_only=True)
class RetargetSettings:
    """Human → robot retargeting (see :mod:`e2h.motion.retarget`); lengths m, speeds m/s."""

    ik_iterations: int = 4
    first_frame_iterations: int = 60
    damping: float = 1e-4
    position_weight: float = 1.0
    orientation_weight: float = 0.3
    posture_weight: float = 1e-3
    tolerance_m: float = 1e-4
    velocity_limit_scale: float = 1.0
    smoothing_sigma_frames: float = 1.0
    contact_height_m: float = 0.05
    contact_speed_mps: float = 0.5
    foot_lock: bool = True
    ground_correction: bool = True
    figure_frames: int = 6


@section("motion.features")
@dataclass(frozen=True, kw_only=True)
class FeaturesSettings:
    """Training data of the generation models and the judge (see
    :mod:`e2h.motion.generate.training_set`)."""

    train_variations_per_keyword: int = 12
    library_train_fraction: float = 0.0
    max_clip_s: float = 10.0
    max_still_s: float | None = None
    generator_synthetic: str = "fill"


@section("motion.tokenizer")
@dataclass(frozen=True, kw_only=True)
class TokenizerSettings:
    """The VQ-VAE tokenizer: sizes, optimisation and loss weights."""

    width: int = 64
    code_dim: int = 64
    n_codes: int = 128
    depth: int = 2
    steps: int = 800
    batch_size: int = 32
    window: int = 64
    lr: float = 2e-3
    beta: float = 0.02
    vel_weight: float = 0.5
    ema_decay: float = 0.99
    root_weight: float = 1.0
    rotation_weight: float = 1.0
    position_weight: float = 0.0
    sampling_power: float = 0.0
    body: str = "recorded"
    mirror: bool = False


@section("motion.lm")
@dataclass(frozen=True, kw_only=True)
class LMSettings:
    """The text + motion-token transformer: sizes and optimisation."""

    d_model: int = 128
    n_heads: int = 4
    n_layers: int = 3
    ffn_dim: int = 256
    max_len: int = 96
    dropout: float = 0.1
    steps: int = 800
    batch_size: int = 32
    lr: float = 1e-3


@section("motion.judge")
@dataclass(frozen=True, kw_only=True)
class JudgeSettings:
    """The motion judge: sizes, optimisation, augmented and mirrored copies per training
    clip, feature-group dropout, and how many members (seeds) it averages."""

    width: int = 96
    embed_dim: int = 32
    n_layers: int = 3
    steps: int = 600
    batch_size: int = 32
    lr: float = 2e-3
    augment_copies: int = 0
    mirror: bool = False
    group_dropout: float = 0.0
    ensemble: int = 1


@section("motion.generate")
@dataclass(frozen=True, kw_only=True)
class GenerateSettings:
    """Sampling of generated clips: clips per keyword, temperature, top-k, length in tokens."""

    clips_per_keyword: int = 2
    temperature: float = 1.0
    top_k: int = 20
    min_tokens: int = 4
    max_tokens: int = 60


@dataclass(frozen=True, kw_only=True)
class SourceSettings:
    """One entry of ``motion.sources``: the synthetic generator, a BVH folder or an AMASS root
    with its index (see :mod:`e2h.motion.sources`), its readers and its held-out takes."""

    kind: str = "bvh"
    name: str | None = None
    root: str | None = None
    index: str | None = None
    keyword_column: str = "keyword"
    content_column: str = "content"
    content_keywords: Mapping[str, str] = field(default_factory=dict)
    style_column: str = "style"
    globs: Mapping[str, str | tuple[str, ...]] = field(default_factory=dict)
    convention: str = "auto"
    joint_map: Mapping[str, str] | None = None
    stature_m: float = 1.55
    up_axis: str = "y"
    held_out: str | tuple[str, ...] | None = None
    held_out_by: str = "style"
    licence: str | None = None


@section("motion")
@dataclass(frozen=True, kw_only=True)
class MotionSettings:
    """Human motion sources (synthetic library, AMASS subset, BVH folder), their readers, the
    batching of import/retarget jobs, and the subsections."""

    model: str = "release"
    release_dir: str | None = None
    source: str = "synthetic"
    sources: tuple[SourceSettings, ...] | None = None
    keywords: tuple[str, ...] | None = None
    smpl_model_dir: str | None = None
    amass_root: str | None = None
    amass_keywords: Mapping[str, str | tuple[str, ...]] = field(default_factory=dict)
    bvh_root: str | None = None
    bvh_index: str | None = None
    bvh_convention: str = "auto"
    bvh_joint_map: Mapping[str, str] | None = None
    bvh_stature_m: float = 1.55
    bvh_up_axis: str = "y"
    batch_size: int = 16
    synth: MotionSynthSettings = field(default_factory=MotionSynthSettings)  # e2h.synth's
    retarget: RetargetSettings = field(default_factory=RetargetSettings)
    features: FeaturesSettings = field(default_factory=FeaturesSettings)
    tokenizer: TokenizerSettings = field(default_factory=TokenizerSettings)
    lm: LMSettings = field(default_factory=LMSettings)
    judge: JudgeSettings = field(default_factory=JudgeSettings)
    generate: GenerateSettings = field(default_factory=GenerateSettings)
