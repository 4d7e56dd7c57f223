"""Motion features: exact inverse, AMASS export, clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from e2h.formats.skeleton import forward_kinematics
from e2h.motion.generate.features import (
    N_FEATURES,
    features_to_joints,
    heading_angles,
    joints_to_amass,
    joints_to_clip,
    joints_to_features,
)
from e2h.synth.motion import Variation, make_clip


def _clip_joints(keyword: str, **variation) -> np.ndarray:
    poses, trans = make_clip(keyword, Variation(**variation))
    return forward_kinematics(poses, trans)


def test_features_invert_exactly_and_export_to_amass():
    joints = _clip_joints("turning", style=1, mirror=True)
    feats = joints_to_features(joints)
    assert feats.shape == (len(joints) - 1, N_FEATURES)
    back = features_to_joints(feats, heading0=heading_angles(joints[:1])[0],
                              position0=joints[0, 0, :2])
    np.testing.assert_allclose(back, joints[:-1], atol=1e-9)
    poses, trans = joints_to_amass(joints)
    np.testing.assert_allclose(forward_kinematics(poses, trans), joints, atol=1e-9)
    # Heading follows the 180° turn of the style-1 turning clip (mirrored: to the right).
    turn = np.degrees(np.unwrap(heading_angles(joints))[-1] - heading_angles(joints)[0])
    assert turn == pytest.approx(-180.0, abs=10.0)
    clip = joints_to_clip(joints, 30.0, "turning", "t")
    assert clip.root_quat.shape == (len(joints), 4)
    np.testing.assert_allclose(np.linalg.norm(clip.root_quat, axis=1), 1.0, atol=1e-9)


def test_features_refuse_non_finite_joints():
    joints = _clip_joints("walking")
    joints[3, 5, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        joints_to_features(joints)
