"""Benchmark (jawgen issue 9, goal 2): the toppling analysis and the design search against the part's size.

* `jawgen.analyze(part)` and `jawgen.design(part)` (tip_radius 0 and the default tip radius) on seeded random
  convex parts with n = 6, 12, 25, 50, 100, 200 vertices; the target is 0.6 of the first landing (or of θn if
  that comes first), as in tests/test_search.py.
* `toppling.toppling_graph(geometry, d_A', θd, thetas=grid)` for one part (n = 50) against the number of θ
  samples (`toppling.theta_grid(geometry, θd, step)` with step 0.4° ... 0.025°).
* Exponents: least squares of log(time) on log(n) (or log(samples)).
* Goal: no worse than n^2; a 50-vertex part's full analysis in less time than a bare `import trimesh` in a
  fresh process (`python -c "import trimesh"` minus `python -c "pass"`), measured in the same run.

Run: `python bench/bench_analysis.py` (~2 min on 2 shared cores: design timed up to n = 50),
`--full` (design timed at every n, ~5 min more), `--repeats K`. Timings are medians of interleaved repeats:
CPU time (`time.process_time`) for the n and θ sweeps and the exponents, wall clock for the comparison with
the import. The last printed line is one JSON object.

`random_part(n, seed)` is also used by bench_batch.py.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import jawgen
from jawgen.mechanics import toppling

SEED = 2026
N_LIST = (6, 12, 25, 50, 100, 200)
STEPS_DEG = (0.4, 0.2, 0.1, 0.05, 0.025)


def random_part(n: int, seed: int = SEED):
    """A seeded random convex n-gon (mm) in its resting pose, and its centroid as the COM.

    The upper boundary is n - 2 points at jittered angles on an ellipse arc (semi-axes a ∈ [20, 30], b ∈ [15,
    35] mm) whose chord is the resting edge, cut at angle t0 ∈ [0.45, 0.75] rad so that the side edges slope
    (like the lever's), then sheared by s ∈ [-0.5, 0.2] (convexity and the horizontal base are kept). Every
    vertex is a clear corner (no collinear points: they lie on a strictly convex arc)."""
    rng = np.random.default_rng([seed, n])
    a, b = rng.uniform(20, 30), rng.uniform(15, 35)
    t0, shear = rng.uniform(0.45, 0.75), rng.uniform(-0.5, 0.2)
    k = n - 2
    t = t0 + (np.arange(1, k + 1) + rng.uniform(-0.3, 0.3, k)) / (k + 1) * (np.pi - 2 * t0)
    angles = np.r_[np.pi - t0, t0, t]
    pts = np.stack([a * np.cos(angles), b * np.sin(angles) - b * math.sin(t0)], axis=-1)
    pts[:2, 1] = 0.0
    pts[:, 0] += shear * pts[:, 1]
    pts -= pts[0]
    x, z = pts[:, 0], pts[:, 1]
    x1, z1 = np.roll(x, -1), np.roll(z, -1)
    cross = x * z1 - x1 * z
    area = cross.sum() / 2
    com = np.array([((x + x1) * cross).sum(), ((z + z1) * cross).sum()]) / (6 * area)
    return pts, com


def targeted_part(n: int, seed: int = SEED, tip_radius: float | None = 0.0, mu_table=0.3, mu_tip=0.1):
    """The random part with its target at 0.6 of the first landing (or θn), as tests/test_search.py does."""
    pts, com = random_part(n, seed)
    grip = None if tip_radius is None else {"tip_radius": tip_radius}
    kw = dict(outline=pts, com=com, mu_table=mu_table, mu_tip=mu_tip, units="mm", thickness=5.0)
    p0 = jawgen.Part(target_angle=1.0, gripper={"tip_radius": 0.0}, **kw)
    rng = jawgen.analyze(p0).range
    first = min([a for a, _ in rng.landings] + [rng.theta_n])
    target = 0.6 * math.degrees(min(first, rng.theta_n))
    return jawgen.Part(target_angle=target, **({"gripper": grip} if grip else {}), **kw)


def timed(fn, clock=time.process_time):
    """(seconds, result). CPU time by default: the machine is shared, and CPU time of this single-threaded
    code is far less inflated by other processes than wall time."""
    t = clock()
    out = fn()
    return clock() - t, out


def fit_exponent(xs, ys) -> float:
    """Slope of the least-squares line of log y on log x."""
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def process_time(code: str) -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    return time.perf_counter() - t


def trimesh_import(repeats: int) -> dict:
    """Median of interleaved fresh-process runs of `import trimesh` and `pass`."""
    imp, bare = [], []
    for _ in range(repeats):
        imp.append(process_time("import trimesh"))
        bare.append(process_time("pass"))
    return {"import_trimesh_s": statistics.median(imp), "python_pass_s": statistics.median(bare),
            "trimesh_net_s": statistics.median(imp) - statistics.median(bare)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--full", action="store_true", help="time the design search at every n (default: n <= 50)"
    )
    ap.add_argument("--repeats", type=int, default=3, help="repeats for n <= 25 and the θ sweep (default 3)")
    ap.add_argument("--design-max-n", type=int, default=50)
    args = ap.parse_args(argv)
    design_max = max(N_LIST) if args.full else args.design_max_n

    # ---- vs n ----------------------------------------------------------------------------------------------
    rows = []
    for n in N_LIST:
        part0 = targeted_part(n, tip_radius=0.0)
        part_r = targeted_part(n, tip_radius=None)
        reps = args.repeats if n <= 25 else 1
        ta, td0, tdr = [], [], []
        feas = {}
        for _ in range(reps):  # interleaved
            t, an = timed(lambda part0=part0: jawgen.analyze(part0))
            ta.append(t)
            feas["analysis"] = an.feasible
            if n <= design_max:
                t, d = timed(lambda part0=part0: jawgen.design(part0))
                td0.append(t)
                feas["design_r0"] = d.feasible
                t, d = timed(lambda part_r=part_r: jawgen.design(part_r))
                tdr.append(t)
                feas["design_default"] = d.feasible
        m = len(toppling.theta_grid(part0.geometry, math.radians(part0.target_angle)))
        rows.append({"n": n, "target_deg": part0.target_angle, "theta_samples": m,
                     "candidates": len(an.candidates), "analyze_s": statistics.median(ta),
                     "design_r0_s": statistics.median(td0) if td0 else None,
                     "design_default_s": statistics.median(tdr) if tdr else None, **feas})
        print(f"  n={n}: analyze {rows[-1]['analyze_s']:.3f} s", file=sys.stderr, flush=True)

    print("\nanalysis and design search against the number of vertices n (median CPU s)")
    print(f"{'n':>4} {'target°':>8} {'θ samples':>9} {'A cands':>7} {'analyze':>9} {'design r=0':>11} "
          f"{'design r=dflt':>13}  feasible (analysis / design r=0 / default)")
    for r in rows:
        f = lambda v: "—" if v is None else f"{v:.3f}"
        print(f"{r['n']:>4} {r['target_deg']:>8.1f} {r['theta_samples']:>9} {r['candidates']:>7} "
              f"{r['analyze_s']:>9.3f} {f(r['design_r0_s']):>11} {f(r['design_default_s']):>13}  "
              f"{r.get('analysis')} / {r.get('design_r0', '—')} / {r.get('design_default', '—')}")
    ns = [r["n"] for r in rows]
    exp_an = fit_exponent(ns, [r["analyze_s"] for r in rows])
    dn = [r for r in rows if r["design_r0_s"]]
    exp_d0 = fit_exponent([r["n"] for r in dn], [r["design_r0_s"] for r in dn])
    exp_dr = fit_exponent([r["n"] for r in dn], [r["design_default_s"] for r in dn])
    # per θ sample: the grid length changes with the target; normalise to compare the n-dependence alone
    exp_an_per_sample = fit_exponent(ns, [r["analyze_s"] / r["theta_samples"] for r in rows])

    # ---- vs θ samples --------------------------------------------------------------------------------------
    part50 = targeted_part(50, tip_radius=0.0)
    g = part50.geometry
    an50 = jawgen.analyze(part50)
    theta_d = an50.theta_d
    d_ap = toppling.candidate_heights(g)[0][0]
    srows = []
    for step in STEPS_DEG:
        grid = toppling.theta_grid(g, theta_d, math.radians(step))
        ts = [
            timed(lambda grid=grid: toppling.toppling_graph(g, d_ap, theta_d, thetas=grid))[0]
            for _ in range(args.repeats)
        ]
        srows.append({"step_deg": step, "samples": len(grid), "graph_s": statistics.median(ts)})
    print(
        f"\ntoppling_graph (CPU s) of the n=50 part (one A' candidate, dA' = {d_ap:.3g} mm) against the θ "
        "samples"
    )
    print(f"{'step°':>6} {'samples':>8} {'graph s':>9} {'µs/sample':>10}")
    for r in srows:
        print(
            f"{r['step_deg']:>6} {r['samples']:>8} {r['graph_s']:>9.4f} "
            f"{1e6 * r['graph_s'] / r['samples']:>10.1f}"
        )
    exp_theta = fit_exponent([r["samples"] for r in srows], [r["graph_s"] for r in srows])

    # ---- 50-vertex analysis against `import trimesh` (interleaved, same run) -------------------------------
    imp, bare, an_t, an_cpu = [], [], [], []
    for _ in range(max(args.repeats, 5)):
        imp.append(process_time("import trimesh"))
        an_t.append(timed(lambda: jawgen.analyze(part50), time.perf_counter)[0])
        an_cpu.append(timed(lambda: jawgen.analyze(part50))[0])
        bare.append(process_time("pass"))
    trimesh_net = statistics.median(imp) - statistics.median(bare)
    an50_s = statistics.median(an_t)
    ratio = an50_s / trimesh_net

    print("\nexponents (log-log least squares; goal <= 2):")
    print(
        f"  analyze vs n: {exp_an:.2f} (per θ sample: {exp_an_per_sample:.2f}); design r=0 vs n: "
        f"{exp_d0:.2f}; "
        f"design default r vs n: {exp_dr:.2f} (n <= {dn[-1]['n']}); toppling_graph vs θ samples: "
        f"{exp_theta:.2f}"
    )
    print(
        f"50-vertex analyze {an50_s:.3f} s vs bare `import trimesh` {trimesh_net:.3f} s "
        f"(import {statistics.median(imp):.3f} − pass {statistics.median(bare):.3f}), all wall: ratio "
        f"{ratio:.2f} (analyze CPU {statistics.median(an_cpu):.3f} s) "
        f"(goal < 1: {'met' if ratio < 1 else 'MISSED'})"
    )
    load = os.getloadavg()
    result = {
        "exp_analyze_n": round(exp_an, 3),
        "exp_analyze_n_per_sample": round(exp_an_per_sample, 3),
        "exp_design_r0_n": round(exp_d0, 3),
        "exp_design_default_n": round(exp_dr, 3),
        "design_max_n": dn[-1]["n"],
        "exp_graph_theta": round(exp_theta, 3),
        "analyze_s": {r["n"]: round(r["analyze_s"], 4) for r in rows},
        "design_r0_s": {r["n"]: round(r["design_r0_s"], 4) for r in dn},
        "design_default_s": {r["n"]: round(r["design_default_s"], 4) for r in dn},
        "analyze50_s": round(an50_s, 4),
        "analyze50_cpu_s": round(statistics.median(an_cpu), 4),
        "timing": "cpu (sweeps), wall (trimesh ratio)",
        "trimesh_import_s": round(trimesh_net, 4),
        "analyze50_over_trimesh": round(ratio, 3),
        "goal_n2": max(exp_an, exp_d0, exp_dr, exp_theta) <= 2.0,
        "goal_trimesh": ratio < 1,
        "loadavg": [round(x, 2) for x in load],
        "seed": SEED,
    }
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
