"""The robot clip: one trajectory of the robot, the file contract between motion, control and the
closed loop (``results/motion/robot/{clip}.npz`` and every executed or generated trajectory).

Fields (npz keys), MuJoCo conventions of :mod:`e2h.robot.model`:

* ``qpos`` (T, 7+n): free-joint position (m), quaternion wxyz, joints in spec order (rad);
* ``fps``; ``keyword``; ``robot`` (the spec's name); ``name``; ``source`` (how it was made:
  ``retargeted``, ``feasible``, ``executed``, ...; empty when unknown);
* optional ``qvel`` (T, 6+n) (root linear velocity world, angular velocity root frame, joint
  rad/s), ``contacts`` (T, 2) bool (left, right foot), ``targets`` (T, K, 3) the scaled human
  keypoints retargeting tracked and ``keypoints`` (K,) their SMPL names;
* ``extras``: scalar facts of the writer (``scale``, ``survived``, ``fell``), kept as they are.

:meth:`RobotClip.load` is the one reader: it validates shapes against the robot and names the
file and field of anything wrong (:class:`~e2h.errors.E2HInputError`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from e2h.errors import E2HInputError
from e2h.io_utils import atomic_path

if TYPE_CHECKING:  # the clip itself needs no MuJoCo (stages without it read clips too)
    from e2h.robot.model import RobotModel

OPTIONAL_ARRAYS = ("qvel", "contacts", "targets", "keypoints")
TEXT_FIELDS = ("keyword", "robot", "name", "source")


@dataclass(frozen=True)
class RobotClip:
    """A robot trajectory (see the module docstring for shapes and units)."""

    qpos: np.ndarray
    fps: float
    keyword: str
    robot: str
    name: str = ""
    source: str = ""
    qvel: np.ndarray | None = None
    contacts: np.ndarray | None = None
    targets: np.ndarray | None = None
    keypoints: tuple[str, ...] | None = None
    extras: Mapping[str, Any] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return int(len(self.qpos))

    @property
    def duration_s(self) -> float:
        return (self.n_frames - 1) / self.fps

    def save(self, path: Path | str) -> None:
        """Write the clip npz atomically (optional fields only when present)."""
        arrays: dict[str, Any] = {"qpos": self.qpos}
        for key in ("qvel", "contacts"):
            if getattr(self, key) is not None:
                arrays[key] = getattr(self, key)
        arrays["fps"] = np.float64(self.fps)
        for key in TEXT_FIELDS:
            arrays[key] = np.str_(getattr(self, key))
        if self.targets is not None:
            arrays["targets"] = self.targets
        if self.keypoints is not None:
            arrays["keypoints"] = np.array(self.keypoints)
        for key, value in self.extras.items():
            arrays[key] = np.asarray(value)
        with atomic_path(path) as tmp:
            np.savez(tmp, **arrays)

    @classmethod
    def load(cls, path: Path | str, robot: RobotModel | None = None,
             require: Sequence[str] = (), min_frames: int = 1) -> RobotClip:
        """Read and validate a robot clip.

        Args:
            robot: when given, ``qpos``/``qvel`` widths and the ``robot`` name are checked
                against it.
            require: optional fields that must be present (e.g. ``("qvel", "contacts")``).
            min_frames: the fewest frames accepted.
        """
        path = Path(path)
        data = _read_npz(path)
        for key in ("qpos", "fps", *require):
            if key not in data:
                raise E2HInputError(path, key, "missing key in robot clip")
        qpos = np.asarray(data.pop("qpos"), dtype=np.float64)
        nq = robot.model.nq if robot is not None else None
        if qpos.ndim != 2 or (nq is not None and qpos.shape[1] != nq) or len(qpos) < min_frames:
            want = f"(T>={min_frames}, {nq if nq is not None else 'nq'})"
            raise E2HInputError(path, "qpos", f"shape {qpos.shape}, expected {want}")
        _require_finite(path, "qpos", qpos)
        fps = float(data.pop("fps"))
        if not fps > 0:
            raise E2HInputError(path, "fps", f"{fps} is not positive")
        texts = {k: str(data.pop(k)) if k in data else "" for k in TEXT_FIELDS}
        if robot is not None and texts["robot"] and texts["robot"] != robot.spec.name:
            raise E2HInputError(path, "robot", f"{texts['robot']} is not {robot.spec.name}")
        qvel = data.pop("qvel", None)
        if qvel is not None:
            qvel = np.asarray(qvel, dtype=np.float64)
            nv = robot.model.nv if robot is not None else qvel.shape[-1]
            if qvel.shape != (len(qpos), nv):
                raise E2HInputError(path, "qvel",
                                    f"shape {qvel.shape}, expected ({len(qpos)}, {nv})")
            _require_finite(path, "qvel", qvel)
        contacts = data.pop("contacts", None)
        if contacts is not None:
            if contacts.shape != (len(qpos), 2):
                raise E2HInputError(path, "contacts",
                                    f"shape {contacts.shape}, expected ({len(qpos)}, 2)")
            contacts = np.asarray(contacts, dtype=bool)
        targets = data.pop("targets", None)
        keypoints = data.pop("keypoints", None)
        return cls(qpos=qpos, fps=fps, qvel=qvel, contacts=contacts, targets=targets,
                   keypoints=tuple(str(k) for k in keypoints) if keypoints is not None else None,
                   extras={k: v[()] if v.ndim == 0 else v for k, v in data.items()},
                   **texts)


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    if not path.is_file():
        raise E2HInputError(path, "<file>", "robot clip does not exist")
    try:
        with np.load(path, allow_pickle=False) as npz:
            return {k: npz[k] for k in npz.files}
    except (OSError, ValueError, EOFError) as err:
        raise E2HInputError(path, "<file>", f"not a readable npz ({err})") from None


def _require_finite(path: Path, key: str, values: np.ndarray) -> None:
    if not np.isfinite(values).all():
        frame, column = (int(v) for v in np.argwhere(~np.isfinite(values))[0])
        raise E2HInputError(path, f"{key} frame {frame} column {column}", "non-finite value")
