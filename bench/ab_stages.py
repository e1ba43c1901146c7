"""Interleaved A/B of a warm lever run's CPU per stage in two source trees (jawgen's own work apart from the
drawings and STEP files).

Each round runs, for tree A then tree B, one process (jawgen taken from that tree through PYTHONPATH) that
makes `pipeline.run(part, dir, report=False)` once to warm up and then RUNS more times, each stage timed with
`time.process_time` (the search, the robustness report, the jaw inputs, profiles, quick checks, solids and
their checks, each file writer, STEP, the drawings) and prints the minimum over its runs (the least disturbed
on a shared machine); "own" = the run less STEP and the drawings.  The medians over the rounds are printed per
stage for both trees; the last line is one JSON object.

    python bench/ab_stages.py TREE_A TREE_B [--rounds 6] [--runs 5] [--part parts/videotape-lever.toml]

A tree is a folder holding the `jawgen` package (a worktree, or `git archive main | tar -x -C DIR`).
"""
from __future__ import annotations

import argparse
import functools
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LEVER = ROOT / "parts" / "videotape-lever.toml"

#: (module, function, stage name) of the stages timed
STAGES = (
    ("jawgen.pipeline", "search", "design"), ("jawgen.pipeline", "prefer_robust", "robustness"),
    ("jawgen.pipeline", "write_drawings", "drawings"), ("jawgen.cad.step", "write_step", "step"),
    ("jawgen.jaws", "jaw_inputs", "jaw_inputs"), ("jawgen.jaws", "_build_profiles", "profiles"),
    ("jawgen.jaws", "_quick_checks", "quick_checks"),
    ("jawgen.jaws", "_build_and_check_solids", "solids_checks"), ("jawgen.cad.export", "write_dxf", "dxf"),
    ("jawgen.cad.export", "write_stl", "stl"), ("jawgen.cad.export", "write_3mf", "3mf"),
    ("jawgen.cad.export", "write_assembly_styles", "glb"),
)


def _worker(part_path: str, runs: int) -> dict:
    """{stage: min CPU s over `runs` warm runs} in this process (the functions of STAGES wrapped in
    timers)."""
    import importlib

    from jawgen import pipeline
    from jawgen.part import load_part

    spent = {}

    def timed(f, name):
        @functools.wraps(f)
        def g(*a, **k):
            t = time.process_time()
            try:
                return f(*a, **k)
            finally:
                spent[name] = spent.get(name, 0.0) + time.process_time() - t
        return g

    for module, func, name in STAGES:
        mod = importlib.import_module(module)
        if hasattr(mod, func):
            setattr(mod, func, timed(getattr(mod, func), name))
    part = load_part(part_path)
    out = tempfile.mkdtemp(prefix="jawgen-ab-stages-")
    best = {}
    for i in range(runs + 1):
        spent.clear()
        t = time.process_time()
        pipeline.run(part, f"{out}/{i}", report=False)
        spent["total"] = time.process_time() - t
        spent["own"] = spent["total"] - spent.get("step", 0.0) - spent.get("drawings", 0.0)
        if i:                                            # the first run warms up
            best = {k: min(v, best.get(k, v)) for k, v in spent.items()}
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("tree_a", nargs="?")
    ap.add_argument("tree_b", nargs="?")
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--part", default=str(LEVER))
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(json.dumps(_worker(args.part, args.runs)))
        return 0
    trees = {"a": Path(args.tree_a).resolve(), "b": Path(args.tree_b).resolve()}
    cpu = {"a": [], "b": []}
    for i in range(args.rounds):
        for key, tree in trees.items():
            env = dict(os.environ, PYTHONPATH=str(tree))
            done = subprocess.run([sys.executable, __file__, "--worker", "--runs", str(args.runs), "--part",
                                   args.part], env=env, cwd=ROOT, capture_output=True, text=True, check=True)
            cpu[key].append(json.loads(done.stdout.strip().splitlines()[-1]))
        print(f"round {i + 1}: own A {cpu['a'][-1]['own']:.3f} s, B {cpu['b'][-1]['own']:.3f} s "
              f"(load {os.getloadavg()[0]:.2f})", flush=True)
    med = {key: {name: statistics.median(r[name] for r in rows) for name in rows[0]}
           for key, rows in cpu.items()}
    for name in med["a"]:
        a, b = med["a"][name], med["b"][name]
        print(f"{name:14s} A {a:.3f}  B {b:.3f}  B - A {b - a:+.3f}")
    print(json.dumps({"trees": {k: str(v) for k, v in trees.items()}, "rounds": args.rounds,
                      "runs": args.runs, "median_min_cpu_s": {k: {n: round(v, 4) for n, v in m.items()}
                                                              for k, m in med.items()}}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
