"""Record or compare TienKungEnv trajectories bit for bit (a guard for env speed-ups).

``record`` runs fixed seeds and fixed random actions through the env in several settings
(residual / absolute actions, randomisation with pushes and observation noise on / off, random
and fixed starts, falls and resets) and pickles every output: reset observations and infos, and
per step the observation, reward, terminated, truncated and the whole info (AMP pair, reward
terms, torques, clip, frame, fall flag). ``compare`` runs the same and reports the first output
that differs (exact comparison: array bytes, float ``==``)::

    python bench/env_trajectory.py record  --clips a.npz b.npz --out before.pkl
    python bench/env_trajectory.py compare --clips a.npz b.npz --against before.pkl
"""

from __future__ import annotations

import argparse
import pickle
import sys

import numpy as np

from e2h.control.env import TienKungEnv
from e2h.control.settings import ControlSettings, EnvSettings, RandomizationSettings

# (name, randomize (or "push": pushes every 5 steps), action_mode, random_start,
#  actions: "zero" | "uniform" | "big" (normal, sd 3, clipped by the env))
CASES = (
    ("residual_zero", False, "residual", False, "zero"),
    ("residual_uniform_random", True, "residual", True, "uniform"),
    ("residual_big", False, "residual", True, "big"),
    ("absolute_uniform", False, "absolute", True, "uniform"),
    ("absolute_random", True, "absolute", False, "uniform"),
    ("residual_pushes", "push", "residual", True, "uniform"),
)


def run(clips: list[str], steps: int) -> dict[str, list]:
    out: dict[str, list] = {}
    for name, randomize, mode, random_start, kind in CASES:
        settings = ControlSettings(env=EnvSettings(action_mode=mode))
        if randomize == "push":       # pushes every 5 steps (the default interval is 4 s)
            settings = ControlSettings(env=EnvSettings(action_mode=mode),
                                       randomization=RandomizationSettings(
                                           enabled=True, push_interval_s=0.1))
            randomize = True
        env = TienKungEnv(clip_paths=clips or None, settings=settings, randomize=randomize,
                          random_start=random_start)
        rng = np.random.default_rng(7)
        rec: list = []
        obs, info = env.reset(seed=11)
        rec.append(("reset", obs.copy(), dict(info)))
        for k in range(steps):
            if kind == "zero":
                action = np.zeros(env.action_space.shape, np.float32)
            elif kind == "uniform":
                action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
            else:
                action = rng.normal(0, 3, env.action_space.shape)   # float64, clipped by env
            if k == 7:
                env.data.qvel[3] += 6.0                               # a roll kick: a fall
            obs, reward, terminated, truncated, info = env.step(action)
            rec.append(("step", obs.copy(), reward, terminated, truncated,
                        {k2: (v.copy() if isinstance(v, np.ndarray) else
                              dict(v) if isinstance(v, dict) else v)
                         for k2, v in info.items()}))
            if terminated or truncated:
                obs, info = env.reset()
                rec.append(("reset", obs.copy(), dict(info)))
        env.close()
        out[name] = rec
    return out


def _equal(a, b, path: str) -> str | None:
    if type(a) is not type(b):
        return f"{path}: type {type(a).__name__} != {type(b).__name__}"
    if isinstance(a, np.ndarray):
        if a.dtype != b.dtype or a.shape != b.shape or a.tobytes() != b.tobytes():
            diff = (np.max(np.abs(a.astype(float) - b.astype(float)))
                    if a.shape == b.shape else "shape")
            return f"{path}: arrays differ (dtype {a.dtype}/{b.dtype}, max |diff| {diff})"
        return None
    if isinstance(a, dict):
        if list(a) != list(b):
            return f"{path}: keys {list(a)} != {list(b)}"
        for k in a:
            err = _equal(a[k], b[k], f"{path}.{k}")
            if err:
                return err
        return None
    if isinstance(a, (tuple, list)):
        if len(a) != len(b):
            return f"{path}: length {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            err = _equal(x, y, f"{path}[{i}]")
            if err:
                return err
        return None
    if isinstance(a, float) and not (a == b or (np.isnan(a) and np.isnan(b))):
        return f"{path}: {a!r} != {b!r} (diff {a - b:.3g})"
    if not isinstance(a, float) and a != b:
        return f"{path}: {a!r} != {b!r}"
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("record", "compare"))
    parser.add_argument("--clips", nargs="*", default=[])
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--out")
    parser.add_argument("--against")
    args = parser.parse_args()
    result = run(args.clips, args.steps)
    n = sum(len(v) for v in result.values())
    if args.mode == "record":
        with open(args.out, "wb") as f:
            pickle.dump(result, f)
        print(f"recorded {n} outputs in {len(result)} cases to {args.out}")
        return
    with open(args.against, "rb") as f:
        before = pickle.load(f)
    err = _equal(before, result, "trajectory")
    if err:
        print("DIFFERENT:", err)
        sys.exit(1)
    print(f"bitwise equal: {n} outputs in {len(result)} cases")


if __name__ == "__main__":
    main()
