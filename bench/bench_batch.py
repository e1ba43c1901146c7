"""Benchmark (jawgen issue 9, goal 4): `jawgen batch DIR -o OUT --no-report` throughput, -j 1 against -j 2,
and the per-part cost inside a batch against a separate `jawgen design` process.

The folder: a copy of the shipped parts (parts/*.toml with parts/meshes/) plus N seeded random convex parts
(a quarter: jittered copies of the lever, which have designs; the rest: `bench_analysis.random_part`
6-14-gons, 30-60 mm, target 0.6 of the first landing, which mostly have none; the default gripper).
* throughput: parts per wall second of the whole `jawgen batch` process, -j 1 and -j 2 interleaved over the
  repeats (medians);
* per-part cost: for a few parts, `time_s` of that part in the -j 1 batch's summary.csv (load + pipeline, in a
  warm worker) against the wall time of a separate `jawgen design PART -o DIR --no-report` process (median
  over the repeats).
Goals: -j 2 at least 1.7x the throughput of -j 1; the per-part cost in a batch at most half a separate
  process's.
Note: the machine has 2 cores shared with other jobs, so -j 2 competes with them (the load average is
  printed).

Run: `python bench/bench_batch.py` (N = 20, 1 repeat, ~1-2 min), `--random 100 --repeats 3` for the full goal
(~4 min on a quiet machine: one part's time in one batch is a single sample, so take the median of a few). The
last printed line is one JSON object.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
import numpy as np  # noqa: E402
from bench_analysis import random_part  # noqa: E402

import jawgen  # noqa: E402

SEED = 9


def jawgen_cmd() -> list:
    """The `jawgen` console script of this interpreter (the one the baseline runs), not the first on PATH: a
    pyenv shim there is a bash script that adds ~0.1 s to every start; `python -m jawgen` where there is no
    script."""
    exe = Path(sys.executable).parent / "jawgen"
    return [str(exe)] if exe.is_file() else [sys.executable, "-m", "jawgen"]


LEVER_CM = np.array([[0, 0], [4.1, 0], [5.61, 2.24], [3.6, 3.75], [1.02, 3.49], [-1.02, 0.77]])


def _toml(path: Path, name: str, pts, com, mu_table, mu_tip, target, extra="") -> Path:
    outline = ", ".join(f"[{x:.6f}, {z:.6f}]" for x, z in pts)
    path.write_text(f'name = "{name}"\nunits = "mm"\nthickness = 5.0\noutline = [{outline}]\n'
                    f"com = [{com[0]:.6f}, {com[1]:.6f}]\nmu_table = {mu_table}\nmu_tip = {mu_tip}\n"
                    f"target_angle = {target:.4f}\n{extra}")
    return path


def write_random_parts(folder: Path, count: int) -> list:
    """i % 4 == 0: the lever (mm) with every vertex and the COM jittered by up to 1.2 / 1 mm, target 30-37°,
    the lever's friction (these have designs: the whole pipeline runs, jaws and checks). Otherwise: a random
    convex 6-14-gon from `random_part`, 30-60 mm, target 0.6 of the first landing (these mostly have no
    design: analysis and search only)."""
    paths = []
    for i in range(count):
        name = f"random-{i:03d}"
        rng = np.random.default_rng([SEED, i])
        if i % 4 == 0:
            pts = (LEVER_CM + rng.uniform(-0.12, 0.12, LEVER_CM.shape)) * 10
            pts[:2, 1] = 0.0
            pts[0] = 0.0
            com = (np.array([1.53, 1.58]) + rng.uniform(-0.1, 0.1, 2)) * 10
            paths.append(_toml(folder / f"{name}.toml", name, pts, com, 0.176, 0.087, rng.uniform(30, 37),
                               "epsilon = 1.0\n"))
            continue
        n = 6 + i % 9
        pts, com = random_part(n, seed=SEED * 1000 + i)
        scale = 30.0 / float(np.ptp(pts, axis=0).max()) * (1 + (i % 3) / 2)  # 30-60 mm
        pts, com = pts * scale, com * scale
        p0 = jawgen.Part(outline=pts, com=com, mu_table=0.3, mu_tip=0.1, target_angle=1.0, units="mm",
                         thickness=5.0)
        top = jawgen.analyze(p0).range
        first = min([a for a, _ in top.landings] + [top.theta_n])
        paths.append(_toml(folder / f"{name}.toml", name, pts, com, 0.3, 0.1,
                           0.6 * math.degrees(min(first, top.theta_n))))
    return paths


def run_batch(folder: Path, out: Path, jobs: int) -> tuple:
    shutil.rmtree(out, ignore_errors=True)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    proc = subprocess.run(
        jawgen_cmd() + ["batch", str(folder), "-o", str(out), "--no-report", "-j", str(jobs), "-q"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)  # the batch and its workers
    with open(out / "summary.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    return wall, cpu, rows, proc.returncode


def run_design(path: Path, out: Path) -> float:
    shutil.rmtree(out, ignore_errors=True)
    t = time.perf_counter()
    subprocess.run(jawgen_cmd() + ["design", str(path), "-o", str(out), "--no-report", "-q"],
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--random", type=int, default=20, help="random parts added to the shipped ones (default 20)"
    )
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--compare", default="videotape-lever,hexagon,random-001",
                    help="parts timed as separate `jawgen design` processes (comma-separated names)")
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="jawgen-batch-"))
    try:
        folder = tmp / "parts"
        shutil.copytree(ROOT / "parts", folder)
        write_random_parts(folder, args.random)
        total = len(list(folder.glob("*.toml")))
        walls = {1: [], 2: []}
        cpus = {1: [], 2: []}
        rows1 = None
        statuses = {}
        sep = {name: [] for name in args.compare.split(",")}
        for _rep in range(args.repeats):
            for jobs in (1, 2):
                wall, cpu, rows, rc = run_batch(folder, tmp / f"out-j{jobs}", jobs)
                walls[jobs].append(wall)
                cpus[jobs].append(cpu)
                if jobs == 1:
                    rows1 = rows
                statuses[jobs] = {s: sum(r["status"] == s for r in rows) for s in {r["status"] for r in rows}}
                print(
                    f"  batch -j {jobs}: {wall:.1f} s ({cpu:.1f} s CPU) for {len(rows)} parts (exit {rc})",
                    file=sys.stderr,
                    flush=True,
                )
            for name in sep:
                sep[name].append(run_design(folder / f"{name}.toml", tmp / "single" / name))
        load = os.getloadavg()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    w1, w2 = statistics.median(walls[1]), statistics.median(walls[2])
    c1, c2 = statistics.median(cpus[1]), statistics.median(cpus[2])
    thr1, thr2 = total / w1, total / w2
    speedup = thr2 / thr1
    in_batch = {r["part"]: float(r["time_s"]) for r in rows1}
    sum_in_batch = sum(in_batch.values())
    print(
        f"\n`jawgen batch` of {total} parts ({total - args.random} shipped + {args.random} random), "
        f"--no-report, median of {args.repeats}"
    )
    print(f"{'jobs':>4} {'wall s':>8} {'parts/s':>8} {'x -j 1':>7} {'CPU s':>7} {'CPU/wall':>8}  statuses")
    print(f"{1:>4} {w1:>8.1f} {thr1:>8.3f} {1.0:>7.2f} {c1:>7.1f} {c1 / w1:>8.2f}  {statuses[1]}")
    print(f"{2:>4} {w2:>8.1f} {thr2:>8.3f} {speedup:>7.2f} {c2:>7.1f} {c2 / w2:>8.2f}  {statuses[2]}")
    print(
        "(CPU = the batch process and its workers; CPU/wall = the cores it actually got: < 2 at -j 2 means "
        "the other jobs on the machine took the rest)"
    )
    print(
        f"-j 1: sum of per-part time_s {sum_in_batch:.1f} s of {w1:.1f} s wall (the rest: start-up, imports, "
        f"loading the folder, summary)"
    )
    print(
        "\nper-part cost: in the -j 1 batch (summary.csv time_s) against a separate `jawgen design "
        "--no-report`"
    )
    print(f"{'part':<20} {'in batch s':>10} {'separate s':>10} {'ratio':>6}")
    ratios = {}
    for name, ts in sep.items():
        s = statistics.median(ts)
        ratios[name] = in_batch[name] / s
        print(f"{name:<20} {in_batch[name]:>10.2f} {s:>10.2f} {ratios[name]:>6.2f}")
    worst = max(ratios.values())
    print(
        f"\ngoals: -j 2 throughput {speedup:.2f}x of -j 1 (goal >= 1.7: "
        f"{'met' if speedup >= 1.7 else 'MISSED'}); "
        f"per-part in-batch / separate, worst {worst:.2f} (goal <= 0.5: "
        f"{'met' if worst <= 0.5 else 'MISSED'}); "
        f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    )
    result = {
        "parts": total,
        "random": args.random,
        "wall_j1_s": round(w1, 2),
        "wall_j2_s": round(w2, 2),
        "throughput_j1": round(thr1, 4),
        "throughput_j2": round(thr2, 4),
        "cpu_j1_s": round(c1, 2),
        "cpu_j2_s": round(c2, 2),
        "cores_used_j2": round(c2 / w2, 2),
        "speedup_j2": round(speedup, 3),
        "per_part_ratio": {k: round(v, 3) for k, v in ratios.items()},
        "per_part_ratio_worst": round(worst, 3),
        "sum_time_s_j1": round(sum_in_batch, 2),
        "statuses_j1": statuses[1],
        "goal_speedup": speedup >= 1.7,
        "goal_per_part": worst <= 0.5,
        "repeats": args.repeats,
        "loadavg": [round(x, 2) for x in load],
    }
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
