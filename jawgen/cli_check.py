"""`jawgen check out/<part>/`: re-run every check on a written design folder.

The jaws are rebuilt from design.json (its `part_input` and `tips`; the build is deterministic) and checked again
(clearance over the trajectory, B/B' first touch, table gap, wall, tool radius, mesh); the STL files on disk are read
back and checked as meshes (watertight, winding, volume, one body) and compared with the rebuilt solids (volume).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path


def check_folder(folder) -> dict:
    """{"ok": bool, "checks": [...]} for a design folder (see module docstring)."""
    import trimesh

    from .cad import profiles, solids
    from .cad.build import jaw_inputs, trimmed_pair
    from . import checks as chk
    from .grasp.search import design_from_tips
    from .part import part_from_dict
    from . import __version__

    folder = Path(folder)
    doc = json.loads((folder / "design.json").read_text())
    if not doc.get("feasible"):
        raise ValueError(f"{folder}/design.json holds no feasible design (reasons: {doc.get('reasons')})")
    part = part_from_dict(doc["part_input"], name=doc["part"])
    written = doc.get("jawgen_version")                   # absent before jawgen recorded it
    design = design_from_tips(part, doc["tips"])
    inputs = jaw_inputs(design)
    mirrored = part.geometry.mirrored
    reports = []
    for style in ("tips", "swept"):
        make = profiles.tips_profile if style == "tips" else profiles.swept_profile
        made = {}
        for side in ("right", "left"):
            out_side = {"right": "left", "left": "right"}[side] if mirrored else side
            if (folder / f"jaw_{out_side}_{style}.stl").is_file():
                made[side] = make(inputs[side])
        if len(made) == 2:  # jaws that would meet at θd were trimmed clear of each other when they were written
            made["right"], made["left"], _, _ = trimmed_pair(design, made["right"], made["left"])
        for side, prof in made.items():
            out_side = {"right": "left", "left": "right"}[side] if mirrored else side
            stl = folder / f"jaw_{out_side}_{style}.stl"
            solid = solids.jaw_solid(prof, inputs[side])
            label = f"{out_side} jaw ({style})"
            reports.append(chk.run_checks(prof, solid, inputs[side], label=label))
            mesh = trimesh.load(stl, force="mesh")
            mesh.merge_vertices()
            vol_file, vol_built = float(mesh.volume), float(solids.to_trimesh(solid).volume)
            same = abs(vol_file - vol_built) <= 1e-6 * max(vol_built, 1.0)
            msg = (f"{stl.name}: watertight {mesh.is_watertight}, winding {mesh.is_winding_consistent}, volume "
                   f"{vol_file:.3f} mm³ (rebuilt from design.json: {vol_built:.3f} mm³)")
            if not same and written != __version__:
                msg += (f"; the folder was written by {'jawgen ' + written if written else 'an older jawgen'} and "
                        f"rebuilt by jawgen {__version__}, whose jaws may differ: re-run `jawgen design` to "
                        f"compare like with like")
            reports.append(chk.CheckReport.of([chk.Check(
                "file_matches_design", bool(same and mesh.is_watertight and mesh.is_winding_consistent),
                vol_file, vol_built, {"label": label, "file": stl.name}, msg)]))
    if not reports:
        raise ValueError(f"no jaw files (jaw_*_*.stl) in {folder}")
    return chk.merge_reports(reports).to_dict()


def cmd_check(args) -> int:
    from . import cli

    folder = Path(args.folder)
    if not (folder / "design.json").is_file():
        print(f"jawgen: error: folder: no design.json in {folder}; run `jawgen design PART -o {folder}`",
              file=sys.stderr)
        return cli.EXIT_BAD_INPUT
    try:
        res = check_folder(folder)
    except ValueError as exc:
        print(f"jawgen: error: folder: {exc}", file=sys.stderr)
        return cli.EXIT_BAD_INPUT
    if args.json:
        cli._emit_json(res)
    else:
        bad = [c for c in res["checks"] if not c["ok"]]
        cli._log(args, f"{folder}: {len(res['checks'])} checks, {len(bad)} failed", 0)
        for c in bad:
            cli._log(args, f"  FAILED {c['name']}: {c['message']}", 0)
    return 0 if res["ok"] else 1


def register(sub, common):
    c = sub.add_parser("check", parents=[common], help="re-run all checks on a design folder",
                       description=__doc__.split("\n\n")[1] if __doc__ else None)
    c.add_argument("folder", help="a folder written by `jawgen design` (holds design.json and the jaw files)")
    c.add_argument("--json", action="store_true", help="print the check report as JSON only")
    c.set_defaults(func=cmd_check)
