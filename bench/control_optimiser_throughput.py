"""Sizing the trajectory optimiser: raw ``mj_step`` and ``mujoco.rollout`` throughput of the
robot's scene (one thread, physics steps per CPU second), the planner's cost per control step
and its CPU seconds per clip-second at the given settings, on a clip (or the default stand).

    ./e2h-env python bench/control_optimiser_throughput.py \
        --clips results/control/references/cowboy_00.npz
    ./e2h-env python bench/control_optimiser_throughput.py --samples 8 16 32 --horizons 0.4 0.8

Per CPU second of this process (``time.process_time``): on a shared machine wall time measures
the scheduler. The planner's rollouts are ``samples × horizon / sim_dt`` physics steps per
iteration, so CPU s per clip-second ≈ (samples + 1) · iterations · horizon / sim_dt /
rollout rate / policy_dt; the bench prints both the prediction and the measurement.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import mujoco
import numpy as np
from mujoco import rollout

from e2h.control.env import TienKungEnv
from e2h.control.optimiser import STATE, Planner, planning_model
from e2h.control.reference import load_reference, stand_reference
from e2h.control.settings import ControlSettings, OptimiserSettings
from e2h.robot.model import RobotModel
from e2h.robot.spec import tienkung_lite


def raw_steps(model: mujoco.MjModel, qpos: np.ndarray, steps: int) -> float:
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    data.ctrl[:] = qpos[7:7 + model.nu]
    mujoco.mj_forward(model, data)
    start = time.process_time()
    mujoco.mj_step(model, data, nstep=steps)
    return steps / (time.process_time() - start)


def rollout_steps(model: mujoco.MjModel, qpos: np.ndarray, batch: int, nstep: int,
                  repeats: int = 3) -> float:
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    data.ctrl[:] = qpos[7:7 + model.nu]
    mujoco.mj_forward(model, data)
    state = np.empty(mujoco.mj_stateSize(model, STATE))
    mujoco.mj_getState(model, data, state, STATE)
    ctrl = np.repeat(data.ctrl[None, None], batch, axis=0).repeat(nstep, axis=1)
    ctrl = ctrl + np.random.default_rng(0).normal(0, 0.05, ctrl.shape)
    datas = [mujoco.MjData(model)]
    rollout.rollout(model, datas, np.repeat(state[None], batch, axis=0), ctrl)
    start = time.process_time()
    for _ in range(repeats):
        rollout.rollout(model, datas, np.repeat(state[None], batch, axis=0), ctrl)
    return repeats * batch * nstep / (time.process_time() - start)


def planner_cost(ref, settings: ControlSettings, steps: int) -> dict[str, float]:
    env = TienKungEnv(references=[ref], settings=settings, randomize=False, random_start=False)
    env.reset(seed=0, options={"clip": 0, "frame": 0, "init_noise": 0.0})
    planner = Planner(env, settings.optimiser, 0)
    start = time.process_time()
    physics = 0
    for _ in range(steps):
        action, stats = planner.plan()
        physics += stats.steps
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    cpu = time.process_time() - start
    done = max(env.t, 1)
    return {"cpu_s_per_control_step": cpu / done,
            "cpu_s_per_clip_s": cpu / (done * env.dt),
            "physics_steps_per_cpu_s": physics / cpu}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", nargs="*", default=[])
    parser.add_argument("--samples", type=int, nargs="*", default=[16])
    parser.add_argument("--horizons", type=float, nargs="*", default=[0.8])
    parser.add_argument("--control-steps", type=int, default=50)
    args = parser.parse_args()
    settings = ControlSettings()
    robot = RobotModel.load(tienkung_lite(), settings.env.sim_dt)
    refs = ([load_reference(p, robot, settings.env.policy_dt) for p in args.clips]
            or [stand_reference(robot, settings.env.policy_dt)])
    model, _ = planning_model(robot)
    qpos = refs[0].qpos[0]
    out = {"mj_step_per_cpu_s": raw_steps(robot.model, qpos, 20000),
           "rollout_per_cpu_s": {}, "planner": []}
    for samples in args.samples:
        for horizon in args.horizons:
            nstep = int(round(horizon / settings.env.sim_dt))
            out["rollout_per_cpu_s"][f"{samples}x{nstep}"] = rollout_steps(model, qpos, samples,
                                                                          nstep)
            cfg = dataclasses.replace(settings.optimiser if settings.optimiser
                                      else OptimiserSettings(), samples=samples,
                                      horizon_s=horizon)
            for ref in refs:
                row = {"clip": ref.name, "samples": samples, "horizon_s": horizon,
                       "iterations": cfg.iterations}
                row |= planner_cost(ref, dataclasses.replace(settings, optimiser=cfg),
                                    args.control_steps)
                row["predicted_cpu_s_per_clip_s"] = ((samples + 1) * cfg.iterations * nstep
                                                     / out["rollout_per_cpu_s"][
                                                         f"{samples}x{nstep}"]
                                                     / settings.env.policy_dt)
                out["planner"].append(row)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
