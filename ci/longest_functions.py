#!/usr/bin/env python3
"""List jawgen's longest functions (issue 19: "the longest functions split into named steps").

A function's length is its lines from `def` to its last line (docstring and comments included), as `ast`
reports them; nested functions are counted on their own and inside their parent.

    python ci/longest_functions.py          # the 10 longest, and how many are over 80 lines
    python ci/longest_functions.py -n 20 --over 60
    python ci/longest_functions.py --names  # per module: the share of assigned names of <= 2 characters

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


def short_names(root: Path = ROOT) -> list:
    """[(module, assigned names, of them <= 2 characters)] under jawgen/: every name a module binds (targets
    of assignments, for loops, comprehensions, with and except; function arguments), counted once per
    binding; `_` and dunders are left out."""
    rows = []
    for path in sorted((root / "jawgen").rglob("*.py")):
        names = []
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                names.append(node.id)
            elif isinstance(node, ast.arg):
                names.append(node.arg)
        names = [n for n in names if n != "_" and not n.startswith("__") and n not in ("self", "cls")]
        rows.append((path.relative_to(root).as_posix(), len(names), sum(len(n) <= 2 for n in names)))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-n", type=int, default=10, help="how many to list (default 10)")
    parser.add_argument("--over", type=int, default=80, help="count the functions longer than this")
    parser.add_argument("--names", action="store_true", help="the share of short names per module instead")
    args = parser.parse_args(argv)
    if args.names:
        rows = sorted(short_names(), key=lambda row: -row[2] / max(row[1], 1))
        for rel, total, short in rows[:args.n]:
            print(f"{100 * short / max(total, 1):5.1f} %  {short:4d} of {total:5d}  {rel}")
        total, short = sum(r[1] for r in rows), sum(r[2] for r in rows)
        print(f"{100 * short / total:5.1f} %  {short:4d} of {total:5d}  jawgen/ (all modules)")
        return 0
    rows = function_lengths()
    for lines, where, name in rows[:args.n]:
        print(f"{lines:4d}  {name}  ({where})")
    print(f"{sum(lines > args.over for lines, _, _ in rows)} functions over {args.over} lines")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
