"""`jawgen design --sweep 3d` against the 2D run on mesh parts of 1k to 30k triangles (issue 15, item 7).

    python bench/bench_sweep3d.py                  # 4 curved parts, ~1.8k-31k triangles, both routes
    python bench/bench_sweep3d.py --quick          # the two smaller parts
    python bench/bench_sweep3d.py --cap 120 --src /path/to/other/checkout   # time another version, capped

Each part is made by tests/curved_parts.py (the boss lever's plate with a finely tessellated sphere boss
turned by a generic rotation and a tilted bore: curved faces, nearly one vertex y-level per vertex) and
written with its part file into a temporary folder. Both routes run as a user runs them, in a subprocess:
`jawgen design PART --no-report --no-robustness -q -o DIR` with and without `--sweep 3d`. A run that uses more
than `--cap` CPU seconds (or 20 x that in wall time) is stopped and reported as "> cap". Times: wall clock and
CPU time of the subprocess (the
headline is CPU: the machine is shared, and other jobs inflate wall time). Prints a table and, last, one JSON
line with the 3D / 2D ratios.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from curved_parts import curved_lever_mesh, write_curved_part  # noqa: E402

SEGMENTS = (48, 128, 200, 290)


def _run(args, src: Path, cap: float) -> dict:
    """Run `python -m jawgen ARGS` with jawgen from `src`; wall and CPU seconds, exit code (None if capped:
    more than `cap` CPU seconds, or 20 x cap wall seconds)."""
    env = dict(os.environ, PYTHONPATH=str(src))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()

    def limit():  # a CPU-time cap: the machine is shared, and a wall cap would measure the other jobs
        resource.setrlimit(resource.RLIMIT_CPU, (int(math.ceil(cap)), int(math.ceil(cap)) + 5))

    proc = subprocess.Popen(
        [sys.executable, "-m", "jawgen", *map(str, args)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=limit,
        cwd=src,
    )  # `python -m` puts the working folder first on sys.path
    try:
        out, err = proc.communicate(timeout=20 * cap)
        code = proc.returncode if proc.returncode >= 0 else None  # killed by SIGXCPU: capped
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        code = None
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "exit": code, "stderr": err[-300:]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="only the two smaller parts")
    ap.add_argument(
        "--cap", type=float, default=600.0, help="CPU seconds before a run is stopped (default 600)"
    )
    ap.add_argument(
        "--src", type=Path, default=ROOT, help="the checkout whose jawgen runs (default this one)"
    )
    ap.add_argument(
        "--segments", type=int, nargs="*", help="sphere segments of the parts (default 48 128 200 290)"
    )
    args = ap.parse_args(argv)
    segments = args.segments or (SEGMENTS[:2] if args.quick else SEGMENTS)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in segments:
            toml = write_curved_part(tmp, n)
            mesh = curved_lever_mesh(n)
            row = {"part": toml.stem, "triangles": int(len(mesh.faces)),
                   "y_levels": int(len({round(float(y), 6) for y in mesh.vertices[:, 1]}))}
            for route, extra in (("2d", []), ("3d", ["--sweep", "3d"])):
                res = _run(["design", toml, "--no-report", "--no-robustness", "-q", "-o",
                            Path(tmp) / f"{toml.stem}-{route}", *extra], args.src, args.cap)
                row[route] = res
            capped = row["3d"]["exit"] is None
            row["ratio_cpu"] = round(row["3d"]["cpu_s"] / row["2d"]["cpu_s"], 2)
            row["ratio_wall"] = round(row["3d"]["wall_s"] / row["2d"]["wall_s"], 2)
            row["capped"] = capped
            rows.append(row)
            print(
                f"{row['part']:18s} {row['triangles']:6d} tri {row['y_levels']:6d} y-levels | 2D "
                f"{row['2d']['cpu_s']:7.2f} s cpu {row['2d']['wall_s']:7.2f} s wall (exit "
                f"{row['2d']['exit']}) | "
                f"3D {'>' if capped else ' '}{row['3d']['cpu_s']:7.2f} s cpu {row['3d']['wall_s']:7.2f} s "
                f"wall (exit {row['3d']['exit']}) | ratio {'>' if capped else ''}{row['ratio_cpu']:.1f} cpu, "
                f"{row['ratio_wall']:.1f} wall",
                flush=True,
            )
            for route in ("2d", "3d"):
                if row[route]["exit"] not in (0, None):
                    print(f"  {route} stderr: {row[route]['stderr']}", flush=True)
    summary = {"ratios_cpu": {r["part"]: r["ratio_cpu"] for r in rows},
               "ratios_wall": {r["part"]: r["ratio_wall"] for r in rows},
               "max_ratio_cpu": max(r["ratio_cpu"] for r in rows),
               "capped": [r["part"] for r in rows if r["capped"]], "cap_s": args.cap,
               "triangles": {r["part"]: r["triangles"] for r in rows},
               "exits_3d": {r["part"]: r["3d"]["exit"] for r in rows}, "src": str(args.src)}
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
