"""The settling-phase rules (docs/mechanics.md §6, "The settling rules") against the simulation.

On N random parts of bench/bench_drive.py's generator whose target lies in the settling phase (θd drawn in
θt + (0.05, 0.95)·(θn − θt)), drive "any", point tips: every pair (dA on 25 heights, dA' the A' candidates)
that passes every criterion while the part rolls (g > 0) is judged three times — by the rules before
2026-12-22 ("old": jamming fails where a braking balance exists and C and A' cannot hold the part; rolling
while settling wherever C and A' can hold it and the jaws cannot roll it), by today's
(`toppling.evaluate(...).failures()`: the old jamming rule, rolling while settling only where the part does
not turn ahead of A) and by the drive-on variant tried and reverted on 2026-12-22 ("drive-on": today's, with
jamming only where the jaws cannot drive the part on) — and up to PER pairs per part (plus up to two the old
rules rejected by rolling while settling) are simulated with coupled jaws (tips A and A' only,
bench_drive.simulate_pick). Printed: a table old verdict → new verdict | simulation reaches θd, the pairs
the new rules still reject while the simulation succeeds (and why: "ambiguous" where the driven mode
balances too), and a JSON line.

Run: `python bench/bench_settling.py` (40 parts, seed 11, 4 pairs a part: ~60 simulations, ~10 min on a
loaded shared core); `--n 10` for a quick look.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_drive import make_part, random_spec, simulate_pick  # noqa: E402

import jawgen  # noqa: E402
from jawgen.mechanics import toppling  # noqa: E402
from jawgen.mechanics.radius import toppling_range  # noqa: E402


def first_failure(st, fails: dict):
    """(criterion, angle °) of the earliest failure in `fails` (criterion → (m,) bool), or (None, None)."""
    idx = {c: int(np.argmax(v)) for c, v in fails.items() if v.any()}
    if not idx:
        return None, None
    c = min(idx, key=lambda c: (idx[c], toppling.CRITERIA.index(c)))
    return c, round(math.degrees(st.thetas[idx[c]]), 2)


def old_failures(st) -> dict:
    """The failures under the settling rules before 2026-12-22 (the same predicates, the old composition)."""
    f = dict(st.failures())
    both = st.found_A & st.found_A_prime
    driven = (st.g > 0) | st.holds
    f["rolling"] = both & driven & ~st.rolls
    f["jamming"] = both & ~driven & st.jams
    return f


def drive_on_failures(st) -> dict:
    """Today's failures with jamming relaxed where the driven mode balances too (`jams & ~rolls`): the rule
    tried and reverted on 2026-12-22 (there the motion is not unique, docs/mechanics.md §6)."""
    f = dict(st.failures())
    f["jamming"] = f["jamming"] & ~st.rolls
    return f


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--per", type=int, default=4)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    parts, rows, judged, judged_drive_on = 0, [], Counter(), Counter()
    while parts < args.n:
        spec = random_spec(rng)
        if spec is None:
            continue
        try:
            r = toppling_range(make_part(spec, 1.0, "any").geometry)
        except jawgen.PartError:
            continue
        if r.theta_n - r.theta_t < math.radians(1.0):
            continue
        td = r.theta_t + rng.uniform(0.05, 0.95) * (r.theta_n - r.theta_t)
        try:
            part = make_part(spec, math.degrees(td), "any")
        except jawgen.PartError:
            continue
        g = part.geometry
        parts += 1
        th = toppling.theta_grid(g, td)
        top = float(np.max(g.vertices[:, 1]))
        cand = []
        for dAp, _ in toppling.candidate_heights(g):
            for dA in np.linspace(0.04, 0.98, 25) * top:
                st = toppling.evaluate(g, th, dA, dAp)
                old = old_failures(st)
                if any((v & (st.g > 0)).any() for v in old.values()):
                    continue                                 # fails while rolling: not a settling question
                # a tip loses the part: no run
                lost = bool(old["contact"].any() or old["constraint"].any())
                new = first_failure(st, st.failures())
                ambiguous = new[0] == "jamming" and first_failure(st, drive_on_failures(st))[0] != "jamming"
                cand.append((dA, dAp, first_failure(st, old), new, lost,
                             first_failure(st, drive_on_failures(st)), ambiguous))
        judged.update((x[2][0] or "ok", x[3][0] or "ok") for x in cand)
        judged_drive_on.update((x[5][0] or "ok") for x in cand)
        if not cand:
            continue
        pick = [cand[i] for i in rng.choice(len(cand), min(args.per, len(cand)), replace=False)]
        pick += [x for x in cand if x[2][0] == "rolling" and x not in pick][:2]
        for dA, dAp, old, new, lost, drive_on, ambiguous in pick:
            sim = None if lost else simulate_pick(part, td, dA, dAp)["success"]
            rows.append({"part": parts - 1, "theta_d_deg": round(math.degrees(td), 3),
                         "theta_t_deg": round(math.degrees(r.theta_t), 3), "d_A": dA, "d_A_prime": dAp,
                         "old": old, "new": new, "drive_on": drive_on, "ambiguous": ambiguous, "sim": sim})
    n_judged = sum(judged.values())
    print(f"every pair that passes the rolling phase: {n_judged}; accepted by the old rules "
          f"{sum(k for (o, _), k in judged.items() if o == 'ok')}, by today's "
          f"{sum(k for (_, n), k in judged.items() if n == 'ok')} (by the reverted drive-on variant "
          f"{judged_drive_on['ok']}); old first failure → new: "
          + ", ".join(f"{o} → {n}: {k}" for (o, n), k in sorted(judged.items())))
    table = Counter((r["old"][0] or "ok", r["new"][0] or "ok", r["sim"]) for r in rows)
    print(f"{parts} parts with settling targets (seed {args.seed}), {len(rows)} pairs simulated, "
          f"{time.perf_counter() - t0:.0f} s")
    for (o, n, s), k in sorted(table.items(), key=str):
        print(f"  old {o:<9} -> new {n:<9} | sim reaches θd: {s}: {k}")
    for r in rows:
        if r["new"][0] is not None and r["sim"]:
            print(f"  still rejected, sim ok: part {r['part']} (θd {r['theta_d_deg']}°, "
                  f"θt {r['theta_t_deg']}°): {r['new'][0]} at {r['new'][1]}°"
                  + (" (ambiguous: the driven mode balances too)" if r["ambiguous"] else ""))
    gained = [r for r in rows if r["old"][0] is not None and r["new"][0] is None]
    drive_on_only = [r for r in rows if r["new"][0] is not None and r["drive_on"][0] is None]
    out = {"parts": parts, "seed": args.seed, "judged": n_judged,
           "judged_old_ok": sum(k for (o, _), k in judged.items() if o == "ok"),
           "judged_new_ok": sum(k for (_, n), k in judged.items() if n == "ok"),
           "judged_drive_on_ok": judged_drive_on["ok"], "pairs": len(rows),
           "old_ok": sum(r["old"][0] is None for r in rows), "new_ok": sum(r["new"][0] is None for r in rows),
           "gained": len(gained), "gained_sim_ok": sum(bool(r["sim"]) for r in gained),
           "new_ok_sim_fail": sum(r["new"][0] is None and r["sim"] is False for r in rows),
           "new_rejected_sim_ok": sum(r["new"][0] is not None and bool(r["sim"]) for r in rows),
           "drive_on_only": len(drive_on_only),
           "drive_on_only_sim_ok": sum(bool(r["sim"]) for r in drive_on_only)}
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
