"""Measuring the executions (``e2h closedloop execute``): every generated robot clip executed in
MuJoCo by the controller ``control.controller`` names — the control policy (``policy``), the
trajectory optimiser (``optimiser``: offline, slower than real time), the whole-body
controller (``wbc``, :mod:`e2h.control.wbc`) or the open-loop replay (``open_loop``) — and
judged, as described in :mod:`e2h.closedloop.executions`; plus the generation latency the
episodes add to an attempt. The rows' ``policy`` column, the latency file and the run's metrics
name the controller."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from e2h.closedloop.executions import EXECUTION_COLUMNS, policy_assignment
from e2h.closedloop.settings import ReturnStanceSettings
from e2h.closedloop.stance import return_reference
from e2h.control.env import TienKungEnv
from e2h.control.experts import Diverged, optimise_reference
from e2h.control.policy import load_policy
from e2h.control.reference import load_references
from e2h.control.settings import ControlSettings, derive_seed
from e2h.control.tables import write_tsv
from e2h.control.wbc import WholeBodyController, wbc_settings
from e2h.errors import E2HInputError
from e2h.io_utils import write_json
from e2h.motion.generate import MotionGenerator, description, keyword_seed, load_torch
from e2h.motion.judge import Judge, load_robot_points
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel
from e2h.robot.spec import RobotSpec

log = logging.getLogger(__name__)


def clip_keyword(path: Path) -> str:
    """The ``keyword`` field of a robot clip npz."""
    return RobotClip.load(path, require=("keyword",)).keyword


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
    """An executed trajectory (qpos (T, nq) at ``fps``) as a robot clip (``source: executed``)."""
    RobotClip(qpos=qpos, fps=fps, keyword=keyword, name=name, robot=robot, source="executed",
              extras={"fell": np.bool_(fell)}).save(path)


def judge_file(judge, robot_kinematics, path: Path) -> tuple[str, np.ndarray]:
    """(predicted keyword, probabilities (K,)) of an executed robot clip; ``"none"`` when it is
    too short for the judge (a fall in the first few frames)."""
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


class StanceReturn:
    """The robot's way back to its start stance after an execution (:mod:`.stance`), executed
    by the clip's controller in a fresh env (randomisation as evaluation) and timed in
    simulated seconds; the kinematic robot takes the reference's duration."""

    def __init__(self, robot: RobotModel, dt: float, settings: ReturnStanceSettings,
                 make_env: Callable[[list], Any]):
        self.robot, self.dt, self.settings, self.make_env = robot, dt, settings, make_env

    def reference(self, end_qpos: np.ndarray):
        s = self.settings
        return return_reference(self.robot, end_qpos, self.dt, float(s.joint_speed_rad_s),
                                float(s.settle_s), float(s.min_s))

    def kinematic(self, end_qpos: np.ndarray) -> dict[str, Any]:
        return {"return_s": self.reference(end_qpos).duration, "return_fell": False}

    def with_policy(self, act: Callable[[np.ndarray], np.ndarray]
                    ) -> Callable[[Any, int], tuple[np.ndarray, bool]]:
        """(reference, seed) → (qpos, fell) of ``act`` tracking the reference in a fresh env."""
        def run(ref, seed: int) -> tuple[np.ndarray, bool]:
            env = self.make_env([ref])
            try:
                return rollout_qpos(env, act, 0, seed)
            finally:
                env.close()
        return run

    def executed(self, controller: Callable[[Any, int], tuple[np.ndarray, bool]],
                 end_qpos: np.ndarray, seed: int) -> dict[str, Any]:
        """The way back from ``end_qpos`` run by ``controller`` ((reference, seed) → (qpos at
        the policy rate, fell)): its seconds and whether the robot fell on it."""
        qpos, fell = controller(self.reference(end_qpos), seed)
        return {"return_s": (len(qpos) - 1) * self.dt, "return_fell": bool(fell)}


NO_RETURN = {"return_s": float("nan"), "return_fell": False}  # fell: reset by hand instead


def measure_executions(clips: Mapping[str, Sequence[Path]], policies: Mapping[str, Any],
                       policy_of: Mapping[str, str], trained_on: Mapping[str, bool],
                       make_env: Callable[[list], Any], load_refs: Callable[[Sequence[Path]], list],
                       judge, robot_kinematics, out_dir: Path, rollouts: int, seed: int,
                       robot_name: str, stance: StanceReturn,
                       execute: Callable[[Any, int], tuple] | None = None,
                       executor: str | None = None) -> list[dict[str, Any]]:
    """Execute every clip of every keyword ``rollouts`` times, then the way back to the stance
    from where the robot stands (unless it fell), by the same controller; one row per
    execution.

    Args:
        clips: motion keyword → its generated robot clip files.
        policies: policy name → policy (``predict(obs, deterministic)``).
        policy_of: motion keyword → the policy name that executes it.
        trained_on: motion keyword → whether that policy trained on the keyword.
        make_env: references → a TienKungEnv over them (randomisation as evaluation).
        load_refs: clip files → control references at the policy rate.
        stance: the way back to the stance, executed and timed.
        execute: (reference, seed) → (qpos, fell): when given, this controller (the trajectory
            optimiser, the whole-body controller) executes every clip (and the way back)
            instead of a policy.
        executor: the name of what ran in the policies' place (the ``policy`` column); None:
            the policy's name.
    """
    rows = []
    for k_index, (keyword, paths) in enumerate(sorted(clips.items())):
        refs = load_refs(list(paths))
        for path, ref in zip(paths, refs, strict=True):
            rows.append(kinematic_row(path, ref, keyword, judge, robot_kinematics, out_dir,
                                      robot_name) | stance.kinematic(ref.qpos[-1]))
        env = make_env(refs)
        model = policies.get(policy_of.get(keyword, ""))

        def act(obs, model=model):
            return model.predict(obs, deterministic=True)[0]

        try:
            for c_index, ref in enumerate(refs):
                for r in range(int(rollouts)):
                    run_seed = seed + 10_000 * k_index + 100 * c_index + r
                    if execute is not None:
                        qpos, fell = execute(ref, run_seed)
                        controller = execute
                    else:
                        qpos, fell = rollout_qpos(env, act, c_index, run_seed)
                        controller = stance.with_policy(act)
                    back = (NO_RETURN if fell
                            else stance.executed(controller, qpos[-1], run_seed))
                    path = out_dir / f"{ref.name}_r{r}.npz"
                    save_executed(path, qpos, 1.0 / env.dt, keyword, ref.name, robot_name, fell)
                    rows.append({
                        "controller": "policy", "keyword": keyword, "clip": ref.name, "rollout": r,
                        "policy": executor or policy_of[keyword],
                        "policy_trained_on_keyword": bool(trained_on[keyword]),
                        "fell": bool(fell), "executed_s": (len(qpos) - 1) * env.dt,
                        "clip_s": ref.duration, "file": path.name}
                        | verdict(judge, robot_kinematics, path, keyword) | back)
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


CONTROLLERS = ("policy", "optimiser", "open_loop", "wbc")


class OpenLoop:
    """The open-loop replay as a policy: residual action 0 (the clip's joints as targets)."""

    def __init__(self, n_joints: int):
        self.zeros = np.zeros(n_joints, np.float32)

    def predict(self, obs, deterministic: bool = True):
        return self.zeros, None


def optimised_qpos(ref, spec: RobotSpec, control: ControlSettings, seed: int
                   ) -> tuple[np.ndarray, bool]:
    """qpos (T, nq) and fall of the trajectory optimiser's execution of ``ref`` (offline, slower
    than real time; a diverged simulation counts as a fall at the first frame)."""
    try:
        result = optimise_reference(ref, spec, control, seed)
    except Diverged:
        return ref.qpos[:1].copy(), True
    return result["qpos"], bool(result["fell"])


def wbc_executor(wbc: WholeBodyController, make_env: Callable[[list], Any]
                 ) -> Callable[[Any, int], tuple[np.ndarray, bool]]:
    """(reference, seed) → (qpos, fell) of the whole-body controller tracking the reference in
    a fresh env (``make_env``: absolute actions, randomisation as evaluation)."""
    def run(ref, seed: int) -> tuple[np.ndarray, bool]:
        env = make_env([ref])
        try:
            return rollout_qpos(env, lambda obs: wbc.action(env), 0, seed)
        finally:
            env.close()
    return run


def generation_latency(generator, keywords: Sequence[str], seed: int,
                       options: Mapping[str, Any]) -> dict[str, float]:
    """Seconds the LM + decoder take to generate one clip of each keyword (one sample, timed);
    ``seed``: the config's root seed, ``options``: the generation settings (``motion.generate``)."""
    out = {}
    for index, keyword in enumerate(keywords):
        start = time.perf_counter()
        generator.generate(description(keyword), 1, keyword_seed(seed, index), options)
        out[keyword] = time.perf_counter() - start
    return out


def execute_motions(clips: Sequence[Path], policy_dirs: Mapping[str, Path], release: bool,
                    policy_words: Mapping[str, Sequence[str]], control: ControlSettings,
                    spec: RobotSpec, rollouts: int, return_stance: ReturnStanceSettings,
                    seed: int, judge_path: Path,
                    tokenizer_path: Path, lm_path: Path, generate_options: Any, out_dir: Path,
                    table: Path, latency_path: Path) -> dict[str, float]:
    """Measure every clip's executions and the generation latency; write the executed
    trajectories to ``out_dir``, the rows to ``table`` (:data:`EXECUTION_COLUMNS`) and the
    latency (s per clip per keyword) to ``latency_path``.

    Args:
        policy_dirs: policy name → its folder (releases when ``release``).
        policy_words: the configured policies → the keywords each trained on
            (:func:`e2h.control.clips.policies`); those without a folder are left out.
        rollouts: executions per clip (``closedloop.rollouts_per_clip``);
            ``return_stance``: the way back to the stance; ``seed``: the config's
            root seed; ``generate_options``: the generation settings (``motion.generate``).

    Returns: the run's metrics (executions, seconds, fall and accepted rates, mean generation s).
    """
    torch.set_num_threads(1)
    controller = control.controller
    if controller not in CONTROLLERS:
        raise ValueError(f"control.controller: {controller!r} is not one of {CONTROLLERS}")
    models = ({name: load_policy(folder, spec, control.env, release)[0]
               for name, folder in policy_dirs.items()} if controller == "policy"
              else {name: OpenLoop(spec.n_joints) for name in policy_dirs})
    words = {p: w for p, w in policy_words.items() if p in models}
    by_keyword: dict[str, list[Path]] = {}
    for path in clips:
        by_keyword.setdefault(clip_keyword(path), []).append(path)
    policy_of, trained = policy_assignment(sorted(by_keyword), words)
    sim = RobotModel.load(spec, float(control.env.sim_dt))
    dt = sim.sim_dt * int(control.env.decimation)
    randomize = bool(control.eval.randomize)
    judge = Judge.from_state(load_torch(judge_path))
    kinematics = RobotModel.load(spec)
    start = time.perf_counter()
    out_dir.mkdir(parents=True, exist_ok=True)
    def make_env(refs, settings: ControlSettings = control):
        return TienKungEnv(references=refs, settings=settings, spec=spec, randomize=randomize,
                           random_start=False)

    executor = None
    if controller == "optimiser":
        def executor(ref, s):
            return optimised_qpos(ref, spec, control, s)
    elif controller == "wbc":
        executor = wbc_executor(WholeBodyController(sim, control),
                                lambda refs: make_env(refs, wbc_settings(control)))

    rows = measure_executions(
        by_keyword, models, policy_of, trained, make_env=make_env,
        load_refs=lambda paths: load_references(paths, sim, dt), judge=judge,
        robot_kinematics=kinematics, out_dir=out_dir, rollouts=int(rollouts),
        seed=derive_seed(seed, 23), robot_name=spec.name,
        stance=StanceReturn(sim, dt, return_stance, make_env),
        execute=executor, executor=None if controller == "policy" else controller)
    execute_s = time.perf_counter() - start
    generator = MotionGenerator.load(tokenizer_path, lm_path)
    latency = generation_latency(generator, sorted(by_keyword), int(seed), generate_options)
    write_tsv(table, EXECUTION_COLUMNS, rows)
    write_json(latency_path, {"generation_s": latency, "unit": "s per clip, LM + decoder, "
                              "one thread, one sample timed per keyword",
                              "controller": controller})
    accepted = [not r["fell"] and r["judged"] == r["keyword"] for r in rows]
    returned = [r for r in rows if r["controller"] == "policy" and not r["fell"]]
    metrics = {"executions": float(len(rows)), "seconds": execute_s,
               f"controller_{controller}": 1.0,
               "return_s_mean": (float(np.mean([r["return_s"] for r in returned]))
                                 if returned else float("nan")),
               "return_fall_rate": (float(np.mean([r["return_fell"] for r in returned]))
                                    if returned else float("nan")),
               "fall_rate": float(np.mean([r["fell"] for r in rows])),
               "accepted_rate": float(np.mean(accepted)),
               "generation_s_mean": float(np.mean(list(latency.values())))}
    for keyword in sorted(by_keyword):
        mine = [a for a, r in zip(accepted, rows, strict=True) if r["keyword"] == keyword]
        metrics[f"accepted.{keyword}"] = float(np.mean(mine))
    log.info("executions by the %s: %s", controller,
             {k: round(v, 3) for k, v in metrics.items()})
    return metrics
