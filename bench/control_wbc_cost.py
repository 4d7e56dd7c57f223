"""What the whole-body controller costs: CPU seconds per simulated second of the env driven by
the open-loop replay (the env and physics alone) and by the whole-body controller, in the same
run, and their ratio; real time is 1.0 CPU s per simulated s.

    ./e2h-env python bench/control_wbc_cost.py --clips results/motion/robot_generated/cowboy_0.npz
    ./e2h-env python bench/control_wbc_cost.py            # the default stand, 4 s

Per CPU second of this process (``time.process_time``): on a shared machine wall time measures
the scheduler. Each clip runs once per round, the controllers alternating, randomisation off.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from e2h.closedloop.execute import OpenLoop, rollout_qpos
from e2h.control.env import TienKungEnv
from e2h.control.reference import load_reference, stand_reference
from e2h.control.settings import ControlSettings
from e2h.control.wbc import WholeBodyController, wbc_settings
from e2h.robot.model import RobotModel
from e2h.robot.spec import tienkung_lite


def cpu_per_simulated_s(env: TienKungEnv, act, dt: float) -> tuple[float, float]:
    """(CPU s per simulated s, simulated s) of one episode from the first frame."""
    start = time.process_time()
    qpos, _ = rollout_qpos(env, act, 0, seed=0)
    simulated = (len(qpos) - 1) * dt
    return (time.process_time() - start) / max(simulated, 1e-9), simulated


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", nargs="*", default=[])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    settings = ControlSettings()
    spec = tienkung_lite()
    robot = RobotModel.load(spec, settings.env.sim_dt)
    dt = settings.env.policy_dt
    refs = ([load_reference(p, robot, dt) for p in args.clips] if args.clips
            else [stand_reference(robot, dt, seconds=4.0)])
    wbc = WholeBodyController(robot, settings)
    replay = OpenLoop(robot.n_joints)
    for ref in refs:
        replay_env = TienKungEnv(references=[ref], settings=settings, spec=spec,
                                 randomize=False, random_start=False)
        wbc_env = TienKungEnv(references=[ref], settings=wbc_settings(settings), spec=spec,
                              randomize=False, random_start=False)
        rates: dict[str, list[float]] = {"replay": [], "wbc": []}
        simulated: dict[str, float] = {}
        for _ in range(int(args.rounds)):
            rate, simulated["replay"] = cpu_per_simulated_s(
                replay_env, lambda obs: replay.predict(obs)[0], dt)
            rates["replay"].append(rate)
            rate, simulated["wbc"] = cpu_per_simulated_s(
                wbc_env, lambda obs, env=wbc_env: wbc.action(env), dt)
            rates["wbc"].append(rate)
        r, w = float(np.median(rates["replay"])), float(np.median(rates["wbc"]))
        print(f"{ref.name}: replay {r:.3f} CPU s per simulated s ({simulated['replay']:.2f} s "
              f"before its end or fall), wbc {w:.3f} ({simulated['wbc']:.2f} s); "
              f"wbc / replay {w / r:.1f}x; wbc real-time factor {1.0 / w:.1f}x")
        replay_env.close()
        wbc_env.close()


if __name__ == "__main__":
    main()
