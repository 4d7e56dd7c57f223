"""The Tien Kung tracking environment (gymnasium API, id ``E2H-TienKung-v0``).

* **Time**: the policy acts at ``1 / (sim_dt · decimation)`` Hz (default 0.005 s × 4 = 50 Hz);
  each action holds for ``decimation`` MuJoCo steps.
* **Action**: 20 numbers in [-1, 1] → PD joint targets of the MJCF's position servos, whose force
  range is each joint's effort limit (MuJoCo clips the torque). ``residual`` (default): target =
  reference joint angles of the next frame + ``action_scale``·a, so a = 0 is the open-loop replay;
  ``absolute``: the joint range mapped onto [-1, 1]. Targets are clipped to the control range.
* **Observation** (float32, layout in :mod:`e2h.control.observation`): root linear velocity in the
  base frame, now and averaged over the last ``velocity_window`` steps; root angular velocity;
  gravity in the base frame; joint positions (minus the default pose) and velocities (×0.1); foot
  contacts; the previous action; then for each offset h in ``ref_horizon`` the reference frame
  t+h: its joint angles (minus the default pose), its root position relative to the robot's (in
  the robot's heading frame), its gravity in its base frame, its heading relative to the robot's
  (sin, cos), its root velocity in its heading frame and its root height. Only reference frames,
  no clip identity or phase: one policy runs clips it never saw.
* **Reset**: reference-state initialisation — a random clip, a random frame (leaving
  ``min_remaining_s``), the reference's qpos/qvel plus ``init_noise``; ``random_start=False``
  starts at frame 0 (evaluation).
* **Termination** (fall, :mod:`e2h.control.falls`): root below ``fall_height_m`` (or 0.25 m below
  a reference that is itself that low: crawling, sitting), tilted more than ``max_tilt_deg`` from
  the reference orientation, a non-foot robot geom on the floor (unless the reference is low), or
  the root farther than ``max_root_error_m`` from the reference.
  **Truncation**: the end of the clip or ``max_episode_s``.
* **Info**: ``amp_obs`` (the AMP feature pair (s, s′) of the step, for :mod:`e2h.control.amp`),
  the reward terms, the actuator torques and the fall flag (tracking errors are computed by
  :mod:`e2h.control.evaluate`, not on every training step).
* **Randomisation** (``randomization.enabled``): friction, link masses, motor strength, PD gains
  per episode; observation noise; pushes (root velocity kicks) every ``push_interval_s``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from e2h.control import rewards as R
from e2h.control.falls import fell_on_rows
from e2h.control.observation import ReferenceRows, observation_dim, reference_rows
from e2h.control.reference import Reference, load_references, stand_reference
from e2h.control.settings import ControlSettings
from e2h.control.state import amp_state, amp_state_dim, foot_contacts, root_rotation
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec, tienkung_lite

ENV_ID = "E2H-TienKung-v0"


class TienKungEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, clip_paths: Sequence[str | Path] | None = None,
                 references: Sequence[Reference] | None = None,
                 settings: ControlSettings | None = None, spec: RobotSpec | None = None,
                 render_mode: str | None = None, randomize: bool | None = None,
                 random_start: bool | None = None, clip_weights: Sequence[float] | None = None,
                 render_size: tuple[int, int] = (240, 320)):
        settings = settings if settings is not None else ControlSettings()
        self.settings = settings
        env = settings.env
        self.env_settings = env
        self.rewards = settings.rewards
        self.randomization = settings.randomization
        self.randomize = bool(self.randomization.enabled if randomize is None else randomize)
        self.random_start = bool(env.random_start if random_start is None else random_start)
        if env.action_mode not in ("residual", "absolute"):
            raise ValueError(f"control.env.action_mode: {env.action_mode!r} is not "
                             "residual or absolute")
        self.robot = RobotModel.load(spec or tienkung_lite(), float(env.sim_dt))
        self.model = self.robot.model
        self.data = mujoco.MjData(self.model)
        self.decimation = int(env.decimation)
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
        self.horizon = tuple(int(h) for h in env.ref_horizon)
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
        self.max_steps = int(round(float(env.max_episode_s) / self.dt))
        self.push_every = (int(round(self.randomization.push_interval_s / self.dt))
                           if self.randomization.push_interval_s else 0)
        self._forced_clip: int | None = None
        self._rows_cache: dict[int, ReferenceRows] = {}
        # index views used on every step (slices where the model's addresses are contiguous)
        self._jq = _as_index(self.robot.joint_qpos)
        self._jd = _as_index(self.robot.joint_dof)
        self._act = _as_index(self.robot.actuator_ids)
        self._kp_sites = self.robot.keypoint_sites
        self._n_kp = len(self.robot.keypoint_sites)
        self._root_body = self.robot.root_body
        self._scales = self.rewards.scales
        R.weighted_sum(dict.fromkeys(R.TERMS, 0.0), self.rewards.weights)  # unknown names
        self._weights = [(k, float(self.rewards.weights.get(k, 0.0))) for k in R.TERMS]
        self._action_scale = float(env.action_scale)
        self._horizon = np.asarray(self.horizon, dtype=int)
        # views into MjData (its buffers live as long as it does; mj_resetData keeps them)
        d = self.data
        self._qpos, self._qvel, self._ctrl_all = d.qpos, d.qvel, d.ctrl
        self._ctrl = d.ctrl[self._act] if isinstance(self._act, slice) else _IndexedView(
            d.ctrl, self._act)
        self._force, self._site_xpos = d.actuator_force, d.site_xpos
        self._root_pos, self._root_quat = d.qpos[0:3], d.qpos[3:7]
        self._v_lin, self._v_ang = d.qvel[0:3], d.qvel[3:6]
        self._rot = d.xmat[self.robot.root_body].reshape(3, 3)
        self._root_xpos = d.xpos[self.robot.root_body]
        self._ee_sites = self.robot.ee_sites
        self._amp_ee_end = 2 * n + 3 * len(self.robot.ee_sites)
        self._obs = np.zeros(obs_dim)
        self._obs_ref = self._obs[14 + 3 * n:].reshape(len(self.horizon), n + 12)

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
            last = max(0, self.ref.n_frames - 1 - int(round(self.env_settings.min_remaining_s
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
        noise = float(options.get("init_noise", self.env_settings.init_noise))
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
        self.vel_hist = np.repeat(lin[None], int(self.env_settings.velocity_window), axis=0)
        self.vel_idx = 0
        self.amp_prev = amp_state(self.data, self.robot)
        self.contacts, _ = foot_contacts(self.data, self.robot)
        return self._observation(), {"clip": self.ref.name, "frame": start}

    def step(self, action):
        action = np.minimum(np.maximum(np.asarray(action, dtype=float), -1.0), 1.0)
        data = self.data
        c = self._arrays(self.ref)
        self._ctrl[:] = self._targets(action)
        if self.randomize and self.push_every and self.steps and self.steps % self.push_every == 0:
            kick = self.np_random.uniform(-1, 1, 2) * float(self.randomization.push_velocity)
            data.qvel[0:2] += kick
        mujoco.mj_step(self.model, data, nstep=self.decimation)
        mujoco.mj_kinematics(self.model, data)
        self.t = t = min(self.t + 1, c.n - 1)
        self.steps += 1
        qpos, qvel = self._qpos, self._qvel
        q = qpos[self._jq]
        qd = qvel[self._jd].copy()
        qdd = (qd - self.prev_qd) / self.dt
        torque = self._force[self._act].copy()
        root = self._root_pos
        rot = self._rot
        # tracking terms (rewards.tracking_terms, on the cached reference rows)
        sc = self._scales
        dq = q - c.q[t]
        dqd = qd - c.qd[t]
        kp = (self._site_xpos[self._kp_sites] - root).ravel() - c.kp_flat[t]
        droot = root - c.root[t]
        angle = 2.0 * math.acos(min(1.0, abs(self._root_quat @ c.quat[t])))
        da = action - self.prev_action
        tau = torque / self.effort
        terms = {
            "joint_pos": math.exp(-sc["joint_pos"] * (dq @ dq)),
            "joint_vel": math.exp(-sc["joint_vel"] * (dqd @ dqd)),
            "keypoints": math.exp(-sc["keypoints"] * (kp @ kp) / self._n_kp),
            "root": math.exp(-sc["root"] * ((droot @ droot) + 0.1 * angle ** 2)),
            # regularisers (rewards.regulariser_terms)
            "action_rate": math.exp(-sc["action_rate"] * math.sqrt(da @ da)),
            "joint_vel_reg": math.exp(-sc["joint_vel_reg"] * (qd @ qd)),
            "joint_acc": math.exp(-sc["joint_acc"] * (qdd @ qdd)),
            "torque": math.exp(-sc["torque"] * math.sqrt(tau @ tau)),
        }
        reward = float(sum(w * terms[k] for k, w in self._weights))
        self.contacts, other_contact = foot_contacts(data, self.robot)
        fell = fell_on_rows(self._qpos, rot, c, t, other_contact, self.env_settings)
        truncated = bool(not fell and (t >= c.n - 1 or self.steps >= self.max_steps))
        lin = rot.T @ self._v_lin                  # base-frame root velocity, used three times
        amp_now = self._amp(q, qd, lin)
        info = {
            "amp_obs": np.concatenate([self.amp_prev, amp_now]),
            "terms": terms, "torque": torque, "clip": self.ref.name, "frame": t, "fell": fell,
        }
        self.amp_prev = amp_now
        self.prev_action = action
        self.prev_qd = qd
        self.vel_idx = (self.vel_idx + 1) % len(self.vel_hist)
        self.vel_hist[self.vel_idx] = lin
        return self._observation(rot, lin, q, qd), reward, fell, truncated, info

    def _amp(self, q: np.ndarray, qd: np.ndarray, lin: np.ndarray) -> np.ndarray:
        """:func:`e2h.control.state.amp_state` from the quantities the step has already."""
        n, e, rot = self.robot.n_joints, self._amp_ee_end, self._rot
        out = np.empty(self.amp_dim, dtype=np.float32)
        out[0:n] = q
        out[n:2 * n] = qd
        out[2 * n:e] = ((self._site_xpos[self._ee_sites] - self._root_xpos) @ rot).ravel()
        out[e:e + 3] = lin
        out[e + 3:e + 6] = self._v_ang
        out[e + 6] = self._root_xpos[2]
        out[e + 7:e + 10] = -rot[2]           # R^T (0, 0, -1)
        return out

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
        if self.env_settings.action_mode == "residual":
            c = self._arrays(self.ref)
            nxt = min(self.t + 1, c.n - 1)
            target = c.q[nxt] + self._action_scale * action
        else:
            target = lo + 0.5 * (action + 1.0) * (hi - lo)
        return np.minimum(np.maximum(target, lo), hi)

    def _observation(self, rot: np.ndarray | None = None, lin: np.ndarray | None = None,
                     q: np.ndarray | None = None, qd: np.ndarray | None = None) -> np.ndarray:
        """The observation (float32, see the module docstring); the step passes the root
        rotation, base-frame velocity and joint positions/velocities it has computed."""
        data, robot = self.data, self.robot
        if rot is None:
            rot = root_rotation(data, robot)
        if lin is None:
            lin = rot.T @ data.qvel[0:3]
        if q is None:
            q, qd = data.qpos[self._jq], data.qvel[self._jd]
        c = self._arrays(self.ref)
        yaw = math.atan2(rot[1, 0], rot[0, 0])
        cy, sy = math.cos(yaw), math.sin(yaw)
        obs, n = self._obs, robot.n_joints
        obs[0:3] = lin
        obs[3:6] = self.vel_hist.sum(axis=0) / len(self.vel_hist)
        obs[6:9] = self._v_ang
        obs[9:12] = -rot[2]                       # R^T (0, 0, -1)
        obs[12:12 + n] = q - self.default_pose
        obs[12 + n:12 + 2 * n] = 0.1 * qd
        obs[12 + 2 * n:14 + 2 * n] = self.contacts
        obs[14 + 2 * n:14 + 3 * n] = self.prev_action
        ks = np.minimum(self.t + self._horizon, c.n - 1)
        rel = c.root[ks] - self._root_pos                               # (H, 3) world
        block = self._obs_ref                                            # (H, n + 12) view
        block[:] = c.block[ks]           # joints, gravity, velocity, height (zeros elsewhere)
        block[:, n] = cy * rel[:, 0] + sy * rel[:, 1]                    # root, heading frame
        block[:, n + 1] = -sy * rel[:, 0] + cy * rel[:, 1]
        block[:, n + 2] = rel[:, 2]
        dyaw = c.yaw[ks] - yaw
        block[:, n + 6] = np.sin(dyaw)
        block[:, n + 7] = np.cos(dyaw)
        out = obs.astype(np.float32)
        if self.randomize and self.randomization.obs_noise:
            out += self.np_random.normal(0, float(self.randomization.obs_noise),
                                         out.shape).astype(np.float32)
        return out

    def _arrays(self, ref: Reference) -> ReferenceRows:
        """The per-frame reference rows the step reads (cached per reference)."""
        cached = self._rows_cache.get(id(ref))
        if cached is not None and cached.ref is ref:
            return cached
        cached = reference_rows(ref, self.robot, self.default_pose)
        self._rows_cache[id(ref)] = cached
        return cached

    def _randomize_model(self, rng: np.random.Generator) -> None:
        cfg, nom, m = self.randomization, self._nominal, self.model
        m.geom_friction[:, 0] = nom["friction"] * rng.uniform(*cfg.friction)
        scale = rng.uniform(*cfg.mass_scale, size=m.nbody)
        m.body_mass[:] = nom["mass"] * scale
        m.body_inertia[:] = nom["inertia"] * scale[:, None]
        m.actuator_forcerange[:] = nom["forcerange"] * rng.uniform(*cfg.motor_strength,
                                                                   size=(m.nu, 1))
        kp = rng.uniform(*cfg.kp_scale, size=m.nu)
        m.actuator_gainprm[:, 0] = nom["gainprm"] * kp
        m.actuator_biasprm[:, 1] = nom["biasprm"] * kp
        self.effort = np.abs(m.actuator_forcerange[self.robot.actuator_ids]).max(axis=1)


class _IndexedView:
    """``view[:] = x`` writes ``x`` into ``array[index]`` (a fancy index has no numpy view)."""

    def __init__(self, array: np.ndarray, index: np.ndarray):
        self.array, self.index = array, index

    def __setitem__(self, key, value) -> None:
        self.array[self.index] = value


def _as_index(idx: np.ndarray) -> slice | np.ndarray:
    """A slice when ``idx`` is a run of consecutive integers (a view instead of a copy)."""
    idx = np.asarray(idx, dtype=int)
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


def register() -> None:
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="e2h.control.env:TienKungEnv")


register()
