"""`jawgen poses` on generated curved meshes (issue 16, item 5): time to the first pose line, and the planar
problems of a transition table with the poses computed once against recomputing them per call (the old way).

    python bench/bench_poses.py            # ~1-2 min on 2 shared cores
    python bench/bench_poses.py --quick    # the 3k mesh only
    python bench/bench_poses.py --curved [--before OLD_CHECKOUT]   # cylinders, capsules 1k-30k

--curved times `jawgen poses MESH --no-grasps` to its first pose row on cylinders and capsules of 1,000 to
30,000 triangles (trimesh.creation, exported as STL) against a baseline taken in the same run: a fresh
interpreter that loads the STL with trimesh and takes its convex hull (the least any pose list costs), as a
ratio, so shared-core load cancels (each the least of --repeat runs, default 3). --before also times another
checkout's jawgen, interleaved:

    git archive 6df1c7d | tar -x -C /tmp/before && python bench/bench_poses.py --curved --before /tmp/before

Without --curved the meshes are slots (two half circles of n segments extruded 12 mm): 3,004 and 7,004
triangles, hundreds of hull strips meeting the flat faces at a fraction of a degree, the traits of a real CAD
export of a curved part. Last line: a JSON object.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import shapely
import trimesh

from jawgen.mesh import load_mesh, mass_properties, planar_problem, stable_poses

ROOT = Path(__file__).resolve().parents[1]


def stadium(segments: int) -> trimesh.Trimesh:
    a = np.linspace(-np.pi / 2, np.pi / 2, segments + 1)
    right = np.column_stack([20 + 10 * np.cos(a), 10 * np.sin(a)])
    left = np.column_stack([-20 - 10 * np.cos(a), -10 * np.sin(a)])
    return trimesh.creation.extrude_polygon(shapely.Polygon(np.vstack([right, left])), 12.0)


def first_pose_line_s(path: Path, root: Path = ROOT) -> tuple[float, float]:
    """Wall seconds from starting `jawgen poses FILE --no-grasps` (the jawgen of checkout `root`) to its first
    pose row, and to its exit."""
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "jawgen", "poses", str(path), "--no-grasps"], cwd=root,
                            env={**os.environ, "PYTHONPATH": str(root)},
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    first = None
    for line in proc.stdout:
        if first is None and line.strip()[:1].isdigit():
            first = time.perf_counter() - start
    proc.wait()
    return first if first is not None else float("nan"), time.perf_counter() - start


BASELINE = "import sys, trimesh; trimesh.load(sys.argv[1]).convex_hull"


def baseline_s(path: Path) -> float:
    """Wall seconds of a fresh interpreter loading `path` with trimesh and taking its convex hull."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", BASELINE, str(path)], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def curved_meshes() -> dict:
    """Cylinders (4 triangles a section) and capsules (2 per UV cell) of 1,000 to 30,000 triangles, mm."""
    meshes = {}
    for n in (1000, 5000, 10000, 20000, 30000):
        meshes[f"cylinder{n}"] = trimesh.creation.cylinder(radius=10, height=30, sections=n // 4)
    for n, count in {1000: [32, 16], 5000: [50, 50], 10000: [100, 50], 20000: [100, 100],
                     30000: [150, 100]}.items():
        meshes[f"capsule{n}"] = trimesh.creation.capsule(radius=10, height=30, count=count)
    return meshes


def curved(roots: dict, repeat: int = 3) -> dict:
    """Per mesh: the baseline, then each checkout's time to the pose list (interleaved, so they share the
    load; each the least of `repeat` runs), printed and returned as ratios."""
    result = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, mesh in curved_meshes().items():
            path = Path(tmp) / f"{name}.stl"
            mesh.export(path)
            base = min(baseline_s(path) for _ in range(repeat))
            line = f"{name:>14} ({len(mesh.faces):>6} tri): baseline (trimesh load + hull) {base:5.2f} s"
            for label, root in roots.items():
                first = min(first_pose_line_s(path, root)[0] for _ in range(repeat))
                line += f"; {label}: pose list {first:6.2f} s = {first / base:5.1f}x"
                result[f"pose_list_ratio_{label}_{name}"] = round(first / base, 2)
            print(line, flush=True)
    return result


def planar_table_s(mesh, count: int) -> tuple[float, float, int]:
    """CPU seconds for `count` planar problems of the first stable pose, poses passed in vs recomputed."""
    com = mass_properties(mesh).com
    poses = stable_poses(mesh, com)
    targets = sorted(set(poses[0].neighbours.tolist()))[:count]
    t0 = time.process_time()
    for j in targets:
        planar_problem(mesh, com, 0, target_pose=j, poses=poses)
    once = time.process_time() - t0
    few = targets[:max(1, count // 10)]   # the old way is slow: time a tenth and scale
    t0 = time.process_time()
    for j in few:
        planar_problem(mesh, com, 0, target_pose=j)
    per_call = (time.process_time() - t0) / len(few)
    return once / len(targets), per_call, len(targets)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--curved", action="store_true", help="cylinders and capsules of 1k-30k triangles")
    ap.add_argument("--before", type=Path, help="with --curved: also time this checkout's jawgen (e.g. an "
                                                "older commit's `git archive` unpacked in /tmp)")
    ap.add_argument("--repeat", type=int, default=3, help="with --curved: runs per timing (the least counts)")
    args = ap.parse_args(argv)
    if args.curved:
        roots = ({"before": args.before.resolve()} if args.before else {}) | {"this": ROOT}
        print(json.dumps(curved(roots, args.repeat)))
        return 0
    result = {}
    with tempfile.TemporaryDirectory() as tmp:
        for segments in (375,) if args.quick else (375, 875):
            mesh = stadium(segments)
            path = Path(tmp) / f"slot{len(mesh.faces)}.stl"
            mesh.export(path)
            first, total = first_pose_line_s(path)
            once, recomputed, n = planar_table_s(load_mesh(path), 40)
            tri = len(mesh.faces)
            print(f"{tri:>6} triangles: first pose line {first:.2f} s (exit {total:.2f} s); planar problem "
                  f"{once * 1e3:.1f} ms with the poses once vs {recomputed * 1e3:.1f} ms recomputing them "
                  f"({recomputed / once:.0f}x, {n} transitions)")
            result[f"first_line_s_{tri}"] = round(first, 3)
            result[f"planar_speedup_{tri}"] = round(recomputed / once, 1)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
