"""When the robot has fallen (the env's termination, the feasibility step's cut-off).

Fall = the root below ``fall_height_m`` (unless the reference itself is that low: then 0.25 m
below the reference), the base tilted more than ``max_tilt_deg`` away from the reference's
orientation, a non-foot robot geom on the floor (unless the reference is low too), or the root
farther than ``max_root_error_m`` from the reference root. :func:`is_fall` tests a simulated
state against a reference ``qpos``; :func:`fell_on_rows` is the same test on the env's cached
reference rows (same thresholds, fewer conversions per step).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from e2h.control.observation import ReferenceRows
from e2h.control.settings import EnvSettings
from e2h.control.state import foot_contacts, root_rotation
from e2h.robot.model import RobotModel


def is_fall(data: mujoco.MjData, robot: RobotModel, ref_qpos: np.ndarray, env: EnvSettings,
            other_contact: bool | None = None) -> bool:
    """Whether the state in ``data`` (after kinematics) is a fall against the reference frame
    ``ref_qpos`` (nq,); ``other_contact``: a non-foot floor contact, when the caller knows."""
    rot = root_rotation(data, robot)
    ref_rot = np.empty(9)
    mujoco.mju_quat2Mat(ref_rot, ref_qpos[3:7])
    up, ref_up = rot[:, 2], ref_rot.reshape(3, 3)[:, 2]
    tilt = np.degrees(np.arccos(np.clip(up @ ref_up, -1.0, 1.0)))
    floor = min(float(env.fall_height_m), float(ref_qpos[2]) - 0.25)
    if other_contact is None:
        _, other_contact = foot_contacts(data, robot)
    low_reference = ref_qpos[2] < env.fall_height_m
    return bool(data.qpos[2] < floor or tilt > env.max_tilt_deg
                or (other_contact and not low_reference)
                or np.linalg.norm(data.qpos[0:3] - ref_qpos[0:3]) > env.max_root_error_m)


def fell_on_rows(qpos: np.ndarray, rot: np.ndarray, rows: ReferenceRows, t: int,
                 other_contact: bool, env: EnvSettings) -> bool:
    """:func:`is_fall` of the state (``qpos`` (nq,), root rotation ``rot`` (3, 3)) against frame
    ``t`` of the cached reference rows."""
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(rot[:, 2] @ rows.up[t])))))
    ref_z = float(rows.root[t, 2])
    floor = min(float(env.fall_height_m), ref_z - 0.25)
    low_reference = ref_z < env.fall_height_m
    d = qpos[0:3] - rows.root[t]
    return bool(qpos[2] < floor or tilt > env.max_tilt_deg
                or (other_contact and not low_reference)
                or math.sqrt(float(d @ d)) > env.max_root_error_m)
