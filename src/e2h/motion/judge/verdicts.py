"""The judge over files: one TSV row per clip (file, predicted keyword, top 3, their
probabilities, the keyword the clip carries)."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

import numpy as np

from e2h.motion.judge.inputs import load_human_points, load_robot_points
from e2h.motion.judge.model import Judge
from e2h.motion.settings import MotionSettings
from e2h.robot.model import RobotModel

VERDICT_COLUMNS = ("file", "predicted", "top3", "probabilities", "true_keyword")


def judge_files(judge_path: Path, paths: Sequence[Path], stream: TextIO,
                robot: RobotModel | None = None, motion: MotionSettings | None = None) -> None:
    """The ``judge`` action: load the judge (model file), judge each clip and write its row to
    ``stream`` (:func:`write_verdicts`)."""
    write_verdicts(Judge.load(judge_path), paths, stream, robot, motion)


def write_verdicts(judge: Judge, paths: Sequence[Path], stream: TextIO,
                   robot: RobotModel | None = None, motion: MotionSettings | None = None
                   ) -> None:
    """Judge each clip and write its row to ``stream`` (tab-separated, a header first).

    With ``robot`` the files are robot clips (keypoints by forward kinematics), else human
    clips read with ``motion``'s reader settings (see :func:`load_human_points`).
    """
    writer = csv.writer(stream, delimiter="\t", lineterminator="\n")
    writer.writerow(VERDICT_COLUMNS)
    for path in paths:
        if robot is not None:
            clip = load_robot_points(path, judge.names, robot)
        else:
            clip = load_human_points(path, judge.names, motion)
        _, probs = judge.judge(clip.points)
        order = np.argsort(-probs)
        writer.writerow([str(path), judge.keywords[order[0]],
                         ",".join(judge.keywords[i] for i in order[:3]),
                         ",".join(f"{judge.keywords[i]}:{probs[i]:.3f}" for i in order[:3]),
                         clip.keyword])
    stream.flush()
