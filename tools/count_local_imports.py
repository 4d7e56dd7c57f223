"""Count function-local imports (import statements inside a def) per file and in total.

Usage: python tools/count_local_imports.py src/e2h [more paths]
The layer rules (docs/ARCHITECTURE.md) want imports at module top; the ones left carry a
``# heavy:`` comment saying which heavy dependency they keep away from which callers.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path


def local_imports(tree: ast.AST) -> int:
    """Import/ImportFrom nodes nested in a function (at any depth)."""
    count = 0

    def visit(node: ast.AST, inside: bool) -> None:
        nonlocal count
        for child in ast.iter_child_nodes(node):
            if inside and isinstance(child, ast.Import | ast.ImportFrom):
                count += 1
            visit(child, inside or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef))

    visit(tree, False)
    return count


def main(paths: list[str]) -> int:
    total = 0
    for root in map(Path, paths):
        for path in [root] if root.is_file() else sorted(root.rglob("*.py")):
            n = local_imports(ast.parse(path.read_text()))
            if n:
                print(f"{n:4d} {path}")
            total += n
    print(f"{total:4d} total")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:] or ["src/e2h"]))
