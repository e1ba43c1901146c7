"""What `[gripper] drive = "symmetric"` recovers over the drive-independent analysis ("any"), checked by
simulation.

On N seeded random convex parts (Valtr polygons as in tests/strategies.py, 4-10 vertices, 20-80 mm, a random
resting edge, the COM above it, µ_table and µ_tip in [0.1, 0.6], point tips, a target drawn in (0.15,
0.95)·θn) the toppling analysis (`jawgen.analyze`: every A' candidate, the feasible dA band) runs under drive
"any" and under "symmetric". For each drive the pick is the middle of the widest feasible dA band; each pick
is simulated (jawgen.sim, MuJoCo, tips A and A' only) with coupled jaws, the symmetric gripper.  Printed: how
many parts each drive accepts, how many "symmetric" recovers (feasible there, not under "any") and the sim's
verdict for each (and for its full design: the search's B and B', the full run with a lift, `jawgen verify`),
and every part "any" accepts and "symmetric" rejects (there should be none unless the sim confirms the
failure: its "any" pick is simulated too).

Run: `python bench/bench_drive.py` (N = 150, seed 17; ~3-4 min on a shared core), `--n 40` for a quick look.
The last line is a JSON object.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from strategies import MIN_REST, _clean, _top_at, _valtr  # noqa: E402

import jawgen  # noqa: E402
from jawgen.grasp.trajectory import trajectory  # noqa: E402
from jawgen.mechanics.radius import toppling_range  # noqa: E402
from jawgen.sim import SimSetup, simulate  # noqa: E402
from jawgen.verify import verify_design  # noqa: E402


def random_spec(rng: np.random.Generator):
    """(outline (n, 2) mm, com (2,), mu_table, mu_tip) or None when the draw degenerates (then draw again)."""
    n = int(rng.integers(4, 11))
    xs, ys = rng.random(n), rng.random(n)
    v = _valtr(list(xs), list(ys), list(rng.random(n - 2) < 0.5), list(rng.random(n - 2) < 0.5),
               list(rng.permutation(n))) * np.array([rng.uniform(0.5, 2.0), 1.0])
    v = _clean(v)
    if len(v) < 3:
        return None
    size = rng.uniform(20.0, 80.0)
    v = v * size / np.max(np.linalg.norm(v[:, None] - v[None], axis=-1))
    v = np.roll(v, -int(rng.integers(len(v))), axis=0)
    d = v[1] - v[0]
    if np.linalg.norm(d) < MIN_REST * size:
        return None
    a = math.atan2(d[1], d[0])
    c, s = math.cos(-a), math.sin(-a)
    v = (v - v[0]) @ np.array([[c, -s], [s, c]]).T
    v[0], v[1, 1] = 0.0, 0.0
    x = rng.uniform(0.1, 0.9) * v[1, 0]
    com = np.array([x, rng.uniform(0.1, 0.9) * _top_at(v, x)])
    return v, com, float(rng.uniform(0.1, 0.6)), float(rng.uniform(0.1, 0.6))


def make_part(spec, target_deg, drive):
    v, com, mu_b, mu_t = spec
    return jawgen.Part(outline=v.tolist(), com=com.tolist(), units="mm", thickness=10.0, mu_table=mu_b,
                       mu_tip=mu_t, target_angle=target_deg, gripper={"tip_radius": 0.0, "drive": drive})


def pick(analysis):
    """(dA, dA') mm at the middle of the widest feasible dA band over the candidates, or None."""
    best = None
    for c in analysis.candidates:
        for lo, hi in c.feasible_d_A:
            hi = min(hi, float(np.max(analysis.part.geometry.vertices[:, 1])))
            if best is None or hi - lo > best[0]:
                best = (hi - lo, 0.5 * (lo + hi), c.d_A_prime)
    return None if best is None else (best[1], best[2])


def simulate_pick(part, theta_d, d_A, d_A_prime, drive="symmetric") -> dict:
    """The toppling run (A and A' only) of the pick, with the given drive."""
    g = part.geometry
    tr = trajectory(g, theta_d, d_A, d_A_prime, 0.0)
    X0 = {side: float(tr.offset(side, [0.0])[0]) for side in ("right", "left")}
    setup = SimSetup(
        outline=g.vertices,
        com=g.com,
        thickness=g.thickness,
        mu_table=g.mu_table,
        mu_tip=g.mu_tip,
        tip_radius=0.0,
        right_tips={"A": (tr.a_x["right"] - X0["right"], d_A)},
        left_tips={"A_prime": (tr.a_x["left"] - X0["left"], d_A_prime)},
        target_angle=theta_d,
        angle_tol=math.radians(1.0),
        drive=drive,
    )
    r = simulate(setup, tips="toppling")
    d = r.to_dict()
    return {"success": bool(r.success), "final_angle_deg": round(math.degrees(r.final_angle), 2),
            "why": (d.get("reasons") or ["-"])[0]}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=150)
    ap.add_argument("--seed", type=int, default=17)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    rows = []
    while len(rows) < args.n:
        spec = random_spec(rng)
        if spec is None:
            continue
        u = float(rng.uniform(0.15, 0.95))
        try:
            p0 = make_part(spec, 1.0, "any")
            theta_n = toppling_range(p0.geometry).theta_n
            target = math.degrees(u * theta_n)
            parts = {d: make_part(spec, target, d) for d in ("any", "symmetric")}
            an = {d: jawgen.analyze(p) for d, p in parts.items()}
        except jawgen.PartError:
            continue
        row = {"i": len(rows), "target_deg": target, "theta_t_deg": math.degrees(an["any"].range.theta_t),
               "picks": {d: pick(a) for d, a in an.items()}, "spec": spec}
        rows.append(row)
    t_an = time.perf_counter() - t0
    recovered, lost, any_ok = [], [], []
    for row in rows:
        pa, ps = row["picks"]["any"], row["picks"]["symmetric"]
        if ps is not None and pa is None:
            recovered.append(row)
        if pa is not None and ps is None:
            lost.append(row)
        if pa is not None:
            any_ok.append(row)
    sims = {}
    for row, which in [(r, "symmetric") for r in recovered] + [(r, "any") for r in lost + any_ok]:
        key = (row["i"], which)
        if key in sims:
            continue
        part = make_part(row["spec"], row["target_deg"], which)
        dA, dAp = row["picks"][which]
        sims[key] = simulate_pick(part, jawgen.analyze(part).theta_d, dA * part.scale, dAp * part.scale)
    elapsed = time.perf_counter() - t0
    rec_ok = sum(sims[(r["i"], "symmetric")]["success"] for r in recovered)
    any_sim_ok = sum(sims[(r["i"], "any")]["success"] for r in any_ok)
    lost_sim_fail = sum(not sims[(r["i"], "any")]["success"] for r in lost)
    print(
        f"{args.n} random parts (seed {args.seed}); analysis {t_an:.1f} s, with simulations {elapsed:.1f} s"
    )
    print(f"  feasible under 'any': {len(any_ok)}; under 'symmetric': "
          f"{sum(r['picks']['symmetric'] is not None for r in rows)}")
    print(
        f"  recovered by 'symmetric' (infeasible under 'any'): {len(recovered)}; the symmetric-jaw sim "
        f"reaches θd with C on the table in {rec_ok} of them"
    )
    cross, full = [], []
    for r in recovered:
        s = sims[(r["i"], "symmetric")]
        print(f"    part {r['i']:3d}: θd {r['target_deg']:.2f}° (θt {r['theta_t_deg']:.2f}°), pick dA, dA' = "
              f"{r['picks']['symmetric'][0]:.3f}, {r['picks']['symmetric'][1]:.3f} mm: sim "
              f"{'ok' if s['success'] else 'FAILS'} (ends at {s['final_angle_deg']}°)")
        for drive in ("left-fixed", "right-fixed"):      # the same tips with one jaw still: analysis and sim
            other = make_part(r["spec"], r["target_deg"], drive)
            dA, dAp = r["picks"]["symmetric"]
            v = jawgen.toppling_verdict(other, dA, dAp)
            sim = simulate_pick(other, jawgen.analyze(other).theta_d, dA, dAp, drive)
            cross.append((v.ok, sim["success"]))
            print(
                f"      with {drive}: analysis "
                f"{'ok' if v.ok else v.criterion + ' at ' + format(v.angle_deg, '.2f')}"
                f"°, sim {'ok' if sim['success'] else 'fails: ' + sim['why']}"
            )
        des = jawgen.design(make_part(r["spec"], r["target_deg"], "symmetric"), per_side=60)
        # the whole design (B, B'), simulated in full: closing, then a lift
        if des.feasible:
            res = verify_design(des)
            full.append(res["success"])
            print(f"      full design: sim {'ok' if res['success'] else 'fails: ' + res['reasons'][0]}")
        else:
            print(f"      full design: none ({des.reasons[0][:90]})")
    print(
        f"  accepted by 'any', rejected by 'symmetric': {len(lost)} (the sim fails {lost_sim_fail} of them)"
    )
    for r in lost:
        s = sims[(r["i"], "any")]
        print(f"    part {r['i']:3d}: sim of the 'any' pick {'ok' if s['success'] else 'fails: ' + s['why']}")
    print(f"  (the 'any' picks: the symmetric-jaw sim succeeds in {any_sim_ok} of {len(any_ok)})")
    out = {
        "parts": args.n,
        "seed": args.seed,
        "feasible_any": len(any_ok),
        "feasible_symmetric": sum(r["picks"]["symmetric"] is not None for r in rows),
        "recovered": len(recovered),
        "recovered_sim_ok": rec_ok,
        "lost": len(lost),
        "lost_sim_fail": lost_sim_fail,
        "any_sim_ok": any_sim_ok,
        "recovered_full_designs": len(full),
        "recovered_full_sim_ok": sum(full),
        "fixed_drive_runs": len(cross),
        "fixed_drive_agree": sum(a == b for a, b in cross),
        "seconds": round(elapsed, 1),
    }
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
