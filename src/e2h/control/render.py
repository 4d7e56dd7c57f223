"""Offscreen MuJoCo rendering of a controller executing a clip → animated GIF + a frame strip PNG.

Needs an OpenGL platform for MuJoCo: ``MUJOCO_GL=egl`` (GPU or Mesa's EGL) or ``osmesa``; set it
before MuJoCo is imported (the ``e2h control`` and ``e2h closedloop report`` commands set
``egl`` when unset). Without one, :func:`check_gl` raises a clear error naming the variable.
:func:`render_policy` is the ``e2h control render`` action.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from PIL import Image

from e2h.control.env import TienKungEnv
from e2h.control.reference import load_reference
from e2h.control.settings import ControlSettings, derive_seed
from e2h.io_utils import atomic_path
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec


class NoGLError(RuntimeError):
    pass


def check_gl(model: mujoco.MjModel) -> None:
    """Raises :class:`NoGLError` (naming ``MUJOCO_GL`` and what to install) when MuJoCo cannot
    open an OpenGL context."""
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
    """Frames (H, W, 3) of one episode from the clip's first frame (every ``1/fps`` s, at most
    ``max_seconds`` s), and its summary."""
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
    """The frames as a looping GIF at ``fps`` frames per second."""
    images = [Image.fromarray(f) for f in frames]
    with atomic_path(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(1000 / fps), loop=0)


def save_strip(frames: list[np.ndarray], path: Path | str, n: int = 6) -> None:
    """``n`` evenly spaced frames side by side (for reports)."""
    idx = np.linspace(0, len(frames) - 1, min(n, len(frames))).round().astype(int)
    strip = np.concatenate([frames[i] for i in idx], axis=1)
    with atomic_path(path) as tmp:
        Image.fromarray(strip).save(tmp, format="PNG")


def render_policy(clip: Path, policy_dir: Path, settings: ControlSettings, spec: RobotSpec,
                  seed: int, gif: Path, strip: Path) -> dict[str, Any]:
    """Render the policy of ``policy_dir`` (a release when it has a manifest) executing ``clip``
    without randomisation: ``gif`` and the frame strip ``strip``. ``seed``: the config's root
    seed. Returns the episode summary (steps, seconds, fell, clip, keyword).

    Raises:
        NoGLError: no OpenGL platform for MuJoCo.
    """
    # heavy: torch + stable_baselines3; the closed-loop report uses this module's GL check only
    from e2h.control.policy import load_policy

    sim = RobotModel.load(spec, float(settings.env.sim_dt))
    model, _, _ = load_policy(policy_dir, spec, settings.env,
                              release=(policy_dir / "manifest.json").is_file())
    dt = sim.sim_dt * int(settings.env.decimation)
    ref = load_reference(clip, sim, dt)
    render = settings.render
    env = TienKungEnv(references=[ref], settings=settings, spec=spec, render_mode="rgb_array",
                      randomize=False, random_start=False,
                      render_size=(int(render.height), int(render.width)))
    try:
        frames, summary = render_episode(
            env, lambda obs: model.predict(obs, deterministic=True)[0], 0,
            derive_seed(seed, 17), int(render.fps), float(render.max_seconds))
    finally:
        env.close()
    save_gif(frames, gif, int(render.fps))
    save_strip(frames, strip)
    return summary | {"frames": len(frames)}
