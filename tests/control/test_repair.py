"""Reference repair: a swinging pelvis over skating feet is repaired into a feasible clip; what
no simple transformation fixes is marked infeasible with the reason; bad clips stop with one
line naming the file and field."""

from __future__ import annotations

import numpy as np
import pytest

from e2h.control.leg_ik import LegIK
from e2h.control.repair import fill_short_flights, repair_clip, repair_references
from e2h.control.settings import PhysicsCheckSettings, RepairSettings
from e2h.errors import E2HInputError
from e2h.robot.clip import RobotClip
from e2h.robot.dynamics import InverseDynamics
from e2h.robot.model import RobotModel
from e2h.robot.spec import tienkung_lite


@pytest.fixture(scope="module")
def tools():
    robot = RobotModel.load(tienkung_lite(), 0.005)
    return robot, InverseDynamics(robot), LegIK(RobotModel.load(tienkung_lite(), 0.005))


def swinging_clip(robot: RobotModel, seconds=2.0, fps=30.0) -> RobotClip:
    """The stand with the whole body (feet included) swinging ±4 cm fore-aft at 2.5 Hz: the
    feet skate and the ZMP leaves the soles, as in the synthetic walk's pelvis swing."""
    n = int(seconds * fps) + 1
    t = np.arange(n) / fps
    qpos = np.repeat(robot.default_qpos()[None], n, axis=0)
    qpos[:, 2] = robot.model.key_qpos[0, 2]
    qpos[:, 0] += 0.04 * np.sin(2 * np.pi * 2.5 * t)
    return RobotClip(qpos=qpos, fps=fps, keyword="standing", robot="tienkung_lite",
                     name="swing_00", qvel=np.zeros((n, robot.model.nv)),
                     contacts=np.ones((n, 2), bool))


def test_swinging_pelvis_over_skating_feet_is_repaired(tools):
    robot, idyn, ik = tools
    clip = swinging_clip(robot)
    result = repair_clip(clip, idyn, ik, PhysicsCheckSettings(), RepairSettings())
    row = result.row
    assert not row["feasible_before"]
    assert "sliding" in row["diagnosis_before"] and "unsupported" in row["diagnosis_before"]
    assert row["feasible"], row["diagnosis"]
    assert "pelvis smoothing" in row["repairs"]
    assert row["skate_mean_cm_s"] < 1.0
    # the feet stay where they were, on the floor
    feet = [ik.foot_pose(q, 0)[0] for q in result.qpos]
    assert np.ptp(np.array(feet), axis=0).max() < 0.005


def test_floating_clip_stays_infeasible_with_the_reason(tools):
    robot, idyn, ik = tools
    clip = swinging_clip(robot)
    qpos = clip.qpos.copy()
    qpos[:, 0] = 0.0
    qpos[:, 2] += 0.3
    floating = RobotClip(qpos=qpos, fps=clip.fps, keyword="standing", robot="tienkung_lite",
                         name="air_00", contacts=np.zeros_like(clip.contacts))
    row = repair_clip(floating, idyn, ik, PhysicsCheckSettings(), RepairSettings()).row
    assert not row["feasible"] and row["repairs"] == "none"
    assert "unsupported base wrench in 100%" in row["diagnosis"]


def test_short_flight_gaps_are_closed():
    contacts = np.array([[1, 0], [1, 0], [0, 0], [0, 1], [0, 0], [0, 0], [0, 0], [1, 0]], bool)
    out = fill_short_flights(contacts, fps=30.0, min_flight_s=0.05)
    assert out[2].tolist() == [True, False]           # one frame: closed
    assert not out[4:7].any()                          # three frames (0.1 s): a real flight


def test_bad_reference_stops_with_file_and_field(tmp_path, tools):
    robot, _, _ = tools
    clip = swinging_clip(robot)
    qpos = clip.qpos.copy()
    qpos[5, 9] = np.nan
    bad = tmp_path / "bad_00.npz"
    RobotClip(qpos=qpos, qvel=clip.qvel, contacts=clip.contacts, fps=clip.fps,
              keyword="standing", robot="tienkung_lite").save(bad)
    with pytest.raises(E2HInputError, match=r"bad_00\.npz.*qpos frame 5 column 9"):
        repair_references([bad], tienkung_lite(), PhysicsCheckSettings(), RepairSettings(),
                          0.005, tmp_path / "out", tmp_path / "references.tsv")
    other = tmp_path / "other_00.npz"
    RobotClip(qpos=clip.qpos, qvel=clip.qvel, contacts=clip.contacts, fps=clip.fps,
              keyword="standing", robot="g1").save(other)
    with pytest.raises(E2HInputError, match=r"other_00\.npz.*robot"):
        repair_references([other], tienkung_lite(), PhysicsCheckSettings(), RepairSettings(),
                          0.005, tmp_path / "out", tmp_path / "references.tsv")
    narrow = tmp_path / "narrow_00.npz"
    RobotClip(qpos=clip.qpos[:, :20], qvel=clip.qvel, contacts=clip.contacts, fps=clip.fps,
              keyword="standing", robot="tienkung_lite").save(narrow)
    with pytest.raises(E2HInputError, match=r"narrow_00\.npz.*qpos"):
        repair_references([narrow], tienkung_lite(), PhysicsCheckSettings(), RepairSettings(),
                          0.005, tmp_path / "out", tmp_path / "references.tsv")
    assert not (tmp_path / "references.tsv").exists()
