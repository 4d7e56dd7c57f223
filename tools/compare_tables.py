"""Compare every TSV/JSON table under two results/ folders: byte-identical, equal within a
tolerance, or different (with the differing fields).

Usage:
    python tools/compare_tables.py BEFORE/results AFTER/results [--tol 1e-9]
        [--volatile REFERENCE/results]

``--volatile`` names a second run of the *before* code: fields that differ between the two
before runs (wall times, throughputs) are reported as volatile, not as differences. Exit code 0
when every table is identical or equal within ``--tol`` outside the volatile fields.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

SKIP_DIRS = {"mlartifacts"}


def tables(root: Path) -> dict[str, Path]:
    return {str(p.relative_to(root)): p for p in sorted(root.rglob("*"))
            if p.suffix in (".tsv", ".json") and p.is_file()
            and not SKIP_DIRS & set(p.relative_to(root).parts)}


def leaves(value, prefix: str = ""):
    """(path, leaf) pairs of a JSON value."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield from leaves(item, f"{prefix}.{key}" if prefix else str(key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from leaves(item, f"{prefix}[{i}]")
    else:
        yield prefix, value


def tsv_leaves(text: str):
    lines = text.rstrip("\n").split("\n")
    header = lines[0].split("\t")
    yield "<header>", lines[0]
    for r, line in enumerate(lines[1:]):
        for name, cell in zip(header, line.split("\t"), strict=False):
            yield f"row{r}.{name}", cell
        yield f"row{r}.<n_cells>", len(line.split("\t"))
    yield "<n_rows>", len(lines) - 1


def as_number(value):
    if isinstance(value, bool):
        return None
    if isinstance(value, int | float):
        return float(value)
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def field_differences(a: Path, b: Path, tol: float) -> list[str]:
    if a.suffix == ".json":
        left = dict(leaves(json.loads(a.read_text())))
        right = dict(leaves(json.loads(b.read_text())))
    else:
        left, right = dict(tsv_leaves(a.read_text())), dict(tsv_leaves(b.read_text()))
    out = []
    for key in sorted(set(left) | set(right)):
        x, y = left.get(key, "<absent>"), right.get(key, "<absent>")
        if x == y:
            continue
        nx, ny = as_number(x), as_number(y)
        if nx is not None and ny is not None and (
                (math.isnan(nx) and math.isnan(ny)) or abs(nx - ny) <= tol):
            continue
        out.append(key)
    return out


def generic(field: str) -> str:
    """A field name without its row/index, so volatility learnt on one row applies to all."""
    parts = field.split(".")
    return ".".join(p for p in parts if not p.startswith("row") and "[" not in p) or field


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--tol", type=float, default=1e-9)
    parser.add_argument("--volatile", type=Path, default=None)
    args = parser.parse_args()
    before, after = tables(args.before), tables(args.after)
    volatile: dict[str, set[str]] = {}
    if args.volatile:
        again = tables(args.volatile)
        for name in sorted(set(before) & set(again)):
            diffs = field_differences(before[name], again[name], args.tol)
            if diffs:
                volatile[name] = {generic(d) for d in diffs}
    identical = within = 0
    failures = []
    for name in sorted(set(before) | set(after)):
        if name not in after or name not in before:
            failures.append(f"{name}: only in {'before' if name in before else 'after'}")
            continue
        if before[name].read_bytes() == after[name].read_bytes():
            identical += 1
            continue
        diffs = field_differences(before[name], after[name], args.tol)
        real = [d for d in diffs if generic(d) not in volatile.get(name, set())]
        if real:
            failures.append(f"{name}: {len(real)} fields differ, e.g. {real[:6]}")
        else:
            within += 1
            if diffs:
                fields = sorted({generic(d) for d in diffs})
                print(f"{name}: equal but for volatile fields {fields}")
    print(f"{len(before)} tables before, {len(after)} after: {identical} byte-identical, "
          f"{within} equal within {args.tol:g} (volatile fields aside), {len(failures)} differ")
    for line in failures:
        print("DIFFERENT:", line)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
