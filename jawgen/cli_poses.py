"""`jawgen poses PART`: the stable poses of a mesh part and which re-orientations a compensatory grasp can make."""
from __future__ import annotations

import dataclasses

import numpy as np

from .cli_part import add_strict, load_part_checked
from .part import Part, PartError


def pose_table(part: Part, *, design_grasps: bool = True) -> list:
    """Every coplanar-merged hull facet of a mesh part: normal (unit, outward, mesh frame), stable, probability,
    height (part units), and for a stable pose each neighbour across a hull edge with the rotation angle and whether
    a compensatory grasp exists for that rotation (toppling analysis, then the full design search)."""
    from .grasp.search import design
    from .mechanics.analysis import analyze
    from .mesh import planar_problem

    info = part.extra.get("mesh")
    if not info:
        raise PartError("mesh", "`jawgen poses` needs a mesh part (a part file with `mesh = ...`)")
    mesh, poses, sc = info["mesh"], info["poses"], part.scale
    com = info["mass"].com
    out = []
    for p in poses:
        row = {"index": p.index, "normal": [round(float(x), 12) + 0.0 for x in p.normal], "stable": bool(p.stable),
               "probability": round(float(p.probability), 12), "height": round(float(p.height / sc), 9),
               "area": round(float(p.area / sc / sc), 9), "rolls_onto": int(p.rolls_onto), "transitions": []}
        if p.stable:
            for other in sorted(set(int(o) for o in p.neighbours)):
                t = {"to": other, "stable": bool(poses[other].stable)}
                try:
                    pp = planar_problem(mesh, com, p.index, target_pose=other)
                    t["angle_deg"] = round(float(np.degrees(pp.target_angle)), 6)
                    sub = dataclasses.replace(part, outline=pp.outline / sc, com=pp.com / sc,
                                              thickness=pp.thickness / sc, target_angle=t["angle_deg"],
                                              target_edge=None, name=f"{part.name}-{p.index}-to-{other}")
                    a = analyze(sub)
                    t["toppling_feasible"] = bool(a.feasible)
                    if a.feasible and design_grasps:
                        d = design(sub, max_alternatives=0)
                        t["grasp"] = bool(d.feasible)
                        if d.feasible:
                            t["tips"] = d.to_dict()["tips"]
                        else:
                            t["reason"] = d.reasons[0]
                    else:
                        t["grasp"] = False if a.feasible is False else None
                except (PartError, ValueError) as exc:
                    t["grasp"] = False
                    t["reason"] = str(exc)
                row["transitions"].append(t)
        out.append(row)
    return out


def cmd_poses(args) -> int:
    from . import cli

    part = load_part_checked(args.part, args.strict)
    rows = pose_table(part, design_grasps=not args.no_design)
    if args.json:
        cli._emit_json(rows)
        return 0
    cli._log(args, f"{part.name}: {len(rows)} hull facets, {sum(r['stable'] for r in rows)} stable", 0)
    cli._log(args, f"  {'pose':>4}  {'stable':6}  {'prob':>7}  {'height':>8}  normal", 0)
    for r in rows:
        n = ", ".join(f"{x:+.3f}" for x in r["normal"])
        cli._log(args, f"  {r['index']:>4}  {str(r['stable']):6}  {r['probability']:7.4f}  {r['height']:8.3f}  [{n}]", 0)
        for t in r["transitions"]:
            g = {True: "grasp: yes", False: "grasp: no", None: "grasp: —"}[t.get("grasp")]
            cli._log(args, f"        → pose {t['to']:>3} by {t.get('angle_deg', float('nan')):7.2f}°  {g}"
                           + (f"  ({t['reason'][:90]})" if t.get("reason") and args.verbose else ""), 0)
    return 0


def register(sub, common):
    p = sub.add_parser("poses", parents=[common], help="stable poses of a mesh part and feasible re-orientations",
                       description="Every facet of the mesh's convex hull (coplanar triangles merged) with its "
                                   "outward normal, stability and quasi-static landing probability; for each stable "
                                   "pose, the neighbouring poses one hull edge away and whether a compensatory grasp "
                                   "makes that rotation.")
    p.add_argument("part", help="mesh part file (.toml with mesh = ...)")
    p.add_argument("--json", action="store_true", help="print the pose list as JSON only")
    p.add_argument("--no-design", action="store_true", help="only the toppling analysis for each rotation (faster)")
    add_strict(p)
    p.set_defaults(func=cmd_poses)
