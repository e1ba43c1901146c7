"""The verify sweep's parts (tests/test_verify.py: its generator, targets and search) designed under drive
"any" and under "symmetric" on the SAME parts, until `want` parts have an "any" design: which designs
differ, and the verdict of `jawgen verify` (coupled jaws, the toppling and the full run) for each.

tests/test_verify.py's sweep takes the first 30 parts with a design under one drive; under "symmetric" these
are other parts (it designs parts "any" rejects), so its two success rates compare different sets. This
compares like with like. Run: `python bench/bench_verify_drives.py [seed] [want]` (seed 0, 30: ~500 draws,
~15 min on a loaded shared core). Prints one line per part with a design, then a summary and a JSON line.
"""
import json
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_verify import part_with_target, random_part  # noqa: E402

import jawgen  # noqa: E402
from jawgen import verify  # noqa: E402

seed = int(sys.argv[1]) if len(sys.argv) > 1 else 0
want = int(sys.argv[2]) if len(sys.argv) > 2 else 30
rng = np.random.default_rng(seed)
n_any, tries, rows = 0, 0, []
t0 = time.perf_counter()
while n_any < want and tries < 3000:
    tries += 1
    spec = random_part(rng)
    if spec is None:
        continue
    res = {}
    for drive in ("any", "symmetric"):
        part, tr = part_with_target(spec, drive)
        if part is None or not jawgen.analyze(part).feasible:
            res[drive] = None
            continue
        d = jawgen.design(part, per_side=60, explain=False)
        res[drive] = d if d.feasible else None
    if res["any"] is None and res["symmetric"] is None:
        continue
    row = {"try": tries, "size": round(spec.size, 1), "spec": spec.as_dict()}
    tips = {}
    for drive, d in res.items():
        if d is None:
            row[drive] = None
            continue
        t = d.to_dict()["tips"]
        tips[drive] = t
        v = verify.verify_design(d)
        row[drive] = {"ok": bool(v["success"]), "why": (v["reasons"] or ["-"])[0][:100],
                      "tips": {k: (round(x, 4) if isinstance(x, float) else x) for k, x in t.items()}}
    if res["any"] is not None:
        n_any += 1
    row["same_design"] = (len(tips) == 2 and tips["any"] == tips["symmetric"])
    rows.append(row)
    a, s = row["any"], row["symmetric"]
    print(f"try {tries:4d} size {row['size']:6.1f}: "
          f"any {'-' if a is None else ('ok' if a['ok'] else 'FAIL')}, "
          f"symmetric {'-' if s is None else ('ok' if s['ok'] else 'FAIL')}, same design {row['same_design']}"
          + ("" if s is None or s['ok'] else f"  [sym: {s['why']}]")
          + ("" if a is None or a['ok'] else f"  [any: {a['why']}]"),
          flush=True)
def verdict(cell):
    return "none" if cell is None else ("ok" if cell["ok"] else "fail")


table = Counter((verdict(r["any"]), verdict(r["symmetric"]), r["same_design"]) for r in rows)
print(f"{tries} draws, {time.perf_counter() - t0:.0f} s; (any, symmetric, same design): count")
for k, n in sorted(table.items()):
    print(f"  {k}: {n}")
sym = [r for r in rows if r["symmetric"] is not None]
summary = {"seed": seed, "draws": tries, "any_designs": n_any,
           "any_ok": sum(verdict(r["any"]) == "ok" for r in rows),
           "symmetric_first_30_ok": sum(r["symmetric"]["ok"] for r in sym[:30]),
           "symmetric_first_30": len(sym[:30]),
           "recovered": sum(r["any"] is None for r in rows),
           "recovered_ok": sum(r["any"] is None and r["symmetric"]["ok"] for r in rows),
           "any_only": sum(r["symmetric"] is None for r in rows),
           "both_differ": sum(r["any"] is not None and r["symmetric"] is not None and not r["same_design"]
                              for r in rows)}
print(json.dumps(summary))
