"""Readers refuse non-finite motion with one line naming the file, the frame and the channel."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from e2h.errors import E2HInputError
from e2h.formats.motion_clip import write_amass_npz
from e2h.motion.io import read_amass, read_bvh
from e2h_testing import CMU_BVH_ROOT

BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.01
nan nan nan 0 0 0 0 0 0
nan nan nan 0 0 0 0 0 0
0 1 0 0 0 0 0 5 inf
"""


def test_nan_bvh_names_file_frame_and_channel(tmp_path):
    path = tmp_path / "nan.bvh"
    path.write_text(BVH)
    with pytest.raises(E2HInputError) as err:
        read_bvh(path, keyword="walking")
    assert str(err.value) == (f"{path}: MOTION frame 0 channel Hips Xposition: non-finite value "
                              "nan (7 non-finite values in 3 frames; frames count from 0)")


def test_nan_cmu_bvh_through_the_cli_is_one_line(tmp_path):
    source = CMU_BVH_ROOT / "16_27_walking.bvh"
    if not source.is_file():
        pytest.skip(f"CMU BVH clips not available at {CMU_BVH_ROOT}")
    lines = source.read_text().splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("Frame Time")) + 1
    for row in (start, start + 1):              # the first two frames: nan root positions
        values = lines[row].split()
        values[:3] = ["nan"] * 3
        lines[row] = " ".join(values)
    path = tmp_path / "bvh" / "walking_nan.bvh"
    path.parent.mkdir()
    path.write_text("\n".join(lines) + "\n")
    (path.parent / "INDEX.tsv").write_text("file\tkeyword\nwalking_nan.bvh\twalking\n")
    from e2h_testing import bvh_folder_config

    config = bvh_folder_config(path.parent, tmp_path / "results")
    done = subprocess.run([sys.executable, "-m", "e2h.cli", "motion", "import", "--config-json",
                           json.dumps(config), "--batch", "b000"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 2
    errors = [ln for ln in done.stderr.splitlines() if "error:" in ln]
    assert errors == [f"e2h motion import: error: {path}: MOTION frame 0 channel Hips Xposition: "
                      "non-finite value nan (6 non-finite values in 2 frames; frames count "
                      "from 0)"]
    assert "Traceback" not in done.stderr and not (tmp_path / "results").exists()


def test_nan_amass_names_frame_and_joint(tmp_path):
    poses = np.zeros((5, 72))
    poses[2, 3 * 4 + 1] = np.nan               # left_knee, y
    path = tmp_path / "a.npz"
    write_amass_npz(path, poses, np.zeros((5, 3)), 30.0, keyword="walking")
    with pytest.raises(E2HInputError, match=r"a\.npz: poses frame 2 channel 13 \(left_knee "
                       r"axis-angle y\): non-finite value nan"):
        read_amass(path)
    trans = np.zeros((5, 3))
    trans[4, 2] = np.inf
    write_amass_npz(path, np.zeros((5, 72)), trans, 30.0, keyword="walking")
    with pytest.raises(E2HInputError, match=r"trans frame 4 channel 2 \(z\): non-finite value inf"):
        read_amass(path)


def test_cmu_clips_still_read(tmp_path):
    if not CMU_BVH_ROOT.is_dir():
        pytest.skip(f"CMU BVH clips not available at {CMU_BVH_ROOT}")
    shutil.copy(CMU_BVH_ROOT / "09_01_running.bvh", tmp_path)
    clip = read_bvh(tmp_path / "09_01_running.bvh", keyword="running")
    assert np.isfinite(clip.joints).all()
