"""The paper's EEG Conformer over wavelet band tokens, with masked-band reconstruction.

Tokenisation is over frequency bands, by one of two spatial encoders (``tokenizer``):

* ``"covariance"`` (default): input ``x`` (batch, n_bands, n_chans, n_chans), each band's
  wavelet covariance, whitened by the baseline (:class:`CovarianceWhitener`, with a noise floor
  added to both). The spatial
  encoder is ``n_filters`` spatial filters ``W`` (a convolution across channels, shared across
  bands) applied to the band's complex wavelet coefficients; the power of filter f in band b
  is ``w_fᵀ C_b w_f``, and its log (BatchNorm-ed) is linearly mapped to a ``d_model`` token.
  Filtering *before* taking power is what lets the encoder find sources whose topography is
  mixed with stronger background at every electrode: per-channel power cannot (see
  ``"power"``). ``W`` starts from the task-vs-baseline eigenvectors of both ends of the
  spectrum (power the task adds, power it suppresses) when given (``init_filters``).
* ``"power"`` (the paper's literal e ∈ R^{N×D}): standardised log band power (batch, n_chans,
  n_bands[, n_times]); a convolution whose kernel spans every channel (and, as input channels,
  every time bin) maps each band's channel vector to a token.

A learned positional embedding marks the band's place. Then ``n_blocks`` Conformer blocks
(Gulati et al. 2020: ½ feed-forward, multi-head self-attention, convolution module = pointwise
conv + GLU + depthwise conv over the band axis + BatchNorm + SiLU + pointwise conv, ½ feed-
forward, final LayerNorm), then the tokens are flattened (``pooling="flatten"``: the head knows
which band is which) or averaged (``"mean"``), and a linear classification head.

Self-supervised objective (masked-band reconstruction): a random ``mask_ratio`` share of band
tokens per trial (at least one) is replaced by a learned mask token before the positional
embedding; a linear head reconstructs each masked band's tokeniser input (the channel vector ×
time bins for ``power``; the normalised log filter powers, held fixed as targets, for
``covariance``) from the encoder output; the loss is the MSE over masked tokens only. The
training loss is ``alpha·CE(clean pass) + beta·MSE(masked pass)``; ``beta = 0`` skips the
masked pass (ablation).
Paper size: 2 blocks, d_model 512, 8 heads, feed-forward 1024.
"""

from __future__ import annotations

import torch
from torch import nn


class FeedForward(nn.Module):
    def __init__(self, d_model: int, ffn_dim: int, dropout: float):
        super().__init__()
        self.net = nn.Sequential(nn.LayerNorm(d_model), nn.Linear(d_model, ffn_dim), nn.SiLU(),
                                 nn.Dropout(dropout), nn.Linear(ffn_dim, d_model),
                                 nn.Dropout(dropout))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


class ConvModule(nn.Module):
    """Pointwise conv → GLU → depthwise conv (over tokens) → BatchNorm → SiLU → pointwise."""

    def __init__(self, d_model: int, kernel_size: int, dropout: float):
        super().__init__()
        self.norm = nn.LayerNorm(d_model)
        self.pointwise_in = nn.Conv1d(d_model, 2 * d_model, 1)
        self.depthwise = nn.Conv1d(d_model, d_model, kernel_size, padding=kernel_size // 2,
                                   groups=d_model)
        self.batch_norm = nn.BatchNorm1d(d_model)
        self.pointwise_out = nn.Conv1d(d_model, d_model, 1)
        self.dropout = nn.Dropout(dropout)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, L, d)
        y = self.norm(x).transpose(1, 2)
        y = nn.functional.glu(self.pointwise_in(y), dim=1)
        y = nn.functional.silu(self.batch_norm(self.depthwise(y)))
        return self.dropout(self.pointwise_out(y)).transpose(1, 2)


class ConformerBlock(nn.Module):
    def __init__(self, d_model: int, n_heads: int, ffn_dim: int, kernel_size: int,
                 dropout: float):
        super().__init__()
        self.ff1 = FeedForward(d_model, ffn_dim, dropout)
        self.attn_norm = nn.LayerNorm(d_model)
        self.attn = nn.MultiheadAttention(d_model, n_heads, dropout=dropout, batch_first=True)
        self.attn_dropout = nn.Dropout(dropout)
        self.conv = ConvModule(d_model, kernel_size, dropout)
        self.ff2 = FeedForward(d_model, ffn_dim, dropout)
        self.out_norm = nn.LayerNorm(d_model)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x + 0.5 * self.ff1(x)
        y = self.attn_norm(x)
        x = x + self.attn_dropout(self.attn(y, y, y, need_weights=False)[0])
        x = x + self.conv(x)
        x = x + 0.5 * self.ff2(x)
        return self.out_norm(x)


class BandConformer(nn.Module):
    """Band-token Conformer classifier; see the module docstring.

    forward(x) → logits (batch, n_outputs); ``encode(x, mask)`` → (tokens (batch, n_bands,
    d_model), pooled (batch, d_model or n_bands·d_model)); ``reconstruction_loss(x, generator)``
    → masked-band MSE.
    """

    def __init__(self, n_chans: int, n_bands: int, n_outputs: int, n_times: int | None = None,
                 d_model: int = 512, n_heads: int = 8, ffn_dim: int = 1024, n_blocks: int = 2,
                 dropout: float = 0.1, conv_kernel: int = 7, mask_ratio: float = 0.25,
                 tokenizer: str = "power", n_filters: int = 16, pooling: str = "mean",
                 init_filters: torch.Tensor | None = None):
        super().__init__()
        if tokenizer not in ("power", "covariance"):
            raise ValueError(f"tokenizer must be power or covariance, not {tokenizer!r}")
        if pooling not in ("flatten", "mean"):
            raise ValueError(f"pooling must be flatten or mean, not {pooling!r}")
        self.n_chans, self.n_bands, self.n_outputs = n_chans, n_bands, n_outputs
        self.tokenizer, self.pooling = tokenizer, pooling
        self.n_times = n_times or 1
        self.has_time_axis = n_times is not None
        self.mask_ratio = mask_ratio
        if tokenizer == "covariance":
            if init_filters is None:
                init_filters = torch.randn(n_filters, n_chans) / n_chans ** 0.5
            self.filters = nn.Parameter(torch.as_tensor(init_filters, dtype=torch.float32)
                                        .reshape(-1, n_chans).clone())
            self.power_norm = nn.BatchNorm1d(n_bands * self.filters.shape[0])
            self.project = nn.Linear(self.filters.shape[0], d_model)
            token_input = self.filters.shape[0]
        else:
            # Kernel over all channels at one band position: the channel vector (× time bins,
            # as input channels) of each band becomes a token; weights shared across bands.
            self.spatial = nn.Conv2d(self.n_times, d_model, kernel_size=(n_chans, 1))
            token_input = n_chans * self.n_times
        self.token_act = nn.Sequential(nn.GELU(), nn.Dropout(dropout))
        self.position = nn.Parameter(torch.zeros(1, n_bands, d_model))
        nn.init.trunc_normal_(self.position, std=0.02)
        self.mask_token = nn.Parameter(torch.zeros(1, 1, d_model))
        nn.init.trunc_normal_(self.mask_token, std=0.02)
        kernel = min(conv_kernel, 2 * (n_bands // 2) + 1)  # odd, no wider than the band axis
        self.blocks = nn.ModuleList(ConformerBlock(d_model, n_heads, ffn_dim, kernel, dropout)
                                    for _ in range(n_blocks))
        pooled = d_model * (n_bands if pooling == "flatten" else 1)
        self.head = nn.Sequential(nn.Dropout(dropout), nn.Linear(pooled, n_outputs))
        self.reconstruct = nn.Linear(d_model, token_input)

    def _as_image(self, x: torch.Tensor) -> torch.Tensor:
        """(B, C, D[, T]) → (B, T, C, D)."""
        if x.dim() == 3:
            return x.unsqueeze(1)
        return x.permute(0, 3, 1, 2)

    def filter_log_power(self, cov: torch.Tensor) -> torch.Tensor:
        """(B, D, C, C) band covariances → (B, D, F) normalised log power of the filters."""
        return self._normalised_log(torch.einsum("fc,bdce,fe->bdf", self.filters, cov,
                                                 self.filters))

    def _normalised_log(self, power: torch.Tensor) -> torch.Tensor:
        """(B, D, F) filter power → BatchNorm-ed log power, same shape."""
        log_power = torch.log(power.clamp_min(1e-8)).flatten(1)
        return self.power_norm(log_power).reshape(len(power), self.n_bands, -1)

    def log_power_from_coefficients(self, analytic: torch.Tensor, whitening: torch.Tensor,
                                    ridge: torch.Tensor | None = None) -> torch.Tensor:
        """Inference without covariances: (B, C, D, T) complex wavelet coefficients, the
        fitted whitening (D, C, C) and noise floor (D,) (``CovarianceWhitener``'s
        ``inverse_sqrt_``, ``ridge_``) → the same (B, D, F) as :meth:`filter_log_power` (eval
        mode). The whitening is folded into per-band filters, F·C·T work per band instead of
        C²·T for the covariance; the floor r adds r·|filter|² to each filter's power."""
        filters = torch.einsum("fc,dce->dfe", self.filters, whitening)  # (D, F, C)
        by_band = analytic.permute(0, 2, 1, 3)  # (B, D, C, T)
        # Real matmuls on the real and imaginary parts: faster than complex einsum on CPU.
        power = ((filters @ by_band.real) ** 2 + (filters @ by_band.imag) ** 2).mean(dim=-1)
        if ridge is not None:
            power = power + ridge[:, None] * (filters ** 2).sum(dim=-1)
        return self._normalised_log(power)

    def forward_from_coefficients(self, analytic: torch.Tensor, whitening: torch.Tensor,
                                  ridge: torch.Tensor | None = None) -> torch.Tensor:
        """Logits from wavelet coefficients (see :meth:`log_power_from_coefficients`)."""
        tokens = self._project_tokens(self.log_power_from_coefficients(analytic, whitening,
                                                                       ridge))
        return self.head(self._run_blocks(tokens)[1])

    def _project_tokens(self, log_power: torch.Tensor) -> torch.Tensor:
        return self.token_act(self.project(log_power))

    def band_vectors(self, x: torch.Tensor) -> torch.Tensor:
        """Each band's tokeniser input (B, D, ·): the reconstruction target."""
        if self.tokenizer == "covariance":
            return self.filter_log_power(x)
        image = self._as_image(x)  # (B, T, C, D)
        return image.permute(0, 3, 2, 1).reshape(x.shape[0], self.n_bands, -1)

    def tokens(self, x: torch.Tensor) -> torch.Tensor:
        if self.tokenizer == "covariance":
            return self._project_tokens(self.filter_log_power(x))
        return self.token_act(self.spatial(self._as_image(x)).squeeze(2).transpose(1, 2))

    def encode(self, x: torch.Tensor, mask: torch.Tensor | None = None):
        tokens = self.tokens(x)
        if mask is not None:  # (B, D) bool: True = masked band
            tokens = torch.where(mask.unsqueeze(-1), self.mask_token.expand_as(tokens), tokens)
        return self._run_blocks(tokens)

    def _run_blocks(self, tokens: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        tokens = tokens + self.position
        for block in self.blocks:
            tokens = block(tokens)
        pooled = tokens.flatten(1) if self.pooling == "flatten" else tokens.mean(dim=1)
        return tokens, pooled

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.encode(x)[1])

    def random_mask(self, batch: int, generator: torch.Generator | None = None) -> torch.Tensor:
        """(batch, n_bands) bool, ``max(1, round(mask_ratio·n_bands))`` True per row."""
        n_masked = max(1, round(self.mask_ratio * self.n_bands))
        scores = torch.rand(batch, self.n_bands, generator=generator)
        order = scores.argsort(dim=1)
        mask = torch.zeros(batch, self.n_bands, dtype=torch.bool)
        mask.scatter_(1, order[:, :n_masked], True)
        return mask

    def reconstruction_loss(self, x: torch.Tensor,
                            generator: torch.Generator | None = None) -> torch.Tensor:
        """Masked-band reconstruction MSE (masked tokens only)."""
        mask = self.random_mask(x.shape[0], generator).to(x.device)
        tokens, _ = self.encode(x, mask)
        predicted = self.reconstruct(tokens)  # (B, D, ·)
        target = self.band_vectors(x).detach()
        return ((predicted - target) ** 2).mean(dim=-1)[mask].mean()
