"""The ``robot`` config section (null everywhere → the built-in Tien Kung Lite)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from e2h.settings import section


@section("robot")
@dataclass(frozen=True, kw_only=True)
class RobotSettings:
    """Another robot plugs in with ``mjcf`` + ``joints`` + ``keypoints`` + ``sole_sites``."""

    name: str | None = None
    mjcf: str | None = None
    scene: str | None = None
    root_body: str | None = None
    joints: tuple[str, ...] | None = None
    keypoints: Mapping[str, str] | None = None
    hip_sites: Mapping[str, str] | None = None
    sole_sites: Mapping[str, tuple[str, ...]] | None = None
    default_pose: tuple[float, ...] | None = None
