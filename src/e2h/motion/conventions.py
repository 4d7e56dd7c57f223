"""BVH joint naming conventions → the 24-joint SMPL skeleton, chosen from the file's joint names.

A :class:`Convention` maps a skeleton's joint names to SMPL joints. Three are built in:

* ``cmu`` — the CMU mocap BVH conversion (31 joints: ``Hips``, ``LHipJoint``, ``LeftUpLeg``, …,
  ``Neck1``, ``LeftHandIndex1``; a T-pose rest skeleton);
* ``bandai`` — the Bandai-Namco-Research-Motiondataset (22 joints: ``joint_Root`` on the floor,
  ``Hips``, ``Spine``, ``Chest``, ``Neck``, ``Head``, ``Shoulder_L``, ``UpperArm_L``,
  ``LowerArm_L``, ``Hand_L``, ``UpperLeg_L``, ``LowerLeg_L``, ``Foot_L``, ``Toes_L``, …; every
  joint has position channels and the rest skeleton is not a standing pose);
* ``mixamo`` — Adobe Mixamo rigs (``mixamorig:Hips``, ``mixamorig:LeftUpLeg``, ``Spine1``,
  ``Spine2``, …; any ``namespace:`` prefix is ignored when matching);
* ``deepmimic`` — DeepMimic's 3-D humanoid as :mod:`e2h.motion.deepmimic` converts its motion
  files (``root``, ``chest``, ``neck``, ``head``, ``left_hip``, ``left_knee``, ``left_ankle``,
  ``left_toe``, ``left_shoulder``, ``left_elbow``, ``left_wrist``, …).

:func:`choose_convention` picks the convention whose required joints the file has (the one
mapping most of its joints when several do), or the one named by ``motion.bvh_convention``; a
file that matches none stops with one line naming the file and the joints the closest
convention lacks. SMPL joints a convention does not map, or maps to a joint on a zero-length
bone, are filled in from their neighbours by the reader (:func:`e2h.motion.io.read_bvh`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from e2h.errors import E2HInputError


@dataclass(frozen=True)
class Convention:
    """A joint naming convention.

    Attributes:
        name: ``cmu``, ``bandai``, ``mixamo``, ``deepmimic`` (or ``custom`` for a configured
            joint map).
        joint_map: file joint name (without namespace prefix) → SMPL joint name.
        optional: joints of ``joint_map`` a file may lack (then filled in from neighbours).
        root_from: ``bvh``: the root orientation is the mapped pelvis joint's BVH rotation
            (its rest frame faces +z with y up, as CMU's); ``joints``: it is built from the
            hip and spine joints (for skeletons whose joint frames are rotated, as Bandai's).
        stature_covers: the share of the stature that the skeleton's measured chain (lowest
            end → root → highest end) spans; 1 where the chain ends at the head top.
    """

    name: str
    joint_map: Mapping[str, str]
    optional: frozenset[str] = field(default_factory=frozenset)
    root_from: str = "bvh"
    stature_covers: float = 1.0

    @property
    def required(self) -> list[str]:
        return [n for n in self.joint_map if n not in self.optional]


def _sides(pairs: Mapping[str, str], left: str, right: str) -> dict[str, str]:
    """A map with ``{side}`` placeholders, written out for both sides."""
    out = {}
    for name, smpl in pairs.items():
        if "{side}" in name:
            out[name.format(side=left)] = smpl.format(side="left")
            out[name.format(side=right)] = smpl.format(side="right")
        else:
            out[name] = smpl
    return out


# CMU (31-joint BVH) → SMPL. Neck → spine3 and Neck1 → neck (CMU's two neck joints). In the
# CMU files Neck and Left/RightShoulder have zero offsets from Spine1, so the reader fills
# spine3 and the collars in between their neighbours (e2h.motion.io._without_zero_bones).
CMU = Convention("cmu", {
    "Hips": "pelvis", "LeftUpLeg": "left_hip", "RightUpLeg": "right_hip",
    "LeftLeg": "left_knee", "RightLeg": "right_knee", "LeftFoot": "left_ankle",
    "RightFoot": "right_ankle", "LeftToeBase": "left_foot", "RightToeBase": "right_foot",
    "Spine": "spine1", "Spine1": "spine2", "Neck": "spine3", "Neck1": "neck", "Head": "head",
    "LeftShoulder": "left_collar", "RightShoulder": "right_collar", "LeftArm": "left_shoulder",
    "RightArm": "right_shoulder", "LeftForeArm": "left_elbow", "RightForeArm": "right_elbow",
    "LeftHand": "left_wrist", "RightHand": "right_wrist", "LeftHandIndex1": "left_hand",
    "RightHandIndex1": "right_hand",
}, optional=frozenset({"LeftHandIndex1", "RightHandIndex1"}))

# Bandai: Spine is 16 cm and Chest 25 cm above the hips (SMPL's spine1 11 cm, spine2 24 cm);
# spine3 (between Chest and Neck) and the hand ends are filled in. Its rest skeleton is not a
# standing pose, so the measured chain is the whole toe → hip → head-joint chain, 146 cm in the
# dataset's skeleton (e2h.motion.bvh.bvh_stature_units); the Head joint (its End Site has zero
# length) stands 138 cm above the floor in a standing frame, the base of the skull, ~87 % of
# the stature (the head is about 1/7.5 of it): stature ~158 cm, covered 146 / 158 = 0.925.
BANDAI = Convention("bandai", _sides({
    "Hips": "pelvis", "Spine": "spine1", "Chest": "spine2", "Neck": "neck", "Head": "head",
    "UpperLeg_{side}": "{side}_hip", "LowerLeg_{side}": "{side}_knee",
    "Foot_{side}": "{side}_ankle", "Toes_{side}": "{side}_foot",
    "Shoulder_{side}": "{side}_collar", "UpperArm_{side}": "{side}_shoulder",
    "LowerArm_{side}": "{side}_elbow", "Hand_{side}": "{side}_wrist",
}, "L", "R"), root_from="joints", stature_covers=0.925)

# Mixamo: three spine joints like SMPL's; the hand end is the middle finger's first joint.
MIXAMO = Convention("mixamo", _sides({
    "Hips": "pelvis", "Spine": "spine1", "Spine1": "spine2", "Spine2": "spine3",
    "Neck": "neck", "Head": "head",
    "{side}UpLeg": "{side}_hip", "{side}Leg": "{side}_knee", "{side}Foot": "{side}_ankle",
    "{side}ToeBase": "{side}_foot", "{side}Shoulder": "{side}_collar",
    "{side}Arm": "{side}_shoulder", "{side}ForeArm": "{side}_elbow",
    "{side}Hand": "{side}_wrist", "{side}HandMiddle1": "{side}_hand",
}, "Left", "Right"), optional=frozenset({"LeftHandMiddle1", "RightHandMiddle1"}),
    root_from="joints")

# DeepMimic's humanoid as e2h.motion.deepmimic writes it (its URDF joint names, plus a toe on
# each foot and a head joint): chest 24 cm above the root (SMPL's spine2), the neck 22 cm above
# it. Its rest skeleton stands: the measured chain (shins, thighs, spine, neck, head and the head
# End Site; the horizontal toe bones are skipped) is 156.9 cm of the humanoid's 161.9 cm (the
# ankles stand 5 cm above the soles).
DEEPMIMIC = Convention("deepmimic", _sides({
    "root": "pelvis", "chest": "spine2", "neck": "neck", "head": "head",
    "{side}_hip": "{side}_hip", "{side}_knee": "{side}_knee", "{side}_ankle": "{side}_ankle",
    "{side}_toe": "{side}_foot", "{side}_shoulder": "{side}_shoulder",
    "{side}_elbow": "{side}_elbow", "{side}_wrist": "{side}_wrist",
}, "left", "right"), root_from="joints", stature_covers=0.969)

CONVENTIONS: dict[str, Convention] = {c.name: c for c in (CMU, BANDAI, MIXAMO, DEEPMIMIC)}
AUTO = "auto"


def base_name(joint: str) -> str:
    """A joint name without its namespace prefix (``mixamorig:Hips`` → ``Hips``)."""
    return joint.rsplit(":", 1)[-1]


def _missing(convention: Convention, names: set[str]) -> list[str]:
    return [n for n in convention.required if n not in names]


def choose_convention(path: Path | str, joints: Sequence[str], requested: str = AUTO,
                      joint_map: Mapping[str, str] | None = None
                      ) -> tuple[Convention, dict[str, str]]:
    """The convention of a skeleton and its map keyed by the file's own joint names.

    Args:
        joints: the file's joint names, as written (prefixes kept).
        requested: ``auto`` (choose from the names) or a name of :data:`CONVENTIONS`.
        joint_map: an explicit map (file joint name → SMPL joint; ``motion.bvh_joint_map``),
            which wins over ``requested``; its hand joints are optional.

    Raises:
        E2HInputError: no convention matches (naming the file and the joints the closest one
            lacks), or the requested one does not (naming the joints it lacks).
    """
    by_base = {base_name(j): j for j in joints}
    names = set(by_base)
    if joint_map:
        convention = Convention("custom", dict(joint_map), frozenset(
            n for n, s in joint_map.items() if s in ("left_hand", "right_hand")))
        names = set(joints)
        by_base = {j: j for j in joints}
        candidates = [convention]
    elif requested == AUTO:
        candidates = list(CONVENTIONS.values())
    elif requested in CONVENTIONS:
        candidates = [CONVENTIONS[requested]]
    else:
        raise E2HInputError(path, "motion.bvh_convention",
                            f"unknown convention {requested!r} (known: {AUTO}, "
                            f"{', '.join(CONVENTIONS)})")
    matching = [c for c in candidates if not _missing(c, names)]
    if not matching:
        closest = min(candidates, key=lambda c: len(_missing(c, names)))
        lacks = _missing(closest, names)
        if joint_map:
            problem = f"joints {lacks} of the joint map (motion.bvh_joint_map) not in file"
        elif requested != AUTO:
            problem = (f"skeleton is not of the {closest.name} convention "
                       f"(motion.bvh_convention): it lacks joints {lacks}")
        else:
            problem = (f"skeleton matches no joint convention ({', '.join(CONVENTIONS)}): the "
                       f"closest, {closest.name}, lacks joints {lacks} (set "
                       f"motion.bvh_joint_map for another skeleton)")
        raise E2HInputError(path, "HIERARCHY", problem)
    best = max(matching, key=lambda c: sum(n in names for n in c.joint_map))
    return best, {by_base[n]: smpl for n, smpl in best.joint_map.items() if n in names}
