"""Hand-built robot clips for the control tests (no retargeting needed)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch

from e2h.robot.spec import TIENKUNG_JOINTS, tienkung_lite

# One thread: the machine is shared; torch's default thread pool oversubscribes it.
torch.set_num_threads(1)


@pytest.fixture(scope="session")
def clip_writer():
    return write_clip


def write_clip(path, seconds=1.0, fps=30.0, arm_amplitude=0.5, keyword="waving", lift=0.0,
               contacts=True):
    """A stand with the left shoulder pitching sinusoidally (a feasible, slow motion)."""
    spec = tienkung_lite()
    model = mujoco.MjModel.from_xml_path(str(spec.scene_path))
    n = int(round(seconds * fps)) + 1
    t = np.arange(n) / fps
    qpos = np.repeat(model.key_qpos[0][None], n, axis=0)
    qpos[:, 2] += lift
    shoulder = 7 + TIENKUNG_JOINTS.index("shoulder_pitch_l_joint")
    qpos[:, shoulder] = -arm_amplitude * np.sin(2 * np.pi * 0.5 * t)
    qvel = np.zeros((n, model.nv))
    for k in range(n - 1):
        mujoco.mj_differentiatePos(model, qvel[k], 1.0 / fps, qpos[k], qpos[k + 1])
    qvel[-1] = qvel[-2]
    np.savez(path, qpos=qpos, qvel=qvel, contacts=np.full((n, 2), contacts), fps=np.float64(fps),
             keyword=np.str_(keyword), robot=np.str_("tienkung_lite"), name=np.str_(path.stem))
    return path


@pytest.fixture(scope="session")
def wave_clips(tmp_path_factory):
    root = tmp_path_factory.mktemp("clips")
    return [write_clip(root / "waving_00.npz", seconds=1.5, arm_amplitude=0.6),
            write_clip(root / "clapping_00.npz", seconds=1.5, arm_amplitude=0.3,
                       keyword="clapping")]
