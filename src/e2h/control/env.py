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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from e2h.control import rewards as R
from e2h.control.observation import ReferenceRows, observation_dim, reference_rows
from e2h.control.reference import Reference, load_references, stand_reference
from e2h.control.settings import ControlSettings, EnvSettings
from e2h.control.state import amp_state_dim, contact_table
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec, tienkung_lite

ENV_ID = "E2H-TienKung-v0"
_STEP_TERMS = ("joint_pos", "joint_vel", "keypoints", "root", "action_rate", "joint_vel_reg",
               "joint_acc", "torque")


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
        self._init_step_buffers()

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
        qpos, qvel = self._qpos, self._qvel           # views; slices where contiguous
        jq, jd = self._jq, self._jd
        qpos[:] = self.ref.qpos[start]
        qvel[:] = self.ref.qvel[start]
        noise = float(options.get("init_noise", self.env_settings.init_noise))
        if noise > 0:
            qpos[jq] += rng.normal(0, noise, self.robot.n_joints)
            qvel[jd] += rng.normal(0, noise, self.robot.n_joints)
        qpos[jq] = np.clip(qpos[jq], self.robot.joint_low, self.robot.joint_high)
        self._ctrl[:] = qpos[jq]
        mujoco.mj_forward(self.model, self.data)
        self.prev_action = np.zeros(self.robot.n_joints)
        self.prev_qd = qvel[jd].copy()
        np.matmul(self._rotT, self._v_lin, out=self._lin)      # base-frame root velocity
        np.negative(self._rot_z, out=self._grav)               # R^T (0, 0, -1)
        # the last velocity_window base-frame velocities (a ring of Python float triples)
        self.vel_hist = [tuple(self._lin.tolist())] * int(self.env_settings.velocity_window)
        self.vel_idx = 0
        q = qpos[jq]
        qd = qvel[jd]
        self._site_xpos.take(self._kp_sites, axis=0, out=self._kp_rel)
        np.subtract(self._kp_rel, self._root_pos, out=self._kp_rel)
        self.amp_prev = self._amp(q, qd, self._kp_rel)            # = state.amp_state(data)
        self.contacts, _ = self._foot_contacts()
        return (self._fill_observation(q, qd, self._step_rows(self.ref)),
                {"clip": self.ref.name, "frame": start})

    def step(self, action):
        # ``np.maximum(…, dtype=float)`` casts first, as ``np.asarray(action, float)`` did
        action = np.maximum(action, self._minus_one, dtype=float)
        np.minimum(action, self._plus_one, out=action)
        data = self.data
        sr = self._sr
        if sr.rows.ref is not self.ref:
            sr = self._step_rows(self.ref)
        c = sr.rows
        self._set_targets(action, sr)
        if self.randomize and self.push_every and self.steps and self.steps % self.push_every == 0:
            kick = self.np_random.uniform(-1, 1, 2) * float(self.randomization.push_velocity)
            data.qvel[0:2] += kick
        mujoco.mj_step(self.model, data, nstep=self.decimation)
        mujoco.mj_kinematics(self.model, data)
        self.t = t = min(self.t + 1, c.n - 1)
        self.steps += 1
        qpos, qvel = self._qpos, self._qvel
        jq, jd = self._jq, self._jd
        q = qpos[jq] if self._joint_views is None else self._joint_views[0]
        qd = (qvel[jd] if self._joint_views is None else self._joint_views[1]).copy()
        qdd = qd - self.prev_qd
        qdd /= self._dt_n
        torque = (self._force[self._act] if self._force_act is None else self._force_act).copy()
        # tracking terms (rewards.tracking_terms, on the cached reference rows): the joint,
        # joint-velocity and root errors are slices of one qpos / qvel difference
        dqpos, dqvel = self._dqpos, self._dqvel
        np.subtract(qpos, sr.qpos_rows[t], out=dqpos)
        np.subtract(qvel, sr.qvel_rows[t], out=dqvel)
        if self._joint_views is None:
            dq, dqd = dqpos[jq], dqvel[jd]
        else:
            dq, dqd = self._joint_views[2], self._joint_views[3]
        droot = self._droot
        kp, kp_flat, kp_rel = self._kp, self._kp_flat, self._kp_rel
        self._site_xpos.take(self._kp_sites, axis=0, out=kp_rel)
        np.subtract(kp_rel, self._root_pos, out=kp_rel)        # keypoints relative to the root
        np.subtract(kp_rel, sr.kp_rows[t], out=kp)
        angle = 2.0 * math.acos(min(1.0, abs(float(self._root_quat.dot(sr.quat_rows[t])))))
        da = action - self.prev_action
        tau = torque / self.effort
        k = self._neg_scales
        root_sq = float(droot.dot(droot))
        terms = {
            "joint_pos": math.exp(k[0] * float(dq.dot(dq))),
            "joint_vel": math.exp(k[1] * float(dqd.dot(dqd))),
            "keypoints": math.exp(k[2] * float(kp_flat.dot(kp_flat)) / self._n_kp),
            "root": math.exp(k[3] * (root_sq + 0.1 * angle ** 2)),
            # regularisers (rewards.regulariser_terms)
            "action_rate": math.exp(k[4] * math.sqrt(da.dot(da))),
            "joint_vel_reg": math.exp(k[5] * float(qd.dot(qd))),
            "joint_acc": math.exp(k[6] * float(qdd.dot(qdd))),
            "torque": math.exp(k[7] * math.sqrt(tau.dot(tau))),
        }
        w = self._weight_values
        v = tuple(terms.values())
        reward = float(sum((w[0] * v[0], w[1] * v[1], w[2] * v[2], w[3] * v[3], w[4] * v[4],
                            w[5] * v[5], w[6] * v[6], w[7] * v[7])))
        self.contacts, other_contact = self._foot_contacts()
        # falls.fell_on_rows, with the root distance of the reward's root term
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(self._rot_up.dot(sr.up_rows[t]))))))
        env = self.env_settings
        root_xyz = self._root_pos.tolist()
        fell = bool(root_xyz[2] < sr.floor[t] or tilt > env.max_tilt_deg
                    or (other_contact and not sr.low[t])
                    or math.sqrt(root_sq) > env.max_root_error_m)
        truncated = bool(not fell and (t >= c.n - 1 or self.steps >= self.max_steps))
        lin = self._lin                    # base-frame root velocity, used three times
        np.matmul(self._rotT, self._v_lin, out=lin)
        np.negative(self._rot_z, out=self._grav)       # R^T (0, 0, -1)
        amp_now = self._amp(q, qd, kp_rel)
        info = {
            "amp_obs": np.concatenate((self.amp_prev, amp_now)),
            "terms": terms, "torque": torque, "clip": self.ref.name, "frame": t, "fell": fell,
        }
        self.amp_prev = amp_now
        self.prev_action = action
        self.prev_qd = qd
        self.vel_idx = (self.vel_idx + 1) % len(self.vel_hist)
        self.vel_hist[self.vel_idx] = lin.tolist()
        return self._fill_observation(q, qd, sr, root_xyz), reward, fell, truncated, info

    def _amp(self, q: np.ndarray, qd: np.ndarray, kp_rel: np.ndarray) -> np.ndarray:
        """:func:`e2h.control.state.amp_state` from the quantities the step has already (the
        base-frame velocity and gravity in ``_lin`` and ``_grav``, the keypoints relative to
        the root ``kp_rel``)."""
        ee = self._ee
        if self._ee_in_kp is not None:    # the end effectors are keypoints: their rows
            kp_rel.take(self._ee_in_kp, axis=0, out=ee)
        else:
            self._site_xpos.take(self._ee_sites, axis=0, out=ee)
            np.subtract(ee, self._root_xpos, out=ee)
        np.matmul(ee, self._rot, out=self._ee_base)
        return np.concatenate((q, qd, self._ee_base_flat, self._lin, self._v_ang,
                               self._root_height, self._grav), dtype=np.float32)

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
    def _set_targets(self, action: np.ndarray, sr: _StepRows) -> None:
        """``ctrl[actuators] = _targets(action)``, written in place (same operations)."""
        if self.env_settings.action_mode != "residual" or not self._ctrl_is_view:
            self._ctrl[:] = self._targets(action)
            return
        nxt = min(self.t + 1, sr.rows.n - 1)
        target = np.multiply(self._scale_n, action)       # action_scale · action
        np.add(sr.q_rows[nxt], target, out=target)
        np.maximum(target, self._ctrl_low, out=target)
        np.minimum(target, self._ctrl_high, out=self._ctrl)

    def _targets(self, action: np.ndarray) -> np.ndarray:
        lo, hi = self.robot.ctrl_low, self.robot.ctrl_high
        if self.env_settings.action_mode == "residual":
            c = self._arrays(self.ref)
            nxt = min(self.t + 1, c.n - 1)
            target = c.q[nxt] + self._action_scale * action
        else:
            target = lo + 0.5 * (action + 1.0) * (hi - lo)
        return np.minimum(np.maximum(target, lo), hi)

    def _fill_observation(self, q: np.ndarray, qd: np.ndarray, sr: _StepRows,
                          root_xyz: list[float] | None = None) -> np.ndarray:
        """The observation (float32, see the module docstring) of the state in ``data``, the
        base-frame velocity and gravity already in ``_lin`` and ``_grav``."""
        t = self.t
        self._block[:] = sr.block_rows[t]  # joints, gravity, velocity, height (zeros elsewhere)
        # Python floats below: the same IEEE operations, in the same order, as numpy's
        # elementwise ones (and as add.reduce over the rows of the velocity window: 0.0 + v₀ +
        # v₁ + …), without numpy's per-call cost on 3-vectors
        sx = sy_ = sz = 0.0
        for x, y, z in self.vel_hist:
            sx += x
            sy_ += y
            sz += z
        w = len(self.vel_hist)
        values = [sx / w, sy_ / w, sz / w]                  # mean base-frame velocity
        values += self._v_ang.tolist()
        # per reference frame: its root relative to the robot's in the robot's heading frame
        # (cy·x + sy·y, −sy·x + cy·y, z), then its relative heading (sin, cos)
        rot = self._rot
        yaw = math.atan2(rot[1, 0], rot[0, 0])
        cy, sy = math.cos(yaw), math.sin(yaw)
        px, py, pz = self._root_pos.tolist() if root_xyz is None else root_xyz
        for x, y, z in sr.root_list[t]:
            rx, ry = x - px, y - py
            values += (cy * rx + sy * ry, -sy * rx + cy * ry, z - pz)
        dyaw = [h - yaw for h in sr.yaw_list[t]]
        values += np.sin(dyaw).tolist()
        values += np.cos(dyaw).tolist()
        self._parts[self._parts_index] = values
        # one float32 cast of the parts, in the layout of e2h.control.observation
        out = np.concatenate((self._head, q - self.default_pose, qd * self._tenth,
                              self.contacts, self.prev_action, self._block_flat),
                             dtype=np.float32)
        if self.randomize and self.randomization.obs_noise:
            out += self.np_random.normal(0, float(self.randomization.obs_noise),
                                         out.shape).astype(np.float32)
        return out

    def _foot_contacts(self) -> tuple[np.ndarray, bool]:
        """:func:`e2h.control.state.foot_contacts` of ``data``, from a per-pair bit table
        (1 left foot–floor, 2 right foot–floor, 4 other robot geom–floor)."""
        if self.data.ncon == 0:
            return np.zeros(2, dtype=bool), False
        bits = 0
        table = self._contact_bits
        for g1, g2 in self.data.contact.geom.tolist():     # the list holds the ncon contacts
            bits |= table[g1][g2]
        return self._feet[bits & 3].copy(), bool(bits & 4)

    def _step_rows(self, ref: Reference) -> _StepRows:
        """The step's per-reference tables (cached per reference, like :meth:`_arrays`)."""
        sr = self._step_cache.get(id(ref))
        if sr is None or sr.rows.ref is not ref:
            sr = _StepRows.build(self._arrays(ref), self._horizon, self.env_settings)
            self._step_cache[id(ref)] = sr
        self._sr = sr
        return sr

    def _init_step_buffers(self) -> None:
        """Scratch arrays and views the step writes in place, and constants it reads."""
        n = self.robot.n_joints
        # the float64 parts of the observation: its head (base-frame velocity, its window
        # mean, angular velocity, gravity) and its reference blocks; the joint, contact and
        # action parts go straight into the float32 concatenation
        H = len(self.horizon)
        self._parts = np.zeros(12 + H * (n + 12))
        self._head, self._block_flat = self._parts[:12], self._parts[12:]
        self._lin, self._grav = self._parts[0:3], self._parts[9:12]
        self._block = self._block_flat.reshape(H, n + 12)
        # indices into _parts of what the observation computes in Python, in its order: the
        # window mean (3), the angular velocity (3), per frame the root (3), the sines, the
        # cosines of the relative headings
        first = 12 + (n + 12) * np.arange(H)
        self._parts_index = np.concatenate([np.arange(3, 9),
                                            (first[:, None] + n + np.arange(3)).ravel(),
                                            first + n + 6, first + n + 7])
        # same-shape arrays instead of scalars (x·0.1, x/dt, x/W are the same per element)
        self._tenth = np.full(n, 0.1)
        self._dt_n = np.full(n, self.dt)
        self._scale_n = np.full(n, self._action_scale)
        self._rotT, self._rot_z, self._rot_up = self._rot.T, self._rot[2], self._rot[:, 2]
        self._dqpos, self._dqvel = np.zeros(self.model.nq), np.zeros(self.model.nv)
        self._droot = self._dqpos[0:3]
        self._kp = np.zeros((self._n_kp, 3))
        self._kp_rel = np.zeros((self._n_kp, 3))
        self._kp_flat = self._kp.reshape(-1)
        self._ee = np.zeros((len(self._ee_sites), 3))
        self._ee_base = np.zeros((len(self._ee_sites), 3))
        self._ee_base_flat = self._ee_base.reshape(-1)
        self._root_height = self._root_xpos[2:3]
        # AMP's end effectors relative to the root xpos are rows of the keypoints relative to
        # the root qpos when they are keypoints and the root body's only joint is the free joint
        # at qpos[0:7] (mj_kinematics then copies qpos[0:3] into its xpos, bit for bit)
        m, root = self.model, self.robot.root_body
        kp_sites = [int(k) for k in self._kp_sites]
        free_root = (m.body_jntnum[root] == 1
                     and m.jnt_type[m.body_jntadr[root]] == mujoco.mjtJoint.mjJNT_FREE
                     and m.jnt_qposadr[m.body_jntadr[root]] == 0)
        self._ee_in_kp = (np.array([kp_sites.index(int(e)) for e in self._ee_sites])
                          if free_root and all(int(e) in kp_sites for e in self._ee_sites)
                          else None)
        self._minus_one, self._plus_one = np.full(n, -1.0), np.full(n, 1.0)
        if tuple(R.TERMS) != _STEP_TERMS:     # the step writes the terms in this order
            raise RuntimeError(f"rewards.TERMS {R.TERMS} != the env step's {_STEP_TERMS}")
        sc = self._scales
        self._neg_scales = tuple(-sc[k] for k in R.TERMS)
        self._weight_values = tuple(w for _, w in self._weights)
        table = contact_table(self.robot)
        self._contact_bits = np.where(table > 0, 1 << np.maximum(table - 1, 0), 0).tolist()
        # the four (left, right) flag arrays (copied: env.contacts is a fresh array per step)
        self._feet = tuple(np.array([bool(b & 1), bool(b & 2)]) for b in range(4))
        # views of the joint positions, velocities and their tracking errors (contiguous joints)
        self._force_act = self._force[self._act] if isinstance(self._act, slice) else None
        if isinstance(self._jq, slice) and isinstance(self._jd, slice):
            self._joint_views = (self._qpos[self._jq], self._qvel[self._jd],
                                 self._dqpos[self._jq], self._dqvel[self._jd])
        else:
            self._joint_views = None
        self._ctrl_is_view = isinstance(self._ctrl, np.ndarray)
        self._ctrl_low, self._ctrl_high = self.robot.ctrl_low, self.robot.ctrl_high
        self._step_cache: dict[int, _StepRows] = {}
        self._sr = self._step_rows(self.ref)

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


@dataclass
class _StepRows:
    """One reference's rows for the step: the cached :class:`ReferenceRows`, its full qpos and
    qvel rows, per frame t the reference frames t + h of the observation (h in ``ref_horizon``,
    clipped to the last frame; the block rows, root positions, headings), and the fall test's
    floor and low-reference flag."""

    rows: ReferenceRows
    qpos: np.ndarray      # (T, nq)
    qvel: np.ndarray      # (T, nv)
    block: np.ndarray     # (T, H, n + 12)
    yaw_list: list[list[float]]   # (T, H) headings
    root_list: list[tuple[tuple[float, float, float], ...]]   # ``root`` as Python floats
    floor: list[float]
    low: list[bool]
    # per-frame rows as lists of views (a list index is cheaper than an ndarray one)
    qpos_rows: list[np.ndarray] = field(default_factory=list)
    qvel_rows: list[np.ndarray] = field(default_factory=list)
    q_rows: list[np.ndarray] = field(default_factory=list)
    kp_rows: list[np.ndarray] = field(default_factory=list)
    quat_rows: list[np.ndarray] = field(default_factory=list)
    up_rows: list[np.ndarray] = field(default_factory=list)
    block_rows: list[np.ndarray] = field(default_factory=list)

    def __post_init__(self) -> None:
        rows = self.rows
        self.qpos_rows, self.qvel_rows = list(self.qpos), list(self.qvel)
        self.q_rows, self.kp_rows = list(rows.q), list(rows.kp_local)
        self.quat_rows, self.up_rows = list(rows.quat), list(rows.up)
        self.block_rows = list(self.block)

    @classmethod
    def build(cls, rows: ReferenceRows, horizon: np.ndarray, env: EnvSettings) -> _StepRows:
        ks = np.minimum(np.arange(rows.n)[:, None] + horizon[None, :], rows.n - 1)
        ref_z = [float(z) for z in rows.root[:, 2]]
        fall_height = float(env.fall_height_m)
        return cls(rows=rows, qpos=np.ascontiguousarray(rows.ref.qpos, dtype=float),
                   qvel=np.ascontiguousarray(rows.ref.qvel, dtype=float),
                   block=rows.block[ks], yaw_list=rows.yaw[ks].tolist(),
                   root_list=[tuple(map(tuple, r)) for r in rows.root[ks].tolist()],
                   floor=[min(fall_height, z - 0.25) for z in ref_z],
                   low=[z < env.fall_height_m for z in ref_z])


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
