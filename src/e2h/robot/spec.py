"""What a robot is: MJCF, actuated joints, keypoint and sole sites, the nominal stand.

A :class:`RobotSpec` is built from the ``robot`` config section. With no overrides it describes the
built-in Tien Kung Lite (``assets/tienkung_lite.xml``); another robot plugs in by giving its MJCF
path, its joint list and a keypoint map (human SMPL joint name → MJCF site or body name).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from e2h.config import ConfigError
from e2h.robot.settings import RobotSettings
from e2h.settings import from_config

ASSETS_DIR = Path(__file__).resolve().parent / "assets"

TIENKUNG_JOINTS: tuple[str, ...] = (
    "hip_roll_l_joint", "hip_yaw_l_joint", "hip_pitch_l_joint", "knee_pitch_l_joint",
    "ankle_pitch_l_joint", "ankle_roll_l_joint",
    "hip_roll_r_joint", "hip_yaw_r_joint", "hip_pitch_r_joint", "knee_pitch_r_joint",
    "ankle_pitch_r_joint", "ankle_roll_r_joint",
    "shoulder_pitch_l_joint", "shoulder_roll_l_joint", "shoulder_yaw_l_joint", "elbow_l_joint",
    "shoulder_pitch_r_joint", "shoulder_roll_r_joint", "shoulder_yaw_r_joint", "elbow_r_joint",
)

# SMPL joint (see e2h.formats.skeleton.SMPL_JOINTS) → MJCF site. These 13 points carry the IK.
TIENKUNG_KEYPOINTS: dict[str, str] = {
    "pelvis": "kp_pelvis",
    "left_knee": "kp_left_knee", "right_knee": "kp_right_knee",
    "left_ankle": "kp_left_ankle", "right_ankle": "kp_right_ankle",
    "left_foot": "kp_left_toe", "right_foot": "kp_right_toe",
    "left_shoulder": "kp_left_shoulder", "right_shoulder": "kp_right_shoulder",
    "left_elbow": "kp_left_elbow", "right_elbow": "kp_right_elbow",
    "left_wrist": "kp_left_hand", "right_wrist": "kp_right_hand",
}

TIENKUNG_DEFAULT_POSE: tuple[float, ...] = (
    0.0, 0.0, -0.25, 0.5, -0.25, 0.0,
    0.0, 0.0, -0.25, 0.5, -0.25, 0.0,
    0.0, 0.1, 0.0, -0.3,
    0.0, -0.1, 0.0, -0.3,
)

TIENKUNG_SOLE_SITES: dict[str, tuple[str, ...]] = {
    "left": ("sole_l_fl", "sole_l_fr", "sole_l_bl", "sole_l_br"),
    "right": ("sole_r_fl", "sole_r_fr", "sole_r_bl", "sole_r_br"),
}


@dataclass(frozen=True)
class RobotSpec:
    """A floating-base robot as retargeting sees it.

    Attributes:
        name: label written into robot clips (``robot`` field).
        mjcf: the robot MJCF (no floor needed; retargeting only uses kinematics).
        scene: MJCF with a floor, for simulation and rendering (defaults to ``mjcf``).
        joints: actuated hinge joints in output order (``qpos[:, 7:]`` follows this order).
        keypoints: SMPL joint name → site (or body) name whose position the IK tracks.
        root_body: the floating-base body (its free joint is the first 7 qpos).
        sole_sites: ``{"left": (...), "right": (...)}`` sole corner sites for ground contact.
        default_pose: joint angles (rad), in ``joints`` order, of the nominal stand.
    """

    name: str
    mjcf: Path
    joints: tuple[str, ...]
    keypoints: Mapping[str, str]
    sole_sites: Mapping[str, tuple[str, ...]]
    default_pose: tuple[float, ...]
    root_body: str = "pelvis"
    scene: Path | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def scene_path(self) -> Path:
        return self.scene or self.mjcf


def tienkung_lite() -> RobotSpec:
    """The built-in Tien Kung Lite description (20 DoF)."""
    return RobotSpec(
        name="tienkung_lite",
        mjcf=ASSETS_DIR / "tienkung_lite.xml",
        scene=ASSETS_DIR / "tienkung_lite_scene.xml",
        joints=TIENKUNG_JOINTS,
        keypoints=dict(TIENKUNG_KEYPOINTS),
        sole_sites=dict(TIENKUNG_SOLE_SITES),
        default_pose=TIENKUNG_DEFAULT_POSE,
    )


def robot_spec(settings: RobotSettings) -> RobotSpec:
    """The robot the settings describe (null entries fall back to the Tien Kung Lite).

    ``mjcf`` may be absolute or relative to the working directory.

    Raises:
        ConfigError: ``mjcf`` is set without ``joints``, ``keypoints`` or ``sole_sites``, or
            ``default_pose`` has the wrong length.
    """
    base = tienkung_lite()
    hip_sites = {"hip_sites": dict(settings.hip_sites or {})}
    if settings.mjcf is None:
        return RobotSpec(
            name=settings.name or base.name, mjcf=base.mjcf, scene=base.scene,
            joints=tuple(settings.joints or base.joints),
            keypoints=dict(settings.keypoints or base.keypoints),
            sole_sites={k: tuple(v) for k, v in (settings.sole_sites or base.sole_sites).items()},
            default_pose=tuple(settings.default_pose or base.default_pose),
            root_body=settings.root_body or base.root_body, extra=hip_sites,
        )
    missing = [k for k in ("joints", "keypoints", "sole_sites") if not getattr(settings, k)]
    if missing:
        raise ConfigError(f"config key robot.{missing[0]}: required when robot.mjcf is set")
    joints = tuple(settings.joints)
    pose = tuple(settings.default_pose or (0.0,) * len(joints))
    if len(pose) != len(joints):
        raise ConfigError(f"config key robot.default_pose: {len(pose)} values for "
                          f"{len(joints)} joints")
    return RobotSpec(
        name=settings.name or Path(settings.mjcf).stem, mjcf=Path(settings.mjcf),
        scene=Path(settings.scene) if settings.scene else None, joints=joints,
        keypoints=dict(settings.keypoints),
        sole_sites={k: tuple(v) for k, v in settings.sole_sites.items()},
        default_pose=pose, root_body=settings.root_body or "pelvis", extra=hip_sites,
    )


def robot_spec_from_config(config: Mapping[str, Any]) -> RobotSpec:
    """:func:`robot_spec` of the config's ``robot`` section (for commands, at the edge)."""
    return robot_spec(from_config(RobotSettings, config))
