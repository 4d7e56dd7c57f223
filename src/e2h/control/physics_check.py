"""A physics check of every reference before simulation, with pinocchio.

The robot model is built from the same MJCF (``pinocchio.buildModelFromMJCF``; the free joint
becomes pinocchio's free flyer). Along each reference (positions from the clip, velocities and
accelerations by finite differences on the configuration manifold, ``pin.difference``):

* **Inverse dynamics with the floating base** (RNEA): τ = M(q)q̈ + h(q, q̇), 6 + n entries. The
  first six (the base wrench) cannot be produced by motors: they must come from the ground through
  the feet in contact. We solve the least-norm contact wrenches f with J_c,baseᵀ f = τ_base (feet
  in contact from the clip's labels, a 6-D wrench at each sole centre); the joint torques are then
  τ_joints − J_c,jointsᵀ f, compared with the effort limits. What the contacts cannot explain —
  the base-wrench residual, all of τ_base in flight phases — is the non-physical "root force" the
  reference silently demands; and a contact force that pulls (f_z < 0) or leaves the friction cone
  is flagged.
* **ZMP vs support polygon**: from the centroidal dynamics (COM acceleration and the rate of
  centroidal angular momentum, ``pin.computeCentroidalMomentumTimeVariation``), the zero-moment
  point on the floor, against the convex hull of the sole corners of the feet in contact.

Together these say which references the feasibility step must change and why (torque saturation,
ZMP outside the feet, pulling or sliding contacts, unsupported root wrench in flight).
:func:`check_references` is the ``e2h control check-references`` action (every clip, the table).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin
from scipy.spatial import ConvexHull

from e2h.control.reference import read_robot_clip
from e2h.control.settings import PhysicsCheckSettings
from e2h.control.tables import write_tsv
from e2h.io_utils import write_json
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec

log = logging.getLogger(__name__)

GRAVITY = 9.81
PHYSICS_COLUMNS = ("clip", "keyword", "n_frames", "peak_torque_ratio", "worst_joint",
                   "torque_over_limit_frac", "root_residual_mean_n", "root_residual_max_n",
                   "root_residual_over_weight", "flight_frac", "pulling_contact_frac",
                   "slipping_contact_frac", "zmp_outside_frac", "zmp_outside_max_cm", "diagnosis")


class PinocchioRobot:
    """Pinocchio model of the MJCF plus the MuJoCo ↔ pinocchio index maps."""

    def __init__(self, spec: RobotSpec, sim: RobotModel):
        self.pin = pin
        self.model = pin.buildModelFromMJCF(str(spec.mjcf))
        self.data = self.model.createData()
        self.sim = sim
        if self.model.joints[1].shortname() != "JointModelFreeFlyer":
            raise ValueError(f"{spec.mjcf}: pinocchio did not build a free-flyer root "
                             f"({self.model.joints[1].shortname()})")
        names = list(self.model.names)
        self.joint_ids = [names.index(j) for j in spec.joints]
        self.q_idx = np.array([self.model.joints[j].idx_q for j in self.joint_ids])
        self.v_idx = np.array([self.model.joints[j].idx_v for j in self.joint_ids])
        self.effort = sim.effort
        # Sole frames: the foot bodies, with the sole corners as local offsets (from MuJoCo).
        self.foot_frames, self.sole_local, self.sole_centre = [], [], []
        for side in ("left", "right"):
            sites = [mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_SITE, s)
                     for s in spec.sole_sites[side]]
            body = sim.model.body(int(sim.model.site_bodyid[sites[0]])).name
            if not self.model.existFrame(body):
                raise ValueError(f"{spec.mjcf}: body {body} not a pinocchio frame")
            self.foot_frames.append(self.model.getFrameId(body))
            local = np.array([sim.model.site_pos[s] for s in sites])
            self.sole_local.append(local)
            self.sole_centre.append(local.mean(axis=0))
        self.mass = float(sum(i.mass for i in self.model.inertias))

    def configuration(self, mj_qpos: np.ndarray) -> np.ndarray:
        """MuJoCo qpos (xyz, wxyz, joints) → pinocchio q (xyz, xyzw, joints in its order)."""
        q = self.pin.neutral(self.model)
        q[0:3] = mj_qpos[0:3]
        q[3:7] = mj_qpos[[4, 5, 6, 3]]
        q[self.q_idx] = mj_qpos[self.sim.joint_qpos]
        return q


def finite_differences(pr: PinocchioRobot, qs: np.ndarray, dt: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Velocities and accelerations (pinocchio's local convention) along configurations."""
    T = len(qs)
    v = np.zeros((T, pr.model.nv))
    for t in range(T - 1):
        v[t] = pin.difference(pr.model, qs[t], qs[t + 1]) / dt
    v[-1] = v[-2] if T > 1 else 0.0
    # central velocity estimate at t: mean of forward differences t-1 and t
    vc = v.copy()
    vc[1:-1] = 0.5 * (v[:-2] + v[1:-1])
    a = np.gradient(vc, dt, axis=0) if T > 2 else np.zeros_like(vc)
    return vc, a


def check_clip(path: Path | str, pr: PinocchioRobot, settings: PhysicsCheckSettings
               ) -> dict[str, Any]:
    """Per-clip physics report (see the module docstring): torque ratios, root residual (N),
    contact and ZMP shares, the worst joint."""
    model, data = pr.model, pr.data
    clip = read_robot_clip(path, pr.sim)
    dt = 1.0 / clip.fps
    contacts = clip.contacts
    qs = np.array([pr.configuration(q) for q in clip.qpos])
    vs, accs = finite_differences(pr, qs, dt)
    mu = float(settings.friction)
    T = len(qs)
    ratio = np.zeros((T, len(pr.joint_ids)))
    residual = np.zeros(T)
    pulling = np.zeros(T, bool)
    slipping = np.zeros(T, bool)
    zmp_out = np.zeros(T)
    stance = contacts.any(axis=1)
    for t in range(T):
        q, v, a = qs[t], vs[t], accs[t]
        tau = pin.rnea(model, data, q, v, a).copy()
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        jac, sides = [], []
        for s in range(2):
            if not contacts[t, s]:
                continue
            frame = pr.foot_frames[s]
            placement = data.oMf[frame]
            offset = placement.rotation @ pr.sole_centre[s]
            J = pin.getFrameJacobian(model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            Jp = J.copy()  # shift the linear part to the sole centre: v_p = v_o + ω × r
            Jp[0:3] = J[0:3] - _skew(offset) @ J[3:6]
            jac.append(Jp)
            sides.append(s)
        joint_tau = tau[pr.v_idx]
        if jac:
            Jc = np.vstack(jac)
            f, *_ = np.linalg.lstsq(Jc[:, 0:6].T, tau[0:6], rcond=None)
            residual[t] = float(np.linalg.norm(Jc[:, 0:6].T @ f - tau[0:6]))
            joint_tau = joint_tau - Jc[:, pr.v_idx].T @ f
            for k in range(len(sides)):
                fz = f[6 * k + 2]
                ft = np.linalg.norm(f[6 * k:6 * k + 2])
                pulling[t] |= fz < -1.0
                slipping[t] |= fz > 0 and ft > mu * fz + 1.0
        else:
            residual[t] = float(np.linalg.norm(tau[0:6]))
        ratio[t] = np.abs(joint_tau) / pr.effort
        if stance[t]:
            pin.centerOfMass(model, data, q, v, a)
            pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
            com, acom = data.com[0], data.acom[0]
            dL = data.dhg.angular
            denom = pr.mass * (acom[2] + GRAVITY)
            if denom <= 1e-6:
                zmp_out[t] = np.inf
                continue
            zmp = np.array([com[0] - com[2] * acom[0] / (acom[2] + GRAVITY) - dL[1] / denom,
                            com[1] - com[2] * acom[1] / (acom[2] + GRAVITY) + dL[0] / denom])
            corners = []
            for s in range(2):
                if contacts[t, s]:
                    pl = data.oMf[pr.foot_frames[s]]
                    corners += [pl.rotation @ c + pl.translation for c in pr.sole_local[s]]
            zmp_out[t] = _outside_distance(np.array(corners)[:, 0:2], zmp, ConvexHull)
    peak = ratio.max(axis=0)
    worst = int(np.argmax(peak))
    n_stance = int(stance.sum())
    return {
        "clip": Path(path).stem, "keyword": clip.keyword, "n_frames": T,
        "peak_torque_ratio": float(peak.max()),
        "worst_joint": pr.sim.spec.joints[worst],
        "torque_over_limit_frac": float((ratio > 1.0).any(axis=1).mean()),
        "root_residual_mean_n": float(residual.mean()),
        "root_residual_max_n": float(residual.max()),
        "root_residual_over_weight": float(residual.max() / (pr.mass * GRAVITY)),
        "flight_frac": float(1.0 - stance.mean()),
        "pulling_contact_frac": float(pulling.mean()),
        "slipping_contact_frac": float(slipping.mean()),
        "zmp_outside_frac": float((zmp_out[stance] > 0.0).mean()) if n_stance else float("nan"),
        "zmp_outside_max_cm": (float(100 * np.minimum(zmp_out[stance], 10.0).max())
                               if n_stance else float("nan")),
        "per_joint_peak_ratio": {j: float(r) for j, r in zip(pr.sim.spec.joints, peak,
                                                             strict=True)},
    }


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])


def _outside_distance(points: np.ndarray, p: np.ndarray, hull_cls) -> float:
    """Distance of p outside the convex hull of points (0 inside)."""
    try:
        hull = hull_cls(points)
    except Exception:   # degenerate (collinear) support: treat as a segment
        d = np.min(np.linalg.norm(points - p, axis=1))
        return float(d)
    eq = hull.equations            # n·x + c <= 0 inside
    signed = eq[:, 0:2] @ p + eq[:, 2]
    return float(max(0.0, signed.max()))


def diagnosis(row: Mapping[str, Any]) -> str:
    """What the feasibility step has to change in this reference, in words."""
    reasons = []
    if row["peak_torque_ratio"] > 1.0:
        reasons.append(f"torque {row['peak_torque_ratio']:.1f}× the limit at {row['worst_joint']}")
    if row["root_residual_over_weight"] > 0.2:
        reasons.append(f"unsupported root wrench up to {row['root_residual_over_weight']:.1f}× "
                       "body weight")
    if row["zmp_outside_frac"] == row["zmp_outside_frac"] and row["zmp_outside_frac"] > 0.1:
        reasons.append(f"ZMP outside the feet in {100 * row['zmp_outside_frac']:.0f}% of stance")
    if row["pulling_contact_frac"] > 0.05:
        reasons.append(f"pulling contact in {100 * row['pulling_contact_frac']:.0f}% of frames")
    if row["slipping_contact_frac"] > 0.05:
        reasons.append(f"outside the friction cone in {100 * row['slipping_contact_frac']:.0f}%")
    return "; ".join(reasons) or "ok"


def check_references(clips: Sequence[Path], spec: RobotSpec, settings: PhysicsCheckSettings,
                     sim_dt: float, out_tsv: Path, out_json: Path) -> dict[str, float]:
    """:func:`check_clip` of every clip with its :func:`diagnosis`: the table ``out_tsv``, the
    rows with the robot's mass in ``out_json``; returns the run's metrics (clips, seconds, clips
    over the torque limit, worst ratios)."""
    sim = RobotModel.load(spec, float(sim_dt))
    pr = PinocchioRobot(spec, sim)
    rows = []
    start = time.perf_counter()
    for path in clips:
        row = check_clip(path, pr, settings)
        row["diagnosis"] = diagnosis(row)
        log.info("%s: %s", row["clip"], row["diagnosis"])
        rows.append(row)
    wall = time.perf_counter() - start
    write_tsv(out_tsv, PHYSICS_COLUMNS, rows)
    write_json(out_json, {"robot": spec.name, "mass_kg": pr.mass, "clips": rows})
    return {"n_clips": float(len(rows)), "seconds": wall,
            "clips_over_torque_limit": float(sum(r["peak_torque_ratio"] > 1 for r in rows)),
            "peak_torque_ratio_max": float(max(r["peak_torque_ratio"] for r in rows)),
            "zmp_outside_frac_mean": float(np.nanmean([r["zmp_outside_frac"] for r in rows])),
            "root_residual_over_weight_max": float(max(r["root_residual_over_weight"]
                                                       for r in rows))}
