"""The motion tokenizer: a 1-D convolutional VQ-VAE over normalised motion features.

As in T2M-GPT / MotionGPT: an encoder of strided 1-D convolutions with dilated residual blocks
down-samples time by 4 (two stride-2 stages), each latent frame is replaced by its nearest code
of a codebook updated by exponential moving averages (EMA, so no codebook loss term is needed),
codes unused for a while are reset to random encoder outputs (dead-code reset), and a mirrored
decoder (nearest-neighbour up-sampling + convolutions) rebuilds the features. Loss:
``smooth_l1(x̂, x) + beta · |z - sg(q)|² + vel_weight · smooth_l1(Δx̂, Δx)`` (reconstruction,
commitment, velocity: Δ is the frame-to-frame difference), plus, with ``position_weight`` > 0,
``position_weight · |J(x̂) - J(x)|₁``: the joints (metres) that :func:`recover_joints` rebuilds
from the de-normalised features of each training window, root trajectory integrated from the
window's first frame. Feature-space losses treat a small error of the root velocity like any
other dimension, but it integrates into drift of the whole body; the joint loss sees that drift
(and weighs every joint position by what the inverse actually uses).

Shapes: features (B, T, F) with T a multiple of 4 (:data:`DOWNSAMPLE`); latents and codes have
T / 4 frames (one token per 4 frames = 133 ms at 30 fps).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from e2h.motion.features import Normalizer

DOWNSAMPLE = 4


@dataclass(frozen=True)
class TokenizerSizes:
    """Architecture sizes (see the presets: tiny, default, paper = MotionGPT's 512 × 512)."""

    n_features: int
    width: int = 128
    code_dim: int = 128
    n_codes: int = 256
    depth: int = 2             # residual blocks per resolution (dilations 1, 3, 9, ...)


@dataclass(frozen=True)
class TokenizerTraining:
    """Optimisation settings."""

    steps: int = 1500
    batch_size: int = 32
    window: int = 64           # frames per training window (multiple of 4)
    lr: float = 1e-3
    weight_decay: float = 0.0
    beta: float = 0.02         # commitment weight
    vel_weight: float = 0.5
    ema_decay: float = 0.99
    dead_code_threshold: float = 1.0   # EMA usage below this → reset
    position_weight: float = 0.0       # weight of the joint-position loss (per metre, L1)


class ResBlock(nn.Module):
    """x + conv1x1(relu(conv3(relu(x), dilation)))."""

    def __init__(self, width: int, dilation: int):
        super().__init__()
        self.conv1 = nn.Conv1d(width, width, 3, padding=dilation, dilation=dilation)
        self.conv2 = nn.Conv1d(width, width, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.conv2(F.relu(self.conv1(F.relu(x))))


def _res_stack(width: int, depth: int) -> nn.Sequential:
    return nn.Sequential(*[ResBlock(width, 3 ** i) for i in range(depth)])


class Encoder(nn.Module):
    """(B, F, T) → (B, code_dim, T / 4)."""

    def __init__(self, sizes: TokenizerSizes):
        super().__init__()
        w = sizes.width
        layers: list[nn.Module] = [nn.Conv1d(sizes.n_features, w, 3, padding=1), nn.ReLU()]
        for _ in range(int(math.log2(DOWNSAMPLE))):
            layers += [nn.Conv1d(w, w, 4, stride=2, padding=1), _res_stack(w, sizes.depth)]
        layers.append(nn.Conv1d(w, sizes.code_dim, 3, padding=1))
        self.net = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


class Decoder(nn.Module):
    """(B, code_dim, T / 4) → (B, F, T)."""

    def __init__(self, sizes: TokenizerSizes):
        super().__init__()
        w = sizes.width
        layers: list[nn.Module] = [nn.Conv1d(sizes.code_dim, w, 3, padding=1), nn.ReLU()]
        for _ in range(int(math.log2(DOWNSAMPLE))):
            layers += [_res_stack(w, sizes.depth), nn.Upsample(scale_factor=2, mode="nearest"),
                       nn.Conv1d(w, w, 3, padding=1)]
        layers += [nn.Conv1d(w, w, 3, padding=1), nn.ReLU(),
                   nn.Conv1d(w, sizes.n_features, 3, padding=1)]
        self.net = nn.Sequential(*layers)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return self.net(z)


class EMAQuantizer(nn.Module):
    """Nearest-code quantiser with an EMA codebook (K codes × D) and dead-code reset."""

    def __init__(self, n_codes: int, code_dim: int, decay: float = 0.99,
                 dead_code_threshold: float = 1.0):
        super().__init__()
        self.n_codes, self.code_dim = n_codes, code_dim
        self.decay, self.dead_code_threshold = decay, dead_code_threshold
        self.register_buffer("codebook", torch.zeros(n_codes, code_dim))
        self.register_buffer("ema_count", torch.ones(n_codes))
        self.register_buffer("ema_sum", torch.zeros(n_codes, code_dim))
        self.register_buffer("initialised", torch.zeros((), dtype=torch.bool))

    def nearest(self, flat: torch.Tensor) -> torch.Tensor:
        """Code index (N,) of each latent (N, D)."""
        dist = (flat.pow(2).sum(1, keepdim=True) - 2 * flat @ self.codebook.T
                + self.codebook.pow(2).sum(1)[None])
        return dist.argmin(dim=1)

    def _random_rows(self, flat: torch.Tensor, n: int) -> torch.Tensor:
        index = torch.randint(0, flat.shape[0], (n,), device=flat.device)
        return flat[index] + 1e-3 * torch.randn(n, flat.shape[1], device=flat.device)

    @torch.no_grad()
    def _update(self, flat: torch.Tensor, codes: torch.Tensor) -> None:
        if not bool(self.initialised):
            self.codebook.copy_(self._random_rows(flat, self.n_codes))
            self.ema_sum.copy_(self.codebook)
            self.ema_count.fill_(1.0)
            self.initialised.fill_(True)
            return
        onehot = F.one_hot(codes, self.n_codes).type(flat.dtype)
        self.ema_count.mul_(self.decay).add_(onehot.sum(0), alpha=1 - self.decay)
        self.ema_sum.mul_(self.decay).add_(onehot.T @ flat, alpha=1 - self.decay)
        n = self.ema_count.sum()
        count = (self.ema_count + 1e-5) / (n + self.n_codes * 1e-5) * n
        self.codebook.copy_(self.ema_sum / count[:, None])
        dead = self.ema_count < self.dead_code_threshold
        n_dead = int(dead.sum())
        if n_dead:
            fresh = self._random_rows(flat, n_dead)
            self.codebook[dead] = fresh
            self.ema_sum[dead] = fresh
            self.ema_count[dead] = 1.0

    def forward(self, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor,
                                                 torch.Tensor]:
        """z (B, D, T') → (straight-through quantised z (B, D, T'), codes (B, T'), commitment
        loss, perplexity of the code usage)."""
        b, d, t = z.shape
        flat = z.permute(0, 2, 1).reshape(-1, d)
        if self.training:
            self._update(flat.detach(), self.nearest(flat.detach()) if bool(self.initialised)
                         else torch.zeros(len(flat), dtype=torch.long))
        codes = self.nearest(flat)
        quant = self.codebook[codes]
        commit = F.mse_loss(flat, quant.detach())
        probs = torch.bincount(codes, minlength=self.n_codes).float() / len(codes)
        perplexity = torch.exp(-(probs * torch.log(probs + 1e-10)).sum())
        quant = flat + (quant - flat).detach()
        return (quant.reshape(b, t, d).permute(0, 2, 1), codes.reshape(b, t), commit, perplexity)


class MotionTokenizer(nn.Module):
    """VQ-VAE: normalised features (B, T, F) ↔ motion codes (B, T / 4)."""

    def __init__(self, sizes: TokenizerSizes, ema_decay: float = 0.99,
                 dead_code_threshold: float = 1.0):
        super().__init__()
        self.sizes = sizes
        self.encoder = Encoder(sizes)
        self.quantizer = EMAQuantizer(sizes.n_codes, sizes.code_dim, ema_decay,
                                      dead_code_threshold)
        self.decoder = Decoder(sizes)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor,
                                                 torch.Tensor]:
        """x (B, T, F) → (reconstruction (B, T, F), codes (B, T/4), commitment, perplexity)."""
        z = self.encoder(x.transpose(1, 2))
        quant, codes, commit, perplexity = self.quantizer(z)
        return self.decoder(quant).transpose(1, 2), codes, commit, perplexity

    @torch.no_grad()
    def encode(self, x: torch.Tensor) -> torch.Tensor:
        """Codes (B, T/4) of features (B, T, F); T is cropped to a multiple of 4."""
        t = (x.shape[1] // DOWNSAMPLE) * DOWNSAMPLE
        if t == 0:
            raise ValueError(f"need at least {DOWNSAMPLE} feature frames, got {x.shape[1]}")
        z = self.encoder(x[:, :t].transpose(1, 2))
        b, d, n = z.shape
        return self.quantizer.nearest(z.permute(0, 2, 1).reshape(-1, d)).reshape(b, n)

    @torch.no_grad()
    def decode(self, codes: torch.Tensor) -> torch.Tensor:
        """Features (B, 4·T', F) of codes (B, T')."""
        quant = self.quantizer.codebook[codes].permute(0, 2, 1)
        return self.decoder(quant).transpose(1, 2)


def recover_joints(features: torch.Tensor, fps: float = 30.0) -> torch.Tensor:
    """Differentiable :func:`e2h.motion.features.features_to_joints` of a batch.

    Args:
        features: (B, T, F) de-normalised features (F = :data:`e2h.motion.features.N_FEATURES`).
        fps: frame rate (the root channels are per second).

    Returns:
        Joints (B, T, 24, 3) m, z up; heading 0 and the root at the origin in frame 0.
    """
    from e2h.motion.features import N_JOINTS, RIC, ROOT_VEL

    b, t, _ = features.shape
    omega = features[..., 0] / fps
    theta = torch.cat([torch.zeros_like(omega[:, :1]), torch.cumsum(omega[:, :-1], 1)], 1)
    c, s = torch.cos(theta), torch.sin(theta)
    vel = features[..., ROOT_VEL] / fps
    step = torch.stack([c * vel[..., 0] - s * vel[..., 1], s * vel[..., 0] + c * vel[..., 1]], -1)
    root_xy = torch.cat([torch.zeros_like(step[:, :1]), torch.cumsum(step[:, :-1], 1)], 1)
    ric = features[..., RIC].reshape(b, t, N_JOINTS - 1, 3)
    x = c[..., None] * ric[..., 0] - s[..., None] * ric[..., 1] + root_xy[..., None, 0]
    y = s[..., None] * ric[..., 0] + c[..., None] * ric[..., 1] + root_xy[..., None, 1]
    rest = torch.stack([x, y, ric[..., 2]], -1)
    root = torch.cat([root_xy, features[..., 3:4]], -1)[:, :, None]
    return torch.cat([root, rest], 2)


def tokenizer_loss(model: MotionTokenizer, x: torch.Tensor, beta: float, vel_weight: float,
                   weights: torch.Tensor | None = None, position_weight: float = 0.0,
                   mean: torch.Tensor | None = None, std: torch.Tensor | None = None
                   ) -> tuple[torch.Tensor, dict[str, float]]:
    """The training loss of a batch (B, T, F) and its parts; ``weights`` (F,) scale the
    reconstruction and velocity terms per feature (mean weight 1 keeps the scale);
    ``position_weight`` > 0 adds the joint-position loss (needs the normaliser's ``mean`` and
    ``std`` (F,) to de-normalise)."""
    recon, _, commit, perplexity = model(x)
    w = torch.ones(x.shape[-1]) if weights is None else weights
    rec = (F.smooth_l1_loss(recon, x, reduction="none") * w).mean()
    vel = (F.smooth_l1_loss(recon[:, 1:] - recon[:, :-1], x[:, 1:] - x[:, :-1],
                            reduction="none") * w).mean()
    loss = rec + beta * commit + vel_weight * vel
    pos = torch.zeros(())
    if position_weight > 0:
        if mean is None or std is None:
            raise ValueError("the position loss needs the normaliser's mean and std")
        pos = (recover_joints(recon * std + mean) - recover_joints(x * std + mean)).abs().mean()
        loss = loss + position_weight * pos
    return loss, {"loss": float(loss.detach()), "recon": float(rec.detach()),
                  "commit": float(commit.detach()), "vel": float(vel.detach()),
                  "position_m": float(pos.detach()), "perplexity": float(perplexity)}


def _windows(features: Sequence[np.ndarray], window: int, batch: int,
             rng: np.random.Generator) -> np.ndarray:
    lengths = np.array([len(f) for f in features], dtype=float)
    picks = rng.choice(len(features), size=batch, p=lengths / lengths.sum())
    out = np.empty((batch, window, features[0].shape[1]), dtype=np.float32)
    for i, k in enumerate(picks):
        start = rng.integers(0, len(features[k]) - window + 1)
        out[i] = features[k][start:start + window]
    return out


def train_tokenizer(features: Sequence[np.ndarray], sizes: TokenizerSizes,
                    training: TokenizerTraining, seed: int,
                    progress: Callable[[int, dict[str, float]], None] | None = None,
                    weights: np.ndarray | None = None,
                    normalizer: Normalizer | None = None
                    ) -> tuple[MotionTokenizer, dict[str, list[float]]]:
    """Train a tokenizer on normalised feature sequences (each (T_i, F)); ``weights`` (F,)
    weight the features in the loss (normalised to mean 1); ``normalizer`` (the one that
    normalised the features) is needed when ``training.position_weight`` > 0.

    Returns the model (eval mode) and the loss history (one entry per 10 steps).
    """
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    shortest = min(len(f) for f in features)
    window = min(training.window, (shortest // DOWNSAMPLE) * DOWNSAMPLE)
    if window < DOWNSAMPLE:
        raise ValueError(f"training clips too short: {shortest} feature frames")
    model = MotionTokenizer(sizes, training.ema_decay, training.dead_code_threshold)
    optimiser = torch.optim.AdamW(model.parameters(), lr=training.lr,
                                  weight_decay=training.weight_decay)
    warmup = max(1, training.steps // 20)
    schedule = torch.optim.lr_scheduler.LambdaLR(optimiser, lambda s: min(1.0, (s + 1) / warmup)
                                                 * 0.5 * (1 + math.cos(math.pi * s
                                                                       / training.steps)))
    history: dict[str, list[float]] = {k: [] for k in ("loss", "recon", "commit", "vel",
                                                       "position_m", "perplexity")}
    running: dict[str, float] = {}
    w = None
    if weights is not None:
        w = torch.as_tensor(np.asarray(weights, dtype=np.float32))
        w = w / w.mean()
    mean = std = None
    if training.position_weight > 0:
        if normalizer is None:
            raise ValueError("position_weight > 0 needs the normalizer")
        mean = torch.as_tensor(normalizer.mean, dtype=torch.float32)
        std = torch.as_tensor(normalizer.std, dtype=torch.float32)
    model.train()
    start = time.perf_counter()
    for step in range(training.steps):
        batch = torch.from_numpy(_windows(features, window, training.batch_size, rng))
        loss, parts = tokenizer_loss(model, batch, training.beta, training.vel_weight, w,
                                     training.position_weight, mean, std)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
        schedule.step()
        for k, v in parts.items():
            running[k] = running.get(k, 0.0) + v
        if (step + 1) % 10 == 0:
            for k in history:
                history[k].append(running[k] / 10)
            running = {}
            if progress:
                progress(step + 1, {k: history[k][-1] for k in history}
                         | {"elapsed_s": time.perf_counter() - start})
    model.eval()
    return model, history


def tokenizer_state(model: MotionTokenizer, training: TokenizerTraining) -> dict:
    """Everything :func:`load_tokenizer_state` needs (a torch-saveable dict of tensors/plain)."""
    return {"sizes": asdict(model.sizes), "training": asdict(training),
            "state_dict": model.state_dict()}


def load_tokenizer_state(state: dict) -> MotionTokenizer:
    training = state.get("training") or {}
    model = MotionTokenizer(TokenizerSizes(**state["sizes"]),
                            float(training.get("ema_decay", 0.99)),
                            float(training.get("dead_code_threshold", 1.0)))
    model.load_state_dict(state["state_dict"])
    model.eval()
    return model
