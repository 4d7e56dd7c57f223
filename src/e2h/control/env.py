"""The Tien Kung tracking environment (gymnasium API, id ``E2H-TienKung-v0``).

* **Time**: the policy acts at ``1 / (sim_dt · decimation)`` Hz (default 0.005 s × 4 = 50 Hz);
  each action holds for ``decimation`` MuJoCo steps.
* **Action**: 20 numbers in [-1, 1] → PD joint targets of the MJCF's position servos, whose force
  range is each joint's effort limit (MuJoCo clips the torque). ``residual`` (default): target =
  reference joint angles of the next frame + ``action_scale``·a, so a = 0 is the open-loop replay;
  ``absolute``: the joint range mapped onto [-1, 1]. Targets are clipped to the control range.
* **Observation** (float32): root linear velocity in the base frame, now and averaged over the
  last ``velocity_window`` steps; root angular velocity; gravity in the base frame; joint
  positions (minus the default pose) and velocities (×0.1); foot contacts; the previous action;
  then for each offset h in ``ref_horizon`` the reference frame t+h: its joint angles (minus the
  default pose), its root position relative to the robot's (in the robot's heading frame), its
  gravity in its base frame, its heading relative to the robot's (sin, cos), its root velocity in
  its heading frame and its root height. Only reference frames, no clip identity or phase: one
  policy runs clips it never saw.
* **Reset**: reference-state initialisation — a random clip, a random frame (leaving
  ``min_remaining_s``), the reference's qpos/qvel plus ``init_noise``; ``random_start=False``
  starts at frame 0 (evaluation).
* **Termination** (fall, :func:`is_fall`): root below ``fall_height_m`` (or 0.25 m below a
  reference that is itself that low: crawling, sitting), tilted more than ``max_tilt_deg`` from the
  reference orientation, a non-foot robot geom on the floor (unless the reference is low), or the
  root farther than ``max_root_error_m`` from the reference.
  **Truncation**: the end of the clip or ``max_episode_s``.
* **Info**: ``amp_obs`` (the AMP feature pair (s, s′) of the step, for :mod:`e2h.control.amp`),
  the reward terms, the actuator torques and the fall flag (tracking errors are computed by
  :mod:`e2h.control.evaluate`, not on every training step).
* **Randomisation** (``randomization.enabled``): friction, link masses, motor strength, PD gains
  per episode; observation noise; pushes (root velocity kicks) every ``push_interval_s``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from e2h.control import rewards as R
from e2h.control.reference import Reference, annotate, load_references
from e2h.control.robot import (
    SimRobot,
    amp_state,
    amp_state_dim,
    foot_contacts,
    root_rotation,
    yaw_rotation,
)
from e2h.control.settings import DEFAULTS, _merge
from e2h.robot.spec import RobotSpec, tienkung_lite

ENV_ID = "E2H-TienKung-v0"
OBS_VERSION = "tienkung-track-v1"   # bump when the observation layout changes (releases check it)


def stand_reference(robot: SimRobot, dt: float, seconds: float = 4.0) -> Reference:
    """A still reference at the default stand (used when no clip is given)."""
    qpos = robot.default_qpos()
    qpos[2] = robot.model.key_qpos[0, 2] if robot.model.nkey else qpos[2]
    n = int(round(seconds / dt)) + 1
    qpos = np.repeat(qpos[None], n, axis=0)
    qvel = np.zeros((n, robot.model.nv))
    keypoints, feats = annotate(robot, qpos, qvel)
    return Reference(name="stand", keyword="stand", dt=dt, qpos=qpos, qvel=qvel,
                     contacts=np.ones((n, 2), bool), keypoints=keypoints, amp=feats)


def is_fall(data: mujoco.MjData, robot: SimRobot, ref_qpos: np.ndarray,
            cfg: Mapping[str, Any], other_contact: bool | None = None) -> bool:
    """Fall = the root below ``fall_height_m`` (unless the reference itself is that low: then
    0.25 m below the reference), the base tilted more than ``max_tilt_deg`` away from the
    reference's orientation, a non-foot contact with the floor (unless the reference is low too),
    or the root farther than ``max_root_error_m`` from the reference root."""
    rot = root_rotation(data, robot)
    ref_rot = np.empty(9)
    mujoco.mju_quat2Mat(ref_rot, ref_qpos[3:7])
    up, ref_up = rot[:, 2], ref_rot.reshape(3, 3)[:, 2]
    tilt = np.degrees(np.arccos(np.clip(up @ ref_up, -1.0, 1.0)))
    floor = min(float(cfg["fall_height_m"]), float(ref_qpos[2]) - 0.25)
    if other_contact is None:
        _, other_contact = foot_contacts(data, robot)
    low_reference = ref_qpos[2] < cfg["fall_height_m"]
    return bool(data.qpos[2] < floor or tilt > cfg["max_tilt_deg"]
                or (other_contact and not low_reference)
                or np.linalg.norm(data.qpos[0:3] - ref_qpos[0:3]) > cfg["max_root_error_m"])


def observation_dim(n_joints: int, horizon: Sequence[int]) -> int:
    return 3 + 3 + 3 + 3 + n_joints + n_joints + 2 + n_joints + len(horizon) * (n_joints + 12)


def observation_spec(settings: Mapping[str, Any], robot_name: str, n_joints: int) -> dict:
    """What a policy's input and output mean; a release must match it to be used."""
    env = _merge(DEFAULTS["env"], settings.get("env") or {})
    return {"version": OBS_VERSION, "robot": robot_name, "n_joints": n_joints,
            "ref_horizon": list(env["ref_horizon"]), "velocity_window": env["velocity_window"],
            "action_mode": env["action_mode"], "action_scale": env["action_scale"],
            "policy_hz": 1.0 / (env["sim_dt"] * env["decimation"]),
            "obs_dim": observation_dim(n_joints, env["ref_horizon"])}


class TienKungEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, clip_paths: Sequence[str | Path] | None = None,
                 references: Sequence[Reference] | None = None,
                 settings: Mapping[str, Any] | None = None, spec: RobotSpec | None = None,
                 render_mode: str | None = None, randomize: bool | None = None,
                 random_start: bool | None = None, clip_weights: Sequence[float] | None = None,
                 render_size: tuple[int, int] = (240, 320)):
        settings = _merge(DEFAULTS, settings or {})
        self.settings = settings
        env = settings["env"]
        self.cfg = env
        self.reward_cfg = settings["rewards"]
        self.rand_cfg = settings["randomization"]
        self.randomize = bool(self.rand_cfg["enabled"] if randomize is None else randomize)
        self.random_start = bool(env["random_start"] if random_start is None else random_start)
        if env["action_mode"] not in ("residual", "absolute"):
            raise ValueError(f"control.env.action_mode: {env['action_mode']!r} is not "
                             "residual or absolute")
        self.robot = SimRobot.load(spec or tienkung_lite(), float(env["sim_dt"]))
        self.model = self.robot.model
        self.data = mujoco.MjData(self.model)
        self.decimation = int(env["decimation"])
        self.dt = self.robot.sim_dt * self.decimation
        if references is not None:
            self.references = list(references)
        elif clip_paths:
            self.references = load_references(list(clip_paths), self.robot, self.dt)
        else:
            self.references = [stand_reference(self.robot, self.dt)]
        for ref in self.references:
            if abs(ref.dt - self.dt) > 1e-9:
                raise ValueError(f"reference {ref.name} has dt {ref.dt}, env dt is {self.dt}")
        weights = np.ones(len(self.references)) if clip_weights is None else np.asarray(
            clip_weights, float)
        self.clip_p = weights / weights.sum()
        self.horizon = tuple(int(h) for h in env["ref_horizon"])
        n = self.robot.n_joints
        self.default_pose = np.asarray(self.robot.spec.default_pose)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)
        obs_dim = observation_dim(n, self.horizon)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(obs_dim,),
                                                dtype=np.float32)
        self.amp_dim = amp_state_dim(self.robot)
        self.render_mode = render_mode
        self._renderer = None
        self._render_size = render_size
        self._nominal = {
            "friction": self.model.geom_friction[:, 0].copy(),
            "mass": self.model.body_mass.copy(), "inertia": self.model.body_inertia.copy(),
            "forcerange": self.model.actuator_forcerange.copy(),
            "gainprm": self.model.actuator_gainprm[:, 0].copy(),
            "biasprm": self.model.actuator_biasprm[:, 1].copy(),
        }
        self.effort = self.robot.effort
        self.ref: Reference = self.references[0]
        self.t = 0
        self.steps = 0
        self.max_steps = int(round(float(env["max_episode_s"]) / self.dt))
        self.push_every = (int(round(self.rand_cfg["push_interval_s"] / self.dt))
                           if self.rand_cfg["push_interval_s"] else 0)
        self._forced_clip: int | None = None
        self._ref_cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    # --- gymnasium API ------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        rng = self.np_random
        if "clip" in options:
            clip = int(options["clip"])
        elif self._forced_clip is not None:
            clip = self._forced_clip
        else:
            clip = int(rng.choice(len(self.references), p=self.clip_p))
        self.ref = self.references[clip]
        if "frame" in options:
            start = int(options["frame"])
        elif self.random_start:
            last = max(0, self.ref.n_frames - 1 - int(round(self.cfg["min_remaining_s"]
                                                            / self.dt)))
            start = int(rng.integers(0, last + 1))
        else:
            start = 0
        self.t = start
        self.steps = 0
        if self.randomize:
            self._randomize_model(rng)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.ref.qpos[start]
        self.data.qvel[:] = self.ref.qvel[start]
        noise = float(options.get("init_noise", self.cfg["init_noise"]))
        if noise > 0:
            self.data.qpos[self.robot.joint_qpos] += rng.normal(0, noise, self.robot.n_joints)
            self.data.qvel[self.robot.joint_dof] += rng.normal(0, noise, self.robot.n_joints)
        jq = self.robot.joint_qpos
        self.data.qpos[jq] = np.clip(self.data.qpos[jq], self.robot.joint_low,
                                     self.robot.joint_high)
        self.data.ctrl[self.robot.actuator_ids] = self.data.qpos[jq]
        mujoco.mj_forward(self.model, self.data)
        self.prev_action = np.zeros(self.robot.n_joints)
        self.prev_qd = self.data.qvel[self.robot.joint_dof].copy()
        rot = root_rotation(self.data, self.robot)
        lin = rot.T @ self.data.qvel[0:3]
        self.vel_hist = np.repeat(lin[None], int(self.cfg["velocity_window"]), axis=0)
        self.vel_idx = 0
        self.amp_prev = amp_state(self.data, self.robot)
        self.contacts, _ = foot_contacts(self.data, self.robot)
        return self._observation(), {"clip": self.ref.name, "frame": start}

    def step(self, action):
        action = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        target = self._targets(action)
        self.data.ctrl[self.robot.actuator_ids] = target
        if self.randomize and self.push_every and self.steps and self.steps % self.push_every == 0:
            kick = self.np_random.uniform(-1, 1, 2) * float(self.rand_cfg["push_velocity"])
            self.data.qvel[0:2] += kick
        for _ in range(self.decimation):
            mujoco.mj_step(self.model, self.data)
        mujoco.mj_kinematics(self.model, self.data)
        self.t = min(self.t + 1, self.ref.n_frames - 1)
        self.steps += 1
        data, robot, ref, t = self.data, self.robot, self.ref, self.t
        q = data.qpos[robot.joint_qpos]
        qd = data.qvel[robot.joint_dof]
        qdd = (qd - self.prev_qd) / self.dt
        torque = data.actuator_force[robot.actuator_ids].copy()
        keypoints = data.site_xpos[robot.keypoint_sites]
        root = data.qpos[0:3]
        scales = self.reward_cfg["scales"]
        terms = R.tracking_terms(q, ref.qpos[t, robot.joint_qpos], qd, ref.qvel[t, robot.joint_dof],
                                 keypoints, ref.keypoints[t], root, ref.qpos[t, 0:3],
                                 data.qpos[3:7], ref.qpos[t, 3:7], scales)
        terms |= R.regulariser_terms(action, self.prev_action, qd, qdd, torque, self.effort, scales)
        reward = R.weighted_sum(terms, self.reward_cfg["weights"])
        self.contacts, other_contact = foot_contacts(data, robot)
        rot = root_rotation(data, robot)
        fell = is_fall(data, robot, ref.qpos[t], self.cfg, other_contact)
        truncated = bool(not fell and (t >= ref.n_frames - 1 or self.steps >= self.max_steps))
        amp_now = amp_state(data, robot)
        info = {
            "amp_obs": np.concatenate([self.amp_prev, amp_now]),
            "terms": terms, "torque": torque, "clip": ref.name, "frame": t, "fell": fell,
        }
        self.amp_prev = amp_now
        self.prev_action = action
        self.prev_qd = qd.copy()
        self.vel_idx = (self.vel_idx + 1) % len(self.vel_hist)
        self.vel_hist[self.vel_idx] = rot.T @ data.qvel[0:3]
        return self._observation(), reward, fell, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            height, width = self._render_size
            self._renderer = mujoco.Renderer(self.model, height=height, width=width)
        camera = "track" if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA,
                                              "track") >= 0 else -1
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --- helpers ------------------------------------------------------------------------------
    def _targets(self, action: np.ndarray) -> np.ndarray:
        lo, hi = self.robot.ctrl_low, self.robot.ctrl_high
        if self.cfg["action_mode"] == "residual":
            nxt = min(self.t + 1, self.ref.n_frames - 1)
            target = self.ref.qpos[nxt, self.robot.joint_qpos] + float(
                self.cfg["action_scale"]) * action
        else:
            target = lo + 0.5 * (action + 1.0) * (hi - lo)
        return np.clip(target, lo, hi)

    def _observation(self) -> np.ndarray:
        data, robot, ref = self.data, self.robot, self.ref
        rot = root_rotation(data, robot)
        heading = yaw_rotation(rot)
        lin = rot.T @ data.qvel[0:3]
        parts = [lin, self.vel_hist.mean(axis=0), data.qvel[3:6],
                 rot.T @ np.array([0.0, 0.0, -1.0]),
                 data.qpos[robot.joint_qpos] - self.default_pose,
                 0.1 * data.qvel[robot.joint_dof], self.contacts.astype(float), self.prev_action]
        yaw = np.arctan2(rot[1, 0], rot[0, 0])
        static, ryaws = self._ref_static(ref)
        n = robot.n_joints
        for h in self.horizon:
            k = min(self.t + h, ref.n_frames - 1)
            parts += [static[k, :n], heading.T @ (ref.qpos[k, 0:3] - data.qpos[0:3]),
                      static[k, n:n + 3], [np.sin(ryaws[k] - yaw), np.cos(ryaws[k] - yaw)],
                      static[k, n + 3:]]
        obs = np.concatenate(parts).astype(np.float32)
        if self.randomize and self.rand_cfg["obs_noise"]:
            obs += self.np_random.normal(0, float(self.rand_cfg["obs_noise"]),
                                         obs.shape).astype(np.float32)
        return obs

    def _ref_static(self, ref: Reference) -> tuple[np.ndarray, np.ndarray]:
        """Per-frame observation parts that depend on the reference alone (cached): joints minus
        the default pose, gravity in its base frame, root velocity in its heading frame, root
        height; and its heading angle."""
        cached = self._ref_cache.get(id(ref))
        if cached is not None:
            return cached
        rot = np.empty((ref.n_frames, 9))
        for k in range(ref.n_frames):
            mujoco.mju_quat2Mat(rot[k], ref.qpos[k, 3:7])
        rot = rot.reshape(-1, 3, 3)
        yaw = np.arctan2(rot[:, 1, 0], rot[:, 0, 0])
        c, s = np.cos(yaw), np.sin(yaw)
        vel = ref.qvel[:, 0:3]
        heading_vel = np.stack([c * vel[:, 0] + s * vel[:, 1], -s * vel[:, 0] + c * vel[:, 1],
                                vel[:, 2]], axis=1)
        gravity = -rot[:, 2, :]          # R^T (0, 0, -1) = minus the third row of R
        static = np.concatenate([ref.qpos[:, self.robot.joint_qpos] - self.default_pose, gravity,
                                 heading_vel, ref.qpos[:, 2:3]], axis=1)
        self._ref_cache[id(ref)] = (static, yaw)
        return static, yaw

    def _randomize_model(self, rng: np.random.Generator) -> None:
        cfg, nom, m = self.rand_cfg, self._nominal, self.model
        m.geom_friction[:, 0] = nom["friction"] * rng.uniform(*cfg["friction"])
        scale = rng.uniform(*cfg["mass_scale"], size=m.nbody)
        m.body_mass[:] = nom["mass"] * scale
        m.body_inertia[:] = nom["inertia"] * scale[:, None]
        m.actuator_forcerange[:] = nom["forcerange"] * rng.uniform(*cfg["motor_strength"],
                                                                   size=(m.nu, 1))
        kp = rng.uniform(*cfg["kp_scale"], size=m.nu)
        m.actuator_gainprm[:, 0] = nom["gainprm"] * kp
        m.actuator_biasprm[:, 1] = nom["biasprm"] * kp
        self.effort = np.abs(m.actuator_forcerange[self.robot.actuator_ids]).max(axis=1)


def register() -> None:
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="e2h.control.env:TienKungEnv")


register()
