#!/usr/bin/env python3
"""List jawgen's longest functions (issue 19: "the longest functions split into named steps").

A function's length is its lines from `def` to its last line (docstring and comments included), as `ast`
reports them; nested functions are counted on their own and inside their parent.

    python ci/longest_functions.py          # the 10 longest, and how many are over 80 lines
    python ci/longest_functions.py -n 20 --over 60

Reads the sources with `ast` (imports nothing).  Exit 0 always: a measurement, not a gate.
"""
from __future__ import annotations

import argparse
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def function_lengths(root: Path = ROOT) -> list:
    """[(lines, "module:line", qualified name)] of every function under jawgen/, longest first."""
    rows = []

    def visit(node, rel, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{prefix}{child.name}"
                if not isinstance(child, ast.ClassDef):
                    rows.append((child.end_lineno - child.lineno + 1, f"{rel}:{child.lineno}", name))
                visit(child, rel, f"{name}.")
            else:
                visit(child, rel, prefix)

    for path in sorted((root / "jawgen").rglob("*.py")):
        visit(ast.parse(path.read_text(encoding="utf-8")), path.relative_to(root).as_posix(), "")
    return sorted(rows, key=lambda row: (-row[0], row[1]))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-n", type=int, default=10, help="how many to list (default 10)")
    parser.add_argument("--over", type=int, default=80, help="count the functions longer than this")
    args = parser.parse_args(argv)
    rows = function_lengths()
    for lines, where, name in rows[:args.n]:
        print(f"{lines:4d}  {name}  ({where})")
    print(f"{sum(lines > args.over for lines, _, _ in rows)} functions over {args.over} lines")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
