"""Leg inverse kinematics for reference repair: place each foot body at a given pose with the
root fixed, moving only the joints between the root and that foot.

The legs are found from the model tree (the hinge joints on the path from the root body to the
body of each foot's sole sites), so any robot whose spec names sole sites works. Damped least
squares on ``mj_jacBody`` (position and orientation, 6 rows) over those joints, clipped to the
joint ranges, a few iterations per frame from the frame's own angles.
"""

from __future__ import annotations

import mujoco
import numpy as np

from e2h.robot.model import SIDES, RobotModel

DAMPING = 1.0e-3


def rotation_log(rot: np.ndarray) -> np.ndarray:
    """The rotation vector (3,) of a rotation matrix."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot).ravel())
    vel = np.empty(3)
    mujoco.mju_quat2Vel(vel, quat, 1.0)
    return vel


class LegIK:
    """Foot-pose IK of the legs of a :class:`RobotModel` (its scratch data is used)."""

    def __init__(self, robot: RobotModel):
        self.robot = robot
        model = robot.model
        self.foot_bodies = [int(model.site_bodyid[robot.sole_sites[s][0]]) for s in SIDES]
        self.dofs, self.qadr = [], []
        for body in self.foot_bodies:
            dofs, qadr = [], []
            b = body
            while b > robot.root_body:
                for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
                    if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
                        dofs.append(int(model.jnt_dofadr[j]))
                        qadr.append(int(model.jnt_qposadr[j]))
                b = int(model.body_parentid[b])
            self.dofs.append(np.array(dofs[::-1]))
            self.qadr.append(np.array(qadr[::-1]))
        hinge_q = {int(q): k for k, q in enumerate(robot.joint_qpos)}
        self.low = [robot.joint_low[[hinge_q[q] for q in qa]] for qa in self.qadr]
        self.high = [robot.joint_high[[hinge_q[q] for q in qa]] for qa in self.qadr]
        self._jp = np.zeros((3, model.nv))
        self._jr = np.zeros((3, model.nv))

    def foot_pose(self, qpos: np.ndarray, side: int) -> tuple[np.ndarray, np.ndarray]:
        """(position (3,), rotation (3, 3)) of foot ``side`` at ``qpos``."""
        data = self.robot.forward(qpos)
        body = self.foot_bodies[side]
        return data.xpos[body].copy(), data.xmat[body].reshape(3, 3).copy()

    def solve(self, qpos: np.ndarray, targets: dict[int, tuple[np.ndarray, np.ndarray]],
              iterations: int = 12, tol: float = 1.0e-4) -> tuple[np.ndarray, float]:
        """qpos with each foot ``side`` in ``targets`` moved to its (position, rotation); the
        root and the other joints unchanged. Returns it and the largest remaining position
        error (m)."""
        model, robot = self.robot.model, self.robot
        q = np.array(qpos, float)
        worst = 0.0
        for side, (pos, rot) in targets.items():
            body, dofs, qadr = self.foot_bodies[side], self.dofs[side], self.qadr[side]
            err = np.zeros(6)
            for _ in range(iterations):
                data = robot.forward(q)
                err[0:3] = pos - data.xpos[body]
                err[3:6] = rotation_log(rot @ data.xmat[body].reshape(3, 3).T)
                if np.linalg.norm(err[0:3]) < tol and np.linalg.norm(err[3:6]) < 10 * tol:
                    break
                mujoco.mj_comPos(model, data)         # the Jacobians need cdof
                mujoco.mj_jacBody(model, data, self._jp, self._jr, body)
                jac = np.vstack([self._jp[:, dofs], self._jr[:, dofs]])
                step = jac.T @ np.linalg.solve(jac @ jac.T + DAMPING * np.eye(6), err)
                q[qadr] = np.clip(q[qadr] + step, self.low[side], self.high[side])
            data = robot.forward(q)
            worst = max(worst, float(np.linalg.norm(pos - data.xpos[body])))
        return q, worst
