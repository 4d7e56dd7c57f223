"""Contact wrenches of one frame as a small QP: friction cones, centre of pressure inside each
sole, unilateral normal force.

**Parametrisation (span form).** Each foot in contact pushes on the floor through its C sole
corners; each corner force is a non-negative combination of the G = 4 edges of the linearised
friction cone, ``(±μ, 0, 1)`` and ``(0, ±μ, 1)`` in the floor frame — the pyramid MuJoCo itself
uses for ``condim=3`` contacts (``opt.cone = pyramidal``). With every coefficient λ ≥ 0 the corner
forces are unilateral and inside the cone, and the foot's centre of pressure, a convex
combination of the corners, lies inside the sole: all three conditions become bounds, and the
whole wrench cone of a rectangular foot is reached (Caron, Pham & Nakamura, "Stability of
surface contacts for humanoid robots", ICRA 2015).

**Objective.** With ``b = M q̈ + c − passive`` (:class:`e2h.robot.dynamics.InverseDynamics`) and
``A = Σ_corners J_cᵀ E`` (E: the cone edges), the floating base must get all of its wrench from
the contacts (``A_base λ = b_base``) and the joints supply the rest (``τ = b_joints − A_joints
λ``). The QP is

    min_λ≥0  w² ‖S (A_base λ − b_base)‖² + ‖(b_joints − A_joints λ) / τ_max‖² + ε ‖λ / W‖²

S scales the base force by the body weight W and the base moment by W · 1 m (about the root's
height: a horizontal force at the root and the moment it makes about the soles cost the same, so
the QP cannot hide an unsupported moment as a cheaper force or the reverse), w = 100 makes
matching the base wrench dominate (what it cannot match is the *unsupported* wrench the
reference demands), and among the distributions that match, the one needing the least joint
effort relative to the limits is chosen (the double-support split is otherwise undetermined).

**Solver: scipy's NNLS** (``scipy.optimize.nnls``, Lawson–Hanson active set). After the span
form the QP has bounds only (≤ 2 · C · G = 32 variables), so it *is* a non-negative least-squares
problem, which NNLS solves exactly, deterministically and in tens of microseconds, with scipy
already a pinned dependency. ``proxsuite`` (also on PyPI) would add a dependency for general
equality/inequality constraints this problem does not have.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from e2h.robot.dynamics import Soles

BASE_WEIGHT = 100.0         # w: matching the base wrench dominates the joint-effort term
MOMENT_ARM_M = 1.0          # S: base moments are scaled by weight · this length
REGULARISATION = 1.0e-6     # ε on the (weight-normalised) cone coefficients


def cone_edges(mu: float) -> np.ndarray:
    """(4, 3) edges of the linearised friction cone (floor normal +z)."""
    return np.array([[mu, 0.0, 1.0], [-mu, 0.0, 1.0], [0.0, mu, 1.0], [0.0, -mu, 1.0]])


@dataclass
class ContactSolution:
    """One frame's contact forces and what they leave to the joints and to nobody.

    ``corner_forces`` (2, C, 3) N world; ``foot_forces`` (2, 3) N; ``cop`` (2, 2) m world x, y
    (NaN for a foot without force); ``joint_torques`` (n_dof − 6,) N·m; ``residual`` (6,) the
    base wrench the contacts cannot supply (world force N, root-frame moment N·m)."""

    corner_forces: np.ndarray
    foot_forces: np.ndarray
    cop: np.ndarray
    joint_torques: np.ndarray
    residual: np.ndarray


def solve_contacts(b: np.ndarray, soles: Soles, in_contact: np.ndarray, mu: float,
                   effort: np.ndarray, joint_dof: np.ndarray, weight: float) -> ContactSolution:
    """The QP of the module docstring for one frame.

    Args:
        b: (nv,) generalised force the motion needs (``M q̈ + c − passive``).
        soles: sole corners and Jacobians of both feet at this state.
        in_contact: (2,) bool, the feet that may push.
        mu: friction coefficient of the cone.
        effort: (n,) torque limits of the joints at ``joint_dof`` (N·m).
        joint_dof: (n,) dof addresses of the actuated joints.
        weight: body weight (N), the scale of forces.
    """
    n_sides, n_corners = soles.corners.shape[:2]
    edges = cone_edges(mu)                                     # (G, 3)
    feet = [s for s in range(n_sides) if in_contact[s]]
    corner_forces = np.zeros((n_sides, n_corners, 3))
    if feet:
        # columns: generalised force of one unit (weight-normalised) coefficient per edge
        jac = soles.jacobians[feet]                            # (F, C, 3, nv)
        cols = np.einsum("fcxv,gx->fcgv", jac, edges).reshape(-1, jac.shape[-1]).T * weight
        scale = np.r_[np.full(3, 1.0 / weight), np.full(3, 1.0 / (weight * MOMENT_ARM_M))]
        inv_effort = 1.0 / np.where(np.isfinite(effort), effort, 1.0e6)
        matrix = np.vstack([BASE_WEIGHT * scale[:, None] * cols[0:6],
                            inv_effort[:, None] * cols[joint_dof],
                            np.sqrt(REGULARISATION) * np.eye(cols.shape[1])])
        target = np.concatenate([BASE_WEIGHT * scale * b[0:6], inv_effort * b[joint_dof],
                                 np.zeros(cols.shape[1])])
        lam, _ = nnls(matrix, target, maxiter=50 * cols.shape[1])
        generalised = cols @ lam
        corner_forces[feet] = (lam.reshape(len(feet), n_corners, len(edges))
                               @ edges) * weight
    else:
        generalised = np.zeros_like(b)
    foot_forces = corner_forces.sum(axis=1)
    cop = np.full((n_sides, 2), np.nan)
    for s in range(n_sides):
        fz = corner_forces[s, :, 2]
        if fz.sum() > 1e-6:
            cop[s] = (fz[:, None] * soles.corners[s, :, 0:2]).sum(axis=0) / fz.sum()
    return ContactSolution(corner_forces=corner_forces, foot_forces=foot_forces, cop=cop,
                           joint_torques=b[joint_dof] - generalised[joint_dof],
                           residual=b[0:6] - generalised[0:6])


def zero_moment_point(b: np.ndarray, root_pos: np.ndarray, root_mat: np.ndarray
                      ) -> np.ndarray | None:
    """The ZMP (x, y) on the floor z = 0 of the contact wrench the base needs — ``b[0:3]`` the
    world force, ``b[3:6]`` the moment about the root in the root frame — or None when that
    wrench does not push down on the floor (flight, free fall)."""
    force = b[0:3]
    if force[2] <= 1e-6:
        return None
    moment = root_mat @ b[3:6]
    rx, ry, rz = root_pos
    return np.array([rx - (moment[1] + rz * force[0]) / force[2],
                     ry + (moment[0] - rz * force[1]) / force[2]])
