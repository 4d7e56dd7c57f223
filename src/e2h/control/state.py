"""What control reads off a simulated state: root frames, AMP features, foot contacts.

The robot itself (model, indices, limits) is :class:`e2h.robot.model.RobotModel`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from e2h.robot.model import RobotModel


def root_rotation(data: mujoco.MjData, robot: RobotModel) -> np.ndarray:
    """Root body-to-world rotation (3, 3)."""
    return data.xmat[robot.root_body].reshape(3, 3)


def yaw_rotation(rot: np.ndarray) -> np.ndarray:
    """The heading (yaw-only) part of a body-to-world rotation."""
    yaw = np.arctan2(rot[1, 0], rot[0, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def amp_state(data: mujoco.MjData, robot: RobotModel, rot: np.ndarray | None = None) -> np.ndarray:
    """AMP features of one state (after kinematics): joint positions and velocities, end-effector
    positions in the base frame, root linear and angular velocity in the base frame, root height
    and gravity in the base frame. Shared by the env (policy transitions) and the expert data.
    ``rot``: the root rotation (3, 3) when the caller has it already. Returns (F,) float32."""
    if rot is None:
        rot = root_rotation(data, robot)
    n = robot.n_joints
    out = np.empty(2 * n + 3 * len(robot.ee_sites) + 10, dtype=np.float32)
    root = data.xpos[robot.root_body]
    out[0:n] = data.qpos[robot.joint_qpos]
    out[n:2 * n] = data.qvel[robot.joint_dof]
    e = 2 * n + 3 * len(robot.ee_sites)
    out[2 * n:e] = ((data.site_xpos[robot.ee_sites] - root) @ rot).ravel()
    out[e:e + 3] = rot.T @ data.qvel[0:3]
    out[e + 3:e + 6] = data.qvel[3:6]
    out[e + 6] = root[2]
    out[e + 7:e + 10] = -rot[2]           # R^T (0, 0, -1)
    return out


def amp_state_dim(robot: RobotModel) -> int:
    return 2 * robot.n_joints + 3 * len(robot.ee_sites) + 3 + 3 + 1 + 3


def contact_table(robot: RobotModel) -> np.ndarray:
    """(ngeom, ngeom) int8: 1 left foot–floor, 2 right foot–floor, 3 other robot geom–floor,
    0 anything else (robot–robot, floor–floor): the pair kinds :func:`foot_contacts` counts."""
    cls = robot.geom_class
    a, b = cls[:, None], cls[None, :]
    with_floor = (a == -1) ^ (b == -1)
    other = np.maximum(a, b)                 # the robot side of a floor pair
    return np.where(with_floor, np.where(other == 0, 3, other), 0).astype(np.int8)


def foot_contacts(data: mujoco.MjData, robot: RobotModel) -> tuple[np.ndarray, bool]:
    """(left, right) foot-on-floor flags, and whether any non-foot robot geom touches the floor."""
    feet = np.zeros(2, dtype=bool)
    ncon = data.ncon
    if ncon == 0:
        return feet, False
    table = robot.__dict__.get("_contact_table")
    if table is None:
        table = robot.__dict__["_contact_table"] = contact_table(robot)
    geom = data.contact.geom[:ncon]
    kinds = np.bincount(table[geom[:, 0], geom[:, 1]], minlength=4)
    feet[0] = kinds[1] > 0
    feet[1] = kinds[2] > 0
    return feet, bool(kinds[3] > 0)
