"""The trajectory optimiser, the experts' teacher: receding-horizon sampling MPC of the servo
targets on the MuJoCo model itself.

How the public MuJoCo mocap-tracking examples do it, and what we take: MuJoCo MPC's humanoid
``Tracking`` task (``mjpc/tasks/humanoid/tracking``) tracks the mocap bodies' world positions
(pelvis weighted most, then feet, knees, hands, elbows, shoulders, hips), with small costs on
their velocities, joint velocities and controls, over a 0.5 s horizon at the 5 ms physics step,
with predictive sampling or iLQG over spline-parametrised controls (32 sampled trajectories,
16 spline points, exploration 0.15). We do the same on our robot: world keypoint positions,
root height and orientation, small joint-tracking and action costs, a fall penalty — with two
differences. (1) Our actuators are the MJCF's position servos, so the decision variables are the
servo targets in the env's *residual* action space (``target = q_ref[t+1] + action_scale · a``,
a ∈ [−1, 1]ⁿ): every executed action is one the policy can output, and the optimiser's
state–action pairs are behaviour-cloning data without conversion. (2) It runs offline: several
sampling iterations per control step over ``mujoco.rollout`` (one thread), slower than real
time (the CPU seconds per clip-second are measured and reported).

**Planner** (per control step): the nominal plan is ``n_knots`` action knots over the
``horizon_s`` (linear interpolation to the control steps, each held for ``decimation`` physics
steps, as the env holds it). ``samples − 1`` perturbed plans (Gaussian, ``noise`` per knot,
clipped to [−1, 1]) and the nominal are rolled out from the current state; their costs give the
MPPI average ``Σ wᵢ Uᵢ`` with ``wᵢ ∝ exp(−(Jᵢ − J_min) / (temperature · (J_mean − J_min)))``,
kept only if it rolls out better than the best sample (else the best sample is kept:
predictive sampling); ``iterations`` times, then the first control step is executed and the
plan shifted. An action-rate cost (``action_rate_weight``, from the last executed action on)
damps the step-to-step noise of a sampling planner's choices (measured: it lowers the executed
action rate only a little; smaller ``noise`` lowers it more). **Warm start**: the first plan
is the inverse-dynamics feed-forward of the
reference (:mod:`e2h.control.physics_check`: the joint torques it needs, as the servo offset
``(τ + k_v q̇) / k_p``, in action units) or zero (the reference itself), ``warm_start``.

The executed trajectory runs in :class:`~e2h.control.env.TienKungEnv` (randomisation off, from
the clip's first frame, no assist, the env's own fall test), so the recorded observations and
actions are the env's. :mod:`e2h.control.experts` runs it per clip and writes the outputs.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from e2h.control.env import TienKungEnv
from e2h.control.settings import OptimiserSettings
from e2h.robot.model import RobotModel

STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


def planning_model(robot: RobotModel) -> tuple[mujoco.MjModel, int]:
    """The robot's model with one ``framepos`` sensor per keypoint site and a ``framequat`` of
    the root (the physics is the same; the sensors let the rollouts return what the cost reads)
    and where in the sensor data they start (after the MJCF's own sensors)."""
    spec = mujoco.MjSpec.from_file(str(robot.spec.scene_path))
    model = robot.model
    for k, site in enumerate(robot.keypoint_sites):
        spec.add_sensor(name=f"plan_kp{k}", type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=model.site(int(site)).name)
    spec.add_sensor(name="plan_root_quat", type=mujoco.mjtSensor.mjSENS_FRAMEQUAT,
                    objtype=mujoco.mjtObj.mjOBJ_BODY, objname=model.body(robot.root_body).name)
    planned = spec.compile()
    planned.opt.timestep = model.opt.timestep
    first = mujoco.mj_name2id(planned, mujoco.mjtObj.mjOBJ_SENSOR, "plan_kp0")
    return planned, int(planned.sensor_adr[first])


@dataclass
class PlanStats:
    """What planning one control step cost: rollouts (physics steps) and the best cost."""

    steps: int
    best_cost: float


class Planner:
    """Sampling MPC of the residual actions of ``env`` (module docstring); ``plan`` returns the
    action for the env's current state and step."""

    def __init__(self, env: TienKungEnv, settings: OptimiserSettings, seed: int,
                 feedforward: np.ndarray | None = None):
        """Plan for ``env`` from its current reference and step (``env.ref``, ``env.t``: call
        after ``reset``); ``feedforward`` (T, n): the warm start per reference frame."""
        self.env = env
        self.cfg = settings
        self.robot = env.robot
        self.model, self.sensor0 = planning_model(env.robot)
        self.datas = [mujoco.MjData(self.model)]
        self.rng = np.random.default_rng(seed)
        self.n = env.robot.n_joints
        self.decimation = env.decimation
        self.h = max(2, int(round(settings.horizon_s / env.dt)))       # control steps
        self.knots = np.linspace(0, self.h - 1, max(2, int(settings.n_knots)))
        ref = env.ref
        self.rows = env._arrays(ref)
        self.ref_kp = ref.keypoints                                      # (T, K, 3)
        self.feedforward = (np.zeros((ref.n_frames, self.n)) if feedforward is None
                            else np.clip(feedforward, -1.0, 1.0))
        self.plan_knots = self._knots_from(self.feedforward, env.t)
        self.last_action = self.plan_knots[0].copy()      # the action before the first step
        self.nstate = mujoco.mj_stateSize(self.model, STATE)
        self._state = np.empty(self.nstate)
        self.kp_w = np.ones(len(self.robot.keypoint_sites))
        if "pelvis" in self.robot.keypoint_names:
            self.kp_w[self.robot.keypoint_names.index("pelvis")] = float(settings.pelvis_weight)
        self.kp_w /= self.kp_w.sum()

    # --- plan representation -------------------------------------------------------------
    def _knots_from(self, per_step: np.ndarray, t: int) -> np.ndarray:
        """Knot values (n_knots, n) sampling a per-control-step array from step ``t``."""
        idx = np.minimum(t + np.round(self.knots).astype(int), len(per_step) - 1)
        return per_step[idx].copy()

    def _expand(self, knots: np.ndarray) -> np.ndarray:
        """(…, n_knots, n) knots → (…, h, n) actions per control step (linear)."""
        steps = np.arange(self.h)
        lo = np.clip(np.searchsorted(self.knots, steps, side="right") - 1, 0,
                     len(self.knots) - 2)
        w = ((steps - self.knots[lo]) / (self.knots[lo + 1] - self.knots[lo]))[:, None]
        return knots[..., lo, :] * (1 - w) + knots[..., lo + 1, :] * w

    def _targets(self, actions: np.ndarray, t: int) -> np.ndarray:
        """(S, h, n) actions at steps t..t+h−1 → (S, h·decimation, nu) servo targets."""
        robot = self.robot
        nxt = np.minimum(t + 1 + np.arange(self.h), self.rows.n - 1)
        targets = self.rows.q[nxt][None] + float(self.env.env_settings.action_scale) * actions
        targets = np.clip(targets, robot.ctrl_low, robot.ctrl_high)
        ctrl = np.zeros((*targets.shape[:2], self.model.nu))
        ctrl[..., robot.actuator_ids] = targets
        return np.repeat(ctrl, self.decimation, axis=1)

    # --- cost ----------------------------------------------------------------------------
    def _costs(self, sensors: np.ndarray, states: np.ndarray, actions: np.ndarray,
               t: int) -> np.ndarray:
        """(S,) cost of rolled-out samples (sensors (S, steps, nsensor), states likewise)."""
        cfg, d = self.cfg, self.decimation
        at = sensors[:, d - 1::d, self.sensor0:]                        # end of each step
        qs = states[:, d - 1::d, 1:1 + self.model.nq]                  # FULLPHYSICS: time first
        idx = np.minimum(t + 1 + np.arange(self.h), self.rows.n - 1)
        k = len(self.robot.keypoint_sites)
        kp = at[..., :3 * k].reshape(*at.shape[:2], k, 3)
        kp_err = ((kp - self.ref_kp[idx][None]) ** 2).sum(-1) @ self.kp_w   # (S, h) m²
        quat = at[..., 3 * k:3 * k + 4]
        rot_err = 1.0 - np.abs((quat * self.rows.quat[idx][None]).sum(-1))  # ~ θ²/4
        q_err = ((qs[..., self.robot.joint_qpos] - self.rows.q[idx][None]) ** 2).mean(-1)
        height = qs[..., 2]
        low = np.minimum(float(self.env.env_settings.fall_height_m), self.rows.root[idx, 2] - 0.25)
        fallen = (height < low[None]).astype(float)
        previous = np.concatenate([np.broadcast_to(self.last_action, (len(actions), 1,
                                                                     self.n)),
                                   actions[:, :-1]], axis=1)
        rate = ((actions - previous) ** 2).mean(-1)
        per_step = (cfg.keypoint_weight * kp_err + cfg.orientation_weight * rot_err
                    + cfg.joint_weight * q_err + cfg.fall_penalty * fallen
                    + cfg.action_weight * (actions ** 2).mean(-1)
                    + cfg.action_rate_weight * rate)
        per_step[:, -1] *= float(cfg.terminal_weight)
        return per_step.sum(axis=1)

    def _rollout(self, knots: np.ndarray, t: int) -> tuple[np.ndarray, np.ndarray]:
        actions = self._expand(knots)
        ctrl = self._targets(actions, t)
        state, sensors = rollout.rollout(self.model, self.datas, np.repeat(
            self._state[None], len(knots), axis=0), ctrl, skip_checks=False)
        return self._costs(sensors, state, actions, t), actions

    # --- one control step ----------------------------------------------------------------
    def plan(self) -> tuple[np.ndarray, PlanStats]:
        """The action (n,) for the env's current state at its step ``env.t``."""
        env, cfg = self.env, self.cfg
        t = env.t
        mujoco.mj_getState(env.model, env.data, self._state, STATE)
        nominal = self.plan_knots
        steps = 0
        best_cost = np.inf
        for _ in range(int(cfg.iterations)):
            noise = self.rng.normal(0.0, float(cfg.noise), (int(cfg.samples) - 1, *nominal.shape))
            candidates = np.clip(np.concatenate([nominal[None], nominal[None] + noise]), -1, 1)
            costs, _ = self._rollout(candidates, t)
            steps += len(candidates) * self.h * self.decimation
            spread = max(float(costs.mean() - costs.min()), 1e-12)
            w = np.exp(-(costs - costs.min()) / (float(cfg.temperature) * spread))
            mean = np.tensordot(w / w.sum(), candidates, axes=1)
            best = int(np.argmin(costs))
            mean_cost, _ = self._rollout(mean[None], t)
            steps += self.h * self.decimation
            if mean_cost[0] <= costs[best]:
                nominal, best_cost = mean, float(mean_cost[0])
            else:
                nominal, best_cost = candidates[best], float(costs[best])
        action = self._expand(nominal)[0].copy()
        self.last_action = action
        # shift: the plan continues from the next step (the last knot held)
        per_step = self._expand(nominal)
        per_step = np.concatenate([per_step[1:], per_step[-1:]])
        self.plan_knots = per_step[np.round(self.knots).astype(int)]
        # blend the feed-forward of the new horizon's end into the last knot
        self.plan_knots[-1] = 0.5 * (self.plan_knots[-1] + self._knots_from(
            self.feedforward, t + 1)[-1])
        return action, PlanStats(steps=steps, best_cost=best_cost)
