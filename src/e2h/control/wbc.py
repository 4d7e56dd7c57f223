"""A whole-body controller: inverse dynamics with contact forces, balance first.

A model-based tracker beside the learned policy and the sampling optimiser, cheap enough to run
faster than real time (one small bounded least-squares problem per control step). At every
control step, on the robot's nominal model (:class:`e2h.robot.dynamics.InverseDynamics`: what
the controller believes, not the randomised simulation):

1. **Desired accelerations** from the reference: its smoothed derivatives (the physics check's
   filter) plus PD feedback on the root orientation, the root position and the joints.
2. **One bounded least-squares problem** over the generalised accelerations q̈ (nv) and the
   friction-pyramid coefficients λ ≥ 0 of the sole corners of the feet on the floor
   (:mod:`e2h.control.contact_qp`'s span form), rows weighted by priority:

   * the floating base's Newton–Euler equation, ``M_b q̈ + h_b = (Jᵀ E λ)_b`` (highest: the
     base only moves by what the contacts push);
   * stance soles do not accelerate (their velocity damped: no slip);
   * **balance**: the centre of mass accelerates towards the reference's centre of mass
     projected ``support_margin_m`` inside the support polygon of the feet in contact or in
     reference stance — a reference that leans out of the feet is followed only as far as the
     feet hold it;
   * a foot the reference puts in stance but that is in the air is brought down flat;
   * tracking: root orientation, root position, joints (the legs of stance feet only weakly,
     so the feet stay planted and the centre-of-mass task moves the pelvis);
   * joint effort relative to the limits, and a small regularisation of λ.

   Solved by ``scipy.optimize.lsq_linear`` (BVLS: bounds only, exact, deterministic).
3. **Servo targets** that make the position servos deliver the joint torques
   ``τ = M_j q̈ + h_j − (Jᵀ E λ)_j``: ``target = q + (τ + k_v q̇) / k_p`` (clipped to the
   torque limits and the servos' control range), as absolute actions of the env
   (``action_mode: absolute``), so the env's randomisation, fall test and bookkeeping apply
   unchanged.

No stepping and no preview: a reference whose centre of mass leaves the feet (most generated
locomotion) still ends in a fall; the controller keeps its balance where the reference's feet
allow it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import mujoco
import numpy as np
from scipy.optimize import lsq_linear

from e2h.control.contact_qp import cone_edges
from e2h.control.leg_ik import LegIK
from e2h.control.reference import Reference
from e2h.control.repair import project_inside
from e2h.control.settings import ControlSettings, WbcSettings
from e2h.control.state import foot_contacts
from e2h.robot.dynamics import InverseDynamics, trajectory_derivatives
from e2h.robot.model import RobotModel


def critically_damped(gain: float) -> tuple[float, float]:
    """(k_p, k_d) of a critically damped PD law with stiffness ``gain`` (1/s²)."""
    return float(gain), 2.0 * math.sqrt(float(gain))


def leg_joints(robot: RobotModel) -> list[np.ndarray]:
    """Per side (``SIDES`` order), the indices (into the actuated joints) of the joints on the
    chain from the root to that foot (the chains :class:`~e2h.control.leg_ik.LegIK` moves)."""
    index = {int(dof): i for i, dof in enumerate(robot.joint_dof)}
    return [np.array(sorted(index[int(d)] for d in dofs if int(d) in index), dtype=int)
            for dofs in LegIK(robot).dofs]


@dataclasses.dataclass
class _Track:
    """A reference's smoothed derivatives and centre-of-mass path at its own rate."""

    qvel: np.ndarray      # (T, nv)
    qacc: np.ndarray      # (T, nv)
    com: np.ndarray       # (T, 3) m
    com_vel: np.ndarray   # (T, 3) m/s


class WholeBodyController:
    """The controller of the module docstring for one robot; :meth:`action` gives the env's
    absolute action (n,) in [-1, 1] for the state and reference frame the env holds."""

    def __init__(self, robot: RobotModel, settings: ControlSettings):
        self.robot = robot
        self.cfg: WbcSettings = settings.wbc
        self.check = settings.physics_check
        self.idyn = InverseDynamics(robot)
        self.kp, self.kv = robot.servo_gains()
        self.edges = cone_edges(float(settings.physics_check.friction))
        self.legs = leg_joints(robot)
        self.nv = self.idyn.model.nv
        self._mass = np.zeros((self.nv, self.nv))
        self._jac_com = np.zeros((3, self.nv))
        self._track: tuple[Reference, _Track] | None = None     # the last reference's
        self.contact_force = np.zeros(3)    # N, world: the last solution's total foot force

    # --- the reference ----------------------------------------------------------------------
    def track(self, ref: Reference) -> _Track:
        """The reference's derivatives and centre of mass (kept for the last reference)."""
        if self._track is None or self._track[0] is not ref:
            qvel, qacc = trajectory_derivatives(self.idyn.model, ref.qpos, 1.0 / ref.dt,
                                                float(self.check.window_s),
                                                int(self.check.polyorder))
            com = np.array([self._com(q) for q in ref.qpos])
            com_vel = np.gradient(com, ref.dt, axis=0) if len(com) > 1 else np.zeros_like(com)
            self._track = (ref, _Track(qvel=qvel, qacc=qacc, com=com, com_vel=com_vel))
        return self._track[1]

    def _com(self, qpos: np.ndarray) -> np.ndarray:
        d = self.idyn.data
        d.qpos[:] = qpos
        mujoco.mj_kinematics(self.idyn.model, d)
        mujoco.mj_comPos(self.idyn.model, d)
        return d.subtree_com[self.robot.root_body].copy()

    # --- one control step -------------------------------------------------------------------
    def desired_acceleration(self, qpos: np.ndarray, qvel: np.ndarray, ref: Reference,
                             track: _Track, t: int) -> np.ndarray:
        """(nv,) reference acceleration plus PD feedback at reference frame ``t``."""
        c = self.cfg
        r = self.robot
        acc = track.qacc[t].copy()
        ref_q, ref_v = ref.qpos[t], track.qvel[t]
        kp, kd = critically_damped(c.root_position_gain)
        acc[0:3] += kp * (ref_q[0:3] - qpos[0:3]) + kd * (ref_v[0:3] - qvel[0:3])
        err = np.zeros(3)
        mujoco.mju_subQuat(err, ref_q[3:7], qpos[3:7])            # root frame, as qvel[3:6]
        kp, kd = critically_damped(c.root_orientation_gain)
        acc[3:6] += kp * err + kd * (ref_v[3:6] - qvel[3:6])
        jq, jd = r.joint_qpos, r.joint_dof
        kp, kd = critically_damped(c.joint_gain)
        acc[jd] += kp * (ref_q[jq] - qpos[jq]) + kd * (ref_v[jd] - qvel[jd])
        return acc

    def torques(self, qpos: np.ndarray, qvel: np.ndarray, acc_des: np.ndarray,
                on_floor: np.ndarray, ref_stance: np.ndarray, com_ref: np.ndarray,
                com_vel_ref: np.ndarray) -> np.ndarray:
        """(n,) joint torques (N·m, before the limits) of the least-squares problem of the
        module docstring; ``on_floor`` / ``ref_stance``: (2,) bool per foot."""
        c, r, nv = self.cfg, self.robot, self.nv
        idyn = self.idyn
        h = idyn.generalized_forces(qpos, qvel, np.zeros(nv))           # c − passive
        mujoco.mj_fullM(idyn.model, idyn.data, self._mass)
        mass = self._mass
        soles = idyn.soles()
        feet = [s for s in range(2) if on_floor[s]]
        if feet:
            jac = soles.jacobians[feet]                                  # (F, C, 3, nv)
            cols = np.einsum("fcxv,gx->fcgv", jac, self.edges).reshape(-1, nv).T * idyn.weight
        else:
            cols = np.zeros((nv, 0))
        n_lam = cols.shape[1]
        zeros = np.zeros
        rows: list[np.ndarray] = []
        rhs: list[np.ndarray] = []

        def add(weight: float, a_qacc: np.ndarray, target: np.ndarray,
                a_lam: np.ndarray | None = None) -> None:
            a_lam = zeros((len(a_qacc), n_lam)) if a_lam is None else a_lam
            rows.append(weight * np.hstack([a_qacc, a_lam]))
            rhs.append(weight * target)

        w_dyn = float(c.dynamics_weight) / idyn.weight
        add(w_dyn, mass[0:6], -h[0:6], -cols[0:6])
        if feet:
            j_feet = jac.reshape(-1, nv)
            add(float(c.contact_weight), j_feet, -float(c.contact_damping) * (j_feet @ qvel))
        landing = [s for s in range(2) if ref_stance[s] and not on_floor[s]]
        kl, dl = critically_damped(c.landing_gain)
        for s in landing:
            jz = soles.jacobians[s][:, 2, :]
            z = soles.corners[s][:, 2]
            add(float(c.landing_weight), jz, -kl * z - dl * (jz @ qvel))
        support = [s for s in range(2) if on_floor[s] or ref_stance[s]]
        mujoco.mj_jacSubtreeCom(idyn.model, idyn.data, self._jac_com, r.root_body)
        com = idyn.data.subtree_com[r.root_body]
        com_vel = self._jac_com @ qvel
        target, target_vel = com_ref.copy(), com_vel_ref.copy()
        if support:
            corners = soles.corners[support].reshape(-1, 3)[:, 0:2]
            inside = project_inside(corners, target[0:2], float(c.support_margin_m))
            if np.linalg.norm(inside - target[0:2]) > 1e-9:
                target_vel[0:2] = 0.0
            target[0:2] = inside
        kc, dc = critically_damped(c.com_gain)
        add(float(c.com_weight), self._jac_com,
            kc * (target - com) + dc * (target_vel - com_vel))
        task = np.r_[np.full(3, float(c.root_position_weight)),
                     np.full(3, float(c.root_orientation_weight)),
                     np.full(nv - 6, float(c.joint_weight))]
        for s in set(feet) | set(landing):
            task[r.joint_dof[self.legs[s]]] = float(c.stance_leg_weight)
        add(1.0, np.diag(task), task * acc_des)
        inv_effort = float(c.effort_weight) / np.where(np.isfinite(r.effort), r.effort, 1.0e6)
        jd = r.joint_dof
        rows.append(inv_effort[:, None] * np.hstack([mass[jd], -cols[jd]]))
        rhs.append(-inv_effort * h[jd])
        if n_lam:
            rows.append(np.hstack([zeros((n_lam, nv)),
                                   float(c.regularisation) * np.eye(n_lam)]))
            rhs.append(zeros(n_lam))
        lower = np.r_[np.full(nv, -np.inf), np.zeros(n_lam)]
        solution = lsq_linear(np.vstack(rows), np.concatenate(rhs),
                              bounds=(lower, np.full(nv + n_lam, np.inf)), method="bvls").x
        qacc, lam = solution[:nv], solution[nv:]
        self.contact_force = (lam.reshape(-1, len(self.edges)) @ self.edges).sum(axis=0) \
            * idyn.weight if n_lam else np.zeros(3)
        return mass[jd] @ qacc + h[jd] - cols[jd] @ lam

    def action(self, env: Any) -> np.ndarray:
        """The env's absolute action (n,) for its current state and reference frame."""
        r = self.robot
        ref = env.ref
        track = self.track(ref)
        data = env.data
        qpos, qvel = data.qpos.copy(), data.qvel.copy()
        t = min(int(env.t), ref.n_frames - 1)
        acc = self.desired_acceleration(qpos, qvel, ref, track, t)
        on_floor, _ = foot_contacts(data, env.robot)
        tau = self.torques(qpos, qvel, acc, on_floor, ref.contacts[t], track.com[t],
                           track.com_vel[t])
        tau = np.clip(tau, -r.effort, r.effort)
        target = qpos[r.joint_qpos] + (tau + self.kv * qvel[r.joint_dof]) / self.kp
        lo, hi = r.ctrl_low, r.ctrl_high
        target = np.clip(target, lo, hi)
        return (2.0 * (target - lo) / (hi - lo) - 1.0).astype(np.float32)


def wbc_settings(settings: ControlSettings) -> ControlSettings:
    """The control settings the controller runs its env with: absolute servo targets."""
    return dataclasses.replace(settings, env=dataclasses.replace(settings.env,
                                                                 action_mode="absolute"))
