"""The cost of the design tolerance (grasp.tolerance, issue 17 §2) against the search it follows.

For each shipped part with a design (parts/*.toml with an outline), the search (`jawgen.design`) is timed,
then the tolerance bisections it ran (the best design and the alternatives tied with its score) are re-run and
timed alone; printed per part: the search's time, the tolerances' time, their ratio, and t.  The goal (issue
17): the lever's design no more than ~20 % slower — the search's share of `jawgen design --no-report` is about
a quarter, so the ratio here may reach about 0.8 before the whole command slows by 20 %; the command itself is
measured by `bench/bench_end_to_end.py`.

Run: `python bench/bench_tolerance.py` (~1 min).  The last line is a JSON object.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

import jawgen
from jawgen.grasp import tolerance as T
from jawgen.grasp.accessibility import ACCESS_MIN_GAP
from jawgen.grasp.search import MIN_CLOSURE

PARTS = Path(__file__).resolve().parents[1] / "parts"


def main() -> dict:
    out = {}
    for path in sorted(PARTS.glob("*.toml")):
        try:
            part = jawgen.load_part(path)
        except jawgen.PartError:
            continue
        if part.mesh is not None if hasattr(part, "mesh") else False:
            continue
        # warm the caches (imports, numba-free numpy)
        jawgen.design(part)
        t0 = time.perf_counter()
        d = jawgen.design(part)
        t_search = time.perf_counter() - t0
        if not d.feasible:
            continue
        g, grip = part.geometry, part.gripper
        opening = grip.stroke / 2 if grip.stroke else float(np.ptp(g.vertices[:, 0]))
        tied = [x for x in (d.best, *d.alternatives) if x.tolerance is not None]
        t0 = time.perf_counter()
        ctx = T.tolerance_context(g, d.analysis.theta_d, angle_tol=grip.angle_tol, tip_radius=grip.tip_radius,
                                  opening=opening, min_gap=max(ACCESS_MIN_GAP, 5e-4 * g.size),
                                  min_closure=MIN_CLOSURE)
        ts = [T.tolerance(ctx, x) for x in tied]
        t_tol = time.perf_counter() - t0
        out[part.name] = {
            "search_s": round(t_search, 3),
            "tolerance_s": round(t_tol, 3),
            "designs": len(tied),
            "ratio": round(t_tol / t_search, 3),
            "t": round(ts[0] / part.scale, 6),
            "units": part.units,
        }
        print(f"{part.name:20s} search {t_search:6.2f} s  tolerances ({len(tied)}) {t_tol:5.2f} s  "
              f"ratio {t_tol / t_search:5.2f}  t = ±{ts[0] / part.scale:.4g} {part.units}", flush=True)
    return out


if __name__ == "__main__":
    print(json.dumps(main()))
