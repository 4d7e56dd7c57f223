"""The physics check (and the repair) of a motion library's robot clips, per source: how many
recorded (motion-capture) references and how many synthetic ones are within the robot's effort
limits with the base wrench supported by the feet (the QP's centre of pressure inside the soles),
as retargeted and after ``repair-references``.

    ./e2h-env python bench/physics_check_by_source.py --results RUN/results --out-dir /tmp/pc \
        [--config-json JSON] [--repair]

RUN is a finished run of a mixed library (e.g. ``--configfile config.yaml
resources/motion/mocap_sources.yaml``); a clip's source is the ``source`` column of
``RUN/results/motion/library_clips.tsv`` (``synthetic`` for the generator's). ``--config-json``
(default: the repository's ``config.yaml``, default preset) gives the robot and the control
stage's check settings.
Prints one table row per source and split, and writes the per-clip tables under ``--out-dir``.
"""

from __future__ import annotations

import argparse
import csv
import time
from collections import Counter, defaultdict
from pathlib import Path

from e2h.cli_args import config_from_json
from e2h.config import load_config
from e2h.control.physics_check import check_references
from e2h.control.repair import repair_references
from e2h.control.settings import ControlSettings
from e2h.robot.spec import robot_spec_from_config
from e2h.settings import from_config


def read_tsv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle, delimiter="\t"))


def provenance(results: Path) -> dict[str, tuple[str, str]]:
    """clip name → (source, split) from the library's clip table."""
    rows = read_tsv(results / "motion" / "library_clips.tsv")
    return {r["clip"]: (r["source"], r["split"] or "-") for r in rows}


def is_feasible(row: dict[str, str]) -> bool:
    return row["feasible"] in ("True", "1", "true")


def shares(rows: list[dict[str, str]], key: str) -> dict[tuple[str, str], dict[str, float]]:
    """Per (source, split): clips, feasible share, within-torque share, median peak torque ratio,
    mean share of frames with an unsupported base wrench, the commonest first reason."""
    groups: dict[tuple[str, str], list[dict[str, str]]] = defaultdict(list)
    for row in rows:
        groups[row[key]].append(row)
    out = {}
    for group, members in sorted(groups.items()):
        reasons = Counter(m["diagnosis"].split(";")[0].split(" ")[0] for m in members
                          if not is_feasible(m))
        out[group] = {
            "clips": len(members),
            "feasible": sum(map(is_feasible, members)) / len(members),
            "within_torque": sum(float(m["peak_torque_ratio"]) <= 1.0 for m in members)
            / len(members),
            "median_peak_torque_ratio": sorted(float(m["peak_torque_ratio"])
                                               for m in members)[len(members) // 2],
            "mean_unsupported_frac": sum(float(m["unsupported_frac"]) for m in members)
            / len(members),
            "top_reason": reasons.most_common(1)[0][0] if reasons else "-"}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", required=True, type=Path)
    parser.add_argument("--out-dir", required=True, type=Path)
    parser.add_argument("--config-json", default=None, type=config_from_json, dest="config")
    parser.add_argument("--repair", action="store_true",
                        help="also repair every clip and check the result")
    args = parser.parse_args()
    config = args.config if args.config is not None else load_config()
    control = from_config(ControlSettings, config)
    spec = robot_spec_from_config(config)
    origin = provenance(args.results)
    clips = sorted((args.results / "motion" / "robot").glob("*.npz"))
    clips = [c for c in clips if c.stem in origin]
    args.out_dir.mkdir(parents=True, exist_ok=True)
    start = time.process_time()
    check_references(clips, spec, control.physics_check, control.env.sim_dt,
                     args.out_dir / "physics_check.tsv", args.out_dir / "physics_check.json")
    print(f"checked {len(clips)} clips in {time.process_time() - start:.0f} CPU s")
    tables = {"as retargeted": read_tsv(args.out_dir / "physics_check.tsv")}
    if args.repair:
        start = time.process_time()
        repair_references(clips, spec, control.physics_check, control.repair,
                          control.env.sim_dt, args.out_dir / "repaired",
                          args.out_dir / "repaired.tsv")
        print(f"repaired {len(clips)} clips in {time.process_time() - start:.0f} CPU s")
        tables["after repair"] = read_tsv(args.out_dir / "repaired.tsv")
    print("| clips | source | split | n | feasible | within torque limits | median peak "
          "torque / limit | unsupported frames | commonest reason |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, rows in tables.items():
        for row in rows:
            row["group"] = origin[row["clip"]]
        for (source, split), s in shares(rows, "group").items():
            print(f"| {name} | {source} | {split} | {s['clips']} | {s['feasible']:.2f} | "
                  f"{s['within_torque']:.2f} | {s['median_peak_torque_ratio']:.2f} | "
                  f"{s['mean_unsupported_frac']:.2f} | {s['top_reason']} |")


if __name__ == "__main__":
    main()
