"""Decoder latency at the paper's size, on one CPU thread.

Inference per trial: one raw cue-locked trial (128 channels, 1000 Hz, the 0.5–2.0 s silent-speech
window plus the wavelet margin) → decimation → FFT Morlet filter bank (16 bands) → the paper-size
Conformer (2 blocks, d=512, 8 heads, FFN 1024) → probabilities, for both tokenisers:

* covariance (the default): complex coefficients → the whitening folded into per-band spatial
  filters → log filter power (``BandConformer.forward_from_coefficients``; no covariance is
  formed at inference);
* power (the paper-literal ablation): log band power per channel → standardisation → Conformer.

Target ≤ 20 ms. Training: time per epoch for one subject's paper-size data (24 words × 250
repetitions = 6000 trials), measured on a few batches of *synthetic arrays of the right shape*
(random numbers; timing only) and extrapolated to a full epoch, with and without the
self-supervised pass.

    .venv/bin/python bench/decoder_latency.py [--repeats 50] [--train-batches 3]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import torch
from scipy.signal import resample_poly

from e2h.config import load_config
from e2h.decode import features as F
from e2h.decode import wavelets as W
from e2h.decode.conformer import BandConformer
from e2h.decode.settings import FeatureSettings
from e2h.settings import from_config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--train-batches", type=int, default=3)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = load_config(overrides={"preset": "paper"})
    feat, dec = cfg["features"], cfg["decoder"]
    n_chans, sfreq, n_trials = 128, 1000.0, 24 * 250
    freqs = W.band_frequencies(feat["fmin"], feat["fmax"], feat["n_bands"])
    decim = F.auto_decimation(sfreq, feat["fmax"], feat["decim"])
    pad_dec = math.ceil(F.wavelet_padding_s(from_config(FeatureSettings, cfg)) * sfreq / decim)
    n_window = round((feat["tmax"] - feat["tmin"]) * sfreq / decim) * decim
    n_raw = n_window + 2 * pad_dec * decim
    c = dec["conformer"]
    common = dict(d_model=c["d_model"], n_heads=c["n_heads"], ffn_dim=c["ffn_dim"],
                  n_blocks=c["n_blocks"], dropout=c["dropout"], conv_kernel=c["conv_kernel"],
                  pooling=c["pooling"])
    models = {
        "covariance": BandConformer(n_chans, feat["n_bands"], 24, tokenizer="covariance",
                                    n_filters=c["n_filters"], **common).eval(),
        "power": BandConformer(n_chans, feat["n_bands"], 24, tokenizer="power", **common).eval(),
    }
    rng = np.random.default_rng(0)
    trial = rng.standard_normal((1, n_chans, n_raw)) * 20.0
    mean, scale = np.zeros((1, n_chans, len(freqs))), np.ones((1, n_chans, len(freqs)))
    whitening = torch.eye(n_chans).expand(len(freqs), -1, -1).contiguous()
    ridge = torch.full((len(freqs),), 1e-3)
    for name, model in models.items():
        n_params = sum(p.numel() for p in model.parameters())
        stages = {"decimate": [], "wavelet": [], "conformer": [], "total": []}
        with torch.inference_mode():
            for repeat in range(args.repeats + 3):
                t0 = time.perf_counter()
                x = resample_poly(trial, 1, decim, axis=-1)
                t1 = time.perf_counter()
                if name == "covariance":
                    z = W.morlet_analytic_fft(x, sfreq / decim, freqs, feat["n_cycles"])
                    z = torch.from_numpy(np.ascontiguousarray(z[..., pad_dec:-pad_dec]))
                    t2 = time.perf_counter()
                    torch.softmax(model.forward_from_coefficients(z, whitening, ridge), dim=1)
                else:
                    e = W.wavelet_features(x, sfreq / decim, freqs, feat["n_cycles"], pad_dec)
                    t2 = time.perf_counter()
                    torch.softmax(model(torch.from_numpy(((e - mean) / scale)
                                                         .astype(np.float32))), dim=1)
                t3 = time.perf_counter()
                if repeat >= 3:  # warm-up
                    for stage, value in zip(stages, (t1 - t0, t2 - t1, t3 - t2, t3 - t0),
                                            strict=True):
                        stages[stage].append(1000 * value)
        print(f"inference per trial, 1 thread, {name} tokeniser: {n_chans} ch x {n_raw} samples "
              f"at {sfreq:.0f} Hz (window {feat['tmin']}–{feat['tmax']} s + margin), decim "
              f"{decim}, {len(freqs)} bands, Conformer {n_params / 1e6:.2f} M parameters")
        for stage, values in stages.items():
            print(f"  {stage:10s} median {np.median(values):7.2f} ms   p95 "
                  f"{np.percentile(values, 95):7.2f} ms")
        verdict = "meets" if np.median(stages["total"]) <= 20 else "MISSES"
        print(f"  target 20 ms: {verdict}")

    model = models["covariance"]
    model.train()
    batch = dec["train"]["batch_size"]
    steps = math.ceil(n_trials * (1 - dec["val_fraction"]) / batch)
    optimiser = torch.optim.AdamW(model.parameters(), lr=1e-4, weight_decay=0.05)
    noise = torch.randn(batch, len(freqs), n_chans, 2 * n_chans)
    xb = noise @ noise.transpose(-1, -2) / (2 * n_chans)  # SPD "whitened covariances"
    yb = torch.randint(0, 24, (batch,))
    print(f"training (covariance tokeniser), 1 thread, synthetic arrays of the paper's shape: "
          f"{n_trials} trials, "
          f"{steps} batches of {batch} per epoch")
    for beta in (c["beta"], 0.0):
        times = []
        for step in range(args.train_batches + 1):
            t0 = time.perf_counter()
            loss = c["alpha"] * torch.nn.functional.cross_entropy(model(xb), yb)
            if beta > 0:
                loss = loss + beta * model.reconstruction_loss(xb)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            if step > 0:
                times.append(time.perf_counter() - t0)
        per_batch = float(np.median(times))
        print(f"  beta={beta}: {per_batch:.2f} s per batch → {per_batch * steps:.0f} s per epoch "
              f"→ {per_batch * steps * dec['train']['epochs'] / 60:.0f} min for "
              f"{dec['train']['epochs']} epochs (one fold)")


if __name__ == "__main__":
    main()
