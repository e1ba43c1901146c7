"""Benchmark (jawgen issue 15): do tip designs become jaws that pass every check, over random convex parts?

A seeded generator of random convex parts (`random_parts`): tests/strategies.py's random convex polygons
(Valtr), 4-10 vertices, 10-100 mm, a random resting edge and COM, thickness 3-15 mm, mu_table 0.1-0.5,
mu_tip 0.05-0.3, ε 0.5-3 % of the size, target 5-55° and below 0.8 of the first landing or θn; the first N
candidates that have a tip design with the default radius are kept (about a third do). Each part runs with
four tip radii: the default (1 mm), 2.5 mm, 5 mm and 0 (the paper's point tips). Each (part, radius) is
written as a part file, loaded with `jawgen.load_part` (a load-time refusal counts as such), then run as
`jawgen design FILE --no-report` does (`pipeline.run`: search, robustness, jaws of both styles, every
check).

Prints, per tip radius: parts refused at load, parts without a feasible tip design, parts whose jaws pass
every check, and the failures by check (a part counts once per failed check name, on the checks.json of its
run); the pass rate over parts with a feasible tip design (goal: >= 95 % for 1, 2.5 and 5 mm; for radius 0
every part passes or every part is refused at load); and the median time of a part with a design against the
paper's lever's time in the same run (after a warm-up run; goal <= 2, issue 15 item 6).

Run: `python bench/bench_jaws.py` (50 parts x 4 radii, ~30-40 min on the shared 2-core machine), `--parts 8
--radii default` for a quick look. The last printed line is one JSON object.
"""
from __future__ import annotations

import argparse
import collections
import json
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from strategies import seeded_convex_part  # noqa: E402  (the property tests' random convex parts, seeded)

import jawgen  # noqa: E402
from jawgen import pipeline  # noqa: E402
from jawgen.grasp.search import design as search  # noqa: E402
from jawgen.part import PartError  # noqa: E402

SEED = 15
#: tip radii (mm) the bench runs; None is the part file's default (1 mm)
RADII = (None, 2.5, 5.0, 0.0)


def radius_name(r) -> str:
    return "default" if r is None else f"{r:g}"


def _first_landing(pts, com, mu_table, mu_tip) -> float:
    p0 = jawgen.Part(outline=pts, com=com, mu_table=mu_table, mu_tip=mu_tip, target_angle=1.0, units="mm",
                     thickness=5.0)
    top = jawgen.analyze(p0).range
    return min([a for a, _ in top.landings] + [top.theta_n])


def candidate_part(i: int, seed: int = SEED) -> dict:
    """Part-file fields (no [gripper]) of random candidate i (see the module doc)."""
    rng = np.random.default_rng([seed, i])
    spec = None
    while spec is None or not 4 <= len(spec.vertices) <= 10:
        size = float(rng.uniform(10.0, 100.0))
        mu_table, mu_tip = float(rng.uniform(0.1, 0.5)), float(rng.uniform(0.05, 0.3))
        spec = seeded_convex_part(rng, int(rng.integers(4, 11)), size, mu_table, mu_tip)
    pts, com = spec.vertices, spec.com
    first = math.degrees(_first_landing(pts, com, mu_table, mu_tip))
    target = float(rng.uniform(5.0, max(6.0, min(55.0, 0.8 * first))))
    return {"outline": pts, "com": com, "thickness": float(rng.uniform(3.0, 15.0)), "mu_table": mu_table,
            "mu_tip": mu_tip, "epsilon": float(rng.uniform(0.005, 0.03)) * size, "target_angle": target}


def random_parts(count: int, seed: int = SEED, folder: Path | None = None) -> tuple:
    """([(name, fields)], candidates drawn): the first `count` random candidates that have a feasible tip
    design with the default tip radius (`grasp.search.design`; about a third of the candidates do)."""
    out, i = [], 0
    with tempfile.TemporaryDirectory(prefix="jawgen-bench-parts-") as tmp:
        while len(out) < count:
            name, fields = f"rand-{i:03d}", candidate_part(i, seed)
            path = Path(tmp) / f"{name}.toml"
            path.write_text(part_toml(name, fields, None), encoding="utf-8")
            if search(jawgen.load_part(path)).feasible:
                out.append((name, fields))
            i += 1
    return out, i


def part_toml(name: str, fields: dict, tip_radius) -> str:
    outline = ", ".join(f"[{x:.6f}, {z:.6f}]" for x, z in fields["outline"])
    text = (f'name = "{name}"\nunits = "mm"\nthickness = {fields["thickness"]:.4f}\noutline = [{outline}]\n'
            f'com = [{fields["com"][0]:.6f}, {fields["com"][1]:.6f}]\nmu_table = {fields["mu_table"]:.4f}\n'
            f'mu_tip = {fields["mu_tip"]:.4f}\nepsilon = {fields["epsilon"]:.4f}\n'
            f'target_angle = {fields["target_angle"]:.4f}\n')
    if tip_radius is not None:
        text += f"\n[gripper]\ntip_radius = {tip_radius}\n"
    return text


def run_one(path: Path, out: Path) -> dict:
    """One `jawgen design --no-report` run in-process: {status, failed: [check names], time_s, message}."""
    t = time.perf_counter()
    try:
        part = jawgen.load_part(path)
    except PartError as exc:
        return {"status": "refused", "failed": [], "time_s": time.perf_counter() - t, "message": str(exc)}
    res = pipeline.run(part, out, report=False)
    dt = time.perf_counter() - t
    if not res.design.feasible:
        return {"status": "no-design", "failed": [], "time_s": dt, "message": ""}
    failed = sorted({c.name for c in res.checks.checks if not c.ok}) if res.checks is not None else []
    msgs = [c.message for c in res.checks.checks if not c.ok][:3] if res.checks is not None else []
    return {
        "status": "pass" if not failed else "fail",
        "failed": failed,
        "time_s": dt,
        "message": "; ".join(msgs),
    }


def run_bench(parts, radii, folder: Path, verbose: bool = True) -> dict:
    """{radius name: [(part name, result)]} for every part and radius."""
    results = {radius_name(r): [] for r in radii}
    for name, fields in parts:
        for r in radii:
            path = folder / f"{name}-r{radius_name(r)}.toml"
            path.write_text(part_toml(name, fields, r), encoding="utf-8")
            res = run_one(path, folder / "out" / path.stem)
            results[radius_name(r)].append((name, res))
            if verbose:
                print(f"  {name} r={radius_name(r):>7}: {res['status']:<9} {res['time_s']:6.2f} s "
                      f"{','.join(res['failed'])} {res['message'][:150]}", file=sys.stderr, flush=True)
    return results


def summarise(results: dict) -> dict:
    """Per radius: counts by status, failures by check, the pass rate over parts with a design."""
    out = {}
    for r, rows in results.items():
        status = collections.Counter(res["status"] for _, res in rows)
        by_check = collections.Counter(c for _, res in rows for c in res["failed"])
        designed = status["pass"] + status["fail"]
        out[r] = {"parts": len(rows), "refused": status["refused"], "no_design": status["no-design"],
                  "designed": designed, "pass": status["pass"], "fail": status["fail"],
                  "pass_rate": status["pass"] / designed if designed else None,
                  "failures_by_check": dict(sorted(by_check.items()))}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--parts", type=int, default=50, help="random parts (default 50)")
    ap.add_argument(
        "--radii", default="default,2.5,5,0", help="tip radii, comma-separated ('default' = 1 mm)"
    )
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("-q", "--quiet", action="store_true")
    args = ap.parse_args(argv)
    radii = [None if s == "default" else float(s) for s in args.radii.split(",")]
    parts, drawn = random_parts(args.parts, args.seed)
    with tempfile.TemporaryDirectory(prefix="jawgen-bench-jaws-") as tmp:
        folder = Path(tmp)
        t = time.perf_counter()
        run_one(ROOT / "parts" / "videotape-lever.toml", folder / "out" / "warm-up")  # imports, caches
        lever_res = run_one(ROOT / "parts" / "videotape-lever.toml", folder / "out" / "lever")
        lever_s = lever_res["time_s"]
        results = run_bench(parts, radii, folder, verbose=not args.quiet)
        wall = time.perf_counter() - t
    summary = summarise(results)
    checks = sorted({c for s in summary.values() for c in s["failures_by_check"]})
    print(
        f"\n{args.parts} random convex parts with a default-radius design (of {drawn} drawn, seed "
        f"{args.seed}), `jawgen design --no-report` in-process, {wall:.0f} s"
    )
    head = f"{'tip radius':<11}{'refused':>8}{'no design':>10}{'designed':>9}{'pass':>6}{'rate':>8}"
    print(head + "".join(f"{c:>{max(len(c), 4) + 2}}" for c in checks))
    for r, s in summary.items():
        rate = "-" if s["pass_rate"] is None else f"{100 * s['pass_rate']:.0f}%"
        print(f"{r:<11}{s['refused']:>8}{s['no_design']:>10}{s['designed']:>9}{s['pass']:>6}{rate:>8}"
              + "".join(f"{s['failures_by_check'].get(c, 0):>{max(len(c), 4) + 2}}" for c in checks))
    times = [
        res["time_s"] for rows in results.values() for _, res in rows if res["status"] in ("pass", "fail")
    ]
    ratio = statistics.median(times) / lever_s if times and lever_s > 0 else None
    print(f"lever: {lever_s:.2f} s ({lever_res['status']}); parts with a design: median "
          f"{statistics.median(times) if times else float('nan'):.2f} s, "
          f"{'-' if ratio is None else f'{ratio:.2f}'}x the lever (goal <= 2)")
    goal = {}
    for r, s in summary.items():
        if r == "0":
            goal[r] = s["refused"] == s["parts"] or (s["designed"] > 0 and s["pass"] == s["designed"])
        else:
            goal[r] = s["pass_rate"] is not None and s["pass_rate"] >= 0.95
    print("goals: " + ", ".join(f"r={r} {'met' if ok else 'MISSED'}" for r, ok in goal.items()))
    print(
        json.dumps(
            {
                "parts": args.parts,
                "drawn": drawn,
                "seed": args.seed,
                "summary": summary,
                "lever_s": round(lever_s, 3),
                "lever_status": lever_res["status"],
                "median_designed_s": None if not times else round(statistics.median(times), 3),
                "time_ratio": None if ratio is None else round(ratio, 3),
                "goals": goal,
                "wall_s": round(wall, 1),
            }
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
