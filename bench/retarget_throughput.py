"""Retargeting IK throughput, single thread: our DLS IK vs a mink baseline, same targets.

Run by hand:  .venv/bin/python bench/retarget_throughput.py [--clips DIR_OR_BVH ...]

Both solvers track the same 13 keypoint position targets of the scaled human (real CMU clips
from ../shared/data/cmu_bvh when present, else synthetic clips) plus the root orientation,
warm-started frame to frame, with joint position and velocity limits, and the same number of
iterations per frame (``--iterations``). mink solves a QP per iteration (13 FrameTasks with
position cost only + a root FrameTask with orientation cost, ConfigurationLimit and
VelocityLimit, daqp solver). Prints frames/s of each, their ratio and the mean keypoint errors.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from e2h.motion.io import read_amass, read_bvh  # noqa: E402
from e2h.motion.retarget import DlsIK, RetargetSettings, scaled_targets  # noqa: E402
from e2h.robot.model import RobotModel  # noqa: E402
from e2h.robot.spec import tienkung_lite  # noqa: E402
from e2h.synth.motion import synthesize_library  # noqa: E402
from e2h.synth.settings import MotionSynthSettings  # noqa: E402
from e2h.vocabulary import VocabularySettings  # noqa: E402

DEFAULTS = RetargetSettings()   # the schema's motion.retarget

CMU = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "cmu_bvh"


def load_clips(paths: list[Path]):
    clips = []
    for path in paths:
        for f in sorted(path.glob("*.bvh")) if path.is_dir() else [path]:
            clips.append(read_bvh(f, keyword=f.stem.split("_")[-1]))
    if not clips:
        synth = MotionSynthSettings(variations_per_keyword=2, duration_s=3.0)
        words = VocabularySettings(words=("walking", "running", "squatting"), subset6=())
        with tempfile.TemporaryDirectory() as tmp:
            clips = [read_amass(p) for p in synthesize_library(synth, words, 1, tmp)]
    return clips


def keypoint_error(robot, qpos, targets) -> float:
    errors = []
    for q, target in zip(qpos, targets, strict=True):
        robot.forward(q)
        errors.append(np.linalg.norm(robot.data.site_xpos[robot.keypoint_sites] - target, axis=1))
    return float(np.mean(errors) * 100)


def run_ours(robot, problems, iterations):
    solver = DlsIK(robot, RetargetSettings(ik_iterations=iterations))
    frames, seconds, errs = 0, 0.0, []
    for targets, orientations, fps in problems:
        start = time.perf_counter()
        qpos = solver.solve_clip(targets, orientations, fps)
        seconds += time.perf_counter() - start
        frames += len(targets)
        errs.append(keypoint_error(robot, qpos, targets))
    return frames / seconds, float(np.mean(errs))


def run_mink(robot, problems, iterations):
    import mink  # heavy: optional, only this baseline needs it

    model = robot.model
    configuration = mink.Configuration(model)
    tasks = [mink.FrameTask(robot.spec.keypoints[name], "site", position_cost=1.0,
                            orientation_cost=0.0, lm_damping=1e-4)
             for name in robot.keypoint_names]
    root_task = mink.FrameTask(robot.spec.root_body, "body", position_cost=0.0,
                               orientation_cost=np.sqrt(DEFAULTS.orientation_weight))
    velocities = {j: float(v) for j, v in zip(robot.spec.joints, robot.velocity_limit,
                                              strict=True)}
    limits = [mink.ConfigurationLimit(model), mink.VelocityLimit(model, velocities)]
    frames, seconds, errs = 0, 0.0, []
    for targets, orientations, fps in problems:
        q = robot.default_qpos()
        q[:3] = targets[0, robot.keypoint_names.index("pelvis")]
        mujoco.mju_mat2Quat(q[3:7], orientations[0].ravel())
        configuration.update(q)
        out = np.zeros((len(targets), model.nq))
        start = time.perf_counter()
        for t in range(len(targets)):
            for task, target in zip(tasks, targets[t], strict=True):
                task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.identity(),
                                                                       target))
            root_task.set_target(mink.SE3.from_rotation_and_translation(
                mink.SO3.from_matrix(orientations[t]), np.zeros(3)))
            n_iter = DEFAULTS.first_frame_iterations if t == 0 else iterations
            for _ in range(n_iter):
                velocity = mink.solve_ik(configuration, [*tasks, root_task], 1.0 / fps, "daqp",
                                         damping=1e-4, limits=limits)
                configuration.integrate_inplace(velocity, 1.0 / fps)
            out[t] = configuration.q
        seconds += time.perf_counter() - start
        frames += len(targets)
        errs.append(keypoint_error(robot, out, targets))
    return frames / seconds, float(np.mean(errs))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", nargs="*", type=Path, default=[CMU] if CMU.is_dir() else [])
    parser.add_argument("--iterations", type=int, default=DEFAULTS.ik_iterations)
    args = parser.parse_args()
    robot = RobotModel.load(tienkung_lite())
    clips = load_clips(args.clips)
    problems = []
    for clip in clips:
        scaled = scaled_targets(clip, robot)
        problems.append((scaled["targets"], scaled["frames"], clip.fps))
    n_frames = sum(len(p[0]) for p in problems)
    print(f"{len(clips)} clips, {n_frames} frames, {len(robot.keypoint_names)} keypoint tasks, "
          f"{args.iterations} iterations/frame, single thread")
    ours, ours_err = run_ours(robot, problems, args.iterations)
    print(f"ours (DLS on MuJoCo Jacobians): {ours:8.0f} frames/s   mean kp error {ours_err:.2f} cm")
    base, base_err = run_mink(robot, problems, args.iterations)
    print(f"mink baseline (QP, daqp):       {base:8.0f} frames/s   mean kp error {base_err:.2f} cm")
    print(f"ratio ours / mink: {ours / base:.1f}x")


if __name__ == "__main__":
    main()
