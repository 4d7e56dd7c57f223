"""The generation stage of a preset in one process (what its rules run, without the per-job
start-up), timed per step; prints the held-out table and the training time per model.

Run by hand:  .venv/bin/python bench/generation_table.py --preset default --workdir /tmp/gen-default

Steps: synthesise the library (`e2h synth motion`), import (every configured source, e.g. a
mixed motion-capture + synthetic library of motion.sources) and retarget it through the
library functions (robot clips for the judge's --robot rows), then each `e2h motion` action of
the generation rules in process: training-set, train-tokenizer, train-judge, train-lm,
generate (+ retargeting), evaluate-generation, evaluate-judge. One torch thread. MLflow logs go to
<workdir>/results/mlflow.db.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

from e2h.cli import main as e2h  # noqa: E402
from e2h.config import deep_merge, load_config  # noqa: E402
from e2h.formats.motion_clip import load_clip  # noqa: E402
from e2h.motion.library import import_clips  # noqa: E402
from e2h.motion.retarget import RetargetSettings, retarget_clip  # noqa: E402
from e2h.motion.settings import MotionSettings  # noqa: E402
from e2h.motion.sources import generated_names, motion_clips  # noqa: E402
from e2h.paths import WorkflowPaths  # noqa: E402
from e2h.robot.model import RobotModel  # noqa: E402
from e2h.robot.spec import robot_spec_from_config  # noqa: E402
from e2h.settings import from_config  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="default")
    parser.add_argument("--config-json", default="{}",
                        help="overrides on top of the preset (JSON), e.g. a motion section")
    parser.add_argument("--workdir", type=Path, required=True)
    parser.add_argument("--skip-library", action="store_true", help="reuse library/robot clips")
    parser.add_argument("--evaluate-only", action="store_true", help="reuse models and clips")
    parser.add_argument("--library-only", action="store_true",
                        help="stop after the library (and its robot clips)")
    parser.add_argument("--reuse-synth", action="store_true", help="synthetic library exists")
    parser.add_argument("--keep-tokenizer", action="store_true",
                        help="reuse the workdir's training set and tokenizer (train the rest)")
    parser.add_argument("--no-robot-library", action="store_true",
                        help="do not retarget the library (no 'robot library' row)")
    args = parser.parse_args()
    args.workdir.mkdir(parents=True, exist_ok=True)
    os.chdir(args.workdir)
    os.environ.pop("MLFLOW_TRACKING_URI", None)

    config = load_config(overrides=deep_merge({"preset": args.preset},
                                              json.loads(args.config_json)))
    paths = WorkflowPaths.from_config(config)
    clips = motion_clips(config, paths.synth_motion_dir)
    names = generated_names(config)
    cfg = json.dumps(config)
    timings: dict[str, float] = {}
    cpu: dict[str, float] = {}

    def step(name: str, argv: list[str]) -> None:
        start, start_cpu = time.perf_counter(), time.process_time()
        code = e2h(argv)
        if code:
            raise SystemExit(f"{name} failed with {code}")
        timings[name] = timings.get(name, 0.0) + time.perf_counter() - start
        cpu[name] = cpu.get(name, 0.0) + time.process_time() - start_cpu

    library = [str(paths.motion_library_clip(c)) for c in sorted(clips)]
    robot_library = [str(paths.robot_clip(c)) for c in sorted(clips)]
    if not (args.skip_library or args.evaluate_only):
        if not args.reuse_synth:
            step("synth-motion", ["synth", "motion", "--config-json", cfg, "--out-dir",
                                  str(paths.synth_motion_dir)])
        # The library side through the library functions (the rules' commands also draw a
        # figure and log one MLflow run per clip, which is not what this measures).
        robot = RobotModel.load(robot_spec_from_config(config))
        settings = from_config(RetargetSettings, config)
        motion = from_config(MotionSettings, config)
        for c in sorted(clips):
            start, start_cpu = time.perf_counter(), time.process_time()
            import_clips(clips, [c], motion, paths)
            clip = load_clip(paths.motion_library_clip(c))
            if not args.no_robot_library:
                retarget_clip(clip, robot, settings).clip.save(paths.robot_clip(c))
            timings["import+retarget"] = (timings.get("import+retarget", 0.0)
                                          + time.perf_counter() - start)
            cpu["import+retarget"] = (cpu.get("import+retarget", 0.0) + time.process_time()
                                      - start_cpu)
    if args.library_only:
        print({k: round(v, 1) for k, v in timings.items()})
        return
    model = {n: str(paths.motion_model(n)) for n in ("tokenizer", "lm", "judge")}
    summary = {n: str(paths.motion_model_summary(n)) for n in ("tokenizer", "lm", "judge")}
    train = str(paths.motion_training_set)
    if not args.evaluate_only:
        if not args.keep_tokenizer:
            step("motion-training-set", ["motion", "training-set", "--config-json", cfg,
                                         "--library", *library, "--out", train])
            step("train-motion-tokenizer", ["motion", "train-tokenizer", "--config-json", cfg,
                                            "--training-set", train, "--out", model["tokenizer"],
                                            "--summary", summary["tokenizer"]])
        step("train-motion-judge", ["motion", "train-judge", "--config-json", cfg, "--training-set",
                                    train, "--out", model["judge"], "--summary", summary["judge"]])
        step("train-motion-lm", ["motion", "train-lm", "--config-json", cfg, "--training-set",
                                 train, "--tokenizer", model["tokenizer"], "--out", model["lm"],
                                 "--summary", summary["lm"]])
        step("generate-motion", ["motion", "generate", "--config-json", cfg, "--tokenizer",
                                 model["tokenizer"], "--lm", model["lm"], "--out-dir",
                                 str(paths.generated_clip("x").parent), "--robot-out-dir",
                                 str(paths.robot_generated_clip("x").parent)])
    step("evaluate-motion-generation", [
        "motion", "evaluate-generation", "--config-json", cfg, "--training-set", train,
        "--tokenizer", model["tokenizer"], "--judge", model["judge"], "--library", *library,
        "--generated", *[str(paths.generated_clip(n)) for n in names],
        "--robot-library", *([] if args.no_robot_library else robot_library),
        "--robot-generated", *[str(paths.robot_generated_clip(n)) for n in names],
        "--out", str(paths.generation_eval)])
    step("evaluate-motion-judge", ["motion", "evaluate-judge", "--config-json", cfg, "--judge",
                                   model["judge"], "--library", *library, "--out",
                                   str(paths.judge_eval)])
    print(paths.generation_eval.with_suffix(".md").read_text())
    print(paths.judge_eval.with_suffix(".md").read_text())
    extra = json.loads(paths.generation_eval.with_suffix(".json").read_text())
    per_keyword = extra["judge_per_keyword"]
    sets = list(per_keyword)
    print("judge top-1 per keyword\t" + "\t".join(sets))
    for keyword in sorted({k for v in per_keyword.values() for k in v}):
        print(keyword + "\t" + "\t".join(f"{per_keyword[s].get(keyword, float('nan')):.2f}"
                                         for s in sets))
    for name in ("retarget_library", "retarget_generated"):
        if name in extra:
            print(name, {k: round(v, 3) for k, v in extra[name].items()})
    print("seconds per step (one process, one torch thread): wall / CPU")
    for name, seconds in timings.items():
        print(f"  {name}: {seconds:.1f} / {cpu[name]:.1f}")
    own = [k for k in timings if k not in ("synth-motion", "import+retarget")]
    print(f"  generation rules in total: {sum(timings[k] for k in own):.1f} / "
          f"{sum(cpu[k] for k in own):.1f}")


if __name__ == "__main__":
    main()
