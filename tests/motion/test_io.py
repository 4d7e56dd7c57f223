"""BVH and AMASS readers: rotation orders, units, round trips, clear errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from e2h.errors import E2HInputError
from e2h.formats.motion_clip import load_clip, save_clip, write_amass_npz
from e2h.formats.skeleton import forward_kinematics
from e2h.motion.bvh import bvh_forward_kinematics, parse_bvh
from e2h.motion.io import read_amass, resample


def _tiny_bvh(path: Path, order: str, angles: tuple[float, float, float]) -> Path:
    channels = " ".join(f"{axis}rotation" for axis in order)
    values = " ".join(f"{a:g}" for a in angles)
    path.write_text(f"""HIERARCHY
ROOT Hips
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition {channels}
  JOINT Arm
  {{
    OFFSET 0 0 0
    CHANNELS 3 {channels}
    End Site
    {{
      OFFSET 1 0 0
    }}
  }}
}}
MOTION
Frames: 2
Frame Time: 0.01
0 0 0 0 0 0 {values}
0 0 0 0 0 0 {values}
""")
    return path


@pytest.mark.parametrize("order", ["XYZ", "ZYX", "YXZ"])
def test_bvh_rotation_channels_compose_in_the_listed_order(tmp_path, order):
    angles = (30.0, -45.0, 60.0)
    skel = parse_bvh(_tiny_bvh(tmp_path / f"{order}.bvh", order, angles))
    _, rotations = bvh_forward_kinematics(skel)
    expected = np.eye(3)
    for axis, angle in zip(order, angles, strict=True):  # R = R1 · R2 · R3 (intrinsic)
        expected = expected @ Rotation.from_euler(axis.lower(), angle, degrees=True).as_matrix()
    np.testing.assert_allclose(rotations[0, 1], expected, atol=1e-12)


def test_xyz_and_zyx_channels_give_different_results(tmp_path):
    a = bvh_forward_kinematics(parse_bvh(_tiny_bvh(tmp_path / "a.bvh", "XYZ", (30, 40, 50))))[1]
    b = bvh_forward_kinematics(parse_bvh(_tiny_bvh(tmp_path / "b.bvh", "ZYX", (30, 40, 50))))[1]
    assert np.abs(a[0, 1] - b[0, 1]).max() > 0.1


@pytest.mark.parametrize(("edit", "field"), [
    (lambda t: t.replace("HIERARCHY", "HIERARCH"), "HIERARCHY"),
    (lambda t: t.replace("OFFSET 1 0 0", "OFFSET 1 zero 0"), "OFFSET (line"),
    (lambda t: t.replace("CHANNELS 3", "CHANNELS 4"), "CHANNELS (line"),
    (lambda t: t.replace("Frames: 2", "Frames: 5"), "MOTION Frames"),
    (lambda t: t.rsplit("\n", 2)[0] + "\n0 0 0\n", "MOTION"),
    (lambda t: t.replace("MOTION", "MOTON"), "hierarchy (line"),
])
def test_malformed_bvh_raises_one_error_naming_file_and_field(tmp_path, edit, field):
    good = _tiny_bvh(tmp_path / "good.bvh", "ZYX", (1, 2, 3)).read_text()
    bad = tmp_path / "bad.bvh"
    bad.write_text(edit(good))
    with pytest.raises(E2HInputError) as info:
        parse_bvh(bad)
    assert str(bad) in str(info.value) and info.value.field.startswith(field)
    assert "\n" not in str(info.value)


def test_amass_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    poses = rng.normal(scale=0.3, size=(45, 72))
    trans = np.cumsum(rng.normal(scale=0.01, size=(45, 3)), axis=0)
    path = tmp_path / "clip.npz"
    write_amass_npz(path, poses, trans, fps=30.0, keyword="walking")
    clip = read_amass(path)
    assert clip.keyword == "walking" and clip.fps == 30.0 and clip.n_frames == 45
    np.testing.assert_allclose(clip.joints, forward_kinematics(poses, trans), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(clip.root_quat, axis=1), 1.0)
    save_clip(clip, tmp_path / "common.npz")
    again = load_clip(tmp_path / "common.npz")
    np.testing.assert_allclose(again.joints, clip.joints)
    assert again.keyword == "walking"


def test_amass_is_resampled_to_30_fps(tmp_path):
    t = np.arange(121) / 120.0
    poses = np.zeros((121, 72))
    trans = np.stack([t, 0 * t, 0 * t], axis=1)  # 1 m/s along x
    write_amass_npz(tmp_path / "a.npz", poses, trans, fps=120.0, keyword="walking")
    clip = read_amass(tmp_path / "a.npz")
    assert clip.fps == 30.0 and clip.n_frames == 31
    np.testing.assert_allclose(np.diff(clip.root_pos[:, 0]), 1 / 30.0, atol=1e-9)
    assert resample(clip, 30.0) is clip


@pytest.mark.parametrize(("payload", "field"), [
    ({"trans": np.zeros((3, 3)), "mocap_framerate": 30.0}, "poses"),
    ({"poses": np.zeros((3, 10)), "trans": np.zeros((3, 3)), "mocap_framerate": 30.0}, "poses"),
    ({"poses": np.zeros((3, 72)), "trans": np.zeros((4, 3)), "mocap_framerate": 30.0}, "trans"),
    ({"poses": np.zeros((3, 72)), "trans": np.zeros((3, 3)), "mocap_framerate": -1.0},
     "mocap_framerate"),
])
def test_malformed_amass_raises_one_error_naming_file_and_field(tmp_path, payload, field):
    path = tmp_path / "bad.npz"
    np.savez(path, keyword="walking", **payload)
    with pytest.raises(E2HInputError) as info:
        read_amass(path)
    assert info.value.field == field and str(path) in str(info.value)


def test_not_an_npz_is_a_clear_error(tmp_path):
    path = tmp_path / "junk.npz"
    path.write_text("not a zip")
    with pytest.raises(E2HInputError, match="junk.npz: <file>"):
        read_amass(path)


def test_cli_prints_one_line_for_a_malformed_bvh(tmp_path):
    from e2h_testing import bvh_folder_config

    bad = tmp_path / "bvh" / "broken.bvh"
    bad.parent.mkdir()
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    (bad.parent / "INDEX.tsv").write_text("file\tkeyword\nbroken.bvh\twalking\n")
    config = bvh_folder_config(bad.parent, tmp_path / "results")
    result = subprocess.run(
        [sys.executable, "-m", "e2h.cli", "motion", "import", "--config-json", json.dumps(config),
         "--batch", "b000"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "broken.bvh" in lines[0] and "OFFSET" in lines[0]
    assert not (tmp_path / "results").exists()


def test_cli_refuses_a_batch_the_config_does_not_have(tmp_path):
    from e2h.config import load_config

    config = load_config(overrides={"preset": "tiny", "results_dir": str(tmp_path / "r"),
                                    "resources_dir": str(tmp_path / "res")})
    result = subprocess.run(
        [sys.executable, "-m", "e2h.cli", "motion", "retarget", "--config-json", json.dumps(config),
         "--batch", "b007"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert "--batch: 'b007' is not a batch of this config (b000, b001)" in result.stderr
