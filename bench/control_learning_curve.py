"""Learning curve of a trained policy: success (episodes that reach the clip's end without a
fall) and fall fraction per rollout, against environment steps and wall time, from its
``train.json`` (written by ``e2h control train``; a resumed run carries the earlier rows).

    ./e2h-env python bench/control_learning_curve.py results/control/multi/train.json \
        --out docs/control/learning_curve.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from e2h.io_utils import atomic_path


def smooth(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over ``window`` rollouts, NaN rows (no finished episode) skipped."""
    out = np.full(len(values), np.nan)
    for i in range(len(values)):
        chunk = values[max(0, i - window + 1):i + 1]
        if np.isfinite(chunk).any():
            out[i] = np.nanmean(chunk)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("train_json", type=Path)
    parser.add_argument("--out", type=Path, required=True, help="PNG")
    parser.add_argument("--window", type=int, default=5, help="rollouts in the running mean")
    args = parser.parse_args()
    import matplotlib  # heavy: only for the figure, after the arguments are checked

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    train = json.loads(args.train_json.read_text())
    curve = train["curve"]
    if not curve:
        raise SystemExit(f"{args.train_json}: curve: empty (no rollout finished)")
    steps = np.array([r["timesteps"] for r in curve])
    wall = np.array([r["wall_s"] for r in curve]) / 60.0
    success = np.array([r["success"] for r in curve], float)
    ep_len = np.array([r["ep_len"] for r in curve], float)
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    for ax, x, label in ((axes[0], steps / 1e6, "environment steps (millions)"),
                         (axes[1], wall, "wall time (min, one process)")):
        ax.plot(x, success, color="tab:green", alpha=0.25, lw=0.8)
        ax.plot(x, smooth(success, args.window), color="tab:green", label="success")
        ax.plot(x, 1 - smooth(success, args.window), color="tab:red", label="fall")
        ax.set_xlabel(label)
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
        ax.legend(loc="center right")
    axes[0].set_ylabel("fraction of training episodes")
    dt = 1.0 / float(train["obs_spec"]["policy_hz"])
    axes[2].plot(steps / 1e6, smooth(ep_len, args.window) * dt, color="tab:blue")
    axes[2].set_xlabel("environment steps (millions)")
    axes[2].set_ylabel("mean training episode length (s)")
    axes[2].grid(alpha=0.3)
    stop = " (stopped at the wall budget)" if train.get("stopped_at_wall_budget") else ""
    fig.suptitle(f"{args.train_json.parent.name}: {train['timesteps']:,} steps in "
                 f"{train['wall_s'] / 60:.0f} min{stop}; training episodes start at random "
                 "frames, randomisation " + ("on" if train["settings"]["randomization"]["enabled"]
                                             else "off"), fontsize=10)
    fig.tight_layout()
    with atomic_path(args.out) as tmp:
        fig.savefig(tmp, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
