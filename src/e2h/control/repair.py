"""References the robot can follow: every clip through the physics check, the infeasible ones
repaired where a simple transformation suffices, or marked infeasible with the reason.

Repairs, in this order, each kept only when it brings the clip closer to feasible (the check
runs again after each, :mod:`e2h.control.physics_check`; :func:`badness` measures the distance):

1. **Contact labels**: flight gaps shorter than ``min_flight_s`` are closed (a walk's one-frame
   "flights" between steps are label noise, not jumps).
2. **Pelvis smoothing** (unsupported base wrench): the pelvis's horizontal path low-passed
   (Gaussian, ``pelvis_smoothing_s``), removing back-and-forth swings the feet cannot push, with
   the feet planted as in 3.
3. **Contact cleanup** (when 2 was not kept): in every contact segment of a foot, the foot is
   held at one flat pose on the floor (the segment's mean position and heading, roll and pitch
   zero, sole at z = 0); between segments the swing foot keeps its own path plus a correction
   blended from the segments around it, never below the floor; the legs reach these poses by IK
   (:mod:`e2h.control.leg_ik`) with the root and upper body unchanged.
4. **A centre of mass consistent with the feet** (unsupported base wrench left): the shift of
   the centre of mass that puts the ZMP of the needed wrench back inside the support polygon
   (``zmp_margin_m`` inside) is solved on the cart-table model, ``Δc − (h/g) Δc̈ = p* − p`` in
   stance, with the flight frames made ballistic (``c̈_ref + Δc̈ = 0`` horizontally, ``= −g``
   vertically), as one regularised least-squares problem over the clip; the pelvis moves by that
   shift (at most ``max_shift_m``) and the legs keep the planted feet. Up to ``pelvis_passes``
   passes, since moving the pelvis moves the centre of mass by less than itself.
5. **Time scaling** (torque or joint-speed limit exceeded): the same poses played slower, the
   smallest factor of ``time_scales`` that makes the clip pass (accelerations scale with its
   inverse square); none when no factor does (a clip is not slowed down for nothing).

What still fails after all of them is *infeasible*, with the check's reasons.
:func:`repair_references` is the ``e2h control repair-references`` action: one robot clip per
input in ``out_dir`` (``source: repaired`` or ``checked``) and the per-clip table.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.spatial import ConvexHull, QhullError

from e2h.control.contact_qp import zero_moment_point
from e2h.control.leg_ik import LegIK
from e2h.control.physics_check import check_trajectory, summarize
from e2h.control.reference import read_robot_clip
from e2h.control.settings import PhysicsCheckSettings, RepairSettings
from e2h.control.tables import write_tsv
from e2h.io_utils import write_json
from e2h.robot.clip import RobotClip
from e2h.robot.dynamics import GRAVITY, InverseDynamics, trajectory_derivatives
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec

log = logging.getLogger(__name__)

MAX_ZMP_ERROR_M = 0.1      # a ZMP further out is pulled in this far per pass
REPAIR_COLUMNS = ("clip", "keyword", "feasible_before", "repairs", "time_scale", "feasible",
                  "peak_torque_ratio_before", "peak_torque_ratio", "unsupported_frac_before",
                  "unsupported_frac", "skate_mean_cm_s_before", "skate_mean_cm_s",
                  "root_shift_max_cm", "diagnosis_before", "diagnosis")


@dataclass
class Repaired:
    qpos: np.ndarray
    fps: float
    contacts: np.ndarray
    row: dict[str, Any]


def segments(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) runs of True in a boolean array."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


def _flat(rot: np.ndarray) -> np.ndarray:
    yaw = np.arctan2(rot[1, 0], rot[0, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def planted_foot_targets(ik: LegIK, qpos: np.ndarray, contacts: np.ndarray
                         ) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Per foot, per frame, the (position, rotation) of the foot body after contact cleanup."""
    robot = ik.robot
    n_frames = len(qpos)
    out = []
    for side in range(2):
        poses = [ik.foot_pose(q, side) for q in qpos]
        pos = np.array([p for p, _ in poses])
        rot = np.array([r for _, r in poses])
        local = robot.model.site_pos[robot.sole_sites[("left", "right")[side]]]
        sole_drop = -float(local[:, 2].min())      # foot origin above its flat sole
        new_pos, new_rot = pos.copy(), rot.copy()
        corrections = np.full((n_frames, 3), np.nan)
        for start, stop in segments(contacts[:, side]):
            mean = pos[start:stop].mean(axis=0)
            flat = _flat(rot[start:stop].mean(axis=0))
            new_pos[start:stop] = [mean[0], mean[1], sole_drop]
            new_rot[start:stop] = flat
            corrections[start:stop] = new_pos[start:stop] - pos[start:stop]
        known = np.isfinite(corrections[:, 0])
        if known.any() and not known.all():
            t = np.arange(n_frames)
            for k in range(3):
                fill = np.interp(t[~known], t[known], corrections[known, k])
                new_pos[~known, k] = pos[~known, k] + fill
        # a swing sole never below the floor
        for t in np.flatnonzero(~contacts[:, side]):
            corners = new_pos[t] + local @ new_rot[t].T
            new_pos[t, 2] += max(0.0, -float(corners[:, 2].min()))
        out.append(list(zip(new_pos, new_rot, strict=True)))
    return out


def place_feet(ik: LegIK, qpos: np.ndarray, feet: list[list[tuple[np.ndarray, np.ndarray]]]
               ) -> tuple[np.ndarray, float]:
    """qpos with both feet at their target poses (legs by IK); the worst position miss (m)."""
    out = qpos.copy()
    worst = 0.0
    for t in range(len(qpos)):
        out[t], miss = ik.solve(qpos[t], {0: feet[0][t], 1: feet[1][t]})
        worst = max(worst, miss)
    return out, worst


def com_shift(idyn: InverseDynamics, qpos: np.ndarray, fps: float, contacts: np.ndarray,
              settings: PhysicsCheckSettings, margin: float, smooth: float) -> np.ndarray:
    """(T, 3) centre-of-mass shift that makes the ZMP stay in the support polygon in stance and
    the flight phases ballistic (the least-squares problem of the module docstring)."""
    robot = idyn.robot
    n_frames = len(qpos)
    qvel, qacc = trajectory_derivatives(idyn.model, qpos, fps, settings.window_s,
                                        settings.polyorder)
    com = np.zeros((n_frames, 3))
    zmp_err = np.zeros((n_frames, 2))
    stance = contacts.any(axis=1)
    for t in range(n_frames):
        b = idyn.generalized_forces(qpos[t], qvel[t], qacc[t])
        mujoco.mj_comPos(idyn.model, idyn.data)
        com[t] = idyn.data.subtree_com[robot.root_body]
        if not stance[t]:
            continue
        zmp = zero_moment_point(b, qpos[t, 0:3], idyn.data.xmat[robot.root_body].reshape(3, 3))
        if zmp is None:
            continue
        corners = idyn.soles().corners[contacts[t]].reshape(-1, 3)[:, 0:2]
        err = project_inside(corners, zmp, margin) - zmp
        zmp_err[t] = err * min(1.0, MAX_ZMP_ERROR_M / max(float(np.linalg.norm(err)), 1e-12))
    dt = 1.0 / fps
    d2 = (np.eye(n_frames, k=1) - 2 * np.eye(n_frames) + np.eye(n_frames, k=-1)) / dt ** 2
    d2[0] = d2[-1] = 0.0
    com_acc = d2 @ com
    height = float(np.mean(com[stance, 2])) if stance.any() else float(np.mean(com[:, 2]))
    shift = np.zeros((n_frames, 3))
    eye = np.eye(n_frames)
    flight = ~stance
    w_flight = 1.0 / GRAVITY                        # accelerations weighed like ZMP metres·g
    for axis in range(3):
        rows, rhs = [], []
        if axis < 2:
            rows.append((eye - height / GRAVITY * d2)[stance])
            rhs.append(zmp_err[stance, axis])
        target = -GRAVITY if axis == 2 else 0.0
        rows.append(w_flight * d2[flight])
        rhs.append(w_flight * (target - com_acc[flight, axis]))
        rows.append(0.3 * eye)                                          # stay close
        rhs.append(np.zeros(n_frames))
        rows.append(smooth * dt ** 2 * d2[1:-1])                        # and smooth
        rhs.append(np.zeros(n_frames - 2))
        shift[:, axis] = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    return shift


def project_inside(points: np.ndarray, p: np.ndarray, margin: float) -> np.ndarray:
    """``p`` if it lies ``margin`` inside the convex hull of ``points`` (N, 2); else the point
    ``margin`` inside the hull nearest to it (towards the hull's centroid)."""
    try:
        hull = ConvexHull(points)
    except QhullError:
        return points.mean(axis=0)
    centre = points[hull.vertices].mean(axis=0)
    signed = hull.equations[:, 0:2] @ p + hull.equations[:, 2]
    if signed.max() <= -margin:
        return p
    best, best_d = p, np.inf
    verts = points[hull.vertices]
    for a, b in zip(verts, np.roll(verts, -1, axis=0), strict=True):
        edge = b - a
        u = np.clip((p - a) @ edge / max(edge @ edge, 1e-12), 0.0, 1.0)
        q = a + u * edge
        d = np.linalg.norm(q - p)
        if d < best_d:
            best, best_d = q, d
    inward = centre - best
    length = np.linalg.norm(inward)
    return best + inward / length * min(margin, length) if length > 0 else best


def badness(row: dict[str, Any], check: PhysicsCheckSettings) -> float:
    """How far a check row is from feasible (0 when feasible): each limit's excess, relative."""
    def over(value: float, limit: float) -> float:
        return max(0.0, value / limit - 1.0) if limit > 0 else max(0.0, value)

    return (row["unsupported_frac"] * (row["unsupported_frac"] > check.max_unsupported_frac)
            + over(row["peak_torque_ratio"], check.max_torque_ratio)
            + over(row["peak_velocity_ratio"], check.max_velocity_ratio)
            + 0.1 * over(row["penetration_max_cm"], check.max_penetration_cm)
            + 0.1 * over(row["float_mean_cm"], check.max_float_cm)
            + 0.1 * over(row["skate_mean_cm_s"], check.max_skate_cm_s))


def fill_short_flights(contacts: np.ndarray, fps: float, min_flight_s: float) -> np.ndarray:
    """Contact labels with flight gaps shorter than ``min_flight_s`` closed (the feet of the
    frame before stay down): a walk's one-frame "flights" are label noise, not jumps."""
    out = contacts.copy()
    for start, stop in segments(~contacts.any(axis=1)):
        if start > 0 and stop < len(out) and (stop - start) / fps < min_flight_s:
            out[start:stop] = contacts[start - 1]
    return out


def repair_clip(clip: RobotClip, idyn: InverseDynamics, ik: LegIK,
                check: PhysicsCheckSettings, settings: RepairSettings) -> Repaired:
    """The repaired clip (or the clip itself when it passes) and its table row: the steps of the
    module docstring, each kept only when it brings the check closer to feasible."""
    robot = idyn.robot
    fps = clip.fps

    def verdict(qpos: np.ndarray, contacts: np.ndarray, rate: float = fps) -> dict[str, Any]:
        return summarize(check_trajectory(idyn, qpos, rate, contacts, check), contacts, robot,
                         idyn.weight, check)

    qpos, contacts = clip.qpos.copy(), clip.contacts.copy()
    before = now = verdict(qpos, contacts)
    repairs: list[str] = []
    miss = 0.0

    def attempt(name: str, trial: np.ndarray, labels: np.ndarray) -> bool:
        nonlocal qpos, contacts, now
        row = verdict(trial, labels)
        if badness(row, check) < badness(now, check) - 1e-9:
            qpos, contacts, now = trial, labels, row
            repairs.append(name)
            return True
        return False

    if not now["feasible"] and contacts.any():
        labels = fill_short_flights(contacts, fps, float(settings.min_flight_s))
        if (labels != contacts).any():
            attempt("labels", qpos, labels)
    if not now["feasible"] and now["unsupported_frac"] > check.max_unsupported_frac:
        trial = qpos.copy()
        sigma = float(settings.pelvis_smoothing_s) * fps
        trial[:, 0:2] = gaussian_filter1d(trial[:, 0:2], sigma, axis=0, mode="nearest")
        step_miss = 0.0
        if contacts.any():
            trial, step_miss = place_feet(ik, trial, planted_foot_targets(ik, trial, contacts))
        if attempt("pelvis smoothing", trial, contacts):
            miss = step_miss
    if not now["feasible"] and contacts.any() and "pelvis smoothing" not in repairs:
        trial, step_miss = place_feet(ik, qpos, planted_foot_targets(ik, qpos, contacts))
        if attempt("contacts", trial, contacts):
            miss = step_miss
    if not now["feasible"] and now["unsupported_frac"] > check.max_unsupported_frac:
        feet = planted_foot_targets(ik, qpos, contacts) if contacts.any() else None
        for _ in range(int(settings.pelvis_passes)):
            shift = com_shift(idyn, qpos, fps, contacts, check, float(settings.zmp_margin_m),
                              float(settings.smoothing))
            limit = float(settings.max_shift_m)
            trial = qpos.copy()
            trial[:, 0:3] += np.clip(shift, -limit, limit)
            step_miss = 0.0
            if feet is not None:
                trial, step_miss = place_feet(ik, trial, feet)
            if not attempt("centre of mass", trial, contacts):
                break
            miss = step_miss
            if now["unsupported_frac"] <= check.max_unsupported_frac:
                break
    scale = 1.0
    if not now["feasible"] and (now["peak_torque_ratio"] > check.max_torque_ratio
                                or now["peak_velocity_ratio"] > check.max_velocity_ratio):
        for factor in settings.time_scales:
            row = verdict(qpos, contacts, fps / float(factor))
            if row["feasible"]:                 # slower only where that makes it feasible
                scale, now = float(factor), row
                repairs.append(f"time x{factor:g}")
                break
    diagnosis = now["diagnosis"]
    if not now["feasible"] and miss > 0.01:
        diagnosis += f"; the legs cannot reach the planted feet (up to {100 * miss:.0f} cm)"
    row = {"clip": clip.name, "keyword": clip.keyword, "feasible_before": before["feasible"],
           "repairs": "+".join(dict.fromkeys(repairs)) or "none", "time_scale": scale,
           "feasible": now["feasible"],
           "root_shift_max_cm": float(100 * np.abs(qpos[:, 0:3] - clip.qpos[:, 0:3]).max()),
           "diagnosis_before": before["diagnosis"], "diagnosis": diagnosis}
    for key in ("peak_torque_ratio", "unsupported_frac", "skate_mean_cm_s"):
        row[f"{key}_before"] = before[key]
        row[key] = now[key]
    return Repaired(qpos=qpos, fps=fps / scale, contacts=contacts, row=row)


def repair_references(clips: Sequence[Path], spec: RobotSpec, check: PhysicsCheckSettings,
                      settings: RepairSettings, sim_dt: float, out_dir: Path, table: Path
                      ) -> dict[str, float]:
    """:func:`repair_clip` of every clip: ``out_dir/{clip}.npz`` (a robot clip; ``source``
    ``repaired`` when changed, ``checked`` when it passed as it was; ``feasible`` and the
    reasons in its extras) and the per-clip table ``table`` (+ ``.json``)."""
    robot = RobotModel.load(spec, float(sim_dt))
    idyn, ik = InverseDynamics(robot), LegIK(RobotModel.load(spec, float(sim_dt)))
    rows = []
    # every clip validated before anything is written (a bad one stops the run, naming it)
    loaded = [replace(c, name=c.name or Path(p).stem)
              for p, c in ((p, read_robot_clip(p, robot)) for p in clips)]
    for path, clip in zip(clips, loaded, strict=True):
        result = repair_clip(clip, idyn, ik, check, settings)
        qvel, _ = trajectory_derivatives(robot.model, result.qpos, result.fps, check.window_s,
                                         check.polyorder)
        changed = result.row["repairs"] != "none"
        RobotClip(qpos=result.qpos, qvel=qvel, contacts=result.contacts, fps=result.fps,
                  keyword=clip.keyword, robot=spec.name, name=clip.name,
                  source="repaired" if changed else "checked",
                  extras={"feasible": np.bool_(result.row["feasible"]),
                          "diagnosis": np.str_(result.row["diagnosis"]),
                          "time_scale": np.float64(result.row["time_scale"])}
                  ).save(out_dir / f"{Path(path).stem}.npz")
        log.info("%s: %s -> %s (%s)", clip.name, result.row["diagnosis_before"],
                 result.row["diagnosis"], result.row["repairs"])
        rows.append(result.row)
    write_tsv(table, REPAIR_COLUMNS, rows)
    summary = {"n_clips": float(len(rows)),
               "feasible_before": float(sum(bool(r["feasible_before"]) for r in rows)),
               "feasible_after": float(sum(bool(r["feasible"]) for r in rows)),
               "repaired": float(sum(r["repairs"] != "none" for r in rows))}
    write_json(table.with_suffix(".json"), {"summary": summary, "clips": rows})
    return summary
