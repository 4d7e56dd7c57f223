"""The simulated robot: MuJoCo scene model at the control time step, and the indices control needs.

One :class:`SimRobot` per environment (it owns an ``MjModel``; randomisation edits that copy).
Conventions (MuJoCo): ``qpos`` = root position (world), root quaternion wxyz, joints in spec order;
``qvel`` = root linear velocity (world), root angular velocity (root frame), joint velocities.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from e2h.robot.spec import RobotSpec

# Sites whose base-frame positions the AMP features carry (the end effectors).
END_EFFECTOR_KEYPOINTS = ("left_wrist", "right_wrist", "left_ankle", "right_ankle")


@dataclass
class SimRobot:
    spec: RobotSpec
    model: mujoco.MjModel
    root_body: int
    joint_qpos: np.ndarray         # (n,) qpos addresses of spec.joints
    joint_dof: np.ndarray          # (n,) dof addresses
    actuator_ids: np.ndarray       # (n,) actuator driving each spec joint
    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    effort: np.ndarray             # (n,) |force| limit of each actuator (N·m)
    joint_low: np.ndarray
    joint_high: np.ndarray
    keypoint_sites: np.ndarray     # (K,) sites of spec.keypoints (in that order)
    keypoint_names: tuple[str, ...]
    ee_sites: np.ndarray           # (4,) hands and ankles
    foot_geoms: tuple[np.ndarray, np.ndarray]   # geoms of the left / right foot bodies
    floor_geoms: np.ndarray        # geoms not on the robot (floor)
    robot_geoms: np.ndarray
    geom_class: np.ndarray         # (ngeom,) -1 floor, 0 other robot geom, 1 left, 2 right foot

    @classmethod
    def load(cls, spec: RobotSpec, sim_dt: float) -> SimRobot:
        model = mujoco.MjModel.from_xml_path(str(spec.scene_path))
        model.opt.timestep = float(sim_dt)
        joint_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in spec.joints]
        missing = [j for j, i in zip(spec.joints, joint_ids, strict=True) if i < 0]
        if missing:
            raise ValueError(f"{spec.scene_path}: joints {missing} not in the model")
        actuator_of = {int(model.actuator_trnid[a, 0]): a for a in range(model.nu)
                       if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT}
        no_actuator = [j for j, i in zip(spec.joints, joint_ids, strict=True)
                       if i not in actuator_of]
        if no_actuator:
            raise ValueError(f"{spec.scene_path}: joints {no_actuator} have no actuator")
        actuators = np.array([actuator_of[i] for i in joint_ids])
        ctrl = model.actuator_ctrlrange[actuators].copy()
        jrange = model.jnt_range[joint_ids]
        limited = model.actuator_ctrllimited[actuators].astype(bool)
        ctrl[~limited] = jrange[~limited]
        force = np.abs(model.actuator_forcerange[actuators]).max(axis=1)
        force = np.where(model.actuator_forcelimited[actuators].astype(bool), force, np.inf)
        names = tuple(spec.keypoints)
        sites = np.array([_site(model, spec.keypoints[n]) for n in names])
        ee = np.array([_site(model, spec.keypoints[n]) for n in END_EFFECTOR_KEYPOINTS])
        root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, spec.root_body)
        robot_bodies = _subtree(model, root)
        geom_body = model.geom_bodyid
        robot_geoms = np.flatnonzero(np.isin(geom_body, robot_bodies))
        floor = np.flatnonzero(~np.isin(geom_body, robot_bodies))
        feet = []
        for side in ("left", "right"):
            site_body = model.site_bodyid[_site(model, spec.sole_sites[side][0])]
            feet.append(np.flatnonzero(geom_body == site_body))
        return cls(spec=spec, model=model, root_body=root,
                   joint_qpos=model.jnt_qposadr[joint_ids].copy(),
                   joint_dof=model.jnt_dofadr[joint_ids].copy(), actuator_ids=actuators,
                   ctrl_low=ctrl[:, 0].copy(), ctrl_high=ctrl[:, 1].copy(), effort=force,
                   joint_low=jrange[:, 0].copy(), joint_high=jrange[:, 1].copy(),
                   keypoint_sites=sites, keypoint_names=names, ee_sites=ee,
                   foot_geoms=(feet[0], feet[1]), floor_geoms=floor, robot_geoms=robot_geoms,
                   geom_class=_geom_classes(model.ngeom, floor, feet))

    @property
    def n_joints(self) -> int:
        return len(self.joint_qpos)

    @property
    def sim_dt(self) -> float:
        return float(self.model.opt.timestep)

    def default_qpos(self) -> np.ndarray:
        qpos = self.model.qpos0.copy()
        qpos[self.joint_qpos] = self.spec.default_pose
        return qpos


def _site(model: mujoco.MjModel, name: str) -> int:
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
    if index < 0:
        raise ValueError(f"site {name!r} not in the robot model")
    return index


def _subtree(model: mujoco.MjModel, root: int) -> np.ndarray:
    bodies = [root]
    for b in range(root + 1, model.nbody):
        if model.body_parentid[b] in bodies:
            bodies.append(b)
    return np.array(bodies)


def root_rotation(data: mujoco.MjData, robot: SimRobot) -> np.ndarray:
    """Root body-to-world rotation (3, 3)."""
    return data.xmat[robot.root_body].reshape(3, 3)


def yaw_rotation(rot: np.ndarray) -> np.ndarray:
    """The heading (yaw-only) part of a body-to-world rotation."""
    yaw = np.arctan2(rot[1, 0], rot[0, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def amp_state(data: mujoco.MjData, robot: SimRobot, rot: np.ndarray | None = None) -> np.ndarray:
    """AMP features of one state (after kinematics): joint positions and velocities, end-effector
    positions in the base frame, root linear and angular velocity in the base frame, root height
    and gravity in the base frame. Shared by the env (policy transitions) and the expert data.
    ``rot``: the root rotation (3, 3) when the caller has it already. Returns (F,) float32."""
    if rot is None:
        rot = root_rotation(data, robot)
    n = robot.n_joints
    out = np.empty(2 * n + 3 * len(robot.ee_sites) + 10, dtype=np.float32)
    root = data.xpos[robot.root_body]
    out[0:n] = data.qpos[robot.joint_qpos]
    out[n:2 * n] = data.qvel[robot.joint_dof]
    e = 2 * n + 3 * len(robot.ee_sites)
    out[2 * n:e] = ((data.site_xpos[robot.ee_sites] - root) @ rot).ravel()
    out[e:e + 3] = rot.T @ data.qvel[0:3]
    out[e + 3:e + 6] = data.qvel[3:6]
    out[e + 6] = root[2]
    out[e + 7:e + 10] = -rot[2]           # R^T (0, 0, -1)
    return out


def amp_state_dim(robot: SimRobot) -> int:
    return 2 * robot.n_joints + 3 * len(robot.ee_sites) + 3 + 3 + 1 + 3


def _geom_classes(ngeom: int, floor: np.ndarray, feet: list[np.ndarray]) -> np.ndarray:
    classes = np.zeros(ngeom, dtype=np.int8)
    classes[floor] = -1
    classes[feet[0]] = 1
    classes[feet[1]] = 2
    return classes


def contact_table(robot: SimRobot) -> np.ndarray:
    """(ngeom, ngeom) int8: 1 left foot–floor, 2 right foot–floor, 3 other robot geom–floor,
    0 anything else (robot–robot, floor–floor): the pair kinds :func:`foot_contacts` counts."""
    cls = robot.geom_class
    a, b = cls[:, None], cls[None, :]
    with_floor = (a == -1) ^ (b == -1)
    other = np.maximum(a, b)                 # the robot side of a floor pair
    return np.where(with_floor, np.where(other == 0, 3, other), 0).astype(np.int8)


def foot_contacts(data: mujoco.MjData, robot: SimRobot) -> tuple[np.ndarray, bool]:
    """(left, right) foot-on-floor flags, and whether any non-foot robot geom touches the floor."""
    feet = np.zeros(2, dtype=bool)
    ncon = data.ncon
    if ncon == 0:
        return feet, False
    table = robot.__dict__.get("_contact_table")
    if table is None:
        table = robot.__dict__["_contact_table"] = contact_table(robot)
    geom = data.contact.geom[:ncon]
    kinds = np.bincount(table[geom[:, 0], geom[:, 1]], minlength=4)
    feet[0] = kinds[1] > 0
    feet[1] = kinds[2] > 0
    return feet, bool(kinds[3] > 0)
