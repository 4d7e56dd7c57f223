"""BVH files: the parser (any joint tree and channel order) and its forward kinematics.

Rotations compose in channel order (intrinsic, as BVH specifies; e.g. CMU's ``Zrotation
Yrotation Xrotation`` → R = Rz · Ry · Rx). Lengths stay in file units here; the length unit is
inferred from the rest stature (:func:`bvh_stature_units`) by :func:`e2h.motion.io.read_bvh`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from e2h.errors import E2HInputError


@dataclass
class BvhSkeleton:
    """A parsed BVH: joint names, parents, rest offsets (file units), channels, frames."""

    names: list[str]
    parents: list[int]
    offsets: np.ndarray             # (J, 3) parent-relative rest offsets, file units
    channels: list[list[str]]       # per joint, e.g. ["Xposition", ..., "Zrotation"]
    end_sites: dict[int, np.ndarray]  # joint index → End Site offset
    motion: np.ndarray              # (T, n_channels) raw channel values (degrees, file units)
    frame_time: float


_AXES = {"X": 0, "Y": 1, "Z": 2}


def parse_bvh(path: Path | str) -> BvhSkeleton:
    """Parse a BVH file (HIERARCHY + MOTION) of any joint tree and channel order.

    Raises:
        E2HInputError: naming the file and the offending field (line number included).
    """
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise E2HInputError(path, "<file>", f"cannot read ({err})") from None
    lines = text.splitlines()
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[list[str]] = []
    end_sites: dict[int, np.ndarray] = {}
    stack: list[int] = []
    in_end_site = False
    pending: int | None = None  # joint opened by ROOT/JOINT whose '{' is awaited
    i = 0
    if not lines or lines[0].strip() != "HIERARCHY":
        raise E2HInputError(path, "HIERARCHY", "file must start with HIERARCHY")
    for i in range(1, len(lines)):
        tokens = lines[i].split()
        if not tokens:
            continue
        head = tokens[0]
        where = f"line {i + 1}"
        if head in ("ROOT", "JOINT"):
            if len(tokens) < 2:
                raise E2HInputError(path, f"{head} ({where})", "missing joint name")
            if head == "ROOT" and names:
                raise E2HInputError(path, f"ROOT ({where})", "only one ROOT is supported")
            names.append(tokens[1])
            parents.append(stack[-1] if stack else -1)
            offsets.append([0.0, 0.0, 0.0])
            channels.append([])
            pending = len(names) - 1
        elif head == "End":
            in_end_site = True
        elif head == "{":
            if in_end_site:
                continue
            if pending is None:
                raise E2HInputError(path, f"hierarchy ({where})", "unexpected '{'")
            stack.append(pending)
            pending = None
        elif head == "}":
            if in_end_site:
                in_end_site = False
            elif stack:
                stack.pop()
            else:
                raise E2HInputError(path, f"hierarchy ({where})", "unbalanced '}'")
        elif head == "OFFSET":
            try:
                values = [float(v) for v in tokens[1:4]]
            except ValueError:
                raise E2HInputError(path, f"OFFSET ({where})", "non-numeric value") from None
            if len(values) != 3:
                raise E2HInputError(path, f"OFFSET ({where})", "needs 3 numbers")
            if in_end_site:
                end_sites[stack[-1]] = np.array(values)
            elif pending is not None or stack:
                offsets[pending if pending is not None else stack[-1]] = values
        elif head == "CHANNELS":
            joint = stack[-1] if stack else None
            try:
                count = int(tokens[1])
            except (IndexError, ValueError):
                raise E2HInputError(path, f"CHANNELS ({where})", "missing channel count") from None
            names_here = tokens[2:]
            bad = [c for c in names_here
                   if not re.fullmatch(r"[XYZ](position|rotation)", c)]
            if joint is None or len(names_here) != count or bad:
                raise E2HInputError(path, f"CHANNELS ({where})",
                                    f"expected {count} of [XYZ]position/rotation, got "
                                    f"{names_here}")
            channels[joint] = names_here
        elif head == "MOTION":
            break
        else:
            raise E2HInputError(path, f"hierarchy ({where})", f"unknown keyword {head!r}")
    else:
        raise E2HInputError(path, "MOTION", "section missing")
    if stack or not names:
        raise E2HInputError(path, "HIERARCHY", "unbalanced braces or no joints")
    try:
        n_frames = int(lines[i + 1].split(":")[1])
        frame_time = float(lines[i + 2].split(":")[1])
    except (IndexError, ValueError):
        raise E2HInputError(path, "MOTION Frames/Frame Time", "missing or not a number") from None
    if frame_time <= 0:
        raise E2HInputError(path, "MOTION Frame Time", f"must be > 0, got {frame_time}")
    n_channels = sum(len(c) for c in channels)
    rows = [ln for ln in lines[i + 3:] if ln.strip()]
    if len(rows) < n_frames:
        raise E2HInputError(path, "MOTION Frames", f"header says {n_frames} frames, file has "
                            f"{len(rows)}")
    try:
        motion = np.array([[float(v) for v in row.split()] for row in rows[:n_frames]])
    except ValueError:
        raise E2HInputError(path, "MOTION", "non-numeric channel value") from None
    if motion.ndim != 2 or motion.shape[1] != n_channels:
        widths = sorted({len(r.split()) for r in rows[:n_frames]})
        raise E2HInputError(path, "MOTION", f"each frame needs {n_channels} values (from the "
                            f"CHANNELS lines), found {widths}")
    if n_frames < 2:
        raise E2HInputError(path, "MOTION Frames", "needs at least 2 frames")
    bad = np.argwhere(~np.isfinite(motion))
    if len(bad):
        frame, column = (int(v) for v in bad[0])
        labels = [f"{name} {chan}" for name, chans in zip(names, channels, strict=True)
                  for chan in chans]
        raise E2HInputError(path, f"MOTION frame {frame} channel {labels[column]}",
                            f"non-finite value {motion[frame, column]} ({len(bad)} non-finite "
                            f"values in {len(np.unique(bad[:, 0]))} frames; frames count from 0)")
    return BvhSkeleton(names=names, parents=parents, offsets=np.array(offsets),
                       channels=channels, end_sites=end_sites, motion=motion,
                       frame_time=frame_time)


def bvh_forward_kinematics(skel: BvhSkeleton) -> tuple[np.ndarray, np.ndarray]:
    """Global joint positions (T, J, 3) and rotations (T, J, 3, 3), file units and axes.

    Rotation channels of a joint compose in the order listed (``Zrotation Yrotation Xrotation``
    → R = Rz · Ry · Rx, i.e. intrinsic ZYX); position channels replace the rest offset.
    """
    n_frames = skel.motion.shape[0]
    n_joints = len(skel.names)
    positions = np.zeros((n_frames, n_joints, 3))
    rotations = np.zeros((n_frames, n_joints, 3, 3))
    column = 0
    for j in range(n_joints):
        chans = skel.channels[j]
        values = skel.motion[:, column:column + len(chans)]
        column += len(chans)
        local_pos = np.broadcast_to(skel.offsets[j], (n_frames, 3)).copy()
        rot_axes = ""
        rot_cols = []
        for k, name in enumerate(chans):
            if name.endswith("position"):
                local_pos[:, _AXES[name[0]]] = values[:, k]
            else:
                rot_axes += name[0]
                rot_cols.append(k)
        if rot_axes:
            local_rot = Rotation.from_euler(rot_axes.upper(), values[:, rot_cols],
                                            degrees=True).as_matrix()
        else:
            local_rot = np.broadcast_to(np.eye(3), (n_frames, 3, 3))
        parent = skel.parents[j]
        if parent < 0:
            positions[:, j] = local_pos
            rotations[:, j] = local_rot
        else:
            positions[:, j] = positions[:, parent] + np.einsum(
                "tij,tj->ti", rotations[:, parent], local_pos)
            rotations[:, j] = rotations[:, parent] @ local_rot
    return positions, rotations


def rest_motion(skel: BvhSkeleton) -> np.ndarray:
    """One frame of channel values for the rest skeleton: zero rotations, the root at the
    origin, and every other joint's position channels at its OFFSET (files that give every
    joint position channels, as Bandai's, repeat the offsets there)."""
    frame = np.zeros((1, skel.motion.shape[1]))
    column = 0
    for j, chans in enumerate(skel.channels):
        for k, name in enumerate(chans):
            if name.endswith("position") and skel.parents[j] >= 0:
                frame[0, column + k] = skel.offsets[j][_AXES[name[0]]]
        column += len(chans)
    return frame


def bvh_stature_units(skel: BvhSkeleton, up_axis: int = 1,
                      ends: tuple[Sequence[int], Sequence[int]] | None = None) -> float:
    """Stature in file units: the straightened length of the leg chain plus the head chain.

    The leg chain runs from the lowest End Site (the toe) up to where it meets the head chain
    (the pelvis), the head chain from there to the highest End Site (the head). Bones are counted
    with their full length when they point mostly up or down (so splayed rest legs, like CMU's
    20-degree ones, do not shorten the estimate) and skipped when mostly horizontal (the foot).
    The pose read is the rest skeleton (zero rotations). Where that is not a standing pose (it
    spans less than half the chains' length vertically, as Bandai's, whose joint frames are
    turned), the stature is the two chains' whole length between their end *joints* (every
    bone by its median length over the motion's frames; End Sites are left out, as exports of
    one skeleton differ there: Bandai's normal-style files add a 10 cm head top and 5 cm toe
    tips, its other files none), the tips chosen by their median height; ``ends`` (joints of
    the feet, joints of the head), when given, restrict the lowest tip to End Sites below the
    first and the highest to End Sites below the second (a waving hand is no head).
    scale = ``stature_m / stature``.
    """
    if not skel.end_sites:
        raise ValueError("skeleton has no End Site")
    rest = BvhSkeleton(skel.names, skel.parents, skel.offsets, skel.channels, skel.end_sites,
                       rest_motion(skel), skel.frame_time)
    stature, extent, total = _chain_stature(skel, *bvh_forward_kinematics(rest), up_axis)
    if extent >= 0.5 * total:
        return stature
    return _chain_stature(skel, *bvh_forward_kinematics(skel), up_axis, ends,
                          end_sites=False)[2]


def _below(skel: BvhSkeleton, joints: Sequence[int]) -> set[int]:
    """End-Site joints at or below any of ``joints``."""
    out = set()
    for j in skel.end_sites:
        k = j
        while k >= 0 and k not in joints:
            k = skel.parents[k]
        if k >= 0:
            out.add(j)
    return out


def _chain_stature(skel: BvhSkeleton, positions: np.ndarray, rotations: np.ndarray,
                   up_axis: int, ends: tuple[Sequence[int], Sequence[int]] | None = None,
                   end_sites: bool = True) -> tuple[float, float, float]:
    """(stature, vertical extent of the two tips, total chain length) of a pose (T, J, 3);
    ``end_sites``: count the End Site bones."""
    tips = {j: positions[:, j] + np.einsum("tij,j->ti", rotations[:, j], off)
            for j, off in skel.end_sites.items()}
    height = {j: float(np.median(t[:, up_axis])) for j, t in tips.items()}
    low, high = (_below(skel, e) for e in ends) if ends else (set(height), set(height))
    lowest = min(low or height, key=height.get)
    highest = max(high or height, key=height.get)

    def ancestors(joint: int) -> list[int]:
        chain = [joint]
        while skel.parents[chain[-1]] >= 0:
            chain.append(skel.parents[chain[-1]])
        return chain

    above = ancestors(highest)
    meet = next(j for j in ancestors(lowest) if j in above)

    def chain_lengths(joint: int) -> tuple[float, float]:
        bones = [tips[joint] - positions[:, joint]] if end_sites else []
        while joint != meet:
            bones.append(positions[:, joint] - positions[:, skel.parents[joint]])
            joint = skel.parents[joint]
        vertical = total = 0.0
        for bone in bones:
            norms = np.linalg.norm(bone, axis=-1)
            length = float(np.median(norms))
            total += length
            share = np.abs(bone[:, up_axis]) / np.maximum(norms, 1e-12)
            if length > 0 and np.median(share) >= 0.5:
                vertical += length
        return vertical, total

    (v_low, t_low), (v_high, t_high) = chain_lengths(lowest), chain_lengths(highest)
    return v_low + v_high, height[highest] - height[lowest], t_low + t_high


def drop_reference_frame(positions: np.ndarray, factor: float = 5.0) -> int:
    """Number of leading frames to drop (0 or 1): a rest/T-pose reference frame that some BVH
    conversions (e.g. CMU's) put first is discontinuous with the motion that follows.

    Args:
        positions: (T, J, 3) global joint positions.
    """
    if positions.shape[0] < 4:
        return 0
    steps = np.abs(np.diff(positions, axis=0)).max(axis=(1, 2))
    typical = np.percentile(steps[1:], 99)
    return int(steps[0] > factor * max(typical, 1e-9))


def format_bvh(skel: BvhSkeleton, decimals: int = 6) -> str:
    """The BVH text of a skeleton and its motion: the inverse of :func:`parse_bvh`.

    Joints are written in index order, so every joint's parent must come before it (as
    :func:`parse_bvh` returns them).
    """
    if any(p >= j for j, p in enumerate(skel.parents)) or skel.parents[0] != -1:
        raise ValueError("joints must come after their parents, the first being the root")
    children: dict[int, list[int]] = {j: [] for j in range(len(skel.names))}
    for j, p in enumerate(skel.parents[1:], start=1):
        children[p].append(j)
    lines = ["HIERARCHY"]

    def numbers(values: np.ndarray) -> str:
        return " ".join(f"{v:.{decimals}f}" for v in values)

    def joint(j: int, depth: int) -> None:
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if j == 0 else 'JOINT'} {skel.names[j]}")
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET {numbers(skel.offsets[j])}")
        chans = skel.channels[j]
        lines.append(f"{pad}  CHANNELS {len(chans)} {' '.join(chans)}".rstrip())
        for child in children[j]:
            joint(child, depth + 1)
        if j in skel.end_sites:
            lines.extend([f"{pad}  End Site", f"{pad}  {{",
                          f"{pad}    OFFSET {numbers(skel.end_sites[j])}", f"{pad}  }}"])
        lines.append(pad + "}")

    joint(0, 0)
    lines += ["MOTION", f"Frames: {skel.motion.shape[0]}", f"Frame Time: {skel.frame_time:.8f}"]
    lines += [numbers(row) for row in skel.motion]
    return "\n".join(lines) + "\n"
