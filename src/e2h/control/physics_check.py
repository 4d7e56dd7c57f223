"""The physics check of a robot trajectory: can the robot's motors and the floor produce it?

Along a trajectory (a reference clip, or one the simulator executed), on the one MuJoCo model
(:mod:`e2h.robot.dynamics`):

1. **Derivatives** from a local polynomial (Savitzky–Golay) fit over ``window_s`` seconds, so a
   30 fps retargeted clip and a 200 Hz simulated one are smoothed over the same time span; the
   clip's stored ``qvel`` is not used.
2. **Inverse dynamics** without contacts: ``b = M q̈ + c − passive`` (armature, joint damping).
3. **Contact wrenches as a QP per frame** (:mod:`e2h.control.contact_qp`): forces at the sole
   corners of the feet the clip labels in contact, inside the friction pyramids (μ =
   ``friction``), so normal forces push and each foot's centre of pressure stays in its sole;
   the base wrench matched as well as the contacts allow, the joint effort least among the
   distributions that match.
4. **Verdict**: the joint torques ``b_joints − Jᵀf`` against the effort limits, joint speeds
   against the velocity limits, the base wrench no contact can supply (*unsupported*: its norm,
   force / W and moment / (W · 1 m) together, above ``max_residual_over_weight``), and
   the contact geometry the labels imply (soles below the floor, labelled-stance soles in the
   air, stance feet sliding). The ZMP of the needed wrench against the support polygon is
   reported too (it is outside exactly when the QP cannot match the moment).

A clip is *feasible* when every limit of :class:`~e2h.control.settings.PhysicsCheckSettings`
holds; the diagnosis names each one that does not. :func:`check_references` is the ``e2h control
check-references`` action (every clip, the table); :func:`check_trajectory` is the per-frame
check that the validation on the simulator's own trajectories uses.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from e2h.control.contact_qp import MOMENT_ARM_M, solve_contacts, zero_moment_point
from e2h.control.reference import read_robot_clip
from e2h.control.settings import PhysicsCheckSettings
from e2h.control.tables import write_tsv
from e2h.io_utils import write_json
from e2h.robot.dynamics import InverseDynamics, trajectory_derivatives, window_frames
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec
from e2h.settings import as_dict

log = logging.getLogger(__name__)

PHYSICS_COLUMNS = ("clip", "keyword", "n_frames", "fps", "window_frames", "feasible",
                   "peak_torque_ratio", "worst_joint", "torque_over_limit_frac",
                   "peak_velocity_ratio", "root_residual_mean_n", "root_residual_over_weight",
                   "unsupported_frac", "flight_frac", "zmp_outside_frac", "zmp_outside_max_cm",
                   "penetration_max_cm", "float_mean_cm", "skate_mean_cm_s", "diagnosis")


@dataclass
class TrajectoryCheck:
    """Per-frame results of :func:`check_trajectory` (T frames, n joints)."""

    joint_torques: np.ndarray     # (T, n) N·m the joints must supply
    foot_forces: np.ndarray       # (T, 2, 3) N world
    cop: np.ndarray               # (T, 2, 2) m, NaN where a foot carries nothing
    residual: np.ndarray          # (T, 6) base wrench no contact supplies
    zmp_outside: np.ndarray       # (T,) m outside the support polygon (NaN: flight / no push)
    sole_height: np.ndarray       # (T, 2) m lowest sole corner of each foot
    sole_speed: np.ndarray        # (T, 2) m/s horizontal speed of each sole centre
    qvel: np.ndarray              # (T, nv) the smoothed derivatives used
    qacc: np.ndarray


def check_trajectory(idyn: InverseDynamics, qpos: np.ndarray, fps: float, contacts: np.ndarray,
                     settings: PhysicsCheckSettings) -> TrajectoryCheck:
    """The per-frame check of a trajectory ``qpos`` (T, nq) at ``fps`` with foot contacts
    (T, 2) bool (see the module docstring)."""
    robot = idyn.robot
    qvel, qacc = trajectory_derivatives(idyn.model, qpos, fps, float(settings.window_s),
                                        int(settings.polyorder))
    n_frames = len(qpos)
    torques = np.zeros((n_frames, robot.n_joints))
    forces = np.zeros((n_frames, 2, 3))
    cop = np.full((n_frames, 2, 2), np.nan)
    residual = np.zeros((n_frames, 6))
    zmp_out = np.full(n_frames, np.nan)
    sole_height = np.zeros((n_frames, 2))
    centres = np.zeros((n_frames, 2, 3))
    mu = float(settings.friction)
    for t in range(n_frames):
        b = idyn.generalized_forces(qpos[t], qvel[t], qacc[t])
        soles = idyn.soles()
        sole_height[t] = soles.corners[:, :, 2].min(axis=1)
        centres[t] = soles.corners.mean(axis=1)
        sol = solve_contacts(b, soles, contacts[t], mu, robot.effort, robot.joint_dof,
                             idyn.weight)
        torques[t], forces[t], cop[t], residual[t] = (sol.joint_torques, sol.foot_forces,
                                                      sol.cop, sol.residual)
        if contacts[t].any():
            zmp = zero_moment_point(b, idyn.data.qpos[0:3],
                                    idyn.data.xmat[robot.root_body].reshape(3, 3))
            if zmp is not None:
                support = soles.corners[contacts[t]].reshape(-1, 3)[:, 0:2]
                zmp_out[t] = outside_distance(support, zmp)
    speed = np.zeros((n_frames, 2))
    if n_frames > 1:
        step = np.linalg.norm(np.diff(centres[:, :, 0:2], axis=0), axis=-1) * fps
        speed[1:] = step
        speed[0] = step[0]
    return TrajectoryCheck(joint_torques=torques, foot_forces=forces, cop=cop,
                           residual=residual, zmp_outside=zmp_out, sole_height=sole_height,
                           sole_speed=speed, qvel=qvel, qacc=qacc)


def outside_distance(points: np.ndarray, p: np.ndarray) -> float:
    """Distance (m) of ``p`` outside the convex hull of ``points`` (N, 2); 0 inside."""
    try:
        hull = ConvexHull(points)
    except QhullError:          # degenerate (collinear) support: the distance to its points
        return float(np.min(np.linalg.norm(points - p, axis=1)))
    signed = hull.equations[:, 0:2] @ p + hull.equations[:, 2]     # n·x + c <= 0 inside
    return float(max(0.0, signed.max()))


def summarize(check: TrajectoryCheck, contacts: np.ndarray, robot: RobotModel, weight: float,
              settings: PhysicsCheckSettings) -> dict[str, Any]:
    """Per-clip numbers of a :class:`TrajectoryCheck` and the verdict (``feasible``)."""
    ratio = np.abs(check.joint_torques) / robot.effort
    peak = ratio.max(axis=0)
    worst = int(np.argmax(peak))
    speed_ratio = np.abs(check.qvel[:, robot.joint_dof]) / robot.velocity_limit
    force_res = np.linalg.norm(check.residual[:, 0:3], axis=1)
    scaled = np.linalg.norm(np.concatenate([check.residual[:, 0:3],
                                            check.residual[:, 3:6] / MOMENT_ARM_M], axis=1),
                            axis=1) / weight
    unsupported = scaled > float(settings.max_residual_over_weight)
    stance = contacts.any(axis=1)
    zmp = check.zmp_outside[stance]
    zmp = zmp[np.isfinite(zmp)]
    held = contacts[1:] & contacts[:-1]
    row = {
        "n_frames": len(ratio),
        "peak_torque_ratio": float(peak.max()), "worst_joint": robot.spec.joints[worst],
        "torque_over_limit_frac": float((ratio > 1.0).any(axis=1).mean()),
        "peak_velocity_ratio": float(speed_ratio.max()),
        "root_residual_mean_n": float(force_res.mean()),
        "root_residual_over_weight": float(scaled.max()),
        "unsupported_frac": float(unsupported.mean()),
        "flight_frac": float(1.0 - stance.mean()),
        "zmp_outside_frac": float((zmp > 0.005).mean()) if len(zmp) else float("nan"),
        "zmp_outside_max_cm": float(100 * min(zmp.max(), 1.0)) if len(zmp) else float("nan"),
        "penetration_max_cm": float(100 * max(0.0, -check.sole_height.min())),
        "float_mean_cm": (float(100 * np.maximum(check.sole_height[contacts], 0.0).mean())
                          if contacts.any() else 0.0),
        "skate_mean_cm_s": (float(100 * check.sole_speed[1:][held].mean())
                            if held.any() else 0.0),
        "per_joint_peak_ratio": {j: float(r) for j, r in zip(robot.spec.joints, peak,
                                                             strict=True)},
    }
    row["feasible"], row["diagnosis"] = verdict(row, settings)
    return row


def verdict(row: Mapping[str, Any], settings: PhysicsCheckSettings) -> tuple[bool, str]:
    """(feasible, the reasons it is not — or ``ok``) of a :func:`summarize` row."""
    reasons = []
    if row["peak_torque_ratio"] > settings.max_torque_ratio:
        reasons.append(f"torque {row['peak_torque_ratio']:.2f}x the limit at "
                       f"{row['worst_joint']}")
    if row["peak_velocity_ratio"] > settings.max_velocity_ratio:
        reasons.append(f"joint speed {row['peak_velocity_ratio']:.2f}x the limit")
    if row["unsupported_frac"] > settings.max_unsupported_frac:
        reasons.append(f"unsupported base wrench in {100 * row['unsupported_frac']:.0f}% of "
                       f"frames (up to {row['root_residual_over_weight']:.2f}x body weight)")
    if row["penetration_max_cm"] > settings.max_penetration_cm:
        reasons.append(f"sole {row['penetration_max_cm']:.1f} cm below the floor")
    if row["float_mean_cm"] > settings.max_float_cm:
        reasons.append(f"stance soles {row['float_mean_cm']:.1f} cm above the floor")
    if row["skate_mean_cm_s"] > settings.max_skate_cm_s:
        reasons.append(f"stance feet sliding {row['skate_mean_cm_s']:.1f} cm/s")
    return not reasons, "; ".join(reasons) or "ok"


def check_clip(path: Path | str, idyn: InverseDynamics, settings: PhysicsCheckSettings
               ) -> dict[str, Any]:
    """The per-clip row (:func:`summarize`) of the robot clip at ``path``."""
    clip = read_robot_clip(path, idyn.robot)
    check = check_trajectory(idyn, clip.qpos, clip.fps, clip.contacts, settings)
    row = {"clip": Path(path).stem, "keyword": clip.keyword, "fps": clip.fps,
           "window_frames": window_frames(clip.fps, settings.window_s, settings.polyorder)}
    return row | summarize(check, clip.contacts, idyn.robot, idyn.weight, settings)


def check_references(clips: Sequence[Path], spec: RobotSpec, settings: PhysicsCheckSettings,
                     sim_dt: float, out_tsv: Path, out_json: Path) -> dict[str, float]:
    """:func:`check_clip` of every clip: the table ``out_tsv``, the rows with the robot's mass
    in ``out_json``; returns the run's metrics (clips, seconds, feasible clips, worst ratios)."""
    idyn = InverseDynamics(RobotModel.load(spec, float(sim_dt)))
    rows = []
    start = time.perf_counter()
    for path in clips:
        row = check_clip(path, idyn, settings)
        log.info("%s: %s", row["clip"], row["diagnosis"])
        rows.append(row)
    wall = time.perf_counter() - start
    write_tsv(out_tsv, PHYSICS_COLUMNS, rows)
    write_json(out_json, {"robot": spec.name, "mass_kg": idyn.mass,
                          "settings": as_dict(settings),
                          "clips": rows})
    return {"n_clips": float(len(rows)), "seconds": wall,
            "feasible_clips": float(sum(bool(r["feasible"]) for r in rows)),
            "clips_over_torque_limit": float(sum(r["peak_torque_ratio"] > 1 for r in rows)),
            "peak_torque_ratio_max": float(max(r["peak_torque_ratio"] for r in rows)),
            "unsupported_frac_mean": float(np.mean([r["unsupported_frac"] for r in rows]))}
