"""`jawgen poses` on generated curved meshes (issue 16, item 5): time to the first pose line, and the planar
problems of a transition table with the poses computed once against recomputing them per call (the old way).

    python bench/bench_poses.py            # ~1-2 min on 2 shared cores
    python bench/bench_poses.py --quick    # the 3k mesh only

The meshes are slots (two half circles of n segments extruded 12 mm): 3,004 and 7,004 triangles, hundreds of
hull strips meeting the flat faces at a fraction of a degree, the traits of a real CAD export of a curved
part. Last line: a JSON object.
"""
from __future__ import annotations

import argparse
import json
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


def first_pose_line_s(path: Path) -> tuple[float, float]:
    """Wall seconds from starting `jawgen poses FILE --no-grasps` to its first pose row, and to its exit."""
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "jawgen", "poses", str(path), "--no-grasps"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    first = None
    for line in proc.stdout:
        if first is None and line.strip()[:1].isdigit():
            first = time.perf_counter() - start
    proc.wait()
    return first if first is not None else float("nan"), time.perf_counter() - start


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
    args = ap.parse_args(argv)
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
