"""The physics check against the simulator: torque RMS difference / peak on MuJoCo's own servo
trajectory (stand, squat with raised arms, weight shift left and right; e2h.control.validation),
for a few derivative windows, and the check's CPU time per frame.

    ./e2h-env python bench/control_physics_validation.py [--windows 0.1 0.15 0.25]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

from e2h.control.settings import PhysicsCheckSettings
from e2h.control.validation import servo_trajectory, validate_check
from e2h.robot.model import RobotModel
from e2h.robot.spec import tienkung_lite


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--windows", type=float, nargs="*", default=[0.1, 0.15, 0.25])
    parser.add_argument("--sim-dt", type=float, default=0.005)
    args = parser.parse_args()
    robot = RobotModel.load(tienkung_lite(), args.sim_dt)
    trajectory = servo_trajectory(robot)
    out = []
    for window in args.windows:
        settings = dataclasses.replace(PhysicsCheckSettings(), window_s=window)
        start = time.process_time()
        result = validate_check(robot, settings, trajectory)
        cpu = time.process_time() - start
        result["window_s"] = window
        result["cpu_ms_per_frame"] = 1000 * cpu / result["frames"]
        result["per_joint_rms_nm"] = {k: round(v, 3)
                                      for k, v in result["per_joint_rms_nm"].items()}
        out.append(result)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
