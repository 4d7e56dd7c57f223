"""Step 3 of retargeting: damped least-squares IK on MuJoCo site Jacobians.

Keypoint position tasks + a root orientation task + a weak posture prior; each iterate is
clipped to the joint position limits intersected with the velocity limits around the previous
frame, warm-started from the previous frame. Chosen over mink (QP per iteration) for
throughput: see ``bench/retarget_throughput.py``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from e2h.motion.settings import RetargetSettings
from e2h.robot.model import RobotModel


class DlsIK:
    """Damped least-squares IK on MuJoCo Jacobians with box limits (position ∩ velocity)."""

    def __init__(self, robot: RobotModel, settings: RetargetSettings):
        self.robot = robot
        self.settings = settings
        model = robot.model
        self.nv = model.nv
        self.n_sites = len(robot.keypoint_sites)
        self.jac_pos = np.zeros((3, self.nv))
        self.jac_rot = np.zeros((3, self.nv))
        self.jacobian = np.zeros((3 * self.n_sites + 3, self.nv))
        w_pos = float(settings.position_weight)
        w_rot = float(settings.orientation_weight)
        self.weights = np.concatenate([np.full(3 * self.n_sites, w_pos), np.full(3, w_rot)])
        self.posture = np.zeros(self.nv)
        self.posture[robot.joint_dof] = float(settings.posture_weight)
        self.regulariser = np.diag(float(settings.damping) + self.posture)
        self.default_hinges = np.asarray(robot.spec.default_pose, dtype=np.float64)
        self.sites = [int(s) for s in robot.keypoint_sites]

    def solve_frame(self, qpos: np.ndarray, targets: np.ndarray, frame: np.ndarray,
                    lower: np.ndarray, upper: np.ndarray, iterations: int) -> np.ndarray:
        """Refine ``qpos`` (nq,) towards keypoint ``targets`` (K, 3) m and root orientation
        ``frame`` (3, 3); hinge angles stay inside [lower, upper] (n,). Returns the new qpos."""
        robot, model, data = self.robot, self.robot.model, self.robot.data
        jac = self.jacobian
        tol = float(self.settings.tolerance_m)
        q = qpos.copy()
        error = np.empty(3 * self.n_sites + 3)
        for _ in range(iterations):
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            for k, site in enumerate(self.sites):
                mujoco.mj_jacSite(model, data, self.jac_pos, None, site)
                jac[3 * k:3 * k + 3] = self.jac_pos
            error[:-3] = (targets - data.site_xpos[self.sites]).ravel()
            mujoco.mj_jacBody(model, data, None, self.jac_rot, robot.root_body)
            jac[-3:] = self.jac_rot
            root_rot = data.xmat[robot.root_body].reshape(3, 3)
            error[-3:] = _rotation_log(frame @ root_rot.T)
            weighted = jac.T * self.weights
            hessian = weighted @ jac + self.regulariser
            gradient = weighted @ error
            gradient[robot.joint_dof] += self.posture[robot.joint_dof] * (
                self.default_hinges - q[robot.joint_qpos])
            step = np.linalg.solve(hessian, gradient)
            mujoco.mj_integratePos(model, q, step, 1.0)
            q[robot.joint_qpos] = np.clip(q[robot.joint_qpos], lower, upper)
            if np.abs(step).max() < tol:
                break
        return q

    def solve_clip(self, targets: np.ndarray, frames: np.ndarray, fps: float) -> np.ndarray:
        """qpos (T, nq) for keypoint targets (T, K, 3) and root frames (T, 3, 3)."""
        robot = self.robot
        n_frames = targets.shape[0]
        qpos = np.zeros((n_frames, robot.model.nq))
        q = robot.default_qpos()
        q[:3] = targets[0, robot.keypoint_names.index("pelvis")]
        q[3:7] = _matrix_to_wxyz(frames[0])
        max_step = robot.velocity_limit * float(self.settings.velocity_limit_scale) / fps
        iterations = int(self.settings.ik_iterations)
        for t in range(n_frames):
            if t == 0:
                lower, upper = robot.joint_low, robot.joint_high
                n_iter = int(self.settings.first_frame_iterations)
            else:
                hinges = q[robot.joint_qpos]
                lower = np.maximum(robot.joint_low, hinges - max_step)
                upper = np.minimum(robot.joint_high, hinges + max_step)
                n_iter = iterations
            q = self.solve_frame(q, targets[t], frames[t], lower, upper, n_iter)
            qpos[t] = q
        return qpos


def _rotation_log(rot: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of a rotation matrix (the orientation error, world frame)."""
    cos = np.clip(0.5 * (np.trace(rot) - 1.0), -1.0, 1.0)
    angle = np.arccos(cos)
    axis = np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    sin = np.sin(angle)
    if sin < 1e-6:
        return 0.5 * axis
    return axis * (angle / (2.0 * sin))


def _matrix_to_wxyz(rot: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot).ravel())
    return quat
