"""Interleaved A/B of `jawgen design PART --no-report` in two source trees, against the end-to-end baseline.

Each round runs, one after the other, the import baseline of bench_end_to_end.py, tree A's run and tree B's
run (each a fresh process, jawgen taken from that tree through PYTHONPATH, its modules byte-compiled first)
and records their CPU time (user + system, `bench_end_to_end.measure`). Interleaving puts both trees under the
same load: on a shared machine consecutive runs of the whole bench differ by more than a small change (its
baseline moved 3.15 -> 4.01 s CPU between two runs at load 5). Prints each round, the medians and the CPU
ratios to the baseline; the last line is one JSON object.

    python bench/ab_end_to_end.py TREE_A TREE_B [--rounds 6] [--part parts/videotape-lever.toml]

A tree is a folder holding the `jawgen` package (a worktree, or `git archive main | tar -x -C DIR`).
"""
from __future__ import annotations

import argparse
import compileall
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_end_to_end as e2e  # noqa: E402  (the bench's baseline and measuring wrapper)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("tree_a")
    ap.add_argument("tree_b")
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--part", default=str(e2e.LEVER))
    args = ap.parse_args(argv)
    trees = {"a": Path(args.tree_a).resolve(), "b": Path(args.tree_b).resolve()}
    for tree in trees.values():
        compileall.compile_dir(str(tree / "jawgen"), quiet=1)
    tmp = tempfile.mkdtemp(prefix="jawgen-ab-")
    cpu = {"baseline": [], "a": [], "b": []}
    for i in range(args.rounds):
        for key in cpu:
            if key == "baseline":
                argv_ = [sys.executable, "-c", e2e.BASELINE]
            else:
                os.environ["PYTHONPATH"] = str(trees[key])
                argv_ = e2e.jawgen_cmd() + ["design", args.part, "-o", f"{tmp}/{key}{i}", "--no-report", "-q"]
            m = e2e.measure(argv_)
            if m["rc"] != 0:
                raise SystemExit(f"{key}: exit {m['rc']}")
            cpu[key].append(m["cpu"])
        print(f"round {i + 1}: " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in cpu.items())
              + f" (load {os.getloadavg()[0]:.2f})", flush=True)
    med = {k: statistics.median(v) for k, v in cpu.items()}
    ratio = {k: med[k] / med["baseline"] for k in ("a", "b")}
    print(f"median CPU s: baseline {med['baseline']:.3f}, A {med['a']:.3f} (range {min(cpu['a']):.2f}-"
          f"{max(cpu['a']):.2f}), B {med['b']:.3f} (range {min(cpu['b']):.2f}-{max(cpu['b']):.2f})")
    print(f"CPU ratio to the baseline: A {ratio['a']:.2f}, B {ratio['b']:.2f}")
    print(json.dumps({"trees": {k: str(v) for k, v in trees.items()}, "cpu_s": cpu,
                      "median_cpu_s": {k: round(v, 3) for k, v in med.items()},
                      "ratio_cpu": {k: round(v, 2) for k, v in ratio.items()}, "rounds": args.rounds}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
