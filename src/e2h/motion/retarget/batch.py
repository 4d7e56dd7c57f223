"""Retarget library clips file by file: the robot clip, its metrics json and its figure strip.

Per clip ``{clip}`` (paths from :class:`e2h.paths.WorkflowPaths`): the robot clip
``robot/{clip}.npz`` (written, then read back through :meth:`RobotClip.load`, which validates
it, so the metrics describe what was saved), ``metrics/{clip}.json`` (the clip, keyword, robot,
source and :func:`~e2h.motion.retarget.metrics.clip_metrics` plus ``throughput_fps``, IK frames
per second, and ``scale``) and ``figures/{clip}.png``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from e2h.formats.motion_clip import load_clip
from e2h.io_utils import write_json
from e2h.motion.retarget.figures import figure_strip
from e2h.motion.retarget.metrics import clip_metrics
from e2h.motion.retarget.pipeline import retarget_clip
from e2h.motion.settings import RetargetSettings
from e2h.paths import WorkflowPaths
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RetargetedFile:
    """What one retargeted library clip produced."""

    name: str
    keyword: str
    robot: str
    source: str
    metrics: dict[str, float]
    artifacts: tuple[Path, ...]   # the metrics json and the figure


def retarget_file(clip_path: Path, robot: RobotModel, settings: RetargetSettings, out: Path,
                  metrics_path: Path, figure: Path) -> RetargetedFile:
    """Retarget one human clip file: robot clip ``out``, ``metrics_path`` json, ``figure``."""
    human = load_clip(clip_path)
    result = retarget_clip(human, robot, settings)
    result.clip.save(out)
    saved = RobotClip.load(out, robot)
    metrics = clip_metrics(saved, robot)
    metrics["throughput_fps"] = human.n_frames / max(result.ik_seconds, 1e-9)
    metrics["scale"] = float(saved.extras["scale"])
    payload = {"clip": human.name, "keyword": human.keyword, "robot": saved.robot,
               "source": human.source, **metrics}
    write_json(metrics_path, payload)
    figure_strip(human.joints, saved, robot, figure, n_panels=int(settings.figure_frames),
                 title=f"{human.name} ({human.keyword}): human (top) / {saved.robot} (bottom)")
    log.info("%s: %s", human.name, {k: round(v, 3) for k, v in metrics.items()})
    return RetargetedFile(name=human.name, keyword=human.keyword, robot=saved.robot,
                          source=human.source, metrics=metrics,
                          artifacts=(metrics_path, figure))


def retarget_batch(names: Sequence[str], paths: WorkflowPaths, robot: RobotModel,
                   settings: RetargetSettings,
                   on_clip: Callable[[RetargetedFile], None] | None = None
                   ) -> list[RetargetedFile]:
    """Retarget the library clips ``names`` in order; ``on_clip`` is called after each one
    (the command logs its run there, so each run spans its own clip's work)."""
    done = []
    for name in names:
        result = retarget_file(paths.motion_library_clip(name), robot, settings,
                               paths.robot_clip(name), paths.retarget_metrics(name),
                               paths.retarget_figure(name))
        if on_clip is not None:
            on_clip(result)
        done.append(result)
    return done
