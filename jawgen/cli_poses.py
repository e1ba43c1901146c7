"""`jawgen poses FILE`: the stable poses of a mesh (or a mesh part file) and which re-orientations a compensatory
grasp can make; `jawgen design FILE --from-pose I --to-pose J` (the design flags are registered here)."""
from __future__ import annotations

import concurrent.futures
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from .grasp.search import design
from .mechanics.analysis import analyze
from .mesh import MeshInput, mesh_input, planar_problem, pose_groups, posed_mesh
from .part import Part, PartError, part_from_dict

MESH_SUFFIXES = {".stl", ".obj", ".ply", ".3mf", ".glb", ".gltf", ".off"}
PARTIAL_STEP_DEG = 5.0      # partial targets tried below a landing angle: every 5° down to 5°
CLUSTER_DEG = 2.0           # stable poses (and a pose's neighbours) closer than this are listed as one
PART_FIELDS = ("mu_table", "mu_tip", "epsilon", "com_uncertainty", "gripper", "d_A_prime")


# ---------------------------------------------------------------------------------------------------------------
# input: a bare mesh or a part file, with command-line overrides

def read_input(file, args) -> tuple[dict, Path, str, list[str]]:
    """The part-file table for FILE (a TOML part file, or a bare mesh file), with the command line's --units,
    --density, --com, --mu-table, --mu-tip, --flatness, --repair, --use-hull applied. Returns (table, base folder, name, notes
    for the output: the unit when it is the default)."""
    path = Path(file)
    if not path.is_file():
        raise PartError("file", f"no file at {path}; give a mesh (STL, OBJ, PLY, 3MF, GLB) or a part file (.toml)")
    notes = []
    if path.suffix.lower() == ".toml":
        import tomllib

        try:
            data = tomllib.loads(path.read_bytes().decode("utf-8-sig"))
        except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise PartError("file", f"{path} is not a valid UTF-8 TOML part file: {exc}")
        if "mesh" not in data:
            raise PartError("mesh", f"{path} has no `mesh` field: `jawgen poses` needs a mesh or a mesh part file")
        name = str(data.get("name", path.stem))
    elif path.suffix.lower() in MESH_SUFFIXES:
        data, name = {"mesh": str(path.resolve()), "units": "mm"}, path.stem
        if getattr(args, "units", None) is None:
            notes.append("units: mm (the default for a bare mesh; --units to change)")
    else:
        raise PartError("file", f"{path.name}: not a part file (.toml) or a mesh ({', '.join(sorted(MESH_SUFFIXES))})")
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


# ---------------------------------------------------------------------------------------------------------------
# the grasp column: one transition, partial targets included

def transitions(source: MeshInput, cluster_deg: float = CLUSTER_DEG) -> list[dict]:
    """For each stable pose, its neighbours across hull edges, those whose normals lie within `cluster_deg` of
    each other listed as one (the first, lowest index, stands for the rest: on a curved part hundreds of strips
    border one flat face). Returns dicts: from, to, members (neighbour indices), stable (of `to`)."""
    poses, out = source.poses, []
    cos_limit = math.cos(math.radians(cluster_deg))
    for pose in poses:
        if not pose.stable:
            continue
        groups: list[list[int]] = []
        for other in sorted(set(int(o) for o in pose.neighbours)):
            for group in groups:
                if poses[group[0]].normal @ poses[other].normal >= cos_limit:
                    group.append(other)
                    break
            else:
                groups.append([other])
        out += [{"from": pose.index, "to": g[0], "members": g, "stable": bool(poses[g[0]].stable)} for g in groups]
    return out


def transition_task(source: MeshInput, data: dict, name: str, t: dict, budget_s: float) -> dict:
    """The picklable work for one transition: the planar problem (mm -> part units) and the Part's fields."""
    pp = planar_problem(source.mesh, source.mass.com, t["from"], target_pose=t["to"], poses=source.poses)
    sc = source.scale
    fields = {k: data[k] for k in PART_FIELDS if k in data}
    fields.update(outline=pp.outline / sc, com=pp.com / sc, thickness=pp.thickness / sc, units=source.units,
                  name=f"{name}-{t['from']}-to-{t['to']}")
    return {"fields": fields, "landing_deg": math.degrees(pp.landing_angle), "edge": pp.toppling_edge,
            "budget_s": budget_s}


def partial_angles(landing_deg: float, step: float = PARTIAL_STEP_DEG) -> list[float]:
    """The targets tried for a transition: the landing itself, then every `step` degrees below it, largest
    first (a grasp that tips the part most of the way is the more useful one)."""
    below = [step * k for k in range(int(math.ceil(landing_deg / step)) - 1, 0, -1)]
    return [round(landing_deg, 6)] + [a for a in below if a < landing_deg - 1e-6]


def grasp_for_transition(task: dict) -> dict:
    """Whether a compensatory grasp makes this transition, trying the full landing and then partial targets
    (`partial_angles`) until one designs or the time budget runs out (checked between attempts; one design
    attempt is not interrupted). Returns grasp (True/False), target_angle_deg, partial, tips (part units) for a
    yes; reason (the landing's, the most telling) and tried_deg for a no; cut_short and seconds always."""
    start = time.monotonic()
    landing, tried, reason = task["landing_deg"], [], None
    for angle in partial_angles(landing):
        if tried and time.monotonic() - start > task["budget_s"]:
            return {"grasp": False, "reason": reason, "tried_deg": tried, "cut_short": True,
                    "seconds": round(time.monotonic() - start, 3)}
        tried.append(angle)
        try:
            part = Part(target_angle=angle, **task["fields"])
            if angle != tried[0] and not analyze(part).feasible:
                continue                                   # no toppling-tip height: the full search cannot succeed
            found = design(part, max_alternatives=0)
        except PartError as exc:
            reason = reason or str(exc)
            continue
        if found.feasible:
            return {"grasp": True, "target_angle_deg": angle, "partial": angle != tried[0],
                    "toppling_edge": task["edge"], "tips": found.to_dict()["tips"], "tried_deg": tried,
                    "cut_short": False, "seconds": round(time.monotonic() - start, 3)}
        reason = reason or (found.reasons[0] if found.reasons else "no design")
    return {"grasp": False, "reason": reason, "tried_deg": tried, "cut_short": False,
            "seconds": round(time.monotonic() - start, 3)}


def fill_grasps(tasks: list[dict], jobs: int, progress) -> list[dict]:
    """Run `grasp_for_transition` over tasks on `jobs` processes (in this process when 1), calling
    progress(done, total) as each finishes. Results in the order of `tasks`."""
    results: list[dict | None] = [None] * len(tasks)
    if jobs <= 1:
        for k, task in enumerate(tasks):
            results[k] = grasp_for_transition(task)
            progress(k + 1, len(tasks))
        return results
    with concurrent.futures.ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(grasp_for_transition, task): k for k, task in enumerate(tasks)}
        for done, future in enumerate(concurrent.futures.as_completed(futures), start=1):
            results[futures[future]] = future.result()
            progress(done, len(tasks))
    return results


class _Progress:
    """A progress bar on standard error: redrawn in place on a terminal, a line per tenth otherwise."""

    def __init__(self, enabled: bool):
        self.enabled, self.tty, self.start, self.last = enabled, sys.stderr.isatty(), time.monotonic(), -1

    def __call__(self, done: int, total: int):
        if not self.enabled or total == 0:
            return
        elapsed = time.monotonic() - self.start
        if self.tty:
            filled = int(30 * done / total)
            print(f"\r  grasps [{'#' * filled}{'.' * (30 - filled)}] {done}/{total} ({elapsed:.0f} s)", end="",
                  file=sys.stderr, flush=True)
            if done == total:
                print(file=sys.stderr)
        elif done * 10 // total != self.last:
            self.last = done * 10 // total
            print(f"  grasps: {done}/{total} transitions ({elapsed:.1f} s)", file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------------------------
# the table

def pose_rows(source: MeshInput) -> list[dict]:
    """Every hull facet (the JSON contract: index, normal, stable, probability, height and area in part units,
    rolls_onto, transitions), with `group` (the pose a user cannot tell this one from, when stable)."""
    sc, rows = source.scale, []
    group_of = {m: g["index"] for g in pose_groups(source.poses, CLUSTER_DEG) for m in g["members"]}
    for p in source.poses:
        rows.append({"index": p.index, "normal": [round(float(x), 12) + 0.0 for x in p.normal],
                     "stable": bool(p.stable), "probability": round(float(p.probability), 12),
                     "height": round(float(p.height / sc), 9), "area": round(float(p.area / sc / sc), 9),
                     "rolls_onto": int(p.rolls_onto), "group": group_of.get(p.index), "transitions": []})
    return rows


def _grasp_text(t: dict, units: str) -> str:
    g = t.get("grasp")
    if g is None:
        return "grasp: — (" + t.get("reason", "not computed") + ")"
    if g:
        tips = t["tips"]
        where = (f"part-way, at {t['target_angle_deg']:.0f}° (toppling_edge = {t['toppling_edge']}, target_angle = "
                 f"{t['target_angle_deg']:g})" if t["partial"] else "onto it")
        return (f"grasp: yes {where}: dA = {tips['d_A']:.4g}, dA' = {tips['d_A_prime']:.4g}, "
                f"xAB = {tips['x_AB']:.4g} {units}")
    cut = f"; cut short after {t['seconds']:.1f} s (--budget)" if t.get("cut_short") else ""
    tried = t.get("tried_deg") or []
    also = f" (tried {tried[0]:.4g}° down to {tried[-1]:.4g}°{cut})" if len(tried) > 1 else cut
    return f"grasp: no: {t.get('reason')}{also}"


def cmd_poses(args) -> int:
    from . import cli

    data, base, name, notes = read_input(args.part, args)
    source = mesh_input(data, base, confine=False)
    rows = pose_rows(source)
    stable = [r for r in rows if r["stable"]]
    groups = pose_groups(source.poses, CLUSTER_DEG)
    if not args.json:
        cli._log(args, f"{name}: {len(rows)} hull facets, {len(stable)} stable poses in {len(groups)} groups "
                       f"(normals within {CLUSTER_DEG:g}°), units {source.units}", 0)
        if any(len(g["members"]) > 1 for g in groups) and not data.get("flatness"):
            notes.append("some stable poses are nearly the same face: --flatness 0.25 merges faces within 0.25°")
        for n in notes + ([f"repair: {source.repair.describe()}"] if source.repair else []):
            cli._log(args, f"  note: {n}", 0)
        cli._log(args, f"  {'pose':>4}  {'prob':>7}  {'height':>8}  normal                     same as", 0)
        for g in groups:
            r = rows[g["index"]]
            n = ", ".join(f"{x:+.3f}" for x in r["normal"])
            same = ", ".join(map(str, g["members"][1:6])) + (" …" if len(g["members"]) > 6 else "")
            cli._log(args, f"  {r['index']:>4}  {g['probability']:7.4f}  {r['height']:8.3f}  [{n}]  {same}", 0)
        sys.stdout.flush()
    if args.pictures:
        draw_poses(source, groups, Path(args.pictures), name)
        cli._log(args, f"  wrote {len(groups)} pictures into {args.pictures}/", 0)

    todo = transitions(source)
    missing = _missing_frictions(data)
    if args.no_grasps or missing:
        why = "--no-grasps" if args.no_grasps else f"needs {' and '.join('--' + m.replace('_', '-') for m in missing)}"
        results = [{"grasp": None, "reason": why} for _ in todo]
    else:
        tasks = [transition_task(source, data, name, t, args.budget) for t in todo]
        jobs = args.jobs or min(os.cpu_count() or 1, 8)
        results = fill_grasps(tasks, jobs, _Progress(not args.quiet))
    for t, result in zip(todo, results):
        normals = source.poses[t["from"]].normal @ source.poses[t["to"]].normal   # the landing angle's cosine
        rows[t["from"]]["transitions"].append({"to": t["to"], "stable": t["stable"], "also": t["members"][1:],
                                               "angle_deg": round(math.degrees(math.acos(np.clip(normals, -1, 1))),
                                                                  6), **result})
    if args.json:
        cli._emit_json(rows)
        return 0
    cut = sum(1 for r in results if r.get("cut_short"))
    cli._log(args, f"  transitions (one roll across a hull edge; neighbours within {CLUSTER_DEG:g}° listed once)"
                   + (f"; {cut} cut short by the {args.budget:g} s budget" if cut else ""), 0)
    for r in stable:
        for t in r["transitions"]:
            also = f" (+{len(t['also'])} within {CLUSTER_DEG:g}°)" if t["also"] else ""
            cli._log(args, f"    {r['index']:>4} → {t['to']:>4}{also} by {t['angle_deg']:7.2f}°  "
                           f"{_grasp_text(t, source.units)}", 0)
    return 0


# ---------------------------------------------------------------------------------------------------------------
# pictures

def draw_poses(source: MeshInput, groups: list[dict], folder: Path, name: str) -> None:
    """One PNG per pose group, pose_<index>.png: the part resting on the table in that pose (Pose.transform),
    seen from the side and from above, written into a temporary folder and moved into place."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise PartError("pictures", "drawing poses needs matplotlib: pip install matplotlib") from None
    tmp = folder.with_name(folder.name + ".tmp")
    tmp.mkdir(parents=True, exist_ok=True)
    for g in groups:
        pose = source.poses[g["index"]]
        posed = posed_mesh(source.mesh, pose.transform)
        fig = plt.figure(figsize=(6, 3.2))
        for k, (elev, azim) in enumerate(((8, -60), (60, -60))):
            ax = fig.add_subplot(1, 2, k + 1, projection="3d")
            ax.plot_trisurf(*posed.vertices.T, triangles=posed.faces, color="#8aa6c1", edgecolor="none",
                            shade=True)
            lo, hi = posed.bounds
            span = float(np.max(hi - lo))
            grid = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]) * 0.6 * span
            ax.plot(grid[:, 0], grid[:, 1], 0 * grid[:, 0], color="0.4", lw=1)
            ax.set_box_aspect((1, 1, 1))
            ax.set_xlim(-0.6 * span, 0.6 * span), ax.set_ylim(-0.6 * span, 0.6 * span), ax.set_zlim(0, 1.2 * span)
            ax.view_init(elev=elev, azim=azim)
            ax.set_axis_off()
        fig.suptitle(f"{name}: pose {pose.index}, p = {g['probability']:.3f}", fontsize=10)
        fig.savefig(tmp / f"pose_{pose.index}.png", dpi=80)
        plt.close(fig)
    if folder.exists():
        for old in folder.glob("pose_*.png"):
            old.unlink()
        for new in tmp.iterdir():
            new.replace(folder / new.name)
        tmp.rmdir()
    else:
        tmp.replace(folder)


# ---------------------------------------------------------------------------------------------------------------
# `jawgen design FILE --from-pose I --to-pose J`

def add_mesh_flags(p) -> None:
    """The flags a bare mesh needs (it carries no units or frictions): shared by poses and design."""
    p.add_argument("--units", choices=("mm", "cm", "in", "m"), help="the mesh file's unit (default mm)")
    p.add_argument("--density", type=float, help="density in g/cm^3 (default: uniform; the mass is then unknown)")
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
        raise PartError("from_pose", "give both --from-pose I and --to-pose J (pose indices from `jawgen poses`)")
    data, base, name, notes = read_input(args.part, args)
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


def register(sub, common):
    p = sub.add_parser("poses", parents=[common], help="stable poses of a mesh and feasible re-orientations",
                       description="Every stable pose of the mesh's convex hull (coplanar triangles merged; poses "
                                   "whose normals lie within 2° grouped, probabilities summed, most probable first), "
                                   "printed at once; then, for each neighbouring pose one roll away, whether a "
                                   "compensatory grasp makes that rotation (onto it, or part-way), computed in "
                                   "parallel. FILE is a mesh (STL, OBJ, PLY, 3MF, GLB) or a part file, with or "
                                   "without a target.")
    p.add_argument("part", metavar="FILE", help="mesh file, or mesh part file (.toml with mesh = ...)")
    p.add_argument("--json", action="store_true", help="print the pose list as JSON only")
    p.add_argument("--no-grasps", "--no-design", dest="no_grasps", action="store_true",
                   help="skip the grasp column (the pose list only)")
    p.add_argument("-j", "--jobs", type=int, default=0, help="processes for the grasp column (default: the cores)")
    p.add_argument("--budget", type=float, default=30.0,
                   help="seconds per transition before its partial targets are cut short (default 30)")
    p.add_argument("--pictures", metavar="DIR", help="draw each pose group resting on the table into DIR")
    add_mesh_flags(p)
    p.set_defaults(func=cmd_poses)
