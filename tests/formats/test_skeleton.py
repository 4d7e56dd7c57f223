"""SMPL forward kinematics against hand-computed poses."""

from __future__ import annotations

import numpy as np
import pytest

from e2h.formats.skeleton import (
    JOINT_INDEX,
    SMPL_PARENTS,
    SMPL_REST_OFFSETS,
    forward_kinematics,
    rest_joints,
    smpl_model_joints,
)


def test_tree_is_smpl():
    assert len(SMPL_PARENTS) == 24 and SMPL_PARENTS[JOINT_INDEX["left_wrist"]] == 18
    assert all(p < i for i, p in enumerate(SMPL_PARENTS))


def test_zero_pose_is_the_rest_pose_shifted_by_trans():
    trans = np.array([[0.5, -1.0, 2.0]])
    joints = forward_kinematics(np.zeros((1, 24, 3)), trans)
    np.testing.assert_allclose(joints[0], rest_joints() + trans[0])


def test_knee_flexion_of_90_degrees_swings_the_shin_backwards():
    poses = np.zeros((1, 24, 3))
    poses[0, JOINT_INDEX["left_knee"]] = [np.pi / 2, 0, 0]  # +x: knee flexion in SMPL's frame
    joints = forward_kinematics(poses, np.zeros((1, 3)))[0]
    knee = joints[JOINT_INDEX["left_knee"]]
    x, y, z = SMPL_REST_OFFSETS[JOINT_INDEX["left_ankle"]]
    # Rx(90°) maps (x, y, z) to (x, -z, y): the shin (mostly -y) now points to -z (backwards).
    np.testing.assert_allclose(joints[JOINT_INDEX["left_ankle"]] - knee, [x, -z, y], atol=1e-12)


def test_root_rotation_turns_the_whole_body_about_the_pelvis_rest_point():
    poses = np.zeros((1, 24, 3))
    poses[0, 0] = [0, np.pi, 0]  # half turn about the vertical (y in SMPL)
    joints = forward_kinematics(poses, np.zeros((1, 3)))[0]
    rest = rest_joints()
    expected = rest[0] + (rest - rest[0]) * np.array([-1, 1, -1])
    np.testing.assert_allclose(joints, expected, atol=1e-12)


def test_smpl_model_joints_not_configured_and_missing_dir(tmp_path):
    with pytest.raises(ValueError, match="not configured"):
        smpl_model_joints(np.zeros((1, 72)), np.zeros((1, 3)), np.zeros(10), "neutral", None)
    with pytest.raises(FileNotFoundError, match="smpl_model_dir"):
        smpl_model_joints(np.zeros((1, 72)), np.zeros((1, 3)), np.zeros(10), "neutral",
                          tmp_path / "nope")
