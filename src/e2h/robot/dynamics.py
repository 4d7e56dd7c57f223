"""Physics facts of a robot trajectory on the one model (:class:`~e2h.robot.model.RobotModel`):
smoothed velocities and accelerations, inverse dynamics without contacts, and the sole
geometry of each foot (corner positions and their Jacobians).

* **Derivatives** (:func:`trajectory_derivatives`): a local polynomial fit (Savitzky–Golay) over
  a window of ``window_s`` seconds (at least ``polyorder + 2`` frames, odd), evaluated at each
  frame — shifted inwards at the clip's ends. Positions (root, joints) are fitted directly; the
  root orientation is fitted in the tangent space of each frame (the rotation vectors of
  ``R_tᵀ R_{t+k}``), whose first and second derivatives at 0 are exactly the body angular
  velocity and its rate. Output in MuJoCo's conventions: ``qvel``/``qacc`` = root linear (world),
  root angular (root frame), joints. The window is in seconds, so a 30 fps retargeted clip and a
  200 Hz simulated one are smoothed over the same time span.
* **Inverse dynamics** (:class:`InverseDynamics`): MuJoCo's ``mj_inverse`` on a copy of the
  model with contacts, joint limits and dry friction disabled, so ``qfrc_inverse = M q̈ + c −
  passive`` (armature in M, joint damping in the passive force): the generalised force that
  actuators and contacts together must supply. The same MJCF, integrator and inertias as the
  simulation: the check judges the references for the robot that will execute them.
* **Soles** (:meth:`InverseDynamics.soles`): world positions of each foot's sole corners and the
  translational Jacobians (3, nv) at those corners — where the contact QP puts its forces.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from e2h.robot.model import SIDES, RobotModel

GRAVITY = 9.81


def window_frames(fps: float, window_s: float, polyorder: int) -> int:
    """Odd number of frames spanning about ``window_s`` seconds at ``fps``, at least
    ``polyorder + 2`` (so the fit is a smoothing, not an interpolation)."""
    frames = max(int(round(window_s * fps)), polyorder + 2)
    return frames + 1 - frames % 2


def _fit_operator(offsets: np.ndarray, dt: float, polyorder: int) -> np.ndarray:
    """(2, W) rows that map W samples at ``offsets`` frames to the 1st and 2nd derivative of
    their least-squares polynomial at offset 0."""
    s = offsets * dt
    vander = np.stack([s ** p for p in range(polyorder + 1)], axis=1)
    pinv = np.linalg.pinv(vander)
    return np.stack([pinv[1], 2.0 * pinv[2]])


def _windows(n: int, width: int) -> np.ndarray:
    """(T,) first frame of each frame's window (centred, shifted inwards at the ends)."""
    width = min(width, n)
    return np.clip(np.arange(n) - width // 2, 0, n - width)


def polynomial_derivatives(values: np.ndarray, fps: float, window_s: float, polyorder: int = 3
                           ) -> tuple[np.ndarray, np.ndarray]:
    """First and second time derivatives (T, D) of samples (T, D) at ``fps``, from a local
    polynomial fit of order ``polyorder`` over :func:`window_frames` frames."""
    values = np.asarray(values, float)
    n = len(values)
    width = min(window_frames(fps, window_s, polyorder), n)
    order = min(polyorder, width - 1)
    starts = _windows(n, width)
    d1 = np.empty_like(values)
    d2 = np.empty_like(values)
    cache: dict[int, np.ndarray] = {}
    for t in range(n):
        shift = t - starts[t]
        op = cache.get(shift)
        if op is None:
            op = cache[shift] = _fit_operator(np.arange(width) - shift, 1.0 / fps, order)
        window = values[starts[t]:starts[t] + width] - values[t]
        d1[t], d2[t] = op @ window
    return d1, d2


def trajectory_derivatives(model: mujoco.MjModel, qpos: np.ndarray, fps: float,
                           window_s: float, polyorder: int = 3
                           ) -> tuple[np.ndarray, np.ndarray]:
    """(qvel, qacc) (T, nv) of a floating-base trajectory ``qpos`` (T, nq) sampled at ``fps``
    (MuJoCo conventions, see the module docstring), from local polynomial fits."""
    qpos = np.asarray(qpos, float)
    n = len(qpos)
    qvel = np.zeros((n, model.nv))
    qacc = np.zeros((n, model.nv))
    if n < 3:
        return qvel, qacc
    qvel[:, 0:3], qacc[:, 0:3] = polynomial_derivatives(qpos[:, 0:3], fps, window_s, polyorder)
    qvel[:, 6:], qacc[:, 6:] = polynomial_derivatives(qpos[:, 7:], fps, window_s, polyorder)
    width = min(window_frames(fps, window_s, polyorder), n)
    order = min(polyorder, width - 1)
    starts = _windows(n, width)
    rotvec = np.zeros(3)
    cache: dict[int, np.ndarray] = {}
    for t in range(n):
        shift = t - starts[t]
        op = cache.get(shift)
        if op is None:
            op = cache[shift] = _fit_operator(np.arange(width) - shift, 1.0 / fps, order)
        window = np.empty((width, 3))
        for k in range(width):
            # rotation vector of R_tᵀ R_{t+k} (body frame of frame t): mju_subQuat(qb⁻¹ qa)
            mujoco.mju_subQuat(rotvec, qpos[starts[t] + k, 3:7], qpos[t, 3:7])
            window[k] = rotvec
        qvel[t, 3:6], qacc[t, 3:6] = op @ window
    return qvel, qacc


@dataclass
class Soles:
    """Sole corners of the feet at one state: world positions (2, C, 3) and translational
    Jacobians (2, C, 3, nv), C corners per foot."""

    corners: np.ndarray
    jacobians: np.ndarray


class InverseDynamics:
    """``mj_inverse`` without contacts, limits and dry friction on a copy of the robot's model
    (see the module docstring), and the sole-corner kinematics."""

    def __init__(self, robot: RobotModel):
        self.robot = robot
        model = robot.model.__copy__()
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT
                                      | mujoco.mjtDisableBit.mjDSBL_LIMIT
                                      | mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)
        self.model = model
        self.data = mujoco.MjData(model)
        self.mass = float(model.body_mass.sum())
        self.weight = self.mass * GRAVITY
        self._corner_sites = np.stack([robot.sole_sites[s] for s in SIDES])   # (2, C)
        self._jac = np.zeros((3, model.nv))

    def generalized_forces(self, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray
                           ) -> np.ndarray:
        """(nv,) ``M q̈ + c − passive`` at one state (world force and root-frame moment for the
        free joint, N·m for the joints); leaves the kinematics of ``qpos`` in :attr:`data`."""
        d = self.data
        d.qpos[:] = qpos
        d.qvel[:] = qvel
        d.qacc[:] = qacc
        mujoco.mj_inverse(self.model, d)
        return d.qfrc_inverse.copy()

    def soles(self) -> Soles:
        """Sole corners and their Jacobians at the state last given to
        :meth:`generalized_forces` (its kinematics are in :attr:`data`)."""
        sites = self._corner_sites
        corners = self.data.site_xpos[sites.ravel()].reshape(*sites.shape, 3).copy()
        jac = np.zeros((*sites.shape, 3, self.model.nv))
        for s in range(sites.shape[0]):
            for c in range(sites.shape[1]):
                mujoco.mj_jacSite(self.model, self.data, jac[s, c], None, int(sites[s, c]))
        return Soles(corners=corners, jacobians=jac)
