"""Offscreen MuJoCo rendering of a controller executing a clip → animated GIF + a frame strip PNG.

Needs an OpenGL platform for MuJoCo: ``MUJOCO_GL=egl`` (GPU or Mesa's EGL) or ``osmesa``; set it
before MuJoCo is imported (the ``e2h control render`` command sets ``egl`` when unset). Without one,
:func:`check_gl` raises a clear error naming the variable.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from e2h.io_utils import atomic_path


class NoGLError(RuntimeError):
    pass


def check_gl(model) -> None:
    import mujoco

    try:
        renderer = mujoco.Renderer(model, height=16, width=16)
        renderer.close()
    except Exception as err:    # mujoco raises FatalError / OpenGL errors of several kinds
        raise NoGLError(
            f"MuJoCo cannot open an OpenGL context (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): "
            f"{err}. Install EGL (libegl1, e.g. apt-get install libegl1 libgl1) or OSMesa "
            "(libosmesa6) and set MUJOCO_GL=egl or MUJOCO_GL=osmesa.") from None


def render_episode(env, act: Callable[[np.ndarray], np.ndarray], clip: int, seed: int,
                   fps: int, max_seconds: float) -> tuple[list[np.ndarray], dict]:
    """Frames of one episode from the clip's first frame (every ``1/fps`` s), and its summary."""
    check_gl(env.model)
    obs, _ = env.reset(seed=seed, options={"clip": clip, "frame": 0, "init_noise": 0.0})
    every = max(1, int(round(1.0 / (fps * env.dt))))
    frames = [env.render()]
    steps, fell = 0, False
    while steps * env.dt < max_seconds:
        obs, _, terminated, truncated, info = env.step(act(obs))
        steps += 1
        if steps % every == 0:
            frames.append(env.render())
        if terminated or truncated:
            fell = bool(terminated)
            break
    frames.append(env.render())
    return frames, {"steps": steps, "seconds": steps * env.dt, "fell": fell,
                    "clip": env.ref.name, "keyword": env.ref.keyword}


def save_gif(frames: list[np.ndarray], path: Path | str, fps: int) -> None:
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    with atomic_path(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(1000 / fps), loop=0)


def save_strip(frames: list[np.ndarray], path: Path | str, n: int = 6) -> None:
    """``n`` evenly spaced frames side by side (for reports)."""
    from PIL import Image

    idx = np.linspace(0, len(frames) - 1, min(n, len(frames))).round().astype(int)
    strip = np.concatenate([frames[i] for i in idx], axis=1)
    with atomic_path(path) as tmp:
        Image.fromarray(strip).save(tmp, format="PNG")
