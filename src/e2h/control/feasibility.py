"""Dynamically feasible references (the paper's PHC step, done with PD tracking).

Each kinematic reference is executed in MuJoCo by the robot's own position servos (targets = the
reference joint angles, torques clipped to the effort limits) in ``passes`` passes. In pass k a
*root assist* — a PD wrench on the pelvis pulling it towards the reference root pose, the
"hand of god" of residual-force methods — is scaled by α_k = 1 − k/(passes − 1), annealed to zero
in the last pass, while an iterative-learning-control correction of the joint targets
(targets += ``ilc_gain`` · (reference − executed)) is carried from pass to pass, so the joints
learn to do what the assist did. The last pass has no assist: what it executes is physically
produced by the robot, and is kept as the discriminator's expert data (or the plain unassisted
replay, when that lasts longer: corrections learned under assist do not always transfer). A clip
*survives* when the unassisted pass reaches the end without a fall; otherwise the executed
trajectory is kept up to ``fall_margin_s`` before the fall (the lead-up to a fall is not expert
behaviour), and dropped if shorter than 0.5 s. :func:`feasible_references` is the ``e2h control
feasible-references`` action (every clip, the per-clip table).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from e2h.control.falls import is_fall
from e2h.control.reference import Reference, annotate, load_reference
from e2h.control.settings import ControlSettings, EnvSettings, FeasibilitySettings
from e2h.control.state import foot_contacts, root_rotation
from e2h.control.tables import write_tsv
from e2h.io_utils import write_json
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec

log = logging.getLogger(__name__)

MIN_KEEP_S = 0.5
FEASIBLE_COLUMNS = ("clip", "keyword", "n_frames", "survived", "survival_s",
                    "open_loop_survived", "open_loop_survival_s", "kept_frames", "kept_fraction",
                    "joint_rmse_rad", "kp_err_cm", "kp_err_local_cm", "root_drift_max_cm",
                    "assist_force_first_pass_n")


@dataclass
class FeasibleResult:
    reference: Reference
    qpos: np.ndarray            # (T_kept, nq) executed, unassisted
    qvel: np.ndarray
    contacts: np.ndarray
    survived: bool
    metrics: dict[str, Any]


def execute(robot: RobotModel, ref: Reference, targets: np.ndarray, alpha: float,
            cfg: FeasibilitySettings, env_cfg: EnvSettings, decimation: int
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int | None, float]:
    """Run one pass with joint ``targets`` (T, n) rad and the root assist scaled by ``alpha``;
    returns executed qpos, qvel, contacts, the fall frame (or None) and the mean assist force
    (N)."""
    model = robot.model
    data = mujoco.MjData(model)
    data.qpos[:] = ref.qpos[0]
    data.qvel[:] = ref.qvel[0]
    data.ctrl[robot.actuator_ids] = targets[0]
    mujoco.mj_forward(model, data)
    qs, vs, cs = [data.qpos.copy()], [data.qvel.copy()], [foot_contacts(data, robot)[0]]
    forces = []
    err = np.zeros(3)
    for t in range(1, ref.n_frames):
        data.ctrl[robot.actuator_ids] = np.clip(targets[t], robot.ctrl_low, robot.ctrl_high)
        for _ in range(decimation):
            if alpha > 0:
                rot = root_rotation(data, robot)
                force = alpha * (cfg.root_kp * (ref.qpos[t, 0:3] - data.qpos[0:3])
                                 + cfg.root_kd * (ref.qvel[t, 0:3] - data.qvel[0:3]))
                mujoco.mju_subQuat(err, ref.qpos[t, 3:7], data.qpos[3:7])   # in the body frame
                torque = alpha * rot @ (cfg.rot_kp * err
                                        + cfg.rot_kd * (ref.qvel[t, 3:6] - data.qvel[3:6]))
                data.xfrc_applied[robot.root_body, 0:3] = force
                data.xfrc_applied[robot.root_body, 3:6] = torque
                forces.append(float(np.linalg.norm(force)))
            mujoco.mj_step(model, data)
        mujoco.mj_kinematics(model, data)
        qs.append(data.qpos.copy())
        vs.append(data.qvel.copy())
        cs.append(foot_contacts(data, robot)[0])
        if is_fall(data, robot, ref.qpos[t], env_cfg):
            return np.array(qs), np.array(vs), np.array(cs), t, _mean(forces)
    return np.array(qs), np.array(vs), np.array(cs), None, _mean(forces)


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else 0.0


def make_feasible(robot: RobotModel, ref: Reference, cfg: FeasibilitySettings,
                  env_cfg: EnvSettings) -> FeasibleResult:
    """The feasible version of ``ref``: the passes of the module docstring, with the env's fall
    test and ``env_cfg.decimation`` physics steps per reference frame."""
    decimation = int(env_cfg.decimation)
    passes = max(1, int(cfg.passes))
    ref_q = ref.qpos[:, robot.joint_qpos]
    targets = ref_q.copy()
    pass_log = []
    open_loop = execute(robot, ref, ref_q, 0.0, cfg, env_cfg, decimation)
    for k in range(passes):
        alpha = 1.0 - k / (passes - 1) if passes > 1 else 0.0
        qs, vs, cs, fall, assist = execute(robot, ref, targets, alpha, cfg, env_cfg, decimation)
        n = len(qs)
        pass_log.append({"alpha": alpha, "fall_frame": fall, "survival_s": (n - 1) * ref.dt,
                         "assist_force_n": assist})
        if k < passes - 1:
            targets[:n] += float(cfg.ilc_gain) * (ref_q[:n] - qs[:, robot.joint_qpos])
    # ILC corrections learned under assist do not always transfer to the unassisted robot: keep
    # whichever unassisted execution (plain replay or the last, corrected pass) lasts longer.
    used = "ilc"
    if open_loop[3] is None and fall is not None or (
            fall is not None and open_loop[3] is not None and open_loop[3] > fall):
        qs, vs, cs, fall = open_loop[0], open_loop[1], open_loop[2], open_loop[3]
        used = "open_loop"
    survived = fall is None
    survival_s = (len(qs) - 1) * ref.dt
    keep = len(qs) if survived else max(0, fall - int(round(cfg.fall_margin_s / ref.dt)))
    if keep * ref.dt < MIN_KEEP_S:
        keep = 0
    qs, vs, cs = qs[:keep], vs[:keep], cs[:keep]
    metrics = {"clip": ref.name, "keyword": ref.keyword, "n_frames": ref.n_frames,
               "survived": survived, "survival_s": survival_s,
               "open_loop_survival_s": (len(open_loop[0]) - 1) * ref.dt,
               "open_loop_survived": open_loop[3] is None,
               "kept_frames": keep, "kept_from": used, "kept_fraction": keep / ref.n_frames,
               "assist_force_first_pass_n": pass_log[0]["assist_force_n"],
               "passes": pass_log}
    metrics |= departure(robot, ref, qs, vs)
    return FeasibleResult(reference=ref, qpos=qs, qvel=vs, contacts=cs, survived=survived,
                          metrics=metrics)


def departure(robot: RobotModel, ref: Reference, qpos: np.ndarray, qvel: np.ndarray
              ) -> dict[str, float]:
    """How far an executed trajectory is from the kinematic reference over its frames."""
    n = len(qpos)
    if n == 0:
        return {"joint_rmse_rad": float("nan"), "kp_err_cm": float("nan"),
                "kp_err_local_cm": float("nan"), "root_drift_max_cm": float("nan")}
    kps, _ = annotate(robot, qpos, qvel)
    ref_kp = ref.keypoints[:n]
    jq = robot.joint_qpos
    local = (kps - qpos[:, None, 0:3]) - (ref_kp - ref.qpos[:n, None, 0:3])
    return {
        "joint_rmse_rad": float(np.sqrt(np.mean((qpos[:, jq] - ref.qpos[:n, jq]) ** 2))),
        "kp_err_cm": 100 * float(np.mean(np.linalg.norm(kps - ref_kp, axis=-1))),
        "kp_err_local_cm": 100 * float(np.mean(np.linalg.norm(local, axis=-1))),
        "root_drift_max_cm": 100 * float(np.max(np.linalg.norm(
            qpos[:, 0:3] - ref.qpos[:n, 0:3], axis=-1))),
    }


def save_feasible(result: FeasibleResult, path: Path | str, robot_name: str) -> None:
    """The executed trajectory as a robot clip at the control rate (``source: feasible``)."""
    ref = result.reference
    RobotClip(qpos=result.qpos.reshape(-1, ref.qpos.shape[1]),
              qvel=result.qvel.reshape(-1, ref.qvel.shape[1]),
              contacts=result.contacts.reshape(-1, 2), fps=1.0 / ref.dt, keyword=ref.keyword,
              robot=robot_name, name=ref.name, source="feasible",
              extras={"survived": np.bool_(result.survived)}).save(path)


def summarize(rows: list[Mapping[str, Any]]) -> dict[str, float]:
    """Shares of clips that survived (with the ILC passes, and open loop), mean kept fraction,
    mean joint RMSE (rad) and keypoint error (cm) of the kept trajectories."""
    if not rows:
        return {}
    kept = [r for r in rows if r["kept_frames"] > 0]
    return {
        "n_clips": float(len(rows)),
        "survival_fraction": float(np.mean([r["survived"] for r in rows])),
        "open_loop_survival_fraction": float(np.mean([r["open_loop_survived"] for r in rows])),
        "kept_fraction": float(np.mean([r["kept_fraction"] for r in rows])),
        "joint_rmse_rad": float(np.mean([r["joint_rmse_rad"] for r in kept])) if kept else np.nan,
        "kp_err_cm": float(np.mean([r["kp_err_cm"] for r in kept])) if kept else np.nan,
    }


def feasible_references(clips: Sequence[Path], spec: RobotSpec, settings: ControlSettings,
                        out_dir: Path, summary_tsv: Path) -> dict[str, float]:
    """Make every clip feasible: ``out_dir/{clip}.npz`` (robot clips at the control rate),
    the per-clip table ``summary_tsv`` and beside it ``.json`` (summary + rows); returns the
    summary (:func:`summarize`)."""
    sim = RobotModel.load(spec, float(settings.env.sim_dt))
    dt = sim.sim_dt * int(settings.env.decimation)
    rows = []
    for path in clips:
        ref = load_reference(path, sim, dt)
        result = make_feasible(sim, ref, settings.feasibility, settings.env)
        save_feasible(result, out_dir / f"{Path(path).stem}.npz", spec.name)
        log.info("%s: survived=%s (%.2f s of %.2f), open loop %.2f s, joint rmse %.3f rad",
                 ref.name, result.survived, result.metrics["survival_s"], ref.duration,
                 result.metrics["open_loop_survival_s"], result.metrics["joint_rmse_rad"])
        rows.append(result.metrics)
    write_tsv(summary_tsv, FEASIBLE_COLUMNS, rows)
    summary = summarize(rows)
    write_json(summary_tsv.with_suffix(".json"), {"summary": summary, "clips": rows})
    log.info("feasibility: %s", summary)
    return summary
