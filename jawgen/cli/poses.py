"""`jawgen poses FILE`: the stable poses of a mesh (or a mesh part file) and which re-orientations a
compensatory grasp can make; `jawgen design FILE --from-pose I --to-pose J` (the design flags are registered
here)."""
from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np

from ..mesh import mesh_input, pose_groups
from ..part import Part, PartError, part_file_warnings, part_from_dict
from ..poses import (
    CLUSTER_DEG,
    ProgressBar,
    draw_poses,
    fill_grasps,
    grasp_text,
    pose_rows,
    transition_task,
    transitions,
)
from ._args import add_strict, report_warnings
from ._output import emit_json, log

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib

MESH_SUFFIXES = {".stl", ".obj", ".ply", ".3mf", ".glb", ".gltf", ".off"}


# ------------------------------------------------------------------------------------------------------------
# input: a bare mesh or a part file, with command-line overrides

def read_input(file, args) -> tuple[dict, Path, str, list[str]]:
    """The part-file table for FILE (a TOML part file, or a bare mesh file), with the command line's --units,
    --density, --com, --mu-table, --mu-tip, --flatness, --repair, --use-hull applied. Returns (table, base
    folder, name, notes for the output: the unit when it is the default)."""
    path = Path(file)
    if not path.is_file():
        raise PartError(
            "file", f"no file at {path}; give a mesh (STL, OBJ, PLY, 3MF, GLB) or a part file (.toml)"
        )
    notes = []
    if path.suffix.lower() == ".toml":
        try:
            data = tomllib.loads(path.read_bytes().decode("utf-8-sig"))
        except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise PartError("file", f"{path} is not a valid UTF-8 TOML part file: {exc}") from exc
        if "mesh" not in data:
            raise PartError(
                "mesh", f"{path} has no `mesh` field: `jawgen poses` needs a mesh or a mesh part file"
            )
        name = str(data.get("name", path.stem))
    elif path.suffix.lower() in MESH_SUFFIXES:
        data, name = {"mesh": str(path.resolve()), "units": "mm"}, path.stem
        if getattr(args, "units", None) is None:
            notes.append("units: mm (the default for a bare mesh; --units to change)")
    else:
        raise PartError(
            "file", f"{path.name}: not a part file (.toml) or a mesh ({', '.join(sorted(MESH_SUFFIXES))})"
        )
    for key in ("units", "density", "com", "mu_table", "mu_tip", "flatness"):
        value = getattr(args, key, None)
        if value is not None:
            data[key] = list(value) if key == "com" else value
    for key in ("repair", "use_hull"):
        if getattr(args, key, False):
            data[key] = True
    if "density" not in data and "com" not in data:
        notes.append("density: uniform (the COM is the mesh's centroid; --density or --com to change)")
    return data, path.resolve().parent, name, notes


def _missing_frictions(data: dict) -> list[str]:
    return [k for k in ("mu_table", "mu_tip") if k not in data]


# ------------------------------------------------------------------------------------------------------------
# the command

def cmd_poses(args) -> int:
    data, base, name, notes = read_input(args.part, args)
    # a mistyped key: a warning, or exit 2 (--strict)
    report_warnings(part_file_warnings(data), args.strict)
    source = mesh_input(data, base, confine=False)
    rows = pose_rows(source)
    stable = [r for r in rows if r["stable"]]
    groups = pose_groups(source.poses, CLUSTER_DEG)
    if not args.json:
        log(args, f"{name}: {len(rows)} hull facets, {len(stable)} stable poses in {len(groups)} groups "
                  f"(normals within {CLUSTER_DEG:g}°), units {source.units}", 0)
        if any(len(g["members"]) > 1 for g in groups) and not data.get("flatness"):
            notes.append(
                "some stable poses are nearly the same face: --flatness 0.25 merges faces within 0.25°"
            )
        for n in notes + ([f"repair: {source.repair.describe()}"] if source.repair else []):
            log(args, f"  note: {n}", 0)
        log(args, f"  {'pose':>4}  {'prob':>7}  {'height':>8}  normal                     same as", 0)
        for g in groups:
            r = rows[g["index"]]
            n = ", ".join(f"{x:+.3f}" for x in r["normal"])
            same = ", ".join(map(str, g["members"][1:6])) + (" …" if len(g["members"]) > 6 else "")
            log(args, f"  {r['index']:>4}  {g['probability']:7.4f}  {r['height']:8.3f}  [{n}]  {same}", 0)
        sys.stdout.flush()
    if args.pictures:
        draw_poses(source, groups, Path(args.pictures), name)
        log(args, f"  wrote {len(groups)} pictures into {args.pictures}/", 0)

    todo = transitions(source)
    missing = _missing_frictions(data)
    if args.no_grasps or missing:
        flags = " and ".join("--" + m.replace("_", "-") for m in missing)
        why = "--no-grasps" if args.no_grasps else f"needs {flags}"
        results = [{"grasp": None, "reason": why} for _ in todo]
    else:
        tasks = [transition_task(source, data, name, t, args.budget) for t in todo]
        jobs = args.jobs or min(os.cpu_count() or 1, 8)
        results = fill_grasps(tasks, jobs, ProgressBar(not args.quiet), args.total_budget)
    for t, result in zip(todo, results, strict=True):  # one result per transition
        normals = source.poses[t["from"]].normal @ source.poses[t["to"]].normal   # the landing angle's cosine
        rows[t["from"]]["transitions"].append(
            {
                "to": t["to"],
                "stable": t["stable"],
                "also": t["members"][1:],
                "angle_deg": round(math.degrees(math.acos(np.clip(normals, -1, 1))), 6),
                **result,
            }
        )
    if args.json:
        emit_json(rows)
        return 0
    cut = sum(1 for r in results if r.get("cut_short"))
    over = sum(1 for r in results if r.get("over_budget"))
    log(args, f"  transitions (one roll across a hull edge, from each pose group's first pose; neighbours "
              f"within {CLUSTER_DEG:g}° listed once)" + (f"; {cut} cut short by the {args.budget:g} s budget"
                                                       if cut else ""), 0)
    if over:
        log(args, f"  note: {over} of {len(results)} transitions not computed: the overall budget of "
                  f"{args.total_budget:g} s ran out (--total-budget to give more, -j for more processes)", 0)
    for r in stable:
        for t in r["transitions"]:
            also = f" (+{len(t['also'])} within {CLUSTER_DEG:g}°)" if t["also"] else ""
            log(args, f"    {r['index']:>4} → {t['to']:>4}{also} by {t['angle_deg']:7.2f}°  "
                      f"{grasp_text(t, source.units)}", 0)
    return 0


# ------------------------------------------------------------------------------------------------------------
# `jawgen design FILE --from-pose I --to-pose J`

def add_mesh_flags(p) -> None:
    """The flags a bare mesh needs (it carries no units or frictions): shared by poses and design."""
    p.add_argument("--units", choices=("mm", "cm", "in", "m"), help="the mesh file's unit (default mm)")
    p.add_argument(
        "--density", type=float, help="density in g/cm^3 (default: uniform; the mass is then unknown)"
    )
    p.add_argument("--com", type=float, nargs=3, metavar=("X", "Y", "Z"), help="centre of mass, file units")
    p.add_argument("--mu-table", dest="mu_table", type=float, help="table friction (needed for grasps)")
    p.add_argument("--mu-tip", dest="mu_tip", type=float, help="tip friction (needed for grasps)")
    p.add_argument("--repair", action="store_true", help="repair a mesh that is not watertight (pymeshfix; "
                                                         "pip install -e '.[mesh]')")
    p.add_argument("--use-hull", dest="use_hull", action="store_true", help="use the mesh's convex hull")
    p.add_argument("--flatness", type=float, metavar="DEG",
                   help="merge hull faces whose normals lie within DEG degrees (e.g. 0.25 for a CAD export "
                        "tessellated flat only to its chordal error; default 0: coplanar faces only). Pose "
                        "indices depend on it: put `flatness = DEG` in the part file that names them")


def add_design_flags(d) -> None:
    """`jawgen design FILE --from-pose I --to-pose J [--target-angle A]` on a mesh or a part file."""
    g = d.add_argument_group("a mesh without a part file (or a part file's mesh, re-targeted)")
    g.add_argument("--from-pose", dest="from_pose", type=int, help="initial pose (from `jawgen poses`)")
    g.add_argument("--to-pose", dest="to_pose", type=int, help="the neighbouring pose to tip towards")
    g.add_argument("--target-angle", dest="to_angle", type=float,
                   help="tip part-way, to this angle in degrees (default: onto --to-pose)")
    add_mesh_flags(g)


def part_for_design(args) -> Part | None:
    """The Part `jawgen design` runs when --from-pose/--to-pose (or a bare mesh) is given, else None (the part
    file as it is). Nothing is written: the table is built here."""
    is_mesh = Path(args.part).suffix.lower() in MESH_SUFFIXES
    if args.from_pose is None and args.to_pose is None and not is_mesh:
        return None
    if args.from_pose is None or args.to_pose is None:
        raise PartError(
            "from_pose", "give both --from-pose I and --to-pose J (pose indices from `jawgen poses`)"
        )
    data, base, name, notes = read_input(args.part, args)
    report_warnings(part_file_warnings(data), getattr(args, "strict", False))
    missing = _missing_frictions(data)
    if missing:
        flags = " and ".join("--" + m.replace("_", "-") for m in missing)
        raise PartError(missing[0], f"a design needs the frictions: give {flags}")
    for key in ("target_pose", "toppling_edge", "target_angle", "target_edge"):
        data.pop(key, None)
    data["initial_pose"] = args.from_pose
    if "density" not in data and "com" not in data:
        data["density"] = 1.0                           # uniform: only the (unused) mass depends on the value
    if args.to_angle is None:
        data["target_pose"] = args.to_pose
    else:
        source = mesh_input(data, base, confine=False)
        neighbours = source.poses[args.from_pose].neighbours.tolist() if 0 <= args.from_pose < len(
            source.poses) else []
        if args.to_pose not in neighbours:
            raise PartError("to_pose", f"pose {args.to_pose} shares no edge with pose {args.from_pose}; its "
                                       f"neighbours are {sorted(set(neighbours))}")
        data["toppling_edge"], data["target_angle"] = neighbours.index(args.to_pose), args.to_angle
    for n in notes:
        print(f"jawgen: note: {n}", file=sys.stderr)
    return part_from_dict(data, name=name, base=base, source=str(args.part), confine_mesh=False)


DESCRIPTION = (
    "Every stable pose of the mesh's convex hull (coplanar triangles merged; poses whose normals lie "
    "within 2° grouped, probabilities summed, most probable first), printed at once; then, for each "
    "neighbouring pose one roll away, whether a compensatory grasp makes that rotation (onto it, or "
    "part-way), computed in parallel. FILE is a mesh (STL, OBJ, PLY, 3MF, GLB) or a part file, with or "
    "without a target."
)


def poses_arguments(p) -> None:
    p.add_argument("part", metavar="FILE", help="mesh file, or mesh part file (.toml with mesh = ...)")
    p.add_argument("--json", action="store_true", help="print the pose list as JSON only")
    p.add_argument("--no-grasps", "--no-design", dest="no_grasps", action="store_true",
                   help="skip the grasp column (the pose list only)")
    p.add_argument(
        "-j", "--jobs", type=int, default=0, help="processes for the grasp column (default: the cores)"
    )
    p.add_argument("--budget", type=float, default=30.0,
                   help="seconds per transition before its partial targets are cut short (default 30)")
    p.add_argument("--total-budget", dest="total_budget", type=float, default=300.0, metavar="SECONDS",
                   help="seconds for the whole grasp column; the transitions not finished by then are "
                        "reported as not computed (default 300)")
    p.add_argument("--pictures", metavar="DIR", help="draw each pose group resting on the table into DIR")
    add_mesh_flags(p)
    add_strict(p)
