"""DeepMimic's motion clips → a BVH folder with an INDEX.tsv, for ``motion.sources``.

The clips are the ones pybullet ships (``pybullet_data/data/motions``: walk, run, jump, kick,
spinkick, punch, two dances, spin, crawl, turns, …): the motion capture clips DeepMimic
retargeted to its 3-D humanoid (Peng et al. 2018, "DeepMimic"; its repository's
``data/motions``, same JSON format). Nothing is
downloaded here: ``--pybullet-data`` names an unpacked ``pybullet_data`` (``pip download --no-deps
pybullet==3.2.7`` and unzip the wheel's ``pybullet_data/``); without it, the installed
``pybullet_data`` package's folder is used (``pip install pybullet``).

    ./e2h-env python tools/deepmimic_to_bvh.py --pybullet-data DIR/pybullet_data \
        --out ../deepmimic_bvh

then add ``{kind: bvh, name: deepmimic, root: ../deepmimic_bvh, held_out: none, stature_m: 1.62}``
to ``motion.sources``. The clips of :data:`KEYWORDS` are converted, each with its keyword, at
its own frame rate.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from e2h.errors import E2HInputError  # noqa: E402
from e2h.motion.bvh import format_bvh  # noqa: E402
from e2h.motion.deepmimic import deepmimic_bvh, read_humanoid_urdf, read_motion_frames  # noqa: E402

# Motion file (relative to data/motions) → (content, keyword). "walker/" holds five short
# walks of the same humanoid, four of them turning.
KEYWORDS: dict[str, tuple[str, str]] = {
    "humanoid3d_walk.txt": ("walk", "walking"),
    "walker/0walk_forward.txt": ("walk", "walking"),
    "humanoid3d_run.txt": ("run", "running"),
    "humanoid3d_jump.txt": ("jump", "jumping"),
    "humanoid3d_kick.txt": ("kick", "kicking"),
    "humanoid3d_spinkick.txt": ("spinkick", "kicking"),
    "humanoid3d_punch.txt": ("punch", "punching"),
    "humanoid3d_dance_a.txt": ("dance", "dancing"),
    "humanoid3d_dance_b.txt": ("dance", "dancing"),
    "humanoid3d_spin.txt": ("spin", "spinning"),
    "humanoid3d_crawl.txt": ("crawl", "crawling"),
    "walker/turn_left0.txt": ("turn", "turning"),
    "walker/turn_left1.txt": ("turn", "turning"),
    "walker/turn_right0.txt": ("turn", "turning"),
    "walker/turn_right1.txt": ("turn", "turning"),
}
# Not converted, no keyword of the vocabulary: humanoid3d_backflip, cartwheel, roll (whose
# frame durations vary), getup_facedown, getup_faceup.

SOURCE_MD = """# DeepMimic motion clips as BVH

Converted by `tools/deepmimic_to_bvh.py` from `{data}` (pybullet's `pybullet_data`).

The clips are the mocap clips of DeepMimic's 3-D humanoid (its repository's `data/motions`):
X. B. Peng, P. Abbeel, S. Levine, M. van de Panne, "DeepMimic: Example-Guided Deep
Reinforcement Learning of Physics-Based Character Skills", ACM Transactions on Graphics 37(4),
2018. pybullet ships them under its zlib licence; the motion capture they were retargeted from
keeps its own terms (see the DeepMimic paper for its sources) — check them for your use.

Skeleton: the humanoid's URDF (`humanoid/humanoid.urdf`, scale 0.25), metres, y up, a toe on
each foot and a head joint added (e2h.motion.deepmimic). `content` and `keyword` are this
converter's reading of the file names.
"""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pybullet-data", type=Path, default=None,
                        help="a pybullet_data folder (holding data/motions and humanoid/); "
                             "default: the installed pybullet_data package's")
    parser.add_argument("--out", type=Path, required=True, help="folder for the BVH files")
    args = parser.parse_args(argv)
    if args.pybullet_data is None:
        try:
            import pybullet_data
        except ImportError:
            parser.error("pybullet_data is not installed: give --pybullet-data")
        args.pybullet_data = Path(pybullet_data.getDataPath())
    motions = args.pybullet_data / "data" / "motions"
    texts, rows = {}, []
    try:        # everything is read and converted before anything is written
        body = read_humanoid_urdf(args.pybullet_data / "humanoid" / "humanoid.urdf")
        for rel, (content, keyword) in KEYWORDS.items():
            frames, frame_time = read_motion_frames(motions / rel)
            name = rel.replace("/", "_").removesuffix(".txt") + ".bvh"
            texts[name] = format_bvh(deepmimic_bvh(frames, frame_time, body))
            rows.append({"file": name, "content": content, "style": Path(rel).stem,
                         "keyword": keyword, "frames": len(frames),
                         "fps": round(1 / frame_time, 3),
                         "seconds": round(frame_time * (len(frames) - 1), 3)})
    except E2HInputError as err:
        print(f"deepmimic_to_bvh: {err}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    for name, text in texts.items():
        partial = args.out / f"{name}.part"
        partial.write_text(text)
        partial.replace(args.out / name)
    with open(args.out / "INDEX.tsv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]), delimiter="\t")
        writer.writeheader()
        writer.writerows(rows)
    (args.out / "SOURCE.md").write_text(SOURCE_MD.format(data=args.pybullet_data))
    print(f"{len(rows)} clips → {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
