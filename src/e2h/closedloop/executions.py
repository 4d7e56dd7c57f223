"""What the robot does with a decoded keyword, measured in MuJoCo and rated by the motion judge.

For every motion keyword, each generated robot clip (``results/motion/robot_generated/``) is
executed ``rollouts`` times by the control policy that executes the keyword (the policy trained on
it, else the default policy: one policy for keywords it never saw is what a deployed robot
has), with the evaluation's randomisation on, from the clip's first frame until the clip ends or
the robot falls. The executed joint trajectory is saved as a robot clip (``qpos`` at the policy
rate) and judged through the same path as ``e2h motion judge --robot``.

Each generated robot clip is also judged as it is (controller ``kinematic``: no physics, no
fall), so the summary can separate what the controller loses from what decoding and generation
lose.

The closed-loop episodes then *sample* these measured executions (uniformly over the keyword's
clips × rollouts) instead of simulating every attempt again: thousands of attempts cost seconds,
and every outcome an episode uses was simulated and judged. Each row records the execution time
the subject waits for (the clip's duration, or until the fall), the verdict and its probability.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from e2h.errors import E2HInputError
from e2h.robot.clip import RobotClip

EXECUTION_COLUMNS = ("controller", "keyword", "clip", "rollout", "policy",
                     "policy_trained_on_keyword", "fell", "executed_s", "clip_s", "judged",
                     "judged_p", "keyword_p", "file")
# ``policy``: the control policy in MuJoCo. ``kinematic``: the generated robot clip itself, judged
# without physics — what the loop would reach with a perfect tracker (a reference, not a robot).
CONTROLLERS = ("policy", "kinematic")


@dataclass(frozen=True)
class Execution:
    """One measured execution of a clip of ``keyword``."""

    keyword: str
    clip: str
    rollout: int
    fell: bool
    executed_s: float
    judged: str
    file: str


def rollout_qpos(env, act: Callable[[np.ndarray], np.ndarray], clip: int, seed: int
                 ) -> tuple[np.ndarray, bool]:
    """qpos trajectory (T, nq) at the policy rate of one episode from the clip's first frame,
    and whether it ended in a fall."""
    obs, _ = env.reset(seed=seed, options={"clip": clip, "frame": 0, "init_noise": 0.0})
    trace = [env.data.qpos.copy()]
    while True:
        obs, _, terminated, truncated, _ = env.step(act(obs))
        trace.append(env.data.qpos.copy())
        if terminated or truncated:
            return np.asarray(trace), bool(terminated)


def save_executed(path: Path, qpos: np.ndarray, fps: float, keyword: str, name: str,
                  robot: str, fell: bool) -> None:
    RobotClip(qpos=qpos, fps=fps, keyword=keyword, name=name, robot=robot, source="executed",
              extras={"fell": np.bool_(fell)}).save(path)


def judge_file(judge, robot_kinematics, path: Path) -> tuple[str, np.ndarray]:
    """(predicted keyword, probabilities (K,)) of an executed robot clip; ``"none"`` when it is
    too short for the judge (a fall in the first few frames)."""
    from e2h.motion.judge import load_robot_points

    try:
        clip = load_robot_points(path, judge.names, robot_kinematics)
    except E2HInputError:
        return "none", np.zeros(len(judge.keywords))
    _, probs = judge.judge(clip.points)
    return judge.keywords[int(np.argmax(probs))], probs


def verdict(judge, robot_kinematics, path: Path, keyword: str) -> dict[str, Any]:
    """The judge's keyword for a robot clip, its probability, and the probability it gives
    ``keyword`` (NaN when the judge does not know it)."""
    judged, probs = judge_file(judge, robot_kinematics, path)
    return {"judged": judged,
            "judged_p": float(probs.max()) if probs.size else float("nan"),
            "keyword_p": (float(probs[judge.keywords.index(keyword)])
                          if keyword in judge.keywords else float("nan"))}


def measure_executions(clips: Mapping[str, Sequence[Path]], policies: Mapping[str, Any],
                       policy_of: Mapping[str, str], trained_on: Mapping[str, bool],
                       make_env: Callable[[list], Any], load_refs: Callable[[Sequence[Path]], list],
                       judge, robot_kinematics, out_dir: Path, rollouts: int, seed: int,
                       robot_name: str) -> list[dict[str, Any]]:
    """Execute every clip of every keyword ``rollouts`` times; one row per execution.

    Args:
        clips: motion keyword → its generated robot clip files.
        policies: policy name → SB3 model.
        policy_of: motion keyword → the policy name that executes it.
        trained_on: motion keyword → whether that policy trained on the keyword.
        make_env: references → a TienKungEnv over them (randomisation as evaluation).
        load_refs: clip files → control references at the policy rate.
    """
    rows = []
    for k_index, (keyword, paths) in enumerate(sorted(clips.items())):
        refs = load_refs(list(paths))
        for path, ref in zip(paths, refs, strict=True):
            rows.append(kinematic_row(path, ref, keyword, judge, robot_kinematics, out_dir,
                                      robot_name))
        env = make_env(refs)
        model = policies[policy_of[keyword]]

        def act(obs, model=model):
            return model.predict(obs, deterministic=True)[0]

        try:
            for c_index, ref in enumerate(refs):
                for r in range(int(rollouts)):
                    qpos, fell = rollout_qpos(env, act, c_index,
                                              seed + 10_000 * k_index + 100 * c_index + r)
                    path = out_dir / f"{ref.name}_r{r}.npz"
                    save_executed(path, qpos, 1.0 / env.dt, keyword, ref.name, robot_name, fell)
                    rows.append({
                        "controller": "policy", "keyword": keyword, "clip": ref.name, "rollout": r,
                        "policy": policy_of[keyword],
                        "policy_trained_on_keyword": bool(trained_on[keyword]),
                        "fell": bool(fell), "executed_s": (len(qpos) - 1) * env.dt,
                        "clip_s": ref.duration, "file": path.name}
                        | verdict(judge, robot_kinematics, path, keyword))
        finally:
            env.close()
    return rows


def kinematic_row(path: Path, ref, keyword: str, judge, robot_kinematics, out_dir: Path,
                  robot_name: str) -> dict[str, Any]:
    """The generated robot clip judged as it is (saved beside the executions for renders)."""
    target = out_dir / f"{ref.name}_kinematic.npz"
    save_executed(target, ref.qpos, 1.0 / ref.dt, keyword, ref.name, robot_name, False)
    return {"controller": "kinematic", "keyword": keyword, "clip": ref.name, "rollout": 0,
            "policy": "", "policy_trained_on_keyword": False, "fell": False,
            "executed_s": ref.duration, "clip_s": ref.duration, "file": target.name
            } | verdict(judge, robot_kinematics, Path(path), keyword)


def generation_latency(generator, keywords: Sequence[str], seed: int,
                       options: Mapping[str, Any]) -> dict[str, float]:
    """Seconds the LM + decoder take to generate one clip of each keyword (one sample, timed)."""
    from e2h.motion.generate import description, keyword_seed

    out = {}
    for index, keyword in enumerate(keywords):
        start = time.perf_counter()
        generator.generate(description(keyword), 1, keyword_seed(seed, index), options)
        out[keyword] = time.perf_counter() - start
    return out


class ExecutionTable:
    """The measured executions, sampled by the episodes."""

    def __init__(self, rows: pd.DataFrame, generation_s: Mapping[str, float],
                 controller: str = "policy"):
        rows = rows[rows["controller"] == controller] if "controller" in rows else rows
        self.rows = rows
        self.controller = controller
        self.generation_s = dict(generation_s)
        self._by_keyword = {k: [Execution(k, r.clip, int(r.rollout), bool(r.fell),
                                          float(r.executed_s), str(r.judged), str(r.file))
                                for r in g.itertuples()]
                            for k, g in rows.groupby("keyword")}

    @classmethod
    def read(cls, table: Path | str, latency: Mapping[str, float],
             controller: str = "policy") -> ExecutionTable:
        table = Path(table)
        rows = pd.read_csv(table, sep="\t", keep_default_na=False)
        missing = [c for c in EXECUTION_COLUMNS if c not in rows.columns]
        if missing:
            raise E2HInputError(table, missing[0], "missing column")
        rows["fell"] = rows["fell"].astype(str).str.lower().isin(("true", "1"))
        if controller not in set(rows["controller"]):
            raise E2HInputError(table, "controller", f"no {controller!r} rows")
        return cls(rows, latency, controller)

    @property
    def keywords(self) -> list[str]:
        return sorted(self._by_keyword)

    def sample(self, keyword: str, rng: np.random.Generator) -> Execution | None:
        """A measured execution of ``keyword``, or None when no clip of it was generated."""
        options = self._by_keyword.get(keyword)
        if not options:
            return None
        return options[int(rng.integers(len(options)))]
