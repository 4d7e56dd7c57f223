"""Validating the physics check on motion the simulator itself executed.

:func:`servo_trajectory` drives the MuJoCo model with its own position servos through a slow
programme — stand, squat with the arms raised, shift the weight left and right (hip and ankle
rolls in parallel, feet flat) — and records, at the control rate, the state, the feet in contact
and the actuator forces MuJoCo applied. :func:`validate_check` runs
:func:`e2h.control.physics_check.check_trajectory` on that trajectory (the recorded contacts as
labels, nothing else from the simulation) and compares the check's joint torques with the
actuator forces: the RMS difference over frames and joints relative to the peak |actuator
force|, per joint, and whether the check judges the clip feasible. The test
``tests/control/test_physics_check.py`` keeps the result; ``bench/control_physics_validation.py``
prints it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from e2h.control.physics_check import check_trajectory, summarize
from e2h.control.settings import PhysicsCheckSettings
from e2h.control.state import foot_contacts
from e2h.robot.dynamics import InverseDynamics
from e2h.robot.model import RobotModel

# The programme (s): stand, squat (2 s), weight left (2 s), weight right (2 s), stand.
SQUAT = (1.0, 3.0)
SHIFT = (3.0, 7.0)
DURATION_S = 8.0
SQUAT_DEPTH = 0.35        # rad of hip pitch (knee twice, ankle the same): feet stay flat
ARM_RAISE = 0.6           # rad of shoulder pitch during the squat
SHIFT_ROLL = 0.06         # rad of hip roll (ankle roll opposite): the pelvis moves sideways
SETTLE_S = 1.0


@dataclass
class ServoTrajectory:
    """A recorded execution: qpos (T, nq), contacts (T, 2) bool, actuator forces (T, n) N·m in
    joint order, at ``fps``."""

    qpos: np.ndarray
    contacts: np.ndarray
    actuator_force: np.ndarray
    fps: float


def programme_targets(robot: RobotModel, t: float) -> np.ndarray:
    """Servo targets (n,) at time ``t`` s of the stand / squat / weight-shift programme."""
    joints = {j: i for i, j in enumerate(robot.spec.joints)}
    q = np.asarray(robot.spec.default_pose, float).copy()

    def add(name: str, value: float) -> None:
        if name in joints:
            q[joints[name]] += value

    if SQUAT[0] <= t < SQUAT[1]:
        a = np.sin(np.pi * (t - SQUAT[0]) / (SQUAT[1] - SQUAT[0])) ** 2
        for s in "lr":
            add(f"hip_pitch_{s}_joint", -SQUAT_DEPTH * a)
            add(f"knee_pitch_{s}_joint", 2 * SQUAT_DEPTH * a)
            add(f"ankle_pitch_{s}_joint", -SQUAT_DEPTH * a)
            add(f"shoulder_pitch_{s}_joint", -ARM_RAISE * a)
    if SHIFT[0] <= t < SHIFT[1]:
        half = (SHIFT[1] - SHIFT[0]) / 2
        side = 1.0 if t < SHIFT[0] + half else -1.0
        b = side * SHIFT_ROLL * np.sin(np.pi * (t - SHIFT[0]) / half) ** 2
        for s in "lr":
            add(f"hip_roll_{s}_joint", b)
            add(f"ankle_roll_{s}_joint", -b)
    return np.clip(q, robot.ctrl_low, robot.ctrl_high)


def servo_trajectory(robot: RobotModel, decimation: int = 4) -> ServoTrajectory:
    """Execute the programme on ``robot`` (its own model and servos) from the default stand,
    after ``SETTLE_S`` s of settling; record every ``decimation`` physics steps."""
    model = robot.model
    data = mujoco.MjData(model)
    data.qpos[:] = robot.default_qpos()
    if model.nkey:
        data.qpos[2] = model.key_qpos[0, 2]
    data.ctrl[robot.actuator_ids] = data.qpos[robot.joint_qpos]
    mujoco.mj_forward(model, data)
    for _ in range(int(round(SETTLE_S / robot.sim_dt))):
        mujoco.mj_step(model, data)
    dt = robot.sim_dt * decimation
    n = int(round(DURATION_S / dt)) + 1
    qpos, contacts, force = [], [], []
    for k in range(n):
        qpos.append(data.qpos.copy())
        contacts.append(foot_contacts(data, robot)[0])
        force.append(data.actuator_force[robot.actuator_ids].copy())
        data.ctrl[robot.actuator_ids] = programme_targets(robot, (k + 1) * dt)
        mujoco.mj_step(model, data, nstep=decimation)
    return ServoTrajectory(qpos=np.array(qpos), contacts=np.array(contacts),
                           actuator_force=np.array(force), fps=1.0 / dt)


def validate_check(robot: RobotModel, settings: PhysicsCheckSettings,
                   trajectory: ServoTrajectory | None = None) -> dict[str, Any]:
    """The check against the simulator on :func:`servo_trajectory` (or ``trajectory``): RMS
    torque difference (N·m), peak |actuator force|, their ratio, per-joint RMS, the check's
    verdict and the lowest root height (a fall would void the comparison)."""
    traj = trajectory if trajectory is not None else servo_trajectory(robot)
    idyn = InverseDynamics(robot)
    check = check_trajectory(idyn, traj.qpos, traj.fps, traj.contacts, settings)
    row = summarize(check, traj.contacts, robot, idyn.weight, settings)
    diff = check.joint_torques - traj.actuator_force
    rms = float(np.sqrt(np.mean(diff ** 2)))
    peak = float(np.abs(traj.actuator_force).max())
    return {"rms_nm": rms, "peak_nm": peak, "rms_over_peak": rms / peak,
            "per_joint_rms_nm": dict(zip(robot.spec.joints,
                                         np.sqrt(np.mean(diff ** 2, axis=0)).tolist(),
                                         strict=True)),
            "feasible": bool(row["feasible"]), "diagnosis": row["diagnosis"],
            "frames": len(traj.qpos), "fps": traj.fps,
            "both_feet_down_frac": float(traj.contacts.all(axis=1).mean()),
            "min_root_height_m": float(traj.qpos[:, 2].min())}
