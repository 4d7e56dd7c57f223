"""The one robot model: the MuJoCo scene of a :class:`~e2h.robot.spec.RobotSpec` with the indices
every stage needs (joint addresses and limits, actuators, keypoint / sole / hip sites, foot and
floor geoms).

Retargeting (IK), the physics check, the control env, the motion judge and the closed loop all
load the robot through :meth:`RobotModel.load`, so there is one place that turns names into
MuJoCo indices. Conventions (MuJoCo): ``qpos`` = root position (world, m), root quaternion wxyz,
joints in spec order (rad); ``qvel`` = root linear velocity (world), root angular velocity
(root frame), joint velocities (rad/s).

One model per user: the control env's randomisation edits its own copy's ``MjModel``, and
:meth:`forward` writes into the model's scratch ``data``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from e2h.robot.spec import RobotSpec

SIDES = ("left", "right")
# Keypoints whose base-frame positions the AMP features carry (the end effectors).
END_EFFECTOR_KEYPOINTS = ("left_wrist", "right_wrist", "left_ankle", "right_ankle")
# Joint velocity limits (rad/s) of the Tien Kung URDF by joint-name pattern; 10 otherwise.
VELOCITY_LIMITS_BY_PATTERN = {"hip_roll": 12.0, "hip_yaw": 14.0, "hip_pitch": 12.0, "knee": 12.0,
                              "ankle": 7.8, "shoulder": 7.8, "elbow": 7.8}
DEFAULT_VELOCITY_LIMIT = 10.0


@dataclass
class RobotModel:
    """A robot's MuJoCo model (its scene: robot + floor) and the indices derived from its spec.

    Arrays over joints are in ``spec.joints`` order; over keypoints in ``keypoint_names`` order.
    """

    spec: RobotSpec
    model: mujoco.MjModel
    data: mujoco.MjData            # scratch state of :meth:`forward`
    root_body: int
    joint_qpos: np.ndarray         # (n,) qpos addresses of spec.joints
    joint_dof: np.ndarray          # (n,) dof addresses
    joint_low: np.ndarray          # (n,) rad
    joint_high: np.ndarray         # (n,) rad
    velocity_limit: np.ndarray     # (n,) rad/s
    actuator_ids: np.ndarray       # (n,) actuator driving each joint
    ctrl_low: np.ndarray           # (n,) control range (joint range where unlimited)
    ctrl_high: np.ndarray
    effort: np.ndarray             # (n,) |force| limit of each actuator (N·m; inf if unlimited)
    keypoint_names: tuple[str, ...]
    keypoint_sites: np.ndarray     # (K,) sites of spec.keypoints
    ee_sites: np.ndarray           # (4,) hands and ankles
    sole_sites: dict[str, np.ndarray]   # side → sole corner sites
    hip_sites: dict[str, int]      # side → hip joint centre site
    foot_geoms: tuple[np.ndarray, np.ndarray]   # geoms of the left / right foot bodies
    floor_geoms: np.ndarray        # geoms not on the robot (floor)
    robot_geoms: np.ndarray
    geom_class: np.ndarray         # (ngeom,) -1 floor, 0 other robot geom, 1 left, 2 right foot

    @classmethod
    def load(cls, spec: RobotSpec, sim_dt: float | None = None) -> RobotModel:
        """Load ``spec.scene_path``; ``sim_dt`` (s) sets the simulation time step.

        Raises:
            ValueError: a joint, actuator or site the spec names is not in the model.
        """
        model = mujoco.MjModel.from_xml_path(str(spec.scene_path))
        if sim_dt is not None:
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
        jrange = model.jnt_range[joint_ids]
        ctrl = model.actuator_ctrlrange[actuators].copy()
        limited = model.actuator_ctrllimited[actuators].astype(bool)
        ctrl[~limited] = jrange[~limited]
        force = np.abs(model.actuator_forcerange[actuators]).max(axis=1)
        force = np.where(model.actuator_forcelimited[actuators].astype(bool), force, np.inf)
        names = tuple(spec.keypoints)
        root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, spec.root_body)
        robot_bodies = _subtree(model, root)
        geom_body = model.geom_bodyid
        floor = np.flatnonzero(~np.isin(geom_body, robot_bodies))
        feet = [np.flatnonzero(geom_body == model.site_bodyid[_site(model, spec.sole_sites[s][0])])
                for s in SIDES]
        hip_names = spec.extra.get("hip_sites", {})
        return cls(
            spec=spec, model=model, data=mujoco.MjData(model), root_body=root,
            joint_qpos=model.jnt_qposadr[joint_ids].copy(),
            joint_dof=model.jnt_dofadr[joint_ids].copy(),
            joint_low=jrange[:, 0].copy(), joint_high=jrange[:, 1].copy(),
            velocity_limit=velocity_limits(spec), actuator_ids=actuators,
            ctrl_low=ctrl[:, 0].copy(), ctrl_high=ctrl[:, 1].copy(), effort=force,
            keypoint_names=names,
            keypoint_sites=np.array([_site(model, spec.keypoints[n]) for n in names]),
            ee_sites=np.array([_site(model, spec.keypoints[n]) for n in END_EFFECTOR_KEYPOINTS]),
            sole_sites={s: np.array([_site(model, n) for n in spec.sole_sites[s]]) for s in SIDES},
            hip_sites={s: _site(model, hip_names.get(s, f"kp_{s}_hip")) for s in SIDES},
            foot_geoms=(feet[0], feet[1]), floor_geoms=floor,
            robot_geoms=np.flatnonzero(np.isin(geom_body, robot_bodies)),
            geom_class=_geom_classes(model.ngeom, floor, feet))

    @property
    def n_joints(self) -> int:
        return len(self.joint_qpos)

    @property
    def sim_dt(self) -> float:
        return float(self.model.opt.timestep)

    def servo_gains(self) -> tuple[np.ndarray, np.ndarray]:
        """(k_p, k_v) (n,) of the position servos in joint order (force = k_p (target − q) −
        k_v q̇): the servo target that makes a joint torque τ is ``q + (τ + k_v q̇) / k_p``."""
        act = self.actuator_ids
        return (self.model.actuator_gainprm[act, 0].copy(),
                -self.model.actuator_biasprm[act, 2].copy())

    def default_qpos(self) -> np.ndarray:
        """qpos (nq,) of the nominal stand: the model's qpos0 with ``spec.default_pose``."""
        qpos = self.model.qpos0.copy()
        qpos[self.joint_qpos] = self.spec.default_pose
        return qpos

    def forward(self, qpos: np.ndarray) -> mujoco.MjData:
        """Kinematics of ``qpos`` (nq,) into the scratch :attr:`data` (returned)."""
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self.data)
        return self.data


def velocity_limits(spec: RobotSpec) -> np.ndarray:
    """Joint velocity limits (rad/s, joints order): ``spec.extra["velocity_limits"]`` by joint
    name, else the Tien Kung URDF value by joint-name pattern, else 10."""
    given = spec.extra.get("velocity_limits", {})
    return np.array([given.get(j, next((v for k, v in VELOCITY_LIMITS_BY_PATTERN.items()
                                        if k in j), DEFAULT_VELOCITY_LIMIT))
                     for j in spec.joints], dtype=float)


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


def _geom_classes(ngeom: int, floor: np.ndarray, feet: list[np.ndarray]) -> np.ndarray:
    classes = np.zeros(ngeom, dtype=np.int8)
    classes[floor] = -1
    classes[feet[0]] = 1
    classes[feet[1]] = 2
    return classes
