"""Interleaved A/B of the STEP export (`step.write_step` of the lever's four jaws) in one process.

The lever's jaws are built once (this tree's jawgen, `jaws.build_and_check`) and their primitives taken as
`jaws._export` takes them (`step.jaw_features(profile, bands)`, fit_tol the side's certified error); then,
round after round, the four STEP files are written by OLD_TREE's `jawgen/cad/step.py` (loaded as the module
`jawgen.cad.step_old`, its relative imports taken from this tree, so only step.py differs) and by this
tree's, each timed in CPU seconds (`time.process_time`). In one process both see the same load and warm
caches, so a change of ~0.05 s in ~0.75 s is visible where whole-run A/Bs (`ab_end_to_end.py`, ~6 s a run)
cannot resolve it. Also says whether the two trees' files are byte-identical (SOURCE_DATE_EPOCH is set).
Prints the medians; the last line is one JSON object.

    python bench/ab_step.py OLD_TREE [--rounds 8]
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
    import jawgen
    from jawgen import jaws, load_part
    from jawgen.cad import profiles, step

    old = old_module(args.old_tree, "jawgen/cad/step.py", "jawgen.cad.step_old")
    out = Path(tempfile.mkdtemp(prefix="jawgen-abstep-"))
    design = jawgen.design(load_part(LEVER))
    (out / "run").mkdir()
    built = jaws.build_and_check(design, out / "run")
    mirrored = design.part.geometry.mirrored
    jobs = []
    for (side, style), prof in sorted(built.profiles.items()):
        bands = built.bands.get((side, style))
        if mirrored:
            prof = profiles.mirror_profile(prof)
            bands = None if bands is None else [(y0, y1, profiles.mirror_x(m)) for y0, y1, m in bands]
        jobs.append((f"jaw_{side}_{style}.step", step.jaw_features(prof, bands),
                     built.inputs[side].certified_error))
    cpu = {"old": [], "new": []}
    identical = True
    for i in range(args.rounds):
        written = {}
        for key, module in (("old", old), ("new", step)):
            folder = Path(tempfile.mkdtemp(dir=out))
            t = time.process_time()
            for name, features, fit_tol in jobs:
                module.write_step(folder / name, features, fit_tol=fit_tol)
            cpu[key].append(time.process_time() - t)
            written[key] = [(folder / name).read_bytes() for name, _, _ in jobs]
        identical &= written["old"] == written["new"]
        print(f"round {i + 1}: old {cpu['old'][-1]:.3f} s, new {cpu['new'][-1]:.3f} s", flush=True)
    med = medians(cpu)
    print(f"median CPU s of the four STEP files: old {med['old']:.3f}, new {med['new']:.3f}, "
          f"saved {med['old'] - med['new']:.3f}; files byte-identical: {identical}")
    print(json.dumps({"cpu_s": cpu, "median_cpu_s": {k: round(v, 3) for k, v in med.items()},
                      "identical": identical, "rounds": args.rounds,
                      "old_tree": str(Path(args.old_tree).resolve())}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
