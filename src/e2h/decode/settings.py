"""The ``features`` (wavelet band features) and ``decoder`` (decoders, splits, training)
config sections."""

from __future__ import annotations

from dataclasses import dataclass, field

from e2h.settings import section


@section("features")
@dataclass(frozen=True, kw_only=True)
class FeatureSettings:
    """Cue-locked epochs and wavelet band features (``e2h.decode.features``); times in s
    relative to the cue, frequencies in Hz."""

    tmin: float = 0.5
    tmax: float = 2.0
    pad_s: float | None = None
    n_bands: int = 16
    fmin: float = 4.0
    fmax: float = 45.0
    n_cycles: float = 5.0
    n_time_bins: int | None = None
    decim: int | None = None
    reject_ptp_uv: float | None = None
    wavelet: str = "fft"
    covariance: bool = True
    baseline: tuple[float, float] | None = (-1.0, 0.0)
    save_epochs: bool = True


@dataclass(frozen=True, kw_only=True)
class ConformerSettings:
    """The band-token Conformer (``e2h.decode.conformer``)."""

    tokenizer: str = "covariance"
    n_filters: int = 16
    filter_init: str = "mixed"
    whitening_shrinkage: float = 0.001
    pooling: str = "flatten"
    d_model: int = 512
    n_heads: int = 8
    ffn_dim: int = 1024
    n_blocks: int = 2
    dropout: float = 0.1
    conv_kernel: int = 7
    alpha: float = 0.5
    beta: float = 0.5
    mask_ratio: float = 0.25


@dataclass(frozen=True, kw_only=True)
class EEGNetSettings:
    """EEGNet-8,2 (``e2h.decode.baselines.EEGNet``)."""

    f1: int = 8
    depth: int = 2
    f2: int = 16
    dropout: float = 0.25


@dataclass(frozen=True, kw_only=True)
class CSPSettings:
    """CSP + LDA on one band (Hz)."""

    band: tuple[float, float] = (8.0, 30.0)
    n_components: int = 6
    multiclass: str = "ovr"


@dataclass(frozen=True, kw_only=True)
class MNECSPSettings:
    """MNE's CSP + LDA motor-imagery recipe (band in Hz)."""

    band: tuple[float, float] = (7.0, 30.0)
    n_components: int = 4


@dataclass(frozen=True, kw_only=True)
class FBCSPSettings:
    """Filter-bank CSP + LDA (bands in Hz)."""

    bands: tuple[tuple[float, float], ...] = ((4.0, 8.0), (8.0, 13.0), (13.0, 20.0),
                                              (20.0, 30.0), (30.0, 45.0))
    n_components: int = 4
    multiclass: str = "ovr"


@dataclass(frozen=True, kw_only=True)
class TrainSettings:
    """Optimisation of the neural decoders (AdamW, warm-up + linear decay, early stopping)."""

    lr: float = 1.0e-4
    weight_decay: float = 0.05
    warmup_steps: int = 500
    final_lr: float = 1.0e-6
    batch_size: int = 256
    min_batches_per_epoch: int = 4
    epochs: int = 100
    patience: int = 15
    min_val_trials: int = 20
    ensemble: int = 1


@section("decoder")
@dataclass(frozen=True, kw_only=True)
class DecoderSettings:
    """Keyword decoders, cross-validation splits and training budgets (``e2h.decode``)."""

    decoders: tuple[str, ...] = ("conformer", "conformer_nossl", "eegnet", "csp", "fbcsp",
                                 "wavelet_lda", "chance")
    split: str = "auto"
    n_folds: int = 5
    val_fraction: float = 0.15
    device: str = "auto"
    conformer: ConformerSettings = field(default_factory=ConformerSettings)
    eegnet: EEGNetSettings = field(default_factory=EEGNetSettings)
    csp: CSPSettings = field(default_factory=CSPSettings)
    mne_csp: MNECSPSettings = field(default_factory=MNECSPSettings)
    fbcsp: FBCSPSettings = field(default_factory=FBCSPSettings)
    train: TrainSettings = field(default_factory=TrainSettings)
