#!/usr/bin/env python3
"""Check the imports of jawgen's own modules against the house rules (docs/architecture.md, "Imports").

Reads every module under jawgen/ with `ast` (nothing is imported) and reports, one line each:

  cycle A, B, ...              a cycle among top-level imports (one strongly connected component's members)
  function-import A -> B       A imports jawgen module B inside a function (a hidden cycle or a lazy layer)
  dynamic-import A             A calls __import__ / importlib.import_module (an import the graph cannot see)
  upward-import A -> B         A imports B from a higher layer (LAYERS below; top level or in a function)
  private-name A -> B:_x       A imports the private name _x from module B
  private-attribute A -> B._x  A uses B._x of a module B it imported
  private-module A -> B        A imports the private module B of another package

A private name is one with a leading underscore that is not a dunder (`__version__` is public). A module may
use the private modules of its own package (`jawgen.cli._output` from `jawgen.cli.design`): that is where the
helpers a package shares live (shapely's `_geometry.py`).

The rules ratchet: ALLOWED lists the violations of 2026-12-22, one per line; a violation not on it fails, and
so does an entry that no longer occurs (delete it), so the list only shrinks. `--list` prints today's
violations in ALLOWED's format.  Exit 0 clean, 1 a new or a stale entry.

    python ci/check_imports.py            # check (tests/test_imports.py runs this)
    python ci/check_imports.py --list     # today's violations, one per line
    python ci/check_imports.py --graph    # every top-level import edge, importer -> imported
"""
from __future__ import annotations

import argparse
import ast
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "jawgen"

#: The layers, lowest first (shared/DESIGN.md: part <- mechanics <- grasp <- cad <- checks <- report <-
#: pipeline <- cli). A module may import modules of its own layer or of lower ones, never of a higher one.
#: Each entry is a module or a package prefix; the longest matching prefix decides. A module on no layer is
#: reported.
LAYERS = (
    ("base", ("jawgen.errors", "jawgen.constants", "jawgen._version", "jawgen.reproducible")),
    # environment (`jawgen --version`) reports where the shipped parts are: it stands on part.shipped_parts
    ("part", ("jawgen.part", "jawgen.mesh", "jawgen.step_mesh", "jawgen.environment")),
    ("mechanics", ("jawgen.mechanics",)),
    ("grasp", ("jawgen.grasp",)),
    ("cad", ("jawgen.cad",)),
    ("checks", ("jawgen.checks", "jawgen.jaws")),
    ("report", ("jawgen.report", "jawgen.plots", "jawgen.drawing", "jawgen.sim", "jawgen.verify",
                "jawgen.poses", "jawgen.folder_check")),
    # the package itself (jawgen/__init__.py) is the library's front door: it re-exports every layer's API
    ("pipeline", ("jawgen.pipeline", "jawgen.batch", "jawgen.web", "jawgen")),
    ("cli", ("jawgen.cli", "jawgen.__main__")),
)

#: Violations still allowed, one per line in `--list`'s format; each line must still occur (a ratchet). Empty
#: since issue 19's restructuring (it held 113 on 2026-12-22): a new violation fails the run.
ALLOWED = """
""".split("\n")


def module_name(path: Path, root: Path = ROOT) -> str:
    """jawgen/cad/build.py -> jawgen.cad.build; jawgen/cli/__init__.py -> jawgen.cli."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def layer_of(module: str) -> int | None:
    """The index in LAYERS of the longest prefix matching `module`, or None."""
    best, best_len = None, -1
    for index, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best_len:
                best, best_len = index, len(prefix)
    return best


class ModuleImports(ast.NodeVisitor):
    """The jawgen imports of one module: (target, name or None, in a function?) and the private uses."""

    def __init__(self, module: str, is_package: bool, modules: set[str]):
        self.module, self.is_package, self.modules = module, is_package, modules
        # (imported module, the name imported from it or None, inside a function?)
        self.imports: list[tuple[str, str | None, bool]] = []
        self.aliases: dict[str, str] = {}                       # local name -> jawgen module it is bound to
        self.dynamic = False
        self.depth = 0

    def _base(self, level: int, module: str | None) -> str:
        """The absolute module of a (possibly relative) `from` import."""
        if level == 0:
            return module or ""
        here = self.module.split(".") if self.is_package else self.module.split(".")[:-1]
        base = here[: len(here) - (level - 1)]
        return ".".join(base + ([module] if module else []))

    def visit_FunctionDef(self, node):
        self.depth += 1
        self.generic_visit(node)
        self.depth -= 1

    visit_AsyncFunctionDef = visit_Lambda = visit_FunctionDef

    def visit_Import(self, node):
        for alias in node.names:
            if alias.name == PACKAGE or alias.name.startswith(PACKAGE + "."):
                self.imports.append((alias.name, None, self.depth > 0))
                if alias.asname:
                    self.aliases[alias.asname] = alias.name
                else:
                    self.aliases[alias.name.split(".")[0]] = alias.name.split(".")[0]

    def visit_ImportFrom(self, node):
        base = self._base(node.level, node.module)
        if not (base == PACKAGE or base.startswith(PACKAGE + ".")):
            return
        for alias in node.names:
            sub = f"{base}.{alias.name}"
            if sub in self.modules:                              # `from pkg import module`
                self.imports.append((sub, None, self.depth > 0))
                self.aliases[alias.asname or alias.name] = sub
            else:
                self.imports.append((base, alias.name, self.depth > 0))

    def visit_Call(self, node):
        func = node.func
        name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
        if name in ("__import__", "import_module") and node.args:
            arg = node.args[0]
            # a literal names a library (import_module("dask.distributed")); anything else may be jawgen
            if not isinstance(arg, ast.Constant) or str(arg.value).split(".")[0] == PACKAGE:
                self.dynamic = True
        self.generic_visit(node)


def dotted(node) -> str | None:
    """"a.b.c" for the expression a.b.c (names and attributes only), else None."""
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        head = dotted(node.value)
        return None if head is None else f"{head}.{node.attr}"
    return None


def private_attributes(tree, aliases: dict[str, str], modules: set[str]) -> set[tuple[str, str]]:
    """(module, private name) for each `alias.[sub.]_name` where alias is bound to a jawgen module."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and is_private(node.attr):
            head = dotted(node.value)
            if head is None or head.split(".")[0] not in aliases:
                continue
            first, *rest = head.split(".")
            target = ".".join([aliases[first], *rest])
            if target in modules:
                found.add((target, node.attr))
    return found


def scan(root: Path = ROOT) -> tuple[dict[str, set[str]], list[str]]:
    """(top-level import graph {module: {imported modules}}, every violation line) of root/jawgen/**.py."""
    files = sorted((root / PACKAGE).rglob("*.py"))
    modules = {module_name(f, root) for f in files}
    graph: dict[str, set[str]] = defaultdict(set)
    found: set[str] = set()
    for path in files:
        module = module_name(path, root)
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        visitor = ModuleImports(module, path.name == "__init__.py", modules)
        visitor.visit(tree)
        if visitor.dynamic:
            found.add(f"dynamic-import {module}")
        if layer_of(module) is None:
            found.add(f"no-layer {module}")
        for target, name, in_function in visitor.imports:
            if target == module:
                continue
            if in_function:
                found.add(f"function-import {module} -> {target}")
            else:
                graph[module].add(target)
            low, high = layer_of(target), layer_of(module)
            if low is not None and high is not None and low > high:
                found.add(f"upward-import {module} -> {target}")
            if name is not None and is_private(name):
                found.add(f"private-name {module} -> {target}:{name}")
            leaf = target.rsplit(".", 1)
            own_package = module == leaf[0] or module.startswith(leaf[0] + ".")
            if len(leaf) == 2 and is_private(leaf[1]) and not own_package:
                found.add(f"private-module {module} -> {target}")
        for target, name in private_attributes(tree, visitor.aliases, modules):
            if target != module:
                found.add(f"private-attribute {module} -> {target}.{name}")
    for component in cycles(graph):
        found.add("cycle " + ", ".join(sorted(component)))
    return graph, sorted(found)


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index, low, on_stack, stack, out = {}, {}, set(), [], []
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph.get(start, ()))))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    out.append(component)
    return out


def ratchet(found: list[str], allowed: list[str]) -> tuple[list[str], list[str]]:
    """(violations not on the allow-list, allow-list entries that no longer occur)."""
    allowed_set = {line.strip() for line in allowed if line.strip() and not line.lstrip().startswith("#")}
    return sorted(set(found) - allowed_set), sorted(allowed_set - set(found))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--list", action="store_true",
                        help="print today's violations, one per line, and exit 0")
    parser.add_argument("--graph", action="store_true", help="print the top-level import edges and exit 0")
    args = parser.parse_args(argv)
    graph, found = scan()
    if args.graph:
        for module in sorted(graph):
            for target in sorted(graph[module]):
                print(f"{module} -> {target}")
        return 0
    if args.list:
        print("\n".join(found))
        return 0
    new, stale = ratchet(found, ALLOWED)
    for line in new:
        print(f"new violation: {line}")
    for line in stale:
        print(f"stale allow-list entry (fixed: delete it from ci/check_imports.py ALLOWED): {line}")
    kinds = defaultdict(int)
    for line in found:
        kinds[line.split()[0]] += 1
    summary = ", ".join(f"{k} {v}" for k, v in sorted(kinds.items())) or "none"
    print(f"check_imports: {len(found)} violations ({summary}); {len(new)} new, {len(stale)} stale")
    return 1 if new or stale else 0


if __name__ == "__main__":
    sys.exit(main())
