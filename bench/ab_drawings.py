"""Interleaved A/B of the shop drawings (`drawing.write_drawings` of the lever's four jaws) in one process.

The lever is designed once (this tree's jawgen); then, round after round, the four drawing PDFs are written
by OLD_TREE's `jawgen/drawing.py` and `jawgen/plots.py` (loaded as the modules `jawgen.drawing_old` and
`jawgen.plots_old`, the old drawing module drawing with the old plots; their other relative imports taken from
this tree, so only those two files differ) and by this tree's, each timed in CPU seconds
(`time.process_time`).
In one process both see the same load and warm caches, so a change of ~0.1 s in ~1 s is visible where
whole-run A/Bs (`ab_end_to_end.py`, ~6 s a run) cannot resolve it. Prints the medians; the last line is one
JSON object.

    python bench/ab_drawings.py OLD_TREE [--rounds 8]
"""
from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _ab_in_process import LEVER, arguments, medians, old_module  # noqa: E402  (bench's shared pieces)


def main(argv=None) -> int:
    args = arguments(__doc__, argv)
    os.environ.setdefault("SOURCE_DATE_EPOCH", "1766000000")
    from jawgen import drawing, load_part, pipeline

    old = {name: old_module(args.old_tree, f"jawgen/{name}.py", f"jawgen.{name}_old")
           for name in ("plots", "drawing")}
    old["drawing"].plots = old["plots"]
    old = old["drawing"]
    out = Path(tempfile.mkdtemp(prefix="jawgen-abdraw-"))
    run = pipeline.run(load_part(LEVER), out / "run", report=False)
    doc = json.loads((out / "run" / "design.json").read_text())
    cpu = {"old": [], "new": []}
    for i in range(args.rounds):
        for key, module in (("old", old), ("new", drawing)):
            t = time.process_time()
            module.write_drawings(run.design, tempfile.mkdtemp(dir=out), run.jaws, doc, run.checks)
            cpu[key].append(time.process_time() - t)
        print(f"round {i + 1}: old {cpu['old'][-1]:.3f} s, new {cpu['new'][-1]:.3f} s", flush=True)
    med = medians(cpu)
    print(f"median CPU s of the four drawings: old {med['old']:.3f}, new {med['new']:.3f}, "
          f"saved {med['old'] - med['new']:.3f}")
    print(json.dumps({"cpu_s": cpu, "median_cpu_s": {k: round(v, 3) for k, v in med.items()},
                      "rounds": args.rounds, "old_tree": str(Path(args.old_tree).resolve())}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
