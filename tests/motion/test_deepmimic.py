"""DeepMimic motion files → BVH: the written BVH moves as DeepMimic's own quaternion forward
kinematics says, the reader takes it as the ``deepmimic`` convention, and bad files stop with
the file and the field."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from e2h.errors import E2HInputError
from e2h.formats.skeleton import JOINT_INDEX
from e2h.motion.bvh import BvhSkeleton, bvh_forward_kinematics, format_bvh, parse_bvh
from e2h.motion.deepmimic import (
    BVH_JOINTS,
    FRAME_LAYOUT,
    URDF_SCALE,
    deepmimic_bvh,
    read_humanoid_urdf,
    read_motion_frames,
)
from e2h.motion.io import read_bvh
from e2h.motion.settings import SourceSettings
from e2h.motion.sources import recorded_clips

TOOL = Path(__file__).resolve().parents[2] / "tools" / "deepmimic_to_bvh.py"
CONVERTED = (
    "humanoid3d_walk.txt", "walker/0walk_forward.txt", "humanoid3d_run.txt",
    "humanoid3d_jump.txt", "humanoid3d_kick.txt", "humanoid3d_spinkick.txt",
    "humanoid3d_punch.txt", "humanoid3d_dance_a.txt", "humanoid3d_dance_b.txt",
    "humanoid3d_spin.txt", "humanoid3d_crawl.txt", "walker/turn_left0.txt",
    "walker/turn_left1.txt", "walker/turn_right0.txt", "walker/turn_right1.txt",
)

# DeepMimic humanoid.urdf's joint origins (its units; the file is loaded at scale 0.25).
ORIGINS = {
    "root": (0, 0, 0), "chest": (0, 0.944604, 0), "neck": (0, 0.895576, 0),
    "right_hip": (0, 0, 0.339548), "right_knee": (0, -1.686184, 0),
    "right_ankle": (0, -1.63948, 0), "right_shoulder": (-0.0962, 0.974, 0.73244),
    "right_elbow": (0, -1.099152, 0), "right_wrist": (0, -1.035788, 0),
    "left_hip": (0, 0, -0.339548), "left_knee": (0, -1.686184, 0),
    "left_ankle": (0, -1.63948, 0), "left_shoulder": (-0.0962, 0.974, -0.73244),
    "left_elbow": (0, -1.099152, 0), "left_wrist": (0, -1.035788, 0),
}
PARENTS = {"root": "base", "chest": "root", "neck": "chest", "right_hip": "root",
           "right_knee": "right_hip", "right_ankle": "right_knee", "right_shoulder": "chest",
           "right_elbow": "right_shoulder", "right_wrist": "right_elbow", "left_hip": "root",
           "left_knee": "left_hip", "left_ankle": "left_knee", "left_shoulder": "chest",
           "left_elbow": "left_shoulder", "left_wrist": "left_elbow"}


def write_urdf(path: Path, drop: str = "") -> Path:
    joints = "".join(
        f'<joint name="{name}" type="spherical"><parent link="{PARENTS[name]}"/>'
        f'<child link="{name}"/><origin rpy="0 0 0" xyz="{" ".join(map(str, xyz))}"/></joint>'
        for name, xyz in ORIGINS.items() if name != drop)
    links = ('<link name="neck"><collision><origin xyz="0 0.7 0"/><geometry>'
             '<sphere radius="0.41"/></geometry></collision></link>')
    for side in ("left", "right"):
        links += (f'<link name="{side}_ankle"><collision><origin xyz="0.18 -0.09 0"/>'
                  '<geometry><box size="0.708 0.22 0.36"/></geometry></collision></link>')
    # pybullet_data's copy ends in a NUL byte; the reader must take that too.
    path.write_bytes(f'<robot name="humanoid">{links}{joints}</robot>\n'.encode() + b"\x00")
    return path


def random_frames(n: int, seed: int = 0, dt: float = 1 / 30) -> np.ndarray:
    rng = np.random.default_rng(seed)
    frames = [np.full((n, 1), dt), np.c_[np.linspace(0, 1, n), np.full(n, 0.88), np.zeros(n)]]
    frames.append(Rotation.from_rotvec(rng.normal(0, 0.3, (n, 3))).as_quat()[:, [3, 0, 1, 2]])
    for _, width in FRAME_LAYOUT:
        if width == 4:
            quat = Rotation.from_rotvec(rng.normal(0, 0.6, (n, 3))).as_quat()
            frames.append(quat[:, [3, 0, 1, 2]])
        else:
            frames.append(rng.uniform(-2.0, 0.0, (n, 1)))
    return np.concatenate(frames, axis=1)


def quaternion_fk(frames: np.ndarray, offsets: dict[str, np.ndarray]) -> np.ndarray:
    """DeepMimic's forward kinematics straight from the quaternions (T, 18, 3)."""
    local = {"root": frames[:, 4:8]}
    column = 8
    for name, width in FRAME_LAYOUT:
        value = frames[:, column:column + width]
        column += width
        local[name] = value if width == 4 else np.c_[np.cos(value / 2), 0 * value, 0 * value,
                                                     np.sin(value / 2)]
    world: dict[str, Rotation] = {}
    position: dict[str, np.ndarray] = {}
    for name, parent in BVH_JOINTS:
        rot = (Rotation.from_quat(local[name][:, [1, 2, 3, 0]]) if name in local
               else Rotation.identity(len(frames)))
        if parent is None:
            world[name], position[name] = rot, frames[:, 1:4]
        else:
            world[name] = world[parent] * rot
            position[name] = position[parent] + world[parent].apply(offsets[name])
    return np.stack([position[name] for name, _ in BVH_JOINTS], axis=1)


def test_format_bvh_writes_what_parse_bvh_reads(tmp_path: Path) -> None:
    skel = BvhSkeleton(
        names=["hips", "leg", "foot"], parents=[-1, 0, 1],
        offsets=np.array([[0.0, 0.0, 0.0], [0.1, -0.4, 0.0], [0.0, -0.4, 0.05]]),
        channels=[["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"],
                  ["Yrotation", "Xrotation", "Zrotation"], []],
        end_sites={2: np.array([0.0, 0.0, 0.12])},
        motion=np.random.default_rng(1).normal(0, 20, (5, 9)), frame_time=1 / 60)
    path = tmp_path / "small.bvh"
    path.write_text(format_bvh(skel))
    back = parse_bvh(path)
    assert back.names == skel.names and back.parents == skel.parents
    assert back.channels == skel.channels and back.frame_time == pytest.approx(1 / 60)
    np.testing.assert_allclose(back.offsets, skel.offsets)
    np.testing.assert_allclose(back.end_sites[2], skel.end_sites[2])
    np.testing.assert_allclose(back.motion, skel.motion, atol=1e-6)


def test_the_bvh_moves_as_deepmimics_quaternions_say(tmp_path: Path) -> None:
    body = read_humanoid_urdf(write_urdf(tmp_path / "humanoid.urdf"))
    np.testing.assert_allclose(body.offsets["right_knee"], [0, -1.686184 * URDF_SCALE, 0])
    frames = random_frames(12)
    path = tmp_path / "clip.bvh"
    path.write_text(format_bvh(deepmimic_bvh(frames, 1 / 30, body)))
    positions, _ = bvh_forward_kinematics(parse_bvh(path))
    np.testing.assert_allclose(positions, quaternion_fk(frames, body.offsets), atol=1e-5)


def test_the_reader_takes_a_converted_clip_as_the_deepmimic_convention(tmp_path: Path) -> None:
    body = read_humanoid_urdf(write_urdf(tmp_path / "humanoid.urdf"))
    frames = np.zeros((40, 44))
    frames[:, 0] = 1 / 30
    frames[:, 1] = np.linspace(0.0, 1.0, 40)        # walks 1 m along +x (its forward)
    frames[:, 2] = 0.8814                           # the standing root height
    frames[:, [4, 8, 12, 16, 21, 25, 30, 35, 39]] = 1.0   # identity quaternions
    path = tmp_path / "stand.bvh"
    path.write_text(format_bvh(deepmimic_bvh(frames, 1 / 30, body)))
    clip = read_bvh(path, "walking", stature_m=1.62)
    assert "convention=deepmimic" in clip.source
    joints = clip.joints
    assert not np.isnan(joints).any()
    # z up after the reader's turn; the soles on the floor, the head top at the stature.
    assert joints[:, JOINT_INDEX["left_foot"], 2] == pytest.approx(0.0, abs=0.01)
    assert joints[:, JOINT_INDEX["pelvis"], 2] == pytest.approx(0.88, abs=0.02)
    assert joints[:, JOINT_INDEX["head"], 2] == pytest.approx(1.62 - 0.1025, abs=0.03)
    # the left hip is on the body's left: the reader's pelvis frame faces the walking direction
    heading = Rotation.from_quat(clip.root_quat[:, [1, 2, 3, 0]]).apply([1.0, 0.0, 0.0])
    travel = joints[-1, 0] - joints[0, 0]
    assert np.dot(heading[0, :2], travel[:2] / np.linalg.norm(travel[:2])) > 0.99


@pytest.mark.parametrize(("edit", "field"), [
    (lambda f: [row[:-1] for row in f], "Frames"),
    (lambda f: [row if i != 3 else row[:7] + [float("nan")] + row[8:] for i, row in
                enumerate(f)], "Frames[3][7]"),
    (lambda f: [[0.05 if i == 2 else row[0]] + row[1:] for i, row in enumerate(f)],
     "Frames[*][0]"),
])
def test_a_bad_motion_file_names_the_file_and_the_field(tmp_path: Path, edit, field) -> None:
    frames = random_frames(6).tolist()
    path = tmp_path / "bad.txt"
    path.write_text(json.dumps({"Loop": "wrap", "Frames": edit(frames)}))
    with pytest.raises(E2HInputError) as err:
        read_motion_frames(path)
    assert err.value.field == field and str(path) in str(err.value)


def test_a_urdf_without_a_joint_names_it(tmp_path: Path) -> None:
    with pytest.raises(E2HInputError) as err:
        read_humanoid_urdf(write_urdf(tmp_path / "humanoid.urdf", drop="left_knee"))
    assert err.value.field == "joint left_knee"


def test_the_converter_writes_a_bvh_source_the_library_reads(tmp_path: Path) -> None:
    """tools/deepmimic_to_bvh.py on a pybullet_data-shaped folder: one BVH per known motion,
    an INDEX.tsv that a ``kind: bvh`` source reads with its keywords, and a SOURCE.md."""
    data = tmp_path / "pybullet_data"
    (data / "humanoid").mkdir(parents=True)
    write_urdf(data / "humanoid" / "humanoid.urdf")
    for number, rel in enumerate(CONVERTED):
        target = data / "data" / "motions" / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(json.dumps({"Loop": "wrap",
                                      "Frames": random_frames(10, seed=number).tolist()}))
    out = tmp_path / "deepmimic_bvh"
    run = subprocess.run([sys.executable, str(TOOL), "--pybullet-data", str(data), "--out",
                          str(out)], capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    assert (out / "SOURCE.md").is_file() and not list(out.glob("*.part"))
    clips = recorded_clips(SourceSettings(kind="bvh", name="deepmimic", root=str(out),
                                          held_out="none", stature_m=1.62))
    assert len(clips) == len(CONVERTED)
    keywords = sorted(clip.keyword for clip in clips.values())
    assert keywords.count("turning") == 4 and keywords.count("dancing") == 2
    assert {clip.provenance["split"] for clip in clips.values()} == {"train"}
    jump = read_bvh(out / "humanoid3d_jump.bvh", "jumping", stature_m=1.62)
    assert "convention=deepmimic" in jump.source


def test_the_converter_stops_on_a_missing_motion_file(tmp_path: Path) -> None:
    data = tmp_path / "pybullet_data"
    (data / "humanoid").mkdir(parents=True)
    write_urdf(data / "humanoid" / "humanoid.urdf")
    run = subprocess.run([sys.executable, str(TOOL), "--pybullet-data", str(data), "--out",
                          str(tmp_path / "out")], capture_output=True, text=True, check=False)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "humanoid3d_walk.txt" in lines[0] and "Frames" in lines[0]
    assert not (tmp_path / "out").exists()      # nothing half-written
