"""Clips of an external text-to-motion model plug in as joints .npy."""

from __future__ import annotations

import numpy as np
import pytest

from e2h.errors import E2HInputError
from e2h.formats.skeleton import JOINT_INDEX, forward_kinematics
from e2h.motion.generate.external import load_external_clip
from e2h.motion.judge import judge_joint_names, load_human_points
from e2h.robot.spec import TIENKUNG_KEYPOINTS
from e2h.synth.motion import Variation, make_clip


def _clip_joints(keyword: str, **variation) -> np.ndarray:
    poses, trans = make_clip(keyword, Variation(**variation))
    return forward_kinematics(poses, trans)


def test_external_clips_plug_in_as_joints_npy(tmp_path):
    joints = _clip_joints("waving", duration_s=1.0)
    path = tmp_path / "waving_ext.npy"
    np.save(path, joints)
    clip = load_external_clip(path, "waving", "waving_ext")
    np.testing.assert_allclose(clip.joints, joints)
    assert clip.source == f"external:{path}" and clip.keyword == "waving"
    names = judge_joint_names(tuple(TIENKUNG_KEYPOINTS))
    points = load_human_points(path, names).points
    np.testing.assert_allclose(points, joints[:, [JOINT_INDEX[n] for n in names]])
    joints[4, 0, 2] = np.inf
    np.save(path, joints)
    with pytest.raises(E2HInputError, match=r"waving_ext\.npy: joints frame 4: non-finite"):
        load_external_clip(path, "waving", "waving_ext")
