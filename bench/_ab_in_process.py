"""Shared pieces of the in-process A/B benches (ab_drawings.py, ab_step.py): their command line, loading a
module of an old source tree next to this tree's, and the medians they print.

An old tree's module is loaded under a new name inside this tree's package (`jawgen.cad.step_old` for
`jawgen/cad/step.py`), so its relative imports resolve to this tree's modules and only that one file differs.
"""
from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
from pathlib import Path

LEVER = Path(__file__).resolve().parent.parent / "parts" / "videotape-lever.toml"


def arguments(doc: str, argv=None) -> argparse.Namespace:
    """OLD_TREE and --rounds (default 8) of a bench whose module docstring is doc."""
    ap = argparse.ArgumentParser(description=doc.split("\n")[0])
    ap.add_argument("old_tree")
    ap.add_argument("--rounds", type=int, default=8)
    return ap.parse_args(argv)


def old_module(old_tree, relative: str, name: str):
    """The module at old_tree/relative (e.g. "jawgen/cad/step.py"), loaded as `name` (e.g.
    "jawgen.cad.step_old") and registered in sys.modules."""
    spec = importlib.util.spec_from_file_location(name, Path(old_tree).resolve() / relative)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def medians(cpu: dict) -> dict:
    """{"old": s, "new": s}: the median of each tree's CPU times."""
    return {key: statistics.median(values) for key, values in cpu.items()}
