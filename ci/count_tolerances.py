#!/usr/bin/env python3
"""Count the inline tolerance-like float literals left in jawgen's modules (issue 19: tolerances' one home).

A tolerance-like literal is a float constant 0 < |v| <= 1e-3 written in a module's code (an `ast.Constant`;
docstrings and comments are strings, not counted) outside jawgen/constants.py, the home of the tolerances
(`tol`).  Literals of that size that bound nothing — unit conversions, physical defaults of the simulation —
are listed in NOT_TOLERANCES with the reason, keyed by (module, enclosing function, value), and not counted.

    python ci/count_tolerances.py           # per-module counts, most first, and the total
    python ci/count_tolerances.py --list    # every counted literal: module:line: value: source line

Reads the sources with `ast` (imports nothing).  Exit 0 always: a measurement, not a gate.
"""
from __future__ import annotations

import argparse
import ast
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "jawgen"
LARGEST = 1e-3

#: (module relative to the repository, enclosing function's qualified name or "<module>", value): reason.
NOT_TOLERANCES = {
    ("jawgen/checks.py", "check_finger_mass", 1e-6): "unit: mm³ · g/cm³ = 1e-6 kg",
    ("jawgen/checks.py", "guide_moment", 1e-3): "unit: N·mm to N·m",
    ("jawgen/mesh.py", "mass_properties", 1e-6): "unit: mm³ · g/cm³ = 1e-6 kg",
    ("jawgen/sim.py", "<module>", 1.2e-6): "physical default: a density (kg/mm³)",
    ("jawgen/sim.py", "<module>", 1e-3): "unit: metres per millimetre",
    ("jawgen/sim.py", "_contact_pairs", 1e-4): "physical default: MuJoCo's rolling friction",
    ("jawgen/sim.py", "build_mjcf", 1e-5): "physical default: a jaw's inertia (kg·m²)",
    ("jawgen/plots.py", "_draw_tips_and_holes", 1e-9): "plot size: a point tip drawn as a circle",
}


def _literals(path: Path):
    """(line, value, enclosing qualified name) of every float literal 0 < |v| <= LARGEST in `path`."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = []

    def visit(node, scope):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                inner = child.name if scope == "<module>" else f"{scope}.{child.name}"
                # defaults and decorators belong to the function's name too
                visit(child, inner)
            elif isinstance(child, ast.Constant) and isinstance(child.value, float) \
                    and 0 < abs(child.value) <= LARGEST:
                found.append((child.lineno, child.value, scope))
            else:
                visit(child, scope)

    visit(tree, "<module>")
    return sorted(found)


def count(root: Path = ROOT):
    """{module: [(line, value, scope), ...]} of the counted literals, and the excluded ones' number."""
    counted, excluded = {}, 0
    for path in sorted((root / "jawgen").rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        if rel == "jawgen/constants.py":
            continue
        for line, value, scope in _literals(path):
            outer = scope.split(".")[-1] if scope != "<module>" else scope
            if (rel, scope, value) in NOT_TOLERANCES or (rel, outer, value) in NOT_TOLERANCES:
                excluded += 1
                continue
            counted.setdefault(rel, []).append((line, value, scope))
    return counted, excluded


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--list", action="store_true", help="print every counted literal")
    args = parser.parse_args(argv)
    counted, excluded = count()
    if args.list:
        for rel, items in counted.items():
            lines = (ROOT / rel).read_text(encoding="utf-8").splitlines()
            for line, value, scope in items:
                print(f"{rel}:{line}: {value!r} in {scope}: {lines[line - 1].strip()[:90]}")
        print()
    per = Counter({rel: len(items) for rel, items in counted.items()})
    for rel, n in sorted(per.items(), key=lambda kv: (-kv[1], kv[0])):
        print(f"{n:4d}  {rel}")
    print(f"{sum(per.values()):4d}  total ({excluded} literals of NOT_TOLERANCES not counted)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
