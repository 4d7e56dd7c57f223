"""The human/robot figure strip of a retargeted clip, and the stick-figure edges."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from e2h.io_utils import atomic_path
from e2h.robot.clip import RobotClip
from e2h.robot.model import RobotModel

# Stick-figure edges, SMPL joint indices (human) and keypoint names (robot).
HUMAN_EDGES = [(0, 1), (1, 4), (4, 7), (7, 10), (0, 2), (2, 5), (5, 8), (8, 11), (0, 3), (3, 6),
               (6, 9), (9, 12), (12, 15), (9, 13), (13, 16), (16, 18), (18, 20), (9, 14),
               (14, 17), (17, 19), (19, 21)]
ROBOT_EDGES = [("pelvis", "left_knee"), ("left_knee", "left_ankle"), ("left_ankle", "left_foot"),
               ("pelvis", "right_knee"), ("right_knee", "right_ankle"),
               ("right_ankle", "right_foot"), ("pelvis", "left_shoulder"),
               ("pelvis", "right_shoulder"), ("left_shoulder", "right_shoulder"),
               ("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist"),
               ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist")]


def figure_strip(human_joints: np.ndarray, robot_clip: RobotClip,
                 robot: RobotModel, path: Path | str, n_panels: int = 6,
                 title: str = "") -> None:
    """PNG strip: ``n_panels`` evenly spaced frames, human (top, metres as recorded) above the
    robot (bottom: its keypoint skeleton, blue; the scaled human targets, grey dashed), drawn
    in an oblique view (2-D projection, which is much faster than matplotlib's 3-D axes)."""
    import matplotlib  # heavy: matplotlib loads only where a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # heavy: as above

    qpos = robot_clip.qpos
    targets = np.asarray(robot_clip.targets)
    names = list(robot_clip.keypoints)
    robot_edges = [(names.index(a), names.index(b)) for a, b in ROBOT_EDGES]
    frames = np.linspace(0, len(qpos) - 1, n_panels).round().astype(int)
    azimuth = np.radians(30.0)

    def project(points: np.ndarray, centre: np.ndarray) -> np.ndarray:
        rel = points - centre
        return np.stack([rel[:, 1] * np.cos(azimuth) - rel[:, 0] * np.sin(azimuth),
                         points[:, 2]], axis=1)

    fig, axes = plt.subplots(2, n_panels, figsize=(1.6 * n_panels, 4.2), squeeze=False)
    for col, t in enumerate(frames):
        robot.forward(qpos[t])
        sites = robot.data.site_xpos[robot.keypoint_sites].copy()
        panels = [(human_joints[t], HUMAN_EDGES, "tab:orange", None),
                  (sites, robot_edges, "tab:blue", targets[t])]
        for row, (points, edges, colour, ghost) in enumerate(panels):
            ax = axes[row, col]
            centre = points.mean(axis=0)
            if ghost is not None:
                flat = project(ghost, centre)
                for a, b in edges:
                    ax.plot(flat[[a, b], 0], flat[[a, b], 1], color="0.6", lw=1, ls="--")
            flat = project(points, centre)
            for a, b in edges:
                ax.plot(flat[[a, b], 0], flat[[a, b], 1], color=colour, lw=2)
            ax.axhline(0.0, color="0.3", lw=0.8)
            ax.set_xlim(-0.9, 0.9)
            ax.set_ylim(-0.05, 1.9)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            if row == 0:
                ax.set_title(f"frame {t}", fontsize=8)
    fig.suptitle(title or "human (top) / robot (bottom)", fontsize=9)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=0.88, wspace=0.05, hspace=0.05)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=80)
    plt.close(fig)
