"""Band covariances: :func:`e2h.decode.wavelets.band_covariances` (two real batched matrix
products) against the complex einsum it replaced, on one thread, in the same run.

Shapes: a chunk of 64 trials of the default preset (64 channels, 8 bands, 0.75 s at 250 Hz after
decimation), the same at the paper's size (128 channels, 16 bands, 1.5 s at 125 Hz), and one
trial (the fresh-trial and live path). Prints the median seconds of each, the speed-up, and the
largest difference relative to the largest covariance.

    OMP_NUM_THREADS=1 ./e2h-env python bench/wavelet_covariance_speed.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from e2h.decode.wavelets import band_covariances

SHAPES = {"default chunk (64, 64 ch, 8 bands, 188 samples)": (64, 64, 8, 188),
          "paper chunk (64, 128 ch, 16 bands, 188 samples)": (64, 128, 16, 188),
          "one trial (1, 64 ch, 8 bands, 188 samples)": (1, 64, 8, 188)}


def einsum_covariances(analytic: np.ndarray) -> np.ndarray:
    """The replaced implementation: Re(z zᴴ)/n_times by one complex einsum."""
    return (np.einsum("ncbt,ndbt->nbcd", analytic, analytic.conj()).real
            / analytic.shape[-1]).astype(np.float32)


def median_seconds(function, argument: np.ndarray, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function(argument)
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    for name, shape in SHAPES.items():
        z = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)).astype(np.complex64)
        repeats = args.repeats * (20 if shape[0] == 1 else 1)
        baseline = median_seconds(einsum_covariances, z, repeats)
        ours = median_seconds(band_covariances, z, repeats)
        reference = einsum_covariances(z)
        error = float(np.abs(band_covariances(z) - reference).max() / np.abs(reference).max())
        print(f"{name}: einsum {1e3 * baseline:.2f} ms, band_covariances {1e3 * ours:.2f} ms, "
              f"speed-up {baseline / ours:.1f}x, max relative difference {error:.1e}")


if __name__ == "__main__":
    main()
